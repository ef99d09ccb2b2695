// The pair loop: one contact per local minimum, Newton's third law, friction stick and slip,
// sliding across a node, sign of the lubrication, its implicit treatment, contact stress
// symmetry, wall clearance, thread-count independence.
#include "interactions/Interactions.hpp"

#include "InteractionTestSupport.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

using namespace fibershear;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double d = 1.0 / 16.0;  // diameter at AR 16
constexpr double ds = 1.0 / 16.0; // 17 points
constexpr double hr = 0.05 * d;   // roughness height
constexpr double re = 0.1;
const std::array<double, 3> box{4.0, 2.0, 4.0};

Parameters no_walls() {
    Parameters p;
    p.walls.cutoff = 1e-12; // fibers stay far from the walls; pair forces only
    return p;
}

/// Hertz force by hand: K (24/Re) (|delta|/h_r)^1.5 (docs/design.md 4.5, K = 100).
double hertz(double delta) {
    return 100.0 * 24.0 / re * std::pow(-delta / hr, 1.5);
}

/// Fiber a along x through (x0, 1, 2); fiber b along z through (xb, 1 + y_offset, 2 + zb).
FiberSet crossing(double xa, double xb, double y_offset, double zb = 0.0) {
    FiberSet f(2, 17);
    test::place_straight(f, 0, {xa, 1.0, 2.0}, {1, 0, 0});
    test::place_straight(f, 1, {xb, 1.0 + y_offset, 2.0 + zb}, {0, 0, 1});
    return f;
}

Vec3 fiber_total(const FiberSet& f, int fiber) {
    Vec3 s;
    for (int k = 0; k < 17; ++k) {
        const double share = (k == 0 || k == 16) ? 0.5 * ds : ds;
        s += share * f.interaction_force.get(f.index(fiber, k));
    }
    return s;
}

} // namespace

TEST(Interactions, NodeContactCountedOnce) {
    const double delta = -0.3 * hr;
    const double offset = d + hr + delta;
    Parameters p = no_walls();
    Interactions inter(p, box);
    // Crossing at a node of a and a node of b (four segment pairs meet), at a node of a only,
    // at mid-segments, and near (1e-13 from) a node: always one contact with the Hertz force.
    for (const auto& [xa, zb] :
         {std::pair{0.0, 0.0}, std::pair{0.0, 0.5 * ds}, std::pair{0.5 * ds, 0.5 * ds},
          std::pair{1e-13, -1e-13}, std::pair{0.3 * ds, 0.0}}) {
        FiberSet f = crossing(xa, 0.0, offset, zb);
        inter.compute(f, 1e-4);
        ASSERT_EQ(inter.pairs().size(), 1u) << xa << " " << zb;
        const PairForce& pf = inter.pairs()[0];
        EXPECT_TRUE(pf.in_contact);
        EXPECT_NEAR(pf.normal_force, hertz(delta), 1e-9 * hertz(delta));
        EXPECT_NEAR(pf.overlap, 0.3 * hr / d, 1e-9);
        // Fiber a lies below b: the force of b on a points to -y.
        EXPECT_NEAR(pf.contact_force.y, -hertz(delta), 1e-9 * hertz(delta));
        const Vec3 fa = fiber_total(f, 0);
        EXPECT_NEAR(fa.y, -hertz(delta), 1e-9 * hertz(delta));
        EXPECT_NEAR(norm(fa + fiber_total(f, 1)), 0.0, 1e-12 * hertz(delta));
    }
}

