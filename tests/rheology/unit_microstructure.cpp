// Microstructure observables on hand-built fibers (docs/design.md section 4 point 8).
#include "rheology/Microstructure.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace fibershear;

namespace {

// The arc and angle formulas are evaluated in closed form: round-off only.
constexpr double tight = 1e-12;

void place_straight(FiberSet& fibers, int f, const Vec3& center, const Vec3& direction) {
    for (int p = 0; p < fibers.points_per_fiber(); ++p) {
        const double s = -0.5 + p * fibers.segment_length();
        fibers.position.set(fibers.index(f, p), center + s * direction);
    }
}

// The seed paper's definition with angles: theta_z from z, theta_y of the x-y projection from y.
double orbit_constant_from_angles(const Vec3& p, double re) {
    const double theta_z = std::acos(p.z);
    const double theta_y = std::atan2(p.x, p.y);
    const double c = std::abs(std::tan(theta_z)) *
                     std::sqrt(re * re * std::cos(theta_y) * std::cos(theta_y) +
                               std::sin(theta_y) * std::sin(theta_y)) /
                     re;
    return c / (1.0 + c);
}

} // namespace

TEST(Microstructure, CoxEquivalentAspectRatio) {
    // 1.24 * 16 / sqrt(ln 16) = 19.84 / 1.665109 = 11.9151 (hand value).
    EXPECT_NEAR(cox_equivalent_aspect_ratio(16.0), 11.9151, 1e-4);
    EXPECT_THROW(cox_equivalent_aspect_ratio(1.0), InputError);
}

TEST(Microstructure, OrbitConstantMatchesTheAngleDefinitionAndItsLimits) {
    const double re = 11.9;
    EXPECT_NEAR(orbit_constant_b({1.0, 0.0, 0.0}, re), 1.0, tight); // in the shear plane
    EXPECT_NEAR(orbit_constant_b({0.0, 1.0, 0.0}, re), 1.0, tight);
    EXPECT_NEAR(orbit_constant_b({0.0, 0.0, 1.0}, re), 0.0, tight); // along the vorticity
    for (const Vec3 q : {Vec3{0.3, 0.4, 0.5}, Vec3{-0.7, 0.1, 0.2}, Vec3{0.05, -0.9, 0.6}}) {
        const Vec3 p = q / norm(q);
        const double cb = orbit_constant_b(p, re);
        const Vec3 p_up = p.z < 0.0 ? -p : p; // the angle formula needs theta_z in [0, pi/2]
        EXPECT_NEAR(cb, orbit_constant_from_angles(p_up, re), 1e-12);
        EXPECT_NEAR(cb, orbit_constant_b(-p, re), tight); // p and -p are the same fiber
    }
    // p = (0, sin t, cos t): C = tan t, so C_b = sin t / (sin t + cos t).
    const double t = 0.3;
    EXPECT_NEAR(orbit_constant_b({0.0, std::sin(t), std::cos(t)}, re),
                std::sin(t) / (std::sin(t) + std::cos(t)), tight);
}

TEST(Microstructure, EndToEndAndMeanOrbitConstantOfHandBuiltFibers) {
    FiberSet fibers(3, 17);
    place_straight(fibers, 0, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
    place_straight(fibers, 1, {1.0, 1.0, 1.0}, {0.0, 0.0, 1.0});
    // Fiber 2: a circular arc of unit length and curvature kappa in the x-y plane; its
    // chord is 2 sin(kappa/2) / kappa.
    const double kappa = 2.0;
    for (int p = 0; p < 17; ++p) {
        const double s = p * fibers.segment_length();
        fibers.position.set(fibers.index(2, p), {std::sin(kappa * s) / kappa,
                                                 (1.0 - std::cos(kappa * s)) / kappa, 0.0});
    }
    const double chord = 2.0 * std::sin(0.5 * kappa) / kappa;
    EXPECT_NEAR(mean_end_to_end(fibers), (1.0 + 1.0 + chord) / 3.0, tight);
    EXPECT_NEAR(mean_orbit_constant(fibers, 10.0), (1.0 + 0.0 + 1.0) / 3.0, tight);
    EXPECT_EQ(mean_end_to_end(FiberSet(0, 5)), 0.0);
}
