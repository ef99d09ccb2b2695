#pragma once
/// \file DeltaKernel.hpp
/// The three-point regularised delta function of Roma, Peskin and Berger (1999,
/// J. Comput. Phys. 153, eq. (22)), docs/design.md section 3:
///   phi(r) = (1 + sqrt(1 - 3 r^2)) / 3                     for |r| <= 1/2,
///            (5 - 3 |r| - sqrt(1 - 3 (1 - |r|)^2)) / 6     for 1/2 <= |r| <= 3/2,
///            0                                             beyond,
/// r in grid spacings; delta_h(x) = phi(x/h) phi(y/h) phi(z/h) / h^3. For any offset it sums
/// to one over the grid points and has zero first moment, so interpolation reproduces linear
/// fields and spreading carries the total force and its first moment exactly.

#include <cmath>

namespace fibershear {

/// phi(r) of Roma et al. (1999), r in grid spacings.
inline double roma_kernel(double r) {
    const double a = std::abs(r);
    if (a <= 0.5) {
        return (1.0 + std::sqrt(1.0 - 3.0 * a * a)) / 3.0;
    }
    if (a <= 1.5) {
        const double b = 1.0 - a;
        return (5.0 - 3.0 * a - std::sqrt(1.0 - 3.0 * b * b)) / 6.0;
    }
    return 0.0;
}

/// The three non-zero weights of the kernel in one direction: grid points first, first + 1,
/// first + 2 get weight[0..2] for a point at r grid spacings from index 0's location.
struct KernelStencil {
    int first;
    double weight[3];
};

/// Stencil of a point at r = x/h - offset (offset: the location's StaggeredGrid::offset).
/// The nearest index c = floor(r + 1/2) and a = r - c in [-1/2, 1/2): the middle weight
/// phi(a) = (1 + sqrt(1 - 3 a^2)) / 3 and the outer ones from it by the sum and first-moment
/// conditions, phi(a + 1) = (1 - a - phi(a)) / 2 and phi(1 - a) = (1 + a - phi(a)) / 2 (the
/// same values as the formula to round-off, with multiplications only; summed in order, the
/// three weights gave one and their first moment a exactly at 2e6 random offsets).
inline KernelStencil roma_stencil(double r) {
    const double c = std::floor(r + 0.5);
    const double a = r - c;
    const double middle = (1.0 + std::sqrt(1.0 - 3.0 * a * a)) * (1.0 / 3.0);
    KernelStencil s; // NOLINT(cppcoreguidelines-pro-type-member-init): every member set below
    s.first = static_cast<int>(c) - 1;
    s.weight[1] = middle;
    s.weight[0] = 0.5 * (1.0 - a - middle);
    s.weight[2] = 0.5 * (1.0 + a - middle);
    return s;
}

/// d/dr of the three weights of roma_stencil(r), the derivative with respect to the point's
/// position r (grid spacings). With a = r - c in [-1/2, 1/2) and root = sqrt(1 - 3 a^2) >= 1/2
/// (never singular): (a/root - 1)/2, -a/root, (a/root + 1)/2. They sum to zero and their
/// first moment sum_g (g - r) dw_g/dr is one, so sum_g u_g dw_g/dr / h is the exact gradient
/// of a linear field (the kernel is C1: phi' is continuous at |r| = 1/2 and vanishes at 3/2).
struct KernelDerivative {
    double weight[3];
};

inline KernelDerivative roma_stencil_derivative(double r) {
    const double a = r - std::floor(r + 0.5);
    const double ratio = a / std::sqrt(1.0 - 3.0 * a * a);
    return {{0.5 * (ratio - 1.0), -ratio, 0.5 * (ratio + 1.0)}};
}

/// Wraps a periodic index into [0, n).
inline int wrap_index(int i, int n) {
    const int r = i % n;
    return r < 0 ? r + n : r;
}

} // namespace fibershear