TEST(Interactions, EndAgainstKinkedNodeCountedOnce) {
    // Fiber a's free end presses on fiber b at b's middle node, where b is kinked away from a
    // by 2 theta (as a fiber bends in flow): the distance has a local minimum on each of b's
    // two segments, about theta * |r| / ds = 1e-3 segments from the node. One contact, the
    // deeper minimum (equal here), with the Hertz force of that depth; found in the crossing
    // test of tests/simulation, where two records each carried the full force.
    const double theta = 1e-3;
    const double delta = -0.3 * hr;
    const double axis = d + hr + delta; // end of a to b's node
    Parameters p = no_walls();
    Interactions inter(p, box);
    FiberSet f(2, 17);
    test::place_straight(f, 0, {1.0 - 0.5, 1.0 + axis, 2.0}, {1, 0, 0}); // end at (1, 1 + axis, 2)
    for (int k = 0; k < 17; ++k) {
        // b along z through (1, 1, 2), its halves tilted by theta towards a (+y): the node is
        // the farthest point of its neighbourhood, a minimum lies on each side.
        const double z = (k - 8) * ds;
        const Vec3 x{1.0, 1.0 + std::abs(z) * std::sin(theta), 2.0 + z * std::cos(theta)};
        f.position.set(f.index(1, k), x);
        f.previous_position.set(f.index(1, k), x);
    }
    inter.compute(f, 1e-4);
    ASSERT_EQ(inter.pairs().size(), 1u);
    const PairForce& pf = inter.pairs()[0];
    EXPECT_TRUE(pf.in_contact);
    // The minima lie theta * axis / ds segments off the node, axis cos(theta) from a's end:
    // 3.3e-8 L deeper than delta = -9.4e-4 L, a relative change of 5e-5 in the force.
    EXPECT_NEAR(pf.normal_force, hertz(delta), 1e-4 * hertz(delta));
}

TEST(Interactions, ParallelFibersOneContactPerSegmentPair) {
    // Aligned or antiparallel or shifted by half a segment: the flat minimum of parallel
    // fibers is shared so that the lubricated length is the overlap length, 1 L here minus
    // the shift, whatever the segment pairing.
    Parameters p = no_walls();
    for (double shift : {0.0, 0.5 * ds}) {
        for (double sign : {1.0, -1.0}) {
            FiberSet f(2, 17);
            test::place_straight(f, 0, {2.0, 1.0, 2.0}, {1, 0, 0});
            test::place_straight(f, 1, {2.0 + shift, 1.0 + d + 0.1 * d, 2.0}, {sign, 0, 0});
            Interactions inter(p, box);
            inter.compute(f, 0.0);
            ASSERT_FALSE(inter.pairs().empty());
            int expected = shift == 0.0 ? 16 : 31;
            EXPECT_EQ(static_cast<int>(inter.pairs().size()), expected)
                << "shift " << shift << " sign " << sign;
        }
    }
}

