// Each force law against its formula: derived coefficients, Hertz, Brizmer friction,
// lubrication (paper and theory prefactors, min rule), wall Morse; F = -dU/dr.
#include "interactions/ForceLaws.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace fibershear;

namespace {
constexpr double pi = std::numbers::pi;

Parameters paper_case() {
    Parameters p; // Re 0.1, AR 16, eps_r 0.05, Gamma 10, K 100
    return p;
}
} // namespace

TEST(ForceScales, DerivedCoefficients) {
    // docs/design.md section 2: a force in eta gamma_dot L^2 is 1 / (Re (pi/4) r_p^2) fiber units.
    const double rp = 1.0 / 16.0;
    EXPECT_NEAR(viscous_to_fiber_force(0.1, rp), 256.0 * 4.0 / (0.1 * pi), 1e-9);
    // 6 pi eta d^2 gamma_dot = 6 pi r_p^2 (eta gamma_dot L^2) = 24 / Re fiber units.
    EXPECT_NEAR(hydrodynamic_force_scale(0.1, rp), 240.0, 1e-10);
    EXPECT_NEAR(hydrodynamic_force_scale(0.5, 0.1), 48.0, 1e-10);
    // F0 = 6 pi r_p^2 / Gamma = 24 / (Gamma Re).
    EXPECT_NEAR(friction_load_scale(0.1, rp, 10.0), 24.0, 1e-11);
    EXPECT_NEAR(friction_load_scale(0.1, rp, 1000.0), 0.24, 1e-13);
}

TEST(HertzLaw, RateIndependentStiffness) {
    const Parameters p = paper_case();
    const auto law = HertzNormalLaw::from(p.contact, p.fibers, p.flow.reynolds);
    const double hr = 0.05 / 16.0;
    EXPECT_NEAR(law.length_scale, hr, 1e-18);
    // K (24/Re) (|delta|/h_r)^1.5 at delta = -h_r/4: 100 * 240 * 0.125 = 3000.
    EXPECT_NEAR(law.force(-0.25 * hr), 3000.0, 1e-9);
    EXPECT_EQ(law.force(0.0), 0.0);
    EXPECT_EQ(law.force(1e-3), 0.0);
    // Independent of Gamma (docs/design.md 4.5).
    Parameters q = p;
    q.contact.shear_rate = 1000.0;
    EXPECT_EQ(HertzNormalLaw::from(q.contact, q.fibers, q.flow.reynolds).force(-0.25 * hr),
              law.force(-0.25 * hr));
}

TEST(HertzLaw, PaperLiteralLaw) {
    Parameters p = paper_case();
    p.contact.stiffness_law = ContactStiffness::paper;
    const auto law = HertzNormalLaw::from(p.contact, p.fibers, p.flow.reynolds);
    // F0 (|delta|/L)^1.5, F0 = 24 fiber units at Gamma 10, Re 0.1.
    EXPECT_NEAR(law.force(-0.01), 24.0 * 1e-3, 1e-15);
}

TEST(HertzLaw, ForceIsMinusGradientOfPotential) {
    const Parameters p = paper_case();
    const auto law = HertzNormalLaw::from(p.contact, p.fibers, p.flow.reynolds);
    const double hr = law.length_scale;
    for (double delta : {-0.01 * hr, -0.3 * hr, -hr, -3.0 * hr}) {
        const double e = 1e-6 * std::abs(delta);
        // U depends on h through delta = h - h_r; repulsive |F_n| = -dU/dh. Central
        // differences: error (e^2/6) U''' ~ 1e-12 relative.
        const double fd = -(law.energy(delta + e) - law.energy(delta - e)) / (2.0 * e);
        EXPECT_NEAR(fd, law.force(delta), 1e-7 * law.force(delta));
        const double kd = (law.force(delta - e) - law.force(delta + e)) / (2.0 * e);
        EXPECT_NEAR(kd, law.stiffness(delta), 1e-7 * law.stiffness(delta));
    }
}

TEST(FrictionLaw, BrizmerHandComputedValues) {
    const Parameters p = paper_case();
    const auto law = FrictionLaw::from(p.contact, p.fibers, p.flow.reynolds);
    const double f0 = law.load_scale;
    // benchmarks.md: mu(0.01) = 5.016720, mu(1) = 1.024183, mu(10) = 0.499804,
    // mu(100) = 0.308639, mu(1000) = 0.271265 (6 decimals given).
    EXPECT_NEAR(law.mu(0.01 * f0), 5.016720, 1e-6);
    EXPECT_NEAR(law.mu(1.0 * f0), 1.024183, 1e-6);
    EXPECT_NEAR(law.mu(10.0 * f0), 0.499804, 1e-6);
    EXPECT_NEAR(law.mu(100.0 * f0), 0.308639, 1e-6);
    EXPECT_NEAR(law.mu(1000.0 * f0), 0.271265, 1e-6);
    // Plateau at 0.27, approached from above.
    EXPECT_NEAR(law.mu(1e8 * f0), 0.27, 1e-12);
    EXPECT_GT(law.mu(1e4 * f0), 0.27);
    // traction_limit is mu |F_n|.
    for (double x : {0.01, 1.0, 10.0, 1000.0}) {
        EXPECT_NEAR(law.traction_limit(x * f0), law.mu(x * f0) * x * f0, 1e-12 * x * f0);
    }
}

