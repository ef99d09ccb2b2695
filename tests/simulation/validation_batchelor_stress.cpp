// The stress of a single rigid fiber over its Jeffery orbit in shear against Batchelor's
// slender-body stresslet (Batchelor 1970, J. Fluid Mech. 44, 545):
//   S = (pi eta L^3 / (6 ln(2 r))) (p . E . p) p p  (leading order in 1/ln(2 r)),
// so that one fiber in the shear plane at angle phi from the gradient axis, p = (sin phi,
// cos phi, 0), in simple shear (E_xy = gamma_dot / 2) gives
//   Sigma_xy = (1/V) (pi / (6 ln(2 r))) sin^2 phi cos^2 phi   (units eta gamma_dot, L = 1).
// The immersed-boundary fiber's hydrodynamic aspect ratio is set by the grid, not by
// fibers.aspect_ratio: its Jeffery orbit gives r_e (validation_jeffery_orbit), and Cox's
// relation r_e = 1.24 r / sqrt(ln r) gives the cylinder's r (7.97 for r_e = 6.86). The test
// measures the stress of one stiff fiber (8 grid spacings, the Jeffery test's case) over half
// an orbit and a flip, at two dt, and checks that Sigma_xy follows sin^2 phi cos^2 phi (the
// shape), that its amplitude depends on dt as the direct-forcing penalty predicts, and that
// the amplitude extrapolated to dt -> 0 lies within Batchelor's result for that range of r.
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"
#include "rheology/Stress.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace fibershear {
namespace {

struct Orbit {
    double amplitude; ///< A V: Sigma_xy = A sin^2 phi cos^2 phi, times the box volume
    double residual;  ///< largest |Sigma_xy - A sin^2 cos^2| over the peak |Sigma_xy|
};

/// One stiff fiber of 8 grid spacings in the shear plane (the Jeffery test's case: 24 x 24 x
/// 16 cells, dx = L/8, Re = 1, phi0 = 0.3) over half an orbit and a flip (t = 25).
Orbit run(double dt) {
    const double reynolds = 1.0;
    const StaggeredGrid grid(24, 24, 16, 1.0 / 8.0);
    NavierStokes fluid(grid, reynolds, dt);
    fluid.set_couette();
    FiberParams params;
    params.points = 9;
    params.aspect_ratio = 16.0;
    params.bending_rigidity = 1.0;
    FiberSet fibers(1, params.points);
    const double phi0 = 0.3;
    test::place_arc(fibers, 0, {1.5, 1.5, 1.0}, {std::sin(phi0), std::cos(phi0), 0.0},
                    {std::cos(phi0), -std::sin(phi0), 0.0}, 0.0);
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt);
    immersed.initialize(fluid.velocity());
    StressScales scales;
    scales.reynolds = reynolds;
    scales.section = params.section();
    scales.volume = 3.0 * 3.0 * 2.0;
    scales.box_x = 3.0;
    scales.box_z = 2.0;
    const long steps = std::lround(25.0 / dt);
    const long every = std::lround(0.02 / dt);
    double num = 0.0, den = 0.0;
    std::vector<double> g_samples, s_samples;
    for (long s = 1; s <= steps; ++s) {
        immersed.advance(fluid.velocity(), fluid.body_force());
        fluid.step();
        if (s % every == 0 &&
            static_cast<double>(s) * dt > 1.0) { // after the disturbance flow's start-up
            const Vec3 p = fibers.end_to_end(0);
            const double phi = std::atan2(p.x, p.y);
            const Tensor3 t = hydrodynamic_moment_stress(fibers, scales);
            const double g = std::pow(std::sin(phi) * std::cos(phi), 2);
            const double sxy = 0.5 * (t(0, 1) + t(1, 0));
            g_samples.push_back(g);
            s_samples.push_back(sxy);
            num += g * sxy;
            den += g * g;
        }
    }
    Orbit o{};
    const double a = num / den;
    double worst = 0.0, peak = 0.0;
    for (std::size_t i = 0; i < g_samples.size(); ++i) {
        worst = std::max(worst, std::abs(s_samples[i] - a * g_samples[i]));
        peak = std::max(peak, std::abs(s_samples[i]));
    }
    o.amplitude = a * scales.volume;
    o.residual = worst / peak;
    return o;
}

