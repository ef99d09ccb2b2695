// The Roma, Peskin and Berger (1999) three-point kernel: its moment conditions at arbitrary
// offsets, which make interpolation exact for linear fields and spreading exact for the total
// force and its first moment.
#include "coupling/DeltaKernel.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace fibershear;

TEST(DeltaKernel, MomentConditionsAtArbitraryOffsets) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> r(-20.0, 20.0);
    for (int trial = 0; trial < 10000; ++trial) {
        const double x = r(rng);
        // From the closed form phi(x - j), summed over all j that can be non-zero.
        double sum = 0.0, first = 0.0, square = 0.0;
        const int lo = static_cast<int>(std::floor(x)) - 3;
        for (int j = lo; j <= lo + 7; ++j) {
            const double w = roma_kernel(x - j);
            sum += w;
            first += (j - x) * w;
            square += w * w;
        }
        // Round-off of a few terms of order one.
        EXPECT_NEAR(sum, 1.0, 1e-14) << x;
        EXPECT_NEAR(first, 0.0, 1e-13) << x;
        // Roma et al.'s third condition: sum phi^2 = 1/2 at every offset.
        EXPECT_NEAR(square, 0.5, 1e-14) << x;
        // The stencil form gives the same weights on the same points.
        const KernelStencil s = roma_stencil(x);
        double stencil_sum = 0.0;
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(s.weight[a], roma_kernel(x - (s.first + a)), 1e-14) << x;
            stencil_sum += s.weight[a];
        }
        EXPECT_NEAR(stencil_sum, 1.0, 4e-16) << x;
        EXPECT_EQ(roma_kernel(x - (s.first - 1)), 0.0);
        EXPECT_EQ(roma_kernel(x - (s.first + 3)), 0.0);
    }
}

TEST(DeltaKernel, ContinuousAtTheBranchPointsAndCompact) {
    EXPECT_NEAR(roma_kernel(0.5 - 1e-12), roma_kernel(0.5 + 1e-12), 1e-11);
    EXPECT_NEAR(roma_kernel(1.5 - 1e-12), 0.0, 1e-6);
    EXPECT_EQ(roma_kernel(1.5 + 1e-12), 0.0);
    EXPECT_NEAR(roma_kernel(0.0), 2.0 / 3.0, 1e-15);
    EXPECT_NEAR(roma_kernel(1.0), 1.0 / 6.0, 1e-15);
}

TEST(DeltaKernel, WrapIndex) {
    EXPECT_EQ(wrap_index(-1, 8), 7);
    EXPECT_EQ(wrap_index(8, 8), 0);
    EXPECT_EQ(wrap_index(-17, 8), 7);
    EXPECT_EQ(wrap_index(3, 8), 3);
}

// The kernel's gradient (rotational coupling): against a central difference of the closed
// form, and the moment conditions that make the interpolated gradient exact for linear
// fields: sum dw/dr = 0 (derivative of the partition of unity) and sum (j - x) dw/dr = 1.
TEST(DeltaKernel, DerivativeMatchesTheClosedFormAndItsMoments) {
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> r(-20.0, 20.0);
    const double e = 1e-6;
    for (int trial = 0; trial < 10000; ++trial) {
        const double x = r(rng);
        const KernelStencil s = roma_stencil(x);
        const KernelDerivative d = roma_stencil_derivative(x);
        double sum = 0.0, first = 0.0;
        for (int a = 0; a < 3; ++a) {
            const int j = s.first + a;
            // phi is C1 with a bounded second derivative (|phi''| <= 4 on its support), so
            // the central difference is good to e^2 |phi'''| plus round-off 1e-16 / e.
            const double fd = (roma_kernel(x + e - j) - roma_kernel(x - e - j)) / (2.0 * e);
            EXPECT_NEAR(d.weight[a], fd, 1e-7) << x << " point " << a;
            sum += d.weight[a];
            first += (j - x) * d.weight[a];
        }
        EXPECT_NEAR(sum, 0.0, 1e-14) << x;
        EXPECT_NEAR(first, 1.0, 1e-14) << x;
    }
    // The weight of grid point 0 for a point at r = 1/2 -/+ 0: its stencil's middle (left)
    // and first (right) entry; d phi(0 - r)/dr = -phi'(-1/2) = -1 on both sides.
    const double left = roma_stencil_derivative(0.5 - 1e-9).weight[1];
    const double right = roma_stencil_derivative(0.5 + 1e-9).weight[0];
    EXPECT_NEAR(left, -1.0, 1e-8);
    EXPECT_NEAR(right, -1.0, 1e-8);
}
