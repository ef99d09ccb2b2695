// Restart from a checkpoint continues bit-for-bit: N steps straight
// against N/2 steps, save_model, a fresh Model from the same Parameters whose fibers are not
// placed (FiberStart::from_checkpoint, as a resume builds it), load_model, N/2 steps. Every fluid
// value (ghosts included), every FiberSet array, the friction springs and every observe() row after
// the restart must be identical: the exact equality is the point (any state the next step reads and
// the checkpoint misses shows up as a difference, usually within one step), so there is no
// tolerance.
#include "core/Error.hpp"
#include "fibers/Placement.hpp"
#include "io/Checkpoint.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"
#include "simulation/ModelCheckpoint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;

/// A fresh directory under the temporary directory, removed at the end of the test.
class TempDir {
  public:
    explicit TempDir(const std::string& name)
        : m_path(fs::temp_directory_path() /
                 ("fibershear_restart_" + name + "_" + std::to_string(::getpid()))) {
        fs::remove_all(m_path);
        fs::create_directories(m_path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(m_path, ec);
    }
    const fs::path& path() const { return m_path; }

  private:
    fs::path m_path;
};

/// Bitwise equality of two double arrays (so that -0.0 != 0.0 and NaN == NaN by pattern);
/// reports the first difference.
::testing::AssertionResult same_bits(const double* a, const double* b, std::size_t n,
                                     const std::string& what) {
    if (n == 0 || std::memcmp(a, b, n * sizeof(double)) == 0) {
        return ::testing::AssertionSuccess();
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "%s differs at %zu of %zu: %.17g vs %.17g", what.c_str(),
                          i, n, a[i], b[i]);
            return ::testing::AssertionFailure() << buf;
        }
    }
    return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_bits(const std::vector<double>& a, const std::vector<double>& b,
                                     const std::string& what) {
    if (a.size() != b.size()) {
        return ::testing::AssertionFailure()
               << what << ": sizes " << a.size() << " and " << b.size();
    }
    return same_bits(a.data(), b.data(), a.size(), what);
}

template <Location Loc>
::testing::AssertionResult same_field(const Field<Loc>& a, const Field<Loc>& b,
                                      const std::string& what) {
    if (a.size() != b.size()) {
        return ::testing::AssertionFailure() << what << ": sizes differ";
    }
    return same_bits(a.data(), b.data(), a.size(), what);
}