TEST(Interactions, NewtonThirdLawDenseRandomAndThreadIndependent) {
    // phi = 0.15 at AR 16 in a 2 x 2 x 2 box: 391 fibers, placed at random (heavy overlaps,
    // many contacts and lubricated pairs), random velocities; twice, so springs exist.
    const std::array<double, 3> small{2.0, 2.0, 2.0};
    const int n = 391;
    FiberSet f(n, 17);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < n; ++k) {
        Vec3 dir = test::aligned_direction(rng, 0.4);
        test::place_straight(f, k, {2.0 * u(rng), 0.3 + 1.4 * u(rng), 2.0 * u(rng)}, dir);
        test::set_velocity(f, k, {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    }
    Parameters p = no_walls();
    const int saved = omp_get_max_threads();
    FiberSet g = f;
    Interactions one(p, small);
    Interactions two(p, small);
    for (int step = 0; step < 2; ++step) {
        f.interaction_force.fill(0.0);
        g.interaction_force.fill(0.0);
        omp_set_num_threads(1);
        one.compute(f, 1e-4);
        omp_set_num_threads(2);
        two.compute(g, 1e-4);
    }
    omp_set_num_threads(saved);
    const auto diag = one.diagnostics();
    EXPECT_GT(diag.contacts, 100);
    EXPECT_GT(diag.pairs, diag.contacts);
    EXPECT_GT(diag.max_overlap, 0.0);
    double scale = 0.0;
    for (std::size_t i = 0; i < f.total_points(); ++i) {
        scale += norm(f.interaction_force.get(i)) * ds;
    }
    const Vec3 total = test::total_interaction_force(f);
    // Round-off: each of ~1e4 terms contributes an error ~1e-16 of its size.
    EXPECT_LT(norm(total), 1e-13 * scale);
    // A Verlet skin changes the candidates, not the result.
    FiberSet h = f;
    h.interaction_force.fill(0.0);
    FiberSet h0 = h;
    Interactions skinned(p, small, 1.0 / 32.0);
    Interactions plain(p, small);
    skinned.compute(h, 1e-4);
    plain.compute(h0, 1e-4);
    EXPECT_EQ(h.interaction_force.y, h0.interaction_force.y);
    EXPECT_GT(skinned.cell_list().pairs().size(), plain.cell_list().pairs().size());
    // The same bits with 1 and 2 threads.
    EXPECT_EQ(f.interaction_force.x, g.interaction_force.x);
    EXPECT_EQ(f.interaction_force.y, g.interaction_force.y);
    EXPECT_EQ(f.interaction_force.z, g.interaction_force.z);
    EXPECT_EQ(one.contact_history().size(), two.contact_history().size());
}

/// The neighbour lists' test bed: 391 fibers at phi = 0.15 in a 2 x 2 x 2 box without walls,
/// moved each step by a point velocity (shear(y) + jiggle (U - 1/2), U uniform in [0, 1) per
/// component), as one copy under a cell list rebuilt every step and one under the skinned list
/// (skin d/2). step() moves both and compares their forces and pair counts every `every` steps.
struct ListBed {
    static constexpr std::array<double, 3> box{2.0, 2.0, 2.0};
    std::mt19937_64 rng{11};
    std::uniform_real_distribution<double> u{0.0, 1.0};
    FiberSet f{391, 17};
    FiberSet g{391, 17};
    FiberSet start{391, 17};
    Interactions plain;
    Interactions skinned;

    ListBed() : plain(no_walls(), box), skinned(no_walls(), box, 1.0 / 32.0) {
        for (int k = 0; k < f.count(); ++k) {
            test::place_straight(f, k, {2.0 * u(rng), 0.3 + 1.4 * u(rng), 2.0 * u(rng)},
                                 test::aligned_direction(rng, 0.4));
        }
        g = f;
        start = f;
    }

    /// One step of dt: the points moved, then both computed; plain on `plain_threads`, skinned
    /// on `skinned_threads`.
    void step(double dt, double shear, double jiggle, int plain_threads = 1,
              int skinned_threads = 1) {
        for (std::size_t i = 0; i < f.total_points(); ++i) {
            const Vec3 v{shear * (f.position.y[i] - 1.0) + jiggle * (u(rng) - 0.5),
                         jiggle * (u(rng) - 0.5), jiggle * (u(rng) - 0.5)};
            f.velocity.set(i, v);
            f.position.add(i, dt * v);
        }
        g.position = f.position;
        g.velocity = f.velocity;
        f.interaction_force.fill(0.0);
        g.interaction_force.fill(0.0);
        const int saved = omp_get_max_threads();
        omp_set_num_threads(plain_threads);
        plain.compute(f, dt);
        omp_set_num_threads(skinned_threads);
        skinned.compute(g, dt);
        omp_set_num_threads(saved);
    }

    /// Whether the two copies have the same forces (bit for bit) and pair counts.
    ::testing::AssertionResult same() const {
        if (f.interaction_force.x != g.interaction_force.x ||
            f.interaction_force.y != g.interaction_force.y ||
            f.interaction_force.z != g.interaction_force.z) {
            return ::testing::AssertionFailure() << "the forces differ";
        }
        if (plain.pairs().size() != skinned.pairs().size()) {
            return ::testing::AssertionFailure() << "the pair counts differ";
        }
        return ::testing::AssertionSuccess();
    }
};

TEST(Interactions, VerletListGivesTheBitsOfARebuildEveryStep) {
    // Sheared at 5 gamma_dot L across the box and jiggled by gamma_dot L for 150 steps, a
    // speed that uses the skin d/2 up in about 30 steps: the skinned list rebuilds a few times
    // and gives, every step, the forces, pairs and springs of a cell list rebuilt every step,
    // also on two threads.
    ListBed bed;
    const double dt = 1e-4;
    int rebuilds = 0;
    for (int step = 0; step < 150; ++step) {
        bed.step(dt, 5.0, 1.0, 1, step % 2 == 0 ? 2 : 1);
        rebuilds += bed.skinned.rebuilt() ? 1 : 0;
        ASSERT_TRUE(bed.same()) << "step " << step;
        ASSERT_EQ(bed.plain.contact_history().size(), bed.skinned.contact_history().size());
        for (std::size_t k = 0; k < bed.plain.contact_history().size(); ++k) {
            const Vec3 a = bed.plain.contact_history()[k].spring;
            const Vec3 b = bed.skinned.contact_history()[k].spring;
            ASSERT_TRUE(a.x == b.x && a.y == b.y && a.z == b.z);
        }
    }
    EXPECT_GT(bed.plain.diagnostics().contacts, 50);
    EXPECT_GE(rebuilds, 3);
    EXPECT_LE(rebuilds, 30);
    EXPECT_LT(bed.skinned.neighbour_pair_count(), bed.skinned.cell_list().pairs().size());
}

TEST(Interactions, CouetteAdvectionKeepsTheListWithoutRebuilds) {
    // The same fibers carried by the walls' Couette flow u = (y - Ly/2) x, jiggled by 0.1
    // gamma_dot L per point: after 300 steps the fastest points have moved almost twice half the
    // skin, so the displacement bound alone would have rebuilt the list at least once; the
    // bound relative to the Couette flow keeps the first list, and every step still gives
    // the bits of a cell list rebuilt every step.
    ListBed bed;
    const double dt = 1e-4;
    for (int step = 0; step < 300; ++step) {
        bed.step(dt, 1.0, 0.1);
        if (step % 10 == 0 || step == 299) {
            ASSERT_TRUE(bed.same()) << "step " << step;
        }
    }
    double moved = 0.0;
    for (std::size_t i = 0; i < bed.f.total_points(); ++i) {
        moved = std::max(moved, norm(bed.f.position.get(i) - bed.start.position.get(i)));
    }
    EXPECT_GT(moved, 1.5 * (0.5 / 32.0)); // the displacement bound: rebuilt at least once
    EXPECT_EQ(bed.skinned.rebuilds(), 1); // the first compute's build only
    EXPECT_GT(bed.plain.diagnostics().contacts, 50);
}

TEST(Interactions, FrictionSticksThenSlipsAtExactlyMuFn) {
    const double delta = -0.5 * hr;
    const double fn = hertz(delta);
    const double kt = (2.0 / 7.0) * 1.5 * fn / (-delta);
    const double v = 1.0;
    const double dt = 1e-4;
    for (const FrictionModel law :
         {FrictionModel::constant, FrictionModel::load_dependent, FrictionModel::none}) {
        Parameters p = no_walls();
        p.lubrication.enabled = false;
        p.contact.friction_law = law;
        p.contact.friction_coefficient = 0.5;
        double limit = 0.5 * fn;
        if (law == FrictionModel::load_dependent) {
            const double f0 = 24.0 / (10.0 * re);
            limit = 0.27 * fn / std::tanh(0.27 * std::pow(fn / f0, 0.35));
        } else if (law == FrictionModel::none) {
            limit = 0.0;
        }
        Interactions inter(p, box);
        FiberSet f = crossing(0.3 * ds, 0.0, d + hr + delta);
        test::set_velocity(f, 1, {v, 0, 0}); // b slides along +x over a (a at rest)
        int stick_steps = 0;
        for (int step = 1; step <= 400; ++step) {
            inter.compute(f, dt); // positions fixed: the spring integrates v dt
            ASSERT_EQ(inter.pairs().size(), 1u);
            const PairForce& pf = inter.pairs()[0];
            const double stick = kt * v * dt * step;
            // The contact could carry mu |F_n| whether it sticks or slides.
            EXPECT_NEAR(inter.diagnostics().mu_load, limit / fn, 1e-12);
            if (stick < limit) {
                // Stick: the spring follows the tangential displacement; a dragged along +x.
                EXPECT_NEAR(pf.tangential_force, stick, 1e-9 * stick);
                EXPECT_NEAR(pf.contact_force.x, stick, 1e-9 * stick);
                EXPECT_EQ(inter.diagnostics().sliding_fraction, 0.0) << "step " << step;
                ++stick_steps;
            } else {
                EXPECT_NEAR(pf.tangential_force, limit, 1e-12 * fn);
                // Frictionless contacts neither stick nor slide.
                EXPECT_EQ(inter.diagnostics().sliding_fraction,
                          law == FrictionModel::none ? 0.0 : 1.0)
                    << "step " << step;
            }
        }
        if (law != FrictionModel::none) {
            EXPECT_GT(stick_steps, 5);
            EXPECT_LT(stick_steps, 400);
            EXPECT_NEAR(inter.diagnostics().friction_ratio, limit / fn, 1e-12);
        }
        EXPECT_EQ(inter.contact_history().size(), 1u);
    }
}

TEST(Interactions, ContactSlidingAcrossNodeKeepsForceAndSpringContinuous) {
    // b slides along a across node 8 of a (x = 0 relative to a's centre), with friction that
    // never slips: one contact every step, constant F_n, |F_t| growing by k_t v dt per step.
    Parameters p = no_walls();
    p.lubrication.enabled = false;
    p.contact.friction_law = FrictionModel::constant;
    p.contact.friction_coefficient = 1e6;
    const double delta = -0.4 * hr;
    const double fn = hertz(delta);
    const double kt = (2.0 / 7.0) * 1.5 * fn / (-delta);
    const double v = 1.0;
    const double dt = 1e-4;
    Interactions inter(p, box);
    FiberSet f = crossing(2.0, 2.0 - 0.01, d + hr + delta);
    test::set_velocity(f, 1, {v, 0, 0});
    double last_ft = 0.0;
    double last_node_force = 0.0;
    bool crossed = false;
    const std::size_t node = f.index(0, 8);
    for (int step = 1; step <= 200; ++step) {
        inter.compute(f, dt);
        ASSERT_EQ(inter.pairs().size(), 1u) << "step " << step;
        const PairForce& pf = inter.pairs()[0];
        EXPECT_NEAR(pf.normal_force, fn, 1e-9 * fn);
        EXPECT_NEAR(pf.tangential_force - last_ft, kt * v * dt, 1e-6 * kt * v * dt);
        last_ft = pf.tangential_force;
        // The share of the node varies continuously (linearly in the contact position).
        const double node_force = -f.interaction_force.y[node] * ds;
        if (step > 1) {
            EXPECT_LE(std::abs(node_force - last_node_force), fn * (v * dt / ds) * 1.0001 + 1e-9)
                << "step " << step;
        }
        last_node_force = node_force;
        crossed = crossed || f.position.x[f.index(1, 8)] > 2.0;
        f.interaction_force.fill(0.0);
        for (int k = 0; k < 17; ++k) {
            f.position.x[f.index(1, k)] += v * dt;
        }
        ASSERT_EQ(inter.contact_history().size(), 1u);
    }
    EXPECT_TRUE(crossed);
}

TEST(Interactions, LubricationResistsApproachAndSeparation) {
    Parameters p = no_walls();
    Interactions inter(p, box);
    const double gap = 0.1 * d;
    // Crossed at right angles (sin = 1) at mid-segments: the min rule of seed eqs. lub1 and
    // lub2 (the parallel law times ds is the smaller here) with the correction.
    const double A1 = 3.0 * pi * std::sqrt(2.0) / 8.0;
    const double A2 = 207.0 * pi * std::sqrt(2.0) / 160.0;
    auto law = [&](double h) {
        const double x = h / (0.5 * d);
        const double c2 = 4.0 / (pi * re * d * d) * (A1 + A2 * x) * std::pow(x, -1.5) * ds;
        return std::min(12.0 / (re * h), c2);
    };
    const double c = law(gap) - law(0.25 * d);
    for (double w : {-0.3, 0.3}) {
        FiberSet f = crossing(0.5 * ds, 0.5 * ds, d + gap, 0.5 * ds);
        test::set_velocity(f, 1, {0, w, 0}); // b above a; w < 0: approach
        inter.compute(f, 0.0);               // dt = 0: the explicit force -C hdot
        ASSERT_EQ(inter.pairs().size(), 1u);
        const PairForce& pf = inter.pairs()[0];
        EXPECT_FALSE(pf.in_contact);
        // n = -y (from b to a), hdot = (v_a - v_b) . n = w: force on a = -C w n = C w y.
        EXPECT_NEAR(pf.lubrication_force.y, c * w, 1e-9 * c);
        if (w < 0.0) {
            EXPECT_LT(fiber_total(f, 0).y, 0.0); // a pushed away from b
            EXPECT_GT(fiber_total(f, 1).y, 0.0);
        } else {
            EXPECT_GT(fiber_total(f, 0).y, 0.0); // a pulled after b
        }
    }
}

TEST(Interactions, LubricationMinRuleAtAnAngle) {
    Parameters p = no_walls();
    Interactions inter(p, box);
    const double gap = 0.05 * d;
    const double A1 = 3.0 * pi * std::sqrt(2.0) / 8.0;
    const double A2 = 207.0 * pi * std::sqrt(2.0) / 160.0;
    auto c2 = [&](double h) {
        const double x = h / (0.5 * d);
        return 4.0 / (pi * re * d * d) * (A1 + A2 * x) * std::pow(x, -1.5) * ds;
    };
    for (double degrees : {1.0, 3.0, 10.0, 45.0, 90.0}) {
        const double a = degrees * pi / 180.0;
        FiberSet f(2, 17);
        test::place_straight(f, 0, {2.0, 1.0, 2.0}, {1, 0, 0});
        test::place_straight(f, 1, {2.0 + 0.3 * ds, 1.0 + d + gap, 2.0},
                             {std::cos(a), 0, std::sin(a)});
        test::set_velocity(f, 1, {0, -1.0, 0});
        inter.compute(f, 0.0);
        ASSERT_EQ(inter.pairs().size(), 1u) << degrees;
        auto c1 = [&](double h) { return 12.0 / (re * std::sin(a) * h); };
        const double c = std::min(c1(gap), c2(gap)) - std::min(c1(0.25 * d), c2(0.25 * d));
        EXPECT_NEAR(inter.pairs()[0].lubrication_force.y, -c, 1e-9 * c) << degrees;
    }
}

TEST(Interactions, ImplicitLubricationParallelSqueezeAtThePredictedRate) {
    // Two parallel fibers of free point masses (no fluid), pushed together by a constant
    // force per length g each, at dt = 1e-4. Quasi-steady balance of the per-length
    // lubrication correction c(h) = c2(h) - c2(d/4) (seed eq. lub2; parallel: min picks it)
    // gives dh/dt = -g / c(h). The velocity relaxes in 1/(2c) < 1e-5 and c changes on the time
    // h/|dh/dt| > 0.1, so the quasi-steady rate holds to ~1e-3; implicit Euler adds
    // O(dt |d ln c/dt|) ~ 1e-3. Tolerance 1%.
    Parameters p = no_walls();
    p.contact.friction_law = FrictionModel::none;
    const double A1 = 3.0 * pi * std::sqrt(2.0) / 8.0;
    const double A2 = 207.0 * pi * std::sqrt(2.0) / 160.0;
    auto c2 = [&](double h) {
        const double x = h / (0.5 * d);
        return 4.0 / (pi * re * d * d) * (A1 + A2 * x) * std::pow(x, -1.5);
    };
    auto c = [&](double h) { return c2(h) - c2(0.25 * d); };
    const double g = 1.0 / (re * 0.25 * pi * d * d); // 1 eta gamma_dot L^2 per L
    const double dt = 1e-4;
    FiberSet f(2, 17);
    const double h0 = 0.2 * d;
    test::place_straight(f, 0, {2.0, 1.0, 2.0}, {1, 0, 0});
    test::place_straight(f, 1, {2.0, 1.0 + d + h0, 2.0}, {1, 0, 0});
    FiberSet& F = f;
    PointArrays predicted = F.velocity;
    Interactions inter(p, box);
    double h = h0;
    int checked = 0;
    double max_c_dt = 0.0;
    for (int step = 0; step < 200000 && h > 1.5 * hr; ++step) {
        for (std::size_t i = 0; i < F.total_points(); ++i) {
            const double push = i < 17 ? g : -g;
            predicted.set(i, F.velocity.get(i) + Vec3{0.0, dt * push, 0.0});
        }
        F.interaction_force.fill(0.0);
        inter.compute(F, dt, &predicted);
        for (std::size_t i = 0; i < F.total_points(); ++i) {
            F.velocity.set(i, predicted.get(i) + dt * F.interaction_force.get(i));
            F.position.add(i, dt * F.velocity.get(i));
        }
        const double h_new = F.position.y[17] - F.position.y[0] - d;
        const double rate = (h_new - h) / dt;
        ASSERT_LT(rate, 0.0) << "smooth approach, step " << step;
        max_c_dt = std::max(max_c_dt, 2.0 * c(std::max(h, hr)) * dt);
        for (double probe : {0.15 * d, 0.1 * d, 0.08 * d}) {
            if (h > probe && h_new <= probe) {
                EXPECT_NEAR(rate, -g / c(probe), 0.01 * g / c(probe)) << "h/d " << probe / d;
                ++checked;
            }
        }
        h = h_new;
        // The fibers stay straight and parallel: every point at the same y.
        for (int k = 1; k < 17; ++k) {
            ASSERT_NEAR(F.position.y[k], F.position.y[0], 1e-12);
            ASSERT_NEAR(F.position.y[17 + k], F.position.y[17], 1e-12);
        }
    }
    EXPECT_EQ(checked, 3);
    // Stiff: C dt m^-1 = 2 c dt > 2 here, where an explicit force would overshoot and diverge.
    EXPECT_GT(max_c_dt, 10.0);
}

TEST(Interactions, ContactStressSymmetricForTwoFiberContact) {
    // Sum over the points of both fibers of X (x) F (the moment of the contact forces) is
    // r (x) F_n = |F_n| d n (x) n: symmetric, wherever the contact lies along the fibers.
    Parameters p = no_walls();
    p.lubrication.enabled = false;
    Interactions inter(p, box);
    const double delta = -0.5 * hr;
    FiberSet f(2, 17);
    test::place_straight(f, 0, {2.0, 1.0, 2.0}, {1, 0.0, 0.0});
    const Vec3 dir = Vec3{0.3, 0.0, 1.0} / norm(Vec3{0.3, 0.0, 1.0});
    test::place_straight(f, 1, {2.17, 1.0 + d + hr + delta, 2.0 + 0.2}, dir);
    inter.compute(f, 1e-4);
    ASSERT_EQ(inter.pairs().size(), 1u);
    double m[3][3] = {};
    for (std::size_t i = 0; i < f.total_points(); ++i) {
        const int k = static_cast<int>(i % 17);
        const Vec3 F = ((k == 0 || k == 16) ? 0.5 * ds : ds) * f.interaction_force.get(i);
        const Vec3 X = f.position.get(i);
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
                m[a][b] += X[a] * F[b];
            }
        }
    }
    const double fn = hertz(delta);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            EXPECT_NEAR(m[a][b], m[b][a], 1e-10 * fn * d);
        }
    }
    // yy component: r_y F_y = (-(d + hr + delta)) (-F_n).
    EXPECT_NEAR(m[1][1], (d + hr + delta) * fn, 1e-9 * fn * d);
    // The centre-to-centre form of the record: branch (x) F for this pair.
    const PairForce& pf = inter.pairs()[0];
    EXPECT_NEAR(pf.branch.y, -(d + hr + delta), 1e-12);
}

