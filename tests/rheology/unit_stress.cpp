// Bulk stress (docs/design.md section 4 points 3 and 4): the pair virial of a repelling pair, the
// stresslet of a prescribed force dipole on one fiber, symmetry, and the sign of a rigid rod's
// stress in shear.
#include "rheology/Stress.hpp"

#include "interactions/PairForce.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace fibershear;

namespace {

// Round-off only: every check below is a finite sum of O(10) terms of order 1.
constexpr double tight = 1e-12;

StressScales test_scales() {
    StressScales s;
    s.reynolds = 0.1;
    s.section = 0.25 * std::numbers::pi / (16.0 * 16.0);
    s.volume = 2.0 * 3.0 * 2.0;
    s.box_x = 2.0;
    s.box_z = 2.0;
    return s;
}

void place_straight(FiberSet& fibers, int f, const Vec3& center, const Vec3& direction) {
    const int np = fibers.points_per_fiber();
    for (int p = 0; p < np; ++p) {
        const double s = -0.5 + p * fibers.segment_length();
        fibers.position.set(fibers.index(f, p), center + s * direction);
    }
}

double trapezoid_weight(const FiberSet& fibers, int p) {
    const int np = fibers.points_per_fiber();
    return (p == 0 || p == np - 1 ? 0.5 : 1.0) * fibers.segment_length();
}

} // namespace

TEST(PairVirial, TwoFibersPressedTogetherGiveTheForceDipoleStress) {
    // Two parallel fibers along x at y = +-h/2 pushed apart by a contact force f0 (plus a
    // lubrication force g0) along y; the fluid holds each fiber in equilibrium with a uniform
    // force per length, which has no moment about the fiber's centre. The fluid then sees a
    // force dipole of strength f0 h: Sigma_yy = -(Re (pi/4) r_p^2 / V) f0 h, nothing else.
    const StressScales scales = test_scales();
    FiberSet fibers(2, 17);
    const double h = 0.07;
    place_straight(fibers, 0, {1.0, 1.5 + 0.5 * h, 1.0}, {1.0, 0.0, 0.0});
    place_straight(fibers, 1, {1.0, 1.5 - 0.5 * h, 1.0}, {1.0, 0.0, 0.0});
    const double f0 = 3.0;
    const double g0 = 0.5;
    for (int p = 0; p < 17; ++p) {
        // -F + f_on_fiber = 0 with the pair force spread over the unit length.
        fibers.coupling_force.set(fibers.index(0, p), {0.0, f0 + g0, 0.0});
        fibers.coupling_force.set(fibers.index(1, p), {0.0, -(f0 + g0), 0.0});
    }
    PairForce pair{};
    pair.fiber_a = 0;
    pair.fiber_b = 1;
    pair.contact_force = {0.0, f0, 0.0};
    pair.lubrication_force = {0.0, g0, 0.0};
    pair.branch = unwrapped_center(fibers, 0, scales) - unwrapped_center(fibers, 1, scales);
    const std::vector<PairForce> pairs{pair};

    const BulkStress stress = bulk_stress(fibers, pairs, scales);
    const double expected_contact = -scales.prefactor() * f0 * h;
    const double expected_lubrication = -scales.prefactor() * g0 * h;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const bool yy = (i == 1 && j == 1);
            EXPECT_NEAR(stress.hydrodynamic_moment(i, j), 0.0, tight);
            EXPECT_NEAR(stress.contact(i, j), yy ? expected_contact : 0.0, tight);
            EXPECT_NEAR(stress.lubrication(i, j), yy ? expected_lubrication : 0.0, tight);
        }
    }
    EXPECT_LT(stress.contact(1, 1), 0.0); // repulsion: compressive, a positive particle pressure

    // The total equals the moment of all coupling forces about a fixed origin (any origin:
    // the net force on the fluid is zero), computed here independently.
    const Vec3 origin{3.0, -2.0, 7.0};
    Tensor3 moment;
    for (int f = 0; f < 2; ++f) {
        for (int p = 0; p < 17; ++p) {
            add_outer(moment, fibers.coupling_force.get(fibers.index(f, p)),
                      fibers.position.get(fibers.index(f, p)) - origin,
                      -scales.prefactor() * trapezoid_weight(fibers, p));
        }
    }
    const Tensor3 total = stress.fiber_total();
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            EXPECT_NEAR(total(i, j), moment(i, j), tight);
        }
    }
    const StressSummary summary = summarize_stress(stress, 0.0);
    EXPECT_NEAR(summary.N1, -(expected_contact + expected_lubrication), tight);
    EXPECT_NEAR(summary.N2, expected_contact + expected_lubrication, tight);
    EXPECT_NEAR(summary.N1_contact, -expected_contact, tight);
    EXPECT_NEAR(summary.eta_contact, 0.0, tight);
}