TEST(FrictionLaw, BrizmerTractionFiniteAndSmoothAtZeroLoad) {
    const Parameters p = paper_case();
    const auto law = FrictionLaw::from(p.contact, p.fibers, p.flow.reynolds);
    const double f0 = law.load_scale;
    EXPECT_EQ(law.traction_limit(0.0), 0.0);
    // mu |F_n| -> F0 x^0.65 y coth(y) = F0 x^0.65 (1 + y^2/3 - y^4/45 + ...), y = 0.27 x^0.35;
    // the next term 2 y^6 / 945 is below 1e-17 for y < 3e-3.
    for (double x : {1e-30, 1e-20, 1e-12, 1e-6}) {
        const double limit = law.traction_limit(x * f0);
        ASSERT_TRUE(std::isfinite(limit));
        const double y = 0.27 * std::pow(x, 0.35);
        const double series = 1.0 + y * y / 3.0 - y * y * y * y / 45.0;
        EXPECT_NEAR(limit, f0 * std::pow(x, 0.65) * series, 1e-14 * limit);
    }
    // Continuous across the series switch at y = 1e-3.
    const double x_switch = std::pow(1e-3 / 0.27, 1.0 / 0.35);
    const double below = law.traction_limit(x_switch * (1.0 - 1e-12) * f0);
    const double above = law.traction_limit(x_switch * (1.0 + 1e-12) * f0);
    EXPECT_NEAR(below, above, 1e-10 * above);
}

TEST(FrictionLaw, ConstantAndNone) {
    Parameters p = paper_case();
    p.contact.friction_law = FrictionModel::constant;
    p.contact.friction_coefficient = 0.4;
    const auto c = FrictionLaw::from(p.contact, p.fibers, p.flow.reynolds);
    EXPECT_EQ(c.mu(3.0), 0.4);
    EXPECT_NEAR(c.traction_limit(3.0), 1.2, 1e-15);
    p.contact.friction_law = FrictionModel::none;
    const auto n = FrictionLaw::from(p.contact, p.fibers, p.flow.reynolds);
    EXPECT_EQ(n.mu(3.0), 0.0);
    EXPECT_EQ(n.traction_limit(3.0), 0.0);
}

TEST(TangentialSpringLaw, SticksRotatesAndSlipsOntoTheCoulombLimit) {
    const TangentialSpringLaw law{0.5};
    const Vec3 n{0.0, 1.0, 0.0};
    const double dt = 1e-3;
    const double kn = 40.0;
    const double kt = 0.5 * kn;
    // New contact, stick: xi = v_t dt (the normal part of v is dropped), F_t = -k_t xi.
    const auto fresh = law.evaluate(nullptr, n, {2.0, 5.0, -1.0}, dt, kn, 1.0);
    EXPECT_DOUBLE_EQ(fresh.spring.x, 2.0 * dt);
    EXPECT_DOUBLE_EQ(fresh.spring.y, 0.0);
    EXPECT_DOUBLE_EQ(fresh.spring.z, -1.0 * dt);
    EXPECT_DOUBLE_EQ(fresh.force.x, -kt * 2.0 * dt);
    EXPECT_DOUBLE_EQ(fresh.force.z, kt * dt);
    // An old spring with a normal part is rotated onto the tangent plane, keeping its length.
    const Vec3 old{3e-3, 4e-3, 0.0};
    const auto rotated = law.evaluate(&old, n, {}, dt, kn, 1.0);
    EXPECT_NEAR(norm(rotated.spring), norm(old), 1e-18);
    EXPECT_DOUBLE_EQ(rotated.spring.y, 0.0);
    EXPECT_GT(rotated.spring.x, 0.0);
    // Slip: |F_t| on the limit, the spring shrunk to -F_t / k_t.
    const double limit = 0.01;
    const auto slip = law.evaluate(&old, n, {10.0, 0.0, 0.0}, dt, kn, limit);
    EXPECT_NEAR(norm(slip.force), limit, 1e-15);
    EXPECT_NEAR(slip.spring.x, -slip.force.x / kt, 1e-18);
    EXPECT_LT(slip.force.x, 0.0);
    // No friction: no force, no spring.
    const auto none = law.evaluate(&old, n, {10.0, 0.0, 0.0}, dt, kn, 0.0);
    EXPECT_EQ(norm(none.force), 0.0);
    EXPECT_EQ(norm(none.spring), 0.0);
}

