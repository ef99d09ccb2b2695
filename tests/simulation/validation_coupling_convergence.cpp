// The implicit coupling's loads do not depend on dt (docs/fibers.md, "Coupling schemes"), at
// the paper's resolution (AR 16, 17 points, dx = ds = d = L/16) and Re = 0.1, with the real
// flow solver; the explicit scheme's dt dependence beside it.
//
// Single rigid fiber (the Batchelor set-up, as validation_batchelor_stress at L = 8 dx): one
// stiff fiber (B~ = 1) in the shear plane of a 2 x 2 x 1.5 L box, started at phi0 = 0.3 from
// the gradient axis; the stress Sigma_xy (symmetric part, rotlets included) sampled every
// strain 0.05 from 0.25 (after the disturbance flow's start-up) is fitted by
// A sin^2 phi cos^2 phi (Batchelor 1970). Measured A V per fiber (window to strain 1):
// implicit 0.6752 and 0.6754 at dt = 1e-4 and 5e-5; explicit 0.1705 at 1e-4, a quarter: the
// penalty model's dt_c / (dt + dt_c) = 0.28 with dt_c = 3.8e-5.
//
// Batchelor's slender-body stresslet with his O(eps^2) corrections, eps = 1/ln(2 r):
// A V = (pi/6) eps (1 + 0.64 eps)/(1 - 1.5 eps) + 1.659 eps^3. The immersed-boundary line's
// extensional resistance is that of its kernel, not of the nominal d = dx: its hydrodynamic
// diameter lies between the kernel's core, 2 dx, and its support, 3 dx, so r between 16/3 and
// 8 on this grid, A V in [0.584, 0.890]. (The rotation follows Cox's r_e of the nominal AR 16
// by construction: validation_jeffery_orbit; docs/fibers.md, "Hydrodynamic thickness".)
#include "coupling/SingleFiberStress.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace fibershear {
namespace {

using test::stress_amplitude;

TEST(CouplingConvergence, SingleFiberStressDoesNotDependOnDtOrReBelowOne) {
    const double coarse = stress_amplitude(CouplingScheme::implicit, 1e-4, 0.1, 0.75);
    const double fine = stress_amplitude(CouplingScheme::implicit, 5e-5, 0.1, 0.75);
    const double stokes = stress_amplitude(CouplingScheme::implicit, 1e-4, 0.01, 0.75);
    const double seed = stress_amplitude(CouplingScheme::explicit_, 1e-4, 0.1, 0.75);
    const auto batchelor = [](double r) {
        const double eps = 1.0 / std::log(2.0 * r);
        return M_PI / 6.0 * eps * (1.0 + 0.64 * eps) / (1.0 - 1.5 * eps) + 1.659 * eps * eps * eps;
    };
    EXPECT_GT(coarse, batchelor(8.0));
    EXPECT_LT(coarse, batchelor(16.0 / 3.0));
    // Converged within 3 % between dt and dt/2 (measured 0.03 %) ...
    EXPECT_NEAR(fine / coarse, 1.0, 0.03);
    // ... and the Stokes limit: inertia is negligible at Re = 0.1, so Re = 0.01 gives the same
    // stress within 3 %.
    EXPECT_NEAR(stokes / coarse, 1.0, 0.03);
    // The explicit scheme at the paper's dt: the penalty model's share dt_c / (dt + dt_c) of
    // the converged load, dt_c = q Re h^2 = 3.8e-5 (0.28; measured 0.25), within 25 %.
    const double h = 1.0 / 16.0;
    const double q = (M_PI / 4.0) / 256.0 * h / (8.0 * h * h * h);
    const double dt_c = q * 0.1 * h * h;
    EXPECT_NEAR(seed / coarse, dt_c / (1e-4 + dt_c), 0.25 * dt_c / (1e-4 + dt_c));
}

} // namespace
} // namespace fibershear