void expect_same_state(const Model& a, const Model& b) {
    const NavierStokes& fa = a.flow();
    const NavierStokes& fb = b.flow();
    EXPECT_TRUE(same_field(fa.velocity().x, fb.velocity().x, "u"));
    EXPECT_TRUE(same_field(fa.velocity().y, fb.velocity().y, "v"));
    EXPECT_TRUE(same_field(fa.velocity().z, fb.velocity().z, "w"));
    EXPECT_TRUE(same_field(fa.pressure(), fb.pressure(), "p"));
    EXPECT_TRUE(same_field(fa.body_force().x, fb.body_force().x, "f_x"));
    EXPECT_TRUE(same_field(fa.body_force().y, fb.body_force().y, "f_y"));
    EXPECT_TRUE(same_field(fa.body_force().z, fb.body_force().z, "f_z"));
    for (int c = 0; c < 3; ++c) {
        EXPECT_TRUE(same_bits(fa.convection_history(c), fb.convection_history(c),
                              "convection history " + std::to_string(c)));
    }
    EXPECT_EQ(fa.step_count(), fb.step_count());
    EXPECT_EQ(fa.time(), fb.time());
    EXPECT_EQ(fa.has_history(), fb.has_history());
    ASSERT_EQ(a.suspension() == nullptr, b.suspension() == nullptr);
    if (!a.suspension()) {
        return;
    }
    const FiberSet& x = a.suspension()->fibers();
    const FiberSet& y = b.suspension()->fibers();
    const std::pair<const char*, PointArrays FiberSet::*> arrays[] = {
        {"position", &FiberSet::position},
        {"previous_position", &FiberSet::previous_position},
        {"velocity", &FiberSet::velocity},
        {"fluid_velocity", &FiberSet::fluid_velocity},
        {"previous_fluid_velocity", &FiberSet::previous_fluid_velocity},
        {"coupling_force", &FiberSet::coupling_force},
        {"interaction_force", &FiberSet::interaction_force}};
    for (const auto& [name, member] : arrays) {
        EXPECT_TRUE(same_bits((x.*member).x, (y.*member).x, std::string(name) + ".x"));
        EXPECT_TRUE(same_bits((x.*member).y, (y.*member).y, std::string(name) + ".y"));
        EXPECT_TRUE(same_bits((x.*member).z, (y.*member).z, std::string(name) + ".z"));
    }
    EXPECT_TRUE(same_bits(x.tension, y.tension, "tension"));
    const auto& ha = a.suspension()->interactions().contact_history();
    const auto& hb = b.suspension()->interactions().contact_history();
    ASSERT_EQ(ha.size(), hb.size());
    for (std::size_t k = 0; k < ha.size(); ++k) {
        EXPECT_EQ(ha[k].fiber_a, hb[k].fiber_a);
        EXPECT_EQ(ha[k].fiber_b, hb[k].fiber_b);
        const double va[5] = {ha[k].location_a, ha[k].location_b, ha[k].spring.x, ha[k].spring.y,
                              ha[k].spring.z};
        const double vb[5] = {hb[k].location_a, hb[k].location_b, hb[k].spring.x, hb[k].spring.y,
                              hb[k].spring.z};
        EXPECT_TRUE(same_bits(va, vb, 5, "spring " + std::to_string(k)));
    }
}

/// Every column of two rows, bitwise (both missing counts as equal).
void expect_same_row(const Observables& a, const Observables& b, long step) {
    for (std::size_t c = 0; c < column_count; ++c) {
        ASSERT_EQ(a.values[c].has_value(), b.values[c].has_value()) << column_names[c];
        if (a.values[c]) {
            EXPECT_TRUE(
                same_bits(&*a.values[c], &*b.values[c], 1,
                          std::string(column_names[c]) + " at step " + std::to_string(step)));
        }
    }
}

/// Runs `steps` straight and `half` + load + the rest, comparing the rows of every step after
/// the restart and the final states. Returns the contacts at the restart point.
/// `perturb` (optional) changes the straight run's initial state: the resumed run gets it only
/// through the checkpoint.
template <class Perturb>
int check_restart(const Parameters& params, long steps, long half, const std::string& name,
                  Perturb perturb) {
    TempDir dir(name);
    Model straight(params);
    perturb(straight);
    Clock clock{0, params.time.dt};
    int contacts_at_restart = 0;
    std::vector<Observables> rows;
    for (long s = 1; s <= steps; ++s) {
        straight.step();
        ++clock.step;
        if (s > half) {
            rows.push_back(straight.observe());
        }
        if (s == half) {
            CheckpointWriter out(dir.path(), clock.step);
            save_model(straight, clock, out);
            out.commit();
            if (straight.suspension()) {
                contacts_at_restart = straight.suspension()->interactions().diagnostics().contacts;
            }
        }
    }

    Model resumed(params, single_rank(), FiberStart::from_checkpoint);
    Clock resumed_clock{};
    const CheckpointReader in(dir.path());
    EXPECT_EQ(in.step(), half);
    load_model(resumed, resumed_clock, in);
    EXPECT_EQ(resumed_clock.step, half);
    EXPECT_EQ(resumed_clock.dt, params.time.dt);
    for (long s = half + 1; s <= steps; ++s) {
        resumed.step();
        ++resumed_clock.step;
        expect_same_row(rows[static_cast<std::size_t>(s - half - 1)], resumed.observe(), s);
    }
    EXPECT_EQ(resumed_clock.step, clock.step);
    // A run that went unstable would compare NaN patterns: make sure it did not.
    EXPECT_NO_THROW(straight.check_stability(clock.step, clock.strain()));
    expect_same_state(straight, resumed);
    return contacts_at_restart;
}

