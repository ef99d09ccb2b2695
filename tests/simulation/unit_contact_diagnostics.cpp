// The contact statistics that runs report (mu_avg, contacts_per_fiber, max_overlap in
// timeseries.csv) are Interactions::diagnostics (docs/design.md section 4 point 6): checked on
// hand-placed crossings against values computed by hand.
#include "interactions/Interactions.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

using namespace fibershear;

namespace {

void place_straight(FiberSet& fibers, int f, const Vec3& center, const Vec3& direction) {
    for (int p = 0; p < fibers.points_per_fiber(); ++p) {
        const double s = -0.5 + p * fibers.segment_length();
        fibers.position.set(fibers.index(f, p), center + s * direction);
    }
}

} // namespace

// Two crossings at different overlaps and two fibers far from both, load-dependent friction.
TEST(ContactDiagnostics, MeanMuAndContactsPerFiberByHand) {
    constexpr double d = 1.0 / 16.0;  // AR 16
    constexpr double ds = 1.0 / 16.0; // 17 points
    constexpr double hr = 0.05 * d;   // eps_r = 0.05
    constexpr double re = 0.1;
    Parameters p;
    p.walls.cutoff = 1e-12;        // pair forces only
    p.lubrication.enabled = false; // contact forces only
    const std::array<double, 3> box{4.0, 2.0, 4.0};
    const std::array<double, 2> deltas{-0.2 * hr, -0.6 * hr};
    FiberSet fibers(6, 17);
    for (int c = 0; c < 2; ++c) {
        // Fiber 2c along x, fiber 2c + 1 along z, crossing mid-segment above it.
        const double x = 1.0 + 2.0 * c;
        place_straight(fibers, 2 * c, {x + 0.3 * ds, 1.0, x}, {1.0, 0.0, 0.0});
        place_straight(fibers, 2 * c + 1, {x, 1.0 + d + hr + deltas[c], x}, {0.0, 0.0, 1.0});
    }
    place_straight(fibers, 4, {1.0, 0.5, 3.0}, {1.0, 0.0, 0.0});
    place_straight(fibers, 5, {3.0, 1.5, 1.0}, {1.0, 0.0, 0.0});
    fibers.previous_position = fibers.position;
    Interactions interactions(p, box);
    interactions.compute(fibers, 1e-4);
    const InteractionDiagnostics diag = interactions.diagnostics();

    // Hertz F_n = K (24/Re) (|delta|/h_r)^1.5 (K = 100), Brizmer's mu = 0.27 coth(0.27
    // (F_n/F0)^0.35) with F0 = 24 / (Gamma Re), Gamma = 10 (fiber force unit).
    const double f0 = 24.0 / (10.0 * re);
    double mu_sum = 0.0;
    for (const double delta : deltas) {
        const double fn = 100.0 * 24.0 / re * std::pow(-delta / hr, 1.5);
        mu_sum += 0.27 / std::tanh(0.27 * std::pow(fn / f0, 0.35));
    }
    EXPECT_EQ(diag.contacts, 2);
    EXPECT_NEAR(diag.mu_avg, 0.5 * mu_sum, 1e-12);
    EXPECT_NEAR(diag.contacts_per_fiber, 2.0 * 2.0 / 6.0, 1e-15);
    EXPECT_NEAR(diag.max_overlap, 0.6 * hr / d, 1e-9);
    // At rest the springs are unloaded: no tangential force yet.
    EXPECT_EQ(diag.friction_ratio, 0.0);

    // No contact: every statistic is 0.
    FiberSet apart(2, 17);
    place_straight(apart, 0, {1.0, 0.5, 1.0}, {1.0, 0.0, 0.0});
    place_straight(apart, 1, {1.0, 1.5, 1.0}, {0.0, 0.0, 1.0});
    apart.previous_position = apart.position;
    Interactions none(p, box);
    none.compute(apart, 1e-4);
    EXPECT_EQ(none.diagnostics().contacts, 0);
    EXPECT_EQ(none.diagnostics().mu_avg, 0.0);
    EXPECT_EQ(none.diagnostics().contacts_per_fiber, 0.0);
}
