// A dense suspension (phi = 0.15, AR 16, the paper's dx = ds = L/16 and dt = 1e-4) stepped
// 100 times with one and with two threads: the velocity, the pressure and the fiber positions
// must agree bit for bit.
//
// Why bitwise and not "to round-off": every threaded loop of the step is written to be
// independent of the thread count (fluid: one FFTW plan per plane, each plane done by one
// thread; spreading: points read in a fixed bucket order; interactions: pairs swept in cell
// order and summed in a fixed order; fiber solves: one fiber per iteration). A single
// reordered sum would differ in the last bit, and in a dense run a last-bit difference does
// not stay small: contacts switch on at slightly different steps and the dynamics is chaotic,
// so after 100 steps a round-off seed grows to differences no tolerance could separate from a
// real bug. Requiring identity is the only test that is both strict and stable.
#include "fibers/Placement.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <iostream>
#include <memory>

namespace fibershear {
namespace {

constexpr int steps = 100;

Parameters dense_case() {
    // 2 x 1.5 x 1.5 L on 32 x 24 x 24 cells: n = round(0.15 V / ((pi/4) / 16^2)) = 220 fibers.
    return parse_config("[flow]\nreynolds = 0.1\n"
                        "[domain]\nsize = [2.0, 1.5, 1.5]\ncells = [32, 24, 24]\n"
                        "[time]\ndt = 1e-4\nstrain = 0.01\n"
                        "[fibers]\nvolume_fraction = 0.15\naspect_ratio = 16\npoints = 17\n"
                        "bending_rigidity = 0.07\nseed = 3\n"
                        "[contact]\nshear_rate = 10\nroughness = 0.05\n"
                        "friction = \"load-dependent\"\nstiffness = 100\n");
}

template <Location Loc> long first_difference(const Field<Loc>& a, const Field<Loc>& b) {
    for (int k = 0; k < a.nk(); ++k) {
        for (int j = 0; j < a.nj(); ++j) {
            for (int i = 0; i < a.ni(); ++i) {
                if (a(i, j, k) != b(i, j, k)) {
                    return (static_cast<long>(k) * a.nj() + j) * a.ni() + i;
                }
            }
        }
    }
    return -1;
}

/// The lattice placement keeps gaps of at least 0.43 d at phi = 0.15 in this box, and in 100
/// steps (strain 0.01) no pair comes within the lubrication range d/4. To exercise the
/// interactions, every fiber is moved rigidly towards the mid-plane, its centre's distance
/// from y = Ly/2 scaled by `squeeze`: the fibers then fill the middle 2/3 of the channel
/// (locally phi ~ 0.23), about 300 pairs are within d/4 and the closest start at about
/// 0.04 d, inside the roughness h_r = 0.05 d (a Hertz overlap of 0.2 h_r): contact and
/// friction run too. The fibers restart at the fluid velocity.
void squeeze_to_mid_plane(Model& model) {
    constexpr double squeeze = 0.655;
    FiberSet& fibers = model.suspension()->fibers();
    const double mid = 0.5 * model.grid().ly();
    const int np = fibers.points_per_fiber();
    for (int f = 0; f < fibers.count(); ++f) {
        const double shift = (squeeze - 1.0) * (fibers.center(f).y - mid);
        for (int p = 0; p < np; ++p) {
            const std::size_t q = fibers.index(f, p);
            fibers.position.set(q, fibers.position.get(q) + Vec3{0.0, shift, 0.0});
        }
    }
    const double d = model.parameters().fibers.diameter();
    const double h_r = model.parameters().contact.roughness * d;
    double closest = 1e30;
    for (int a = 0; a < fibers.count(); ++a) {
        for (int b = a + 1; b < fibers.count(); ++b) {
            closest = std::min(closest, placement_geometry::fiber_axis_distance(
                                            fibers, a, b, model.grid().lx(), model.grid().lz()));
        }
    }
    ASSERT_GE(closest - d, 0.5 * h_r) << "the squeeze made a deep overlap";
    ASSERT_LT(closest - d, 0.25 * d) << "the squeeze brought no pair into lubrication range";
    model.suspension()->initialize(model.flow().velocity());
}

std::unique_ptr<Model> run(int threads, long& pairs_seen, long& contact_steps) {
    omp_set_num_threads(threads);
    auto model = std::make_unique<Model>(dense_case());
    squeeze_to_mid_plane(*model);
    if (::testing::Test::HasFatalFailure()) {
        return model;
    }
    for (int s = 0; s < steps; ++s) {
        model->step();
        model->check_stability(s + 1, (s + 1) * 1e-4);
        for (const PairForce& pair : model->suspension()->interactions().pairs()) {
            ++pairs_seen;
            contact_steps += pair.in_contact ? 1 : 0;
        }
    }
    return model;
}

TEST(ThreadCount, DenseSuspensionIsBitwiseIndependentOfThreads) {
    long pairs1 = 0, contacts1 = 0, pairs2 = 0, contacts2 = 0;
    const auto one = run(1, pairs1, contacts1);
    ASSERT_FALSE(HasFatalFailure());
    const auto two = run(2, pairs2, contacts2);
    ASSERT_NE(one->suspension(), nullptr);
    ASSERT_EQ(one->fiber_count(), two->fiber_count());
    EXPECT_NEAR(one->fiber_volume_fraction(), 0.15, 0.005);
    // The run must exercise the interactions, or it proves nothing about their loops.
    EXPECT_GT(pairs1, 0);
    EXPECT_GT(contacts1, 0);
    std::cout << "fibers " << one->fiber_count() << ", pair-steps " << pairs1
              << ", contact pair-steps " << contacts1 << "\n";
    EXPECT_EQ(pairs1, pairs2);
    EXPECT_EQ(contacts1, contacts2);

    const VectorField& u1 = one->flow().velocity();
    const VectorField& u2 = two->flow().velocity();
    EXPECT_EQ(first_difference(u1.x, u2.x), -1) << "u";
    EXPECT_EQ(first_difference(u1.y, u2.y), -1) << "v";
    EXPECT_EQ(first_difference(u1.z, u2.z), -1) << "w";
    EXPECT_EQ(first_difference(one->flow().pressure(), two->flow().pressure()), -1) << "p";

    const FiberSet& f1 = one->suspension()->fibers();
    const FiberSet& f2 = two->suspension()->fibers();
    long differing = 0;
    double worst = 0.0;
    for (std::size_t q = 0; q < f1.total_points(); ++q) {
        const Vec3 d = f1.position.get(q) - f2.position.get(q);
        if (!(d.x == 0.0 && d.y == 0.0 && d.z == 0.0)) {
            ++differing;
            worst = std::max(worst, norm(d));
        }
    }
    EXPECT_EQ(differing, 0) << "fiber points differ, by up to " << worst << " L";
}

} // namespace
} // namespace fibershear