TEST(Restart, FlowOnlyContinuesBitForBit) {
    // Start from rest so that the flow is unsteady (the walls' impulsive start), and a
    // Reynolds number that makes the convection history matter.
    const Parameters p = parse_config("[flow]\nreynolds = 10\ninitial = \"rest\"\n"
                                      "[domain]\nsize = [2, 2, 2]\ncells = [16, 16, 16]\n"
                                      "[time]\ndt = 1e-3\nstrain = 1\n");
    check_restart(p, 20, 10, "flow", [](Model& m) {
        // A 3-D disturbance, w = 0.1 sin(2 pi x / Lx) (divergence-free), so that convection
        // and its AB2 history are not zero as they are for the plane-parallel start-up.
        Field<Location::FaceZ>& w = m.flow().velocity().z;
        const StaggeredGrid& g = m.grid();
        for (int k = 0; k < w.nk(); ++k) {
            for (int j = 0; j < w.nj(); ++j) {
                for (int i = 0; i < w.ni(); ++i) {
                    const double x = g.coordinate(Location::FaceZ, 0, i);
                    w(i, j, k) = 0.1 * std::sin(2.0 * std::acos(-1.0) * x / g.lx());
                }
            }
        }
        m.flow().reset_history();
    });
}

TEST(Restart, RefusesACheckpointOfAnotherCaseButAllowsALongerRun) {
    const std::string base = "[domain]\nsize = [2, 2, 2]\ncells = [8, 8, 8]\n"
                             "[time]\ndt = 1e-3\n";
    const Parameters p = parse_config(base + "strain = 1\n");
    TempDir dir("case");
    Model model(p);
    model.step();
    Clock clock{1, p.time.dt};
    CheckpointWriter out(dir.path(), clock.step);
    save_model(model, clock, out);
    out.commit();
    const CheckpointReader in(dir.path());

    // Another Reynolds number: refused, naming the line of the config that differs.
    Parameters other = p;
    other.flow.reynolds = 0.2;
    Model wrong(other);
    Clock c{};
    try {
        load_model(wrong, c, in);
        ADD_FAILURE() << "a checkpoint of another Reynolds number was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("reynolds"), std::string::npos) << e.what();
    }
    // Another dt: refused too.
    Parameters half_dt = p;
    half_dt.time.dt = 5e-4;
    Model wrong_dt(half_dt);
    EXPECT_THROW(load_model(wrong_dt, c, in), InputError);

    // A longer run, other outputs and limits: the same case, accepted.
    Parameters longer = p;
    longer.time.strain = 3.0;
    longer.time.average_from = 2.0;
    longer.output.every = 0.5;
    longer.limits.cfl = 0.3;
    Model resumed(longer);
    load_model(resumed, c, in);
    EXPECT_EQ(c.step, 1);
    EXPECT_TRUE(same_field(model.flow().velocity().x, resumed.flow().velocity().x, "u"));
}

/// Smallest axis distance between fibers a and b (no periodic image), L.
double fiber_distance(const FiberSet& f, int a, int b) {
    double best = 1e300;
    for (int p = 0; p + 1 < f.points_per_fiber(); ++p) {
        for (int q = 0; q + 1 < f.points_per_fiber(); ++q) {
            best = std::min(best,
                            placement_geometry::segment_distance(
                                f.position.get(f.index(a, p)), f.position.get(f.index(a, p + 1)),
                                f.position.get(f.index(b, q)), f.position.get(f.index(b, q + 1))));
        }
    }
    return best;
}

void shift_fiber(FiberSet& f, int b, const Vec3& by) {
    for (int p = 0; p < f.points_per_fiber(); ++p) {
        f.position.add(f.index(b, p), by);
        f.previous_position.add(f.index(b, p), by);
    }
}