double leading(double r) {
    return M_PI / (6.0 * std::log(2.0 * r));
}

/// Batchelor's stresslet with his O(eps^2) corrections, eps = 1/ln(2 r), per fiber (A V).
double corrected(double r) {
    const double eps = 1.0 / std::log(2.0 * r);
    return M_PI / 6.0 * eps * (1.0 + 0.64 * eps) / (1.0 - 1.5 * eps) + 1.659 * eps * eps * eps;
}

TEST(BatchelorStress, SingleRigidFiberStressOverItsOrbit) {
    // Cox: r_e = 1.24 r / sqrt(ln r), r_e = 6.86 (validation_jeffery_orbit, same case).
    const double r_e = 6.86;
    double r_cox = r_e;
    for (int i = 0; i < 50; ++i)
        r_cox = r_e * std::sqrt(std::log(r_cox)) / 1.24;
    const Orbit coarse = run(2e-3);
    const Orbit fine = run(1e-3);
    // The direct-forcing coupling F = (U - U_ib)/dt is a penalty: each step the fluid at a
    // point takes up the share q = m_p sum(phi^2) / h^3 = m_p / (8 h^3) of the slip
    // (m_p = (pi/4) r_p^2 ds), and viscosity spreads it at the rate nu / h^2, so the load a
    // slip drives is F(dt) = F_inf dt_c / (dt + dt_c) with dt_c = q Re h^2 (docs/fibers.md).
    // Here q = 0.0245 and dt_c = 3.8e-4: the loads at dt = 2e-3 are 16 % of the converged ones.
    const double h = 1.0 / 8.0;
    const double q = (M_PI / 4.0) / 256.0 * (1.0 / 8.0) / (8.0 * h * h * h);
    const double dt_c = q * 1.0 * h * h;
    const double predicted_ratio = (2e-3 + dt_c) / (1e-3 + dt_c);
    const double converged = fine.amplitude * (1e-3 + dt_c) / dt_c;
    std::printf("single fiber: A V = %.4f at dt = 2e-3, %.4f at 1e-3 (shape residuals %.3f, "
                "%.3f); ratio %.3f, penalty model %.3f; extrapolated dt -> 0: %.3f; Batchelor "
                "leading order at Cox r = %.2f: %.3f; corrected for r in [r_e/1.24, Cox r]: "
                "[%.3f, %.3f]\n",
                coarse.amplitude, fine.amplitude, coarse.residual, fine.residual,
                fine.amplitude / coarse.amplitude, predicted_ratio, converged, r_cox,
                leading(r_cox), corrected(r_cox), corrected(r_e / 1.24));
    // The shape: Batchelor's sin^2 phi cos^2 phi over the orbit, to 10 % of the peak
    // (measured 4.5 % and 4.9 %: the disturbance flow lags the fiber's rotation).
    EXPECT_LT(coarse.residual, 0.1);
    EXPECT_LT(fine.residual, 0.1);
    // The dt dependence is the penalty's: measured ratio 1.79 against 1.72 (10 % allowed).
    EXPECT_NEAR(fine.amplitude / coarse.amplitude, predicted_ratio, 0.1 * predicted_ratio);
    // The converged amplitude (measured 0.77) lies in Batchelor's corrected values for the
    // cylinders between r_e / 1.24 and Cox's r (the equivalent-aspect-ratio uncertainty):
    // [0.586, 0.852]; the leading order alone (0.189) is far below, as expected at
    // eps = 1/ln(2 r) of 0.36 to 0.42.
    EXPECT_GT(converged, corrected(r_cox));
    EXPECT_LT(converged, corrected(r_e / 1.24));
}

} // namespace
} // namespace fibershear