TEST(LubricationLaw, PaperFormulas) {
    const Parameters p = paper_case();
    const auto law = LubricationLaw::from(p.lubrication, p.contact, p.fibers, p.flow.reynolds);
    const double re = 0.1;
    const double d = 1.0 / 16.0;
    const double a = d / 2.0;
    const double rp = d;
    // Seed eq. lub1: 12 / (Re sin(alpha) h).
    EXPECT_NEAR(law.crossed(0.1 * d, 0.5), 12.0 / (re * 0.5 * 0.1 * d), 1e-9);
    // Seed eq. lub2: 4/(pi Re r_p^2) (A1 + A2 h/a) (h/a)^-1.5.
    const double h = 0.1 * d;
    const double A1 = 3.0 * pi * std::sqrt(2.0) / 8.0;
    const double A2 = 207.0 * pi * std::sqrt(2.0) / 160.0;
    const double expected = 4.0 / (pi * re * rp * rp) * (A1 + A2 * h / a) * std::pow(h / a, -1.5);
    EXPECT_NEAR(law.parallel_per_length(h), expected, 1e-10 * expected);
}

TEST(LubricationLaw, TheoryPrefactorsAreTheReynoldsLimits) {
    Parameters p = paper_case();
    p.lubrication.prefactor_set = LubricationPrefactors::theory;
    const auto theory = LubricationLaw::from(p.lubrication, p.contact, p.fibers, 0.1);
    p.lubrication.prefactor_set = LubricationPrefactors::paper;
    const auto paper = LubricationLaw::from(p.lubrication, p.contact, p.fibers, 0.1);
    const double d = 1.0 / 16.0;
    const double a = d / 2.0;
    const double conv = viscous_to_fiber_force(0.1, d);
    // Crossed cylinders, exact: F = 6 pi eta a^2 hdot / (h sin alpha) (eta gamma_dot L^2).
    for (double h : {0.01 * d, 0.1 * d}) {
        for (double sa : {0.1, 0.7, 1.0}) {
            const double exact = 6.0 * pi * a * a / (h * sa) * conv;
            EXPECT_NEAR(theory.crossed(h, sa), exact, 1e-10 * exact);
            // The paper writes 12 where theory has 6: a factor 2 (docs/design.md 4.9).
            EXPECT_NEAR(paper.crossed(h, sa) / theory.crossed(h, sa), 2.0, 1e-14);
        }
    }
    // Parallel cylinders, exact: (3 pi/2) eta (a/h)^(3/2) hdot per unit length.
    for (double h : {0.01 * d, 0.1 * d}) {
        const double exact = 1.5 * pi * std::pow(a / h, 1.5) * conv;
        EXPECT_NEAR(theory.parallel_per_length(h), exact, 1e-10 * exact);
    }
    // As h -> 0 the paper's A1 term is the theory's law with a = d instead of d/2:
    // ratio 2^(-3/2) (docs/design.md 4.9); A2 h/a adds a relative 1e-8 * A2/A1 at h/a = 1e-8.
    const double tiny = 1e-8 * a;
    EXPECT_NEAR(paper.parallel_per_length(tiny) / theory.parallel_per_length(tiny),
                std::pow(2.0, -1.5), 1e-7);
}