/// Pushes up to `wanted` disjoint pairs of neighbouring fibers into contact, at a gap of 0.9 h_r
/// (overlap delta = -h_r / 10): the placement keeps every gap above h_r and
/// a few hundred steps would pass before shear closes one, so the restart point would see no
/// contact and no friction spring. Each moved fiber is translated as a whole (position and
/// previous position, so its velocity is kept) towards its nearest neighbour, perpendicular to
/// the neighbour's axis, and only when it then stays clear of the walls (as placed) and of
/// every other fiber (gap >= 0).
/// Returns the number of pairs made.
int make_contacts(Model& m, int wanted) {
    FiberSet& f = m.suspension()->fibers();
    const FiberParams& fp = m.parameters().fibers;
    const double d = fp.diameter();
    const double target = d + 0.9 * m.parameters().contact.roughness * d;
    std::vector<char> used(static_cast<std::size_t>(f.count()), 0);
    int made = 0;
    for (int a = 0; a < f.count() && made < wanted; ++a) {
        // Away from the walls, so that no contact force pushes a fiber into the wall's
        // kernel margin.
        if (used[a] || std::abs(f.center(a).y - 0.5 * m.grid().ly()) > 0.25 * m.grid().ly()) {
            continue;
        }
        int b = -1;
        double nearest = 1e300;
        for (int c = 0; c < f.count(); ++c) {
            if (c != a && !used[c]) {
                const double dist = fiber_distance(f, a, c);
                if (dist < nearest) {
                    nearest = dist;
                    b = c;
                }
            }
        }
        if (b < 0 || nearest > 4.0 * d) {
            continue;
        }
        const Vec3 axis = f.end_to_end(a) / norm(f.end_to_end(a));
        Vec3 towards = f.center(a) - f.center(b);
        towards = towards - dot(towards, axis) * axis;
        towards = towards / norm(towards);
        // Bisection on the shift s along `towards`: the distance falls from `nearest` at s = 0.
        double lo = 0.0;
        double hi = nearest;
        for (int it = 0; it < 60; ++it) {
            const double mid = 0.5 * (lo + hi);
            shift_fiber(f, b, mid * towards);
            const double dist = fiber_distance(f, a, b);
            shift_fiber(f, b, -mid * towards);
            (dist > target ? lo : hi) = mid;
        }
        shift_fiber(f, b, lo * towards);
        // Clear of the walls as the placement guarantees (1.5 dx + d/2), and of the others.
        const double margin = 1.5 * m.grid().dx() + 0.5 * d;
        bool clear = true;
        for (int q = 0; q < f.points_per_fiber(); ++q) {
            const double y = f.position.y[f.index(b, q)];
            clear = clear && y >= margin && y <= m.grid().ly() - margin;
        }
        for (int c = 0; c < f.count() && clear; ++c) {
            if (c != a && c != b) {
                clear = fiber_distance(f, b, c) >= d;
            }
        }
        if (!clear) {
            shift_fiber(f, b, -lo * towards);
            continue;
        }
        used[a] = used[b] = 1;
        ++made;
    }
    return made;
}

TEST(Restart, DenseFibersWithContactsContinueBitForBit) {
    // Box 2 x 2 x 2 L, 32^3 cells, phi = 0.1 at AR 16: 261 fibers, with lubrication, Hertz
    // contacts and load-dependent friction springs (the defaults).
    const Parameters p = parse_config("[domain]\nsize = [2, 2, 2]\ncells = [32, 32, 32]\n"
                                      "[time]\ndt = 1e-4\nstrain = 1\n"
                                      "[fibers]\nvolume_fraction = 0.1\n");
    int made = 0;
    const int contacts = check_restart(p, 200, 100, "fibers", [&made](Model& m) {
        ASSERT_EQ(m.fiber_count(), 261);
        made = make_contacts(m, 30);
    });
    EXPECT_GE(made, 10);
    EXPECT_GT(contacts, 0) << "no contact at the restart point: the springs are not tested";
    std::printf("pairs pushed into contact %d, contacts at the restart point %d\n", made, contacts);
}

} // namespace
} // namespace fibershear