TEST(PairVirial, FrictionalPairCarriesShearStressOfItsLeverArm) {
    // A tangential contact force f_t along x between fibers stacked in y: Sigma_xy =
    // -(pref) f_t h and Sigma_yx = 0 (the pair virial alone is not symmetric: the torque it
    // misses is in the fibers' hydrodynamic moments).
    const StressScales scales = test_scales();
    FiberSet fibers(2, 5);
    place_straight(fibers, 0, {0.5, 1.6, 0.5}, {0.0, 0.0, 1.0});
    place_straight(fibers, 1, {0.5, 1.5, 0.5}, {1.0, 0.0, 0.0});
    PairForce pair{};
    pair.contact_force = {-0.8, 2.0, 0.0};
    pair.branch = {0.0, 0.1, 0.0};
    const std::vector<PairForce> pairs{pair};
    const BulkStress stress = bulk_stress(fibers, pairs, scales);
    EXPECT_NEAR(stress.contact(0, 1), scales.prefactor() * 0.8 * 0.1, tight);
    EXPECT_GT(stress.contact(0, 1), 0.0); // friction resisting the shear adds viscosity
    EXPECT_NEAR(stress.contact(1, 0), 0.0, tight);
    EXPECT_NEAR(summarize_stress(stress, 0.0).eta_contact, scales.prefactor() * 0.08, tight);
}

TEST(Stresslet, PointForcePairOnOneFiberGivesTheAnalyticForceDipole) {
    // Point forces +f p at s = +a and -f p at s = -a on a fiber of direction p (force of the
    // fiber on the fluid): the force dipole's stress is -(pref) 2 f a p p, symmetric. The fiber
    // straddles the periodic x boundary (points wrapped) to exercise the unwrapping.
    const StressScales scales = test_scales();
    const int np = 17;
    FiberSet fibers(1, np);
    const Vec3 p = Vec3{1.0, 1.0, 0.0} / std::sqrt(2.0);
    const Vec3 center{0.1, 1.5, 1.0};
    place_straight(fibers, 0, center, p);
    for (int k = 0; k < np; ++k) {
        Vec3 x = fibers.position.get(fibers.index(0, k));
        if (x.x < 0.0) {
            x.x += scales.box_x;
        }
        fibers.position.set(fibers.index(0, k), x);
    }
    const double f = 2.5;
    const int plus = 14; // s = -0.5 + 14/16 = 0.375
    const int minus = 2; // s = -0.375
    const double a = 0.375;
    fibers.coupling_force.set(fibers.index(0, plus), (f / trapezoid_weight(fibers, plus)) * p);
    fibers.coupling_force.set(fibers.index(0, minus), (-f / trapezoid_weight(fibers, minus)) * p);

    const Vec3 c = unwrapped_center(fibers, 0, scales);
    // Unwrapped from the (wrapped) first point: the true centre up to one box length.
    EXPECT_NEAR(std::remainder(c.x - center.x, scales.box_x), 0.0, tight);
    const Tensor3 stress = hydrodynamic_moment_stress(fibers, scales);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            EXPECT_NEAR(stress(i, j), -scales.prefactor() * 2.0 * f * a * p[i] * p[j], tight);
            EXPECT_NEAR(stress(i, j), stress(j, i), tight);
        }
    }
    // The fiber pushes the fluid outward along the extensional axis: negative xy stress, the
    // opposite of a rod that resists extension (next test).
    EXPECT_LT(stress(0, 1), 0.0);
}