TEST(Interactions, WallKeepsPointsBeyondKernelHalfWidth) {
    // A fiber lying flat at y = r_e (the Morse cut-off), pushed toward the wall with a total
    // force of 1 or 3 eta gamma_dot L^2 on every point, free point masses, dt = 1e-4, no
    // damping: it oscillates about the balance point and never comes closer than 1.5 dx =
    // 1.5 L/16 (the Roma kernel half-width at the paper's grid). Stable: bounded for 2e4 steps.
    Parameters p; // default walls
    p.lubrication.enabled = false;
    for (double load : {1.0, 3.0}) {
        FiberSet f(1, 17);
        test::place_straight(f, 0, {2.0, p.walls.cutoff, 2.0}, {1, 0, 0});
        Interactions inter(p, box);
        const double conv = 1.0 / (re * 0.25 * pi * d * d);
        double lowest = 1.0;
        double highest = 0.0;
        for (int step = 0; step < 20000; ++step) {
            f.interaction_force.fill(0.0);
            inter.compute(f, 1e-4);
            for (int k = 0; k < 17; ++k) {
                const double share = (k == 0 || k == 16) ? 0.5 * ds : ds;
                const std::size_t i = f.index(0, k);
                f.velocity.y[i] += 1e-4 * (f.interaction_force.y[i] - load * conv / share);
                f.position.y[i] += 1e-4 * f.velocity.y[i];
                lowest = std::min(lowest, f.position.y[i]);
                highest = std::max(highest, f.position.y[i]);
            }
        }
        EXPECT_GT(lowest, 1.5 / 16.0) << "load " << load;
        EXPECT_LE(highest, p.walls.cutoff + 1e-3) << "load " << load;
        inter.compute(f, 1e-4);
        double now = 1.0;
        for (int k = 0; k < 17; ++k) {
            now = std::min(now, f.position.y[f.index(0, k)]);
        }
        EXPECT_EQ(inter.diagnostics().min_wall_distance, now);
    }
}