TEST(LubricationLaw, CorrectionMinRuleFloorAndRange) {
    Parameters p = paper_case();
    const double d = 1.0 / 16.0;
    const double ds = 1.0 / 16.0;
    const double re = 0.1;
    const double A1 = 3.0 * pi * std::sqrt(2.0) / 8.0;
    const double A2 = 207.0 * pi * std::sqrt(2.0) / 160.0;
    auto c1 = [&](double h, double sa) { return 12.0 / (re * sa * h); };
    auto c2 = [&](double h) {
        const double x = h / (d / 2.0);
        return 4.0 / (pi * re * d * d) * (A1 + A2 * x) * std::pow(x, -1.5) * ds;
    };
    auto hand = [&](double h, double sa, double hr) {
        const double hh = std::max(h, hr);
        return std::min(c1(hh, sa), c2(hh)) - std::min(c1(d / 4, sa), c2(d / 4));
    };
    // With the paper's prefactors and ds = d the crossed law is the smaller one only for
    // h < d sin^2(alpha) / 256 (F1/F2 ds = 6 pi sqrt(2h/d) / (A1 sin(alpha))): below the
    // roughness floor at eps_r = 0.05. To see the switch take eps_r = 0.001 and h = 0.002 d,
    // where it happens at sin(alpha) = 6 pi sqrt(x) / (A1 + A2 x), x = 2h/d: sin^2 = 0.498
    // (45 degrees); the 0.1 degree scan resolves sin^2 to 0.002.
    p.contact.roughness = 0.001;
    const auto law = LubricationLaw::from(p.lubrication, p.contact, p.fibers, 0.1);
    const double h = 0.002 * d;
    double switch_angle = -1.0;
    int switches = 0;
    bool was_parallel = true;
    for (int i = 1; i <= 900; ++i) {
        const double sa = std::sin(i * 0.1 * pi / 180.0);
        const double applied = law.correction(h, sa, ds);
        EXPECT_NEAR(applied, hand(h, sa, 0.001 * d), 1e-10 * applied);
        const bool parallel_now = c2(h) < c1(h, sa);
        if (was_parallel != parallel_now) {
            switch_angle = i * 0.1;
            ++switches;
        }
        was_parallel = parallel_now;
    }
    EXPECT_EQ(switches, 1); // once, from the parallel to the crossed law as the angle grows
    EXPECT_NEAR(std::pow(std::sin(switch_angle * pi / 180.0), 2.0),
                std::pow(6.0 * pi * std::sqrt(0.004) / (A1 + A2 * 0.004), 2.0), 0.01);
    // At the default roughness the parallel law governs at every angle.
    const auto paper = LubricationLaw::from(p.lubrication, paper_case().contact, p.fibers, 0.1);
    const double hr = 0.05 * d;
    for (double sa : {0.05, 0.5, 1.0}) {
        EXPECT_NEAR(paper.correction(hr, sa, ds), c2(hr) - c2(d / 4), 1e-9 * c2(hr));
    }
    // Floor at h_r and zero beyond d/4.
    EXPECT_EQ(paper.correction(0.5 * hr, 1.0, ds), paper.correction(hr, 1.0, ds));
    EXPECT_EQ(paper.correction(-0.1 * d, 1.0, ds), paper.correction(hr, 1.0, ds));
    EXPECT_EQ(paper.correction(0.25 * d, 1.0, ds), 0.0);
    EXPECT_EQ(paper.correction(0.3 * d, 1.0, ds), 0.0);
    EXPECT_NEAR(paper.correction(0.25 * d * (1 - 1e-9), 1.0, ds), 0.0, 1e-4);
    // Stiffness (docs/design.md quotes C dt m^-1 of 20-50 at h_r): with m^-1 = 1/ds for a pair at
    // the middle of two interior segments, (c2(h_r) - c2(d/4)) 1e-4 16 = 18.9.
    const double cdt = paper.correction(hr, 1.0, ds) * 1e-4 / ds;
    EXPECT_NEAR(cdt, (c2(hr) - c2(d / 4)) * 1e-4 * 16.0, 1e-9);
    EXPECT_GT(cdt, 15.0);
    Parameters off = paper_case();
    off.lubrication.enabled = false;
    EXPECT_EQ(
        LubricationLaw::from(off.lubrication, off.contact, off.fibers, 0.1).correction(h, 1.0, ds),
        0.0);
}

TEST(WallLaw, MorseForceIsMinusGradientAndRepulsiveOnly) {
    const Parameters p = paper_case();
    const auto law = WallLaw::from(p.walls, p.fibers, p.flow.reynolds);
    const double re = p.walls.cutoff;
    EXPECT_EQ(law.force(re), 0.0);
    EXPECT_EQ(law.force(re + 0.01), 0.0);
    EXPECT_EQ(law.energy(re + 0.01), 0.0);
    for (double r : {0.02, 0.06, 0.1, 0.14}) {
        const double e = 1e-7;
        const double fd = -(law.energy(r + e) - law.energy(r - e)) / (2.0 * e);
        EXPECT_NEAR(fd, law.force(r), 1e-6 * law.force(r));
        EXPECT_GT(law.force(r), 0.0);
        // Formula: 2 beta D_e (e^{-2 beta (r - r_e)} - e^{-beta (r - r_e)}), D_e in fiber units.
        const double b = 1.0 / p.walls.range;
        const double de = p.walls.strength * viscous_to_fiber_force(0.1, 1.0 / 16.0);
        const double x = std::exp(-b * (r - re));
        EXPECT_NEAR(law.force(r), 2.0 * b * de * (x * x - x), 1e-10 * law.force(r));
    }
    // Monotone: stronger closer to the wall.
    EXPECT_GT(law.force(0.05), law.force(0.1));
}