TEST(Stresslet, RigidRodAlongTheExtensionalAxisAddsPositiveShearStress) {
    // Slender-body theory for a rigid rod in u = y e_x: the fluid force on the rod per length
    // is c (u(X) - U(X)) with U = s dp/dt, dp/dt = W p + E p - (p.E.p) p (Jeffery, r_e -> inf).
    // The force of the fiber on the fluid is F = -c (u - U) = -c s (p.E.p) p along the rod,
    // so Sigma = (pref) c (p.E.p) p p / 12 (Batchelor 1970, with c his 2 pi / ln(2 AR)).
    // At p = (1, 1, 0)/sqrt 2, p.E.p = 1/2: Sigma_xy = (pref) c / 48 > 0 and N1 = 0.
    const StressScales scales = test_scales();
    const int np = 33;
    FiberSet fibers(1, np);
    const Vec3 p = Vec3{1.0, 1.0, 0.0} / std::sqrt(2.0);
    const Vec3 center{1.0, 1.5, 1.0};
    place_straight(fibers, 0, center, p);
    const double c = 2.0 * std::numbers::pi / std::log(2.0 * 16.0);
    // grad u = e_x e_y: E = (e_x e_y + e_y e_x)/2, W = (e_x e_y - e_y e_x)/2.
    const Vec3 Ep{0.5 * p.y, 0.5 * p.x, 0.0};
    const Vec3 Wp{0.5 * p.y, -0.5 * p.x, 0.0};
    const double pEp = dot(p, Ep);
    const Vec3 pdot = Wp + Ep - pEp * p;
    for (int k = 0; k < np; ++k) {
        const double s = -0.5 + k * fibers.segment_length();
        const Vec3 x = fibers.position.get(fibers.index(0, k));
        const Vec3 u{x.y - center.y, 0.0, 0.0}; // the flow seen in the rod's frame of centre
        const Vec3 U = s * pdot;
        fibers.coupling_force.set(fibers.index(0, k), -c * (u - U));
    }
    const Tensor3 stress = hydrodynamic_moment_stress(fibers, scales);
    // The trapezoidal rule of s^2 over [-1/2, 1/2] on 33 points: 1/12 + ds^2/6 exactly.
    const double ds = fibers.segment_length();
    const double second_moment = 1.0 / 12.0 + ds * ds / 6.0;
    EXPECT_GT(stress(0, 1), 0.0);
    EXPECT_NEAR(stress(0, 1), scales.prefactor() * c * pEp * second_moment * p.x * p.y, tight);
    EXPECT_NEAR(stress(0, 1), stress(1, 0), tight);
    EXPECT_NEAR(stress.first_normal_difference(), 0.0, tight);
    // Within the trapezoidal rule's O(ds^2) of the continuous value (pref) c / 48.
    EXPECT_NEAR(stress(0, 1) / (scales.prefactor() * c / 48.0), 1.0, 2.0 * ds * ds);
}

TEST(StressSummary, ViscosityPartsAndNormalDifferences) {
    BulkStress s;
    s.hydrodynamic_moment(0, 1) = 0.5;
    s.lubrication(0, 1) = 0.25;
    s.contact(0, 1) = 2.0;
    s.hydrodynamic_moment(0, 0) = 1.0;
    s.contact(0, 0) = 3.0;
    s.contact(1, 1) = -1.0;
    s.contact(2, 2) = 0.5;
    const StressSummary r = summarize_stress(s, -0.01);
    EXPECT_DOUBLE_EQ(r.eta_r, 3.75);
    EXPECT_DOUBLE_EQ(r.eta_contact, 2.0);
    EXPECT_DOUBLE_EQ(r.eta_hydro, 1.75); // solvent 1 + stresslet 0.5 + lubrication 0.25
    EXPECT_DOUBLE_EQ(r.N1, 5.0);
    EXPECT_DOUBLE_EQ(r.N2, -1.5);
    EXPECT_DOUBLE_EQ(r.N1_contact, 4.0);
    EXPECT_DOUBLE_EQ(r.N2_contact, -1.5);
    EXPECT_DOUBLE_EQ(r.reynolds_stress, -0.01);
}

TEST(Stresslet, IndependentOfTheThreadCountToRoundOff) {
    // 200 random bent fibers with random forces: the OpenMP reduction may reorder the sum over
    // fibers, which changes the result by round-off only (relative 1e-13 of the largest entry).
    const StressScales scales = test_scales();
    FiberSet fibers(200, 17);
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int f = 0; f < fibers.count(); ++f) {
        Vec3 x{u(rng) + 1.0, u(rng) + 1.5, u(rng) + 1.0};
        for (int p = 0; p < 17; ++p) {
            fibers.position.set(fibers.index(f, p), x);
            fibers.coupling_force.set(fibers.index(f, p), {u(rng), u(rng), u(rng)});
            Vec3 step{1.0 + 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
            x += step / (16.0 * norm(step));
        }
    }
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    const Tensor3 one = hydrodynamic_moment_stress(fibers, scales);
    omp_set_num_threads(2);
    const Tensor3 two = hydrodynamic_moment_stress(fibers, scales);
    omp_set_num_threads(saved);
    double largest = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            largest = std::max(largest, std::abs(one(i, j)));
        }
    }
    ASSERT_GT(largest, 0.0);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            EXPECT_NEAR(one(i, j), two(i, j), 1e-13 * largest);
        }
    }
}