namespace {

/// Two crossing fibers pressed together by a total force `load` (fiber units), each moving
/// rigidly in y with the mass 2 ds of the two points of its crossing segment (the contact's
/// local mode, no fluid, no lubrication, no friction), from first touch at rest. Returns the
/// largest overlap |delta|/h_r over 40 oscillation periods (infinite once it passes 100).
double pressed_contact_overlap(double stiffness, double dt, double load) {
    Parameters p = no_walls();
    p.lubrication.enabled = false;
    p.contact.friction_law = FrictionModel::none;
    p.contact.stiffness = stiffness;
    Interactions inter(p, box);
    FiberSet f = crossing(2.0 + 0.5 * ds, 2.0 + 0.5 * ds, d + hr, 0.5 * ds);
    const double mass = 2.0 * ds;
    const double fref = stiffness * 24.0 / re;
    const double k = 1.5 * std::cbrt(load) * std::pow(fref, 2.0 / 3.0) / hr;
    const double period = 2.0 * pi / std::sqrt(k * 2.0 / mass);
    const int steps = static_cast<int>(40.0 * period / dt) + 1;
    double velocity[2] = {0.0, 0.0};
    double worst = 0.0;
    for (int step = 0; step < steps; ++step) {
        f.interaction_force.fill(0.0);
        inter.compute(f, dt);
        for (int fiber = 0; fiber < 2; ++fiber) {
            const double push = fiber == 0 ? load : -load; // a pushed up into b
            velocity[fiber] += dt * (fiber_total(f, fiber).y + push) / mass;
            for (int k2 = 0; k2 < 17; ++k2) {
                f.position.y[f.index(fiber, k2)] += dt * velocity[fiber];
            }
        }
        for (const PairForce& pf : inter.pairs()) {
            worst = std::max(worst, pf.overlap * d / hr);
        }
        if (!std::isfinite(worst) || worst > 100.0) {
            return std::numeric_limits<double>::infinity();
        }
    }
    return worst;
}

} // namespace

