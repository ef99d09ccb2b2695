// The implicit coupling's single-fiber stress at the paper's resolution at three time steps,
// dt = 1e-4, 5e-5 and 2.5e-5 (the Batchelor set-up of validation_coupling_convergence, to
// strain 1), with the explicit scheme's growth with 1/dt beside it. Measured A V: implicit
// 0.6752 and 0.6754 at 1e-4 and 5e-5; explicit 0.1705 at 1e-4. Long: about 70 000 steps.
#include "coupling/SingleFiberStress.hpp"

#include <gtest/gtest.h>

namespace fibershear {
namespace {

using test::stress_amplitude;

TEST(CouplingConvergence, SingleFiberStressAtThreeTimeSteps) {
    const double a1 = stress_amplitude(CouplingScheme::implicit, 1e-4, 0.1, 1.0);
    const double a2 = stress_amplitude(CouplingScheme::implicit, 5e-5, 0.1, 1.0);
    const double a4 = stress_amplitude(CouplingScheme::implicit, 2.5e-5, 0.1, 1.0);
    const double e1 = stress_amplitude(CouplingScheme::explicit_, 1e-4, 0.1, 1.0);
    const double e2 = stress_amplitude(CouplingScheme::explicit_, 5e-5, 0.1, 1.0);
    EXPECT_NEAR(a1 / a4, 1.0, 0.03);
    EXPECT_NEAR(a2 / a4, 1.0, 0.03);
    // The explicit scheme grows by the penalty model's (dt + dt_c) / (dt/2 + dt_c) = 1.57.
    const double dt_c = 3.83e-5;
    EXPECT_NEAR(e2 / e1, (1e-4 + dt_c) / (5e-5 + dt_c), 0.15);
    EXPECT_LT(e2, 0.6 * a4);
}

} // namespace
} // namespace fibershear
