// The implicit coupling's loads do not depend on dt (docs/fibers.md, "Coupling schemes"), at
// the paper's resolution (AR 16, 17 points, dx = ds = d = L/16) and Re = 0.1, with the real
// flow solver; the explicit scheme's dt dependence beside it.
//
// Single rigid fiber (the Batchelor set-up, as validation_batchelor_stress at L = 8 dx): one
// stiff fiber (B~ = 1) in the shear plane of a 2 x 2 x 1.5 L box, started at phi0 = 0.3 from
// the gradient axis; the stress Sigma_xy (symmetric part, rotlets included) sampled every
// strain 0.05 from 0.25 (after the disturbance flow's start-up) is fitted by
// A sin^2 phi cos^2 phi (Batchelor 1970). Measured A V per fiber: implicit 0.6910, 0.6914,
// 0.6915 at dt = 1e-4, 5e-5, 2.5e-5 (window to strain 1); explicit 0.1705 at 1e-4, a quarter:
// the penalty model's dt_c / (dt + dt_c) = 0.28 with dt_c = 3.8e-5.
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
    // Converged within 3 % between dt and dt/2 (measured 0.06 %) ...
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