TEST(Interactions, HertzContactStabilityLimitBracketsTheEstimate) {
    // docs/design.md 4.5: the explicit Hertz spring is stable for omega dt < 2, omega^2 = 2k / M
    // (M = 2 ds per fiber: the local mode of the two points of a crossing segment), with
    // k = 1.5 F^(1/3) F_ref^(2/3) / h_r at load F, F_ref = K 24/Re. The undamped first touch
    // overshoots to |delta|/h_r = (2.5 F/F_ref)^(2/3), where k is 2.5^(1/3) = 1.36 times the
    // static one: limit dt ~ 2 sqrt(ds/k) / 1.17 = 1.8e-4 at K = 100, F = 1 eta gamma_dot L^2,
    // scaling as K^(-1/3) (measured 1.5e-4; 3.5e-4 at K = 10, 7e-5 at K = 1000; see
    // docs/interactions.md). Bracket it from both sides: stable with the predicted overshoot
    // at dt = 1e-4, unstable (overlap growing past 3x the overshoot) at 2e-4; at K = 1000
    // unstable at 1e-4 and stable at 4e-5.
    const double load = 1.0 / (re * 0.25 * pi * d * d);
    auto ratio = [&](double stiffness, double dt) {
        const double expected = std::pow(2.5 * load / (stiffness * 24.0 / re), 2.0 / 3.0);
        return pressed_contact_overlap(stiffness, dt, load) / expected;
    };
    // Symplectic Euler overshoots by O((omega dt)^2): 5% at omega dt ~ 1.
    EXPECT_NEAR(ratio(100.0, 1e-4), 1.0, 0.1);
    EXPECT_GT(ratio(100.0, 2e-4), 3.0);
    EXPECT_GT(ratio(1000.0, 1e-4), 3.0);
    EXPECT_NEAR(ratio(1000.0, 4e-5), 1.0, 0.1);
    // K = 10 is stable to beyond 3e-4.
    EXPECT_NEAR(ratio(10.0, 3e-4), 1.0, 0.2);
}
