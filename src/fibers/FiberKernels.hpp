#pragma once
/// \file FiberKernels.hpp
/// Small pure kernels of the fiber solver (Huang, Shin and Sung 2007, J. Comput. Phys. 226,
/// neutrally buoyant form of the seed paper's eq. (pinal)); the loop over fibers is in
/// FiberSolver.cpp.
///
/// Discretisation. Points X_i, i = 0..N-1, spacing ds = 1/(N-1); tension T_k on the half-points
/// k + 1/2, k = 0..N-2. Each point carries the trapezoidal length w_i ds (w = 1/2 at the ends,
/// 1 inside), the same weight the spreading uses, so that every internal force below sums to
/// zero over a fiber (momentum is conserved exactly) and T = 0 at the free ends holds in the
/// sense of a linear extrapolation from the first half-point.
/// - Tension, per unit length: f^T_i = (T_{i+1/2} D_i - T_{i-1/2} D_{i-1}) / (w_i ds),
///   D_k = (X_{k+1} - X_k) / ds, with T_{-1/2} = T_{N-1/2} = 0.
/// - Bending, from the discrete energy E = (B / 2) sum_{i=1}^{N-2} |kappa_i|^2 ds,
///   kappa_i = (X_{i+1} - 2 X_i + X_{i-1}) / ds^2: f^b_i = -dE/dX_i / (w_i ds)
///   = -(B / ds^4) (A^T A X)_i / w_i. Inside it is -B X_ssss; at the ends it imposes
///   X_ss = X_sss = 0 (eq. BC). The operator is translation and rotation invariant, so it
///   carries no net force or torque.

#include "core/Error.hpp"

#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <type_traits>

namespace fibershear {

/// Bending coefficient B of the fiber equation (seed paper, B~ = (pi/4) r_p^2 Re B): the
/// rigidity B~ = EI / (eta gamma_dot L^4) rescaled to the fiber's force unit
/// rho (pi d^2 / 4) gamma_dot^2 L (docs/design.md section 2). slenderness r_p = d/L.
inline double bending_coefficient(double bending_rigidity, double slenderness, double reynolds) {
    return bending_rigidity / (0.25 * std::numbers::pi * slenderness * slenderness * reynolds);
}

/// Trapezoidal weight of point p of n, in units of ds: 1/2 at the ends, 1 inside.
/// Cox (1971) equivalent ellipsoid aspect ratio of a cylinder of aspect ratio `aspect_ratio`
/// (> 1): r_e = 1.24 AR / sqrt(ln AR), the large-AR slender-body result that sets the Jeffery
/// period of a rigid rod. 11.92 at AR = 16. Throws InputError for AR <= 1.
inline double cox_equivalent_aspect_ratio(double aspect_ratio) {
    if (!(aspect_ratio > 1.0)) {
        throw InputError(
            "equivalent aspect ratio: the Cox formula needs an aspect ratio > 1, got " +
            std::to_string(aspect_ratio));
    }
    return 1.24 * aspect_ratio / std::sqrt(std::log(aspect_ratio));
}

inline double point_weight(int p, int n) {
    return (p == 0 || p == n - 1) ? 0.5 : 1.0;
}

/// Adds `coefficient` times the free-free bending stiffness A^T A (A: the (n-2) x n second
/// difference) to a symmetric pentadiagonal matrix of size n stored as its diagonal d[n],
/// first superdiagonal e[n-1] and second superdiagonal f[n-2].
inline void add_bending_matrix(int n, double coefficient, double* d, double* e, double* f) {
    constexpr double a[3] = {1.0, -2.0, 1.0};
    for (int k = 1; k < n - 1; ++k) {
        // Row k of A touches columns k-1, k, k+1: add coefficient * a a^T there.
        for (int r = 0; r < 3; ++r) {
            d[k - 1 + r] += coefficient * a[r] * a[r];
        }
        e[k - 1] += coefficient * a[0] * a[1];
        e[k] += coefficient * a[1] * a[2];
        f[k - 1] += coefficient * a[0] * a[2];
    }
}

/// out[n] = coefficient * (A^T A x) (the bending stiffness times x, see add_bending_matrix).
/// T: double, or a vector of the compiler's (below, solve_pentadiagonal).
template <class T> inline void bending_times(int n, double coefficient, const T* x, T* out) {
    for (int i = 0; i < n; ++i) {
        out[i] = T{};
    }
    for (int k = 1; k < n - 1; ++k) {
        const T kappa = coefficient * (x[k + 1] - 2.0 * x[k] + x[k - 1]);
        out[k - 1] += kappa;
        out[k] -= 2.0 * kappa;
        out[k + 1] += kappa;
    }
}

/// The square root of a double, or of every lane of a vector of the compiler's.
template <class T> inline T lane_sqrt(T x) {
    if constexpr (std::is_floating_point_v<T>) {
        return std::sqrt(x);
    } else {
        constexpr int lanes = static_cast<int>(sizeof(T) / sizeof(double));
        for (int v = 0; v < lanes; ++v) {
            x[v] = std::sqrt(x[v]);
        }
        return x;
    }
}

/// LDL^T factorisation of a symmetric pentadiagonal matrix (d[n], e[n-1], f[n-2]), without
/// pivoting (the fiber's matrix is dominated by its mass term W/dt^2 and its SPD bending part).
/// Outputs the pivots D[n] and the unit lower factor's subdiagonals l1[n-1], l2[n-2].
inline void factor_pentadiagonal(int n, const double* d, const double* e, const double* f,
                                 double* D, double* l1, double* l2) {
    for (int i = 0; i < n; ++i) {
        double pivot = d[i];
        if (i >= 1) {
            pivot -= l1[i - 1] * l1[i - 1] * D[i - 1];
        }
        if (i >= 2) {
            pivot -= l2[i - 2] * l2[i - 2] * D[i - 2];
        }
        D[i] = pivot;
        if (i < n - 1) {
            double off = e[i];
            if (i >= 1) {
                off -= l2[i - 1] * l1[i - 1] * D[i - 1];
            }
            l1[i] = off / pivot;
        }
        if (i < n - 2) {
            l2[i] = f[i] / pivot;
        }
    }
}

/// Solves L D L^T x = b in place (x[n] holds b on entry), factors from factor_pentadiagonal.
/// T: double, or a vector of the compiler's holding several right-hand sides, each solved with
/// the same operations in the same order (FiberSolver::LaneTypes).
template <class T>
inline void solve_pentadiagonal(int n, const double* D, const double* l1, const double* l2, T* x) {
    for (int i = 1; i < n; ++i) {
        x[i] -= l1[i - 1] * x[i - 1];
        if (i >= 2) {
            x[i] -= l2[i - 2] * x[i - 2];
        }
    }
    for (int i = 0; i < n; ++i) {
        x[i] /= D[i];
    }
    for (int i = n - 2; i >= 0; --i) {
        x[i] -= l1[i] * x[i + 1];
        if (i + 2 < n) {
            x[i] -= l2[i] * x[i + 2];
        }
    }
}

/// In-place Cholesky factorisation of a dense symmetric positive definite n x n matrix a
/// (row-major; the lower triangle is read and overwritten by L, a = L L^T). Each entry's sum
/// runs over k in increasing order as in the textbook loop (so the factor is bitwise that
/// loop's), four rows of a column at a time: four independent sums in flight.
/// `inverse_diagonal` (n values, optional) receives 1 / L_jj for cholesky_solve.
/// T: double, or a vector of the compiler's holding several matrices, each factored with
/// the same operations in the same order.
template <class T> inline void cholesky_factor(int n, T* a, T* inverse_diagonal = nullptr) {
    for (int j = 0; j < n; ++j) {
        const T* row_j = a + static_cast<std::ptrdiff_t>(j) * n;
        T diag = row_j[j];
        for (int k = 0; k < j; ++k) {
            diag -= row_j[k] * row_j[k];
        }
        diag = lane_sqrt(diag);
        a[j * n + j] = diag;
        if (inverse_diagonal != nullptr) {
            inverse_diagonal[j] = 1.0 / diag;
        }
        int i = j + 1;
        for (; i + 3 < n; i += 4) {
            T* r0 = a + static_cast<std::ptrdiff_t>(i) * n;
            T* r1 = r0 + n;
            T* r2 = r1 + n;
            T* r3 = r2 + n;
            T v0 = r0[j], v1 = r1[j], v2 = r2[j], v3 = r3[j];
            for (int k = 0; k < j; ++k) {
                const T ajk = row_j[k];
                v0 -= r0[k] * ajk;
                v1 -= r1[k] * ajk;
                v2 -= r2[k] * ajk;
                v3 -= r3[k] * ajk;
            }
            r0[j] = v0 / diag;
            r1[j] = v1 / diag;
            r2[j] = v2 / diag;
            r3[j] = v3 / diag;
        }
        for (; i < n; ++i) {
            T* r = a + static_cast<std::ptrdiff_t>(i) * n;
            T v = r[j];
            for (int k = 0; k < j; ++k) {
                v -= r[k] * row_j[k];
            }
            r[j] = v / diag;
        }
    }
}

/// Solves L L^T x = b in place (x[n] holds b), L from cholesky_factor. The forward sweep
/// by columns: once x[k] is known it is taken from every later row's sum, which runs over k
/// in increasing order as the row-by-row sweep's does (bitwise its result), with no
/// recurrence between rows.
/// With `inverse_diagonal` (from cholesky_factor) the divisions by L_kk, whose latency the
/// sweeps wait for at every k, become multiplications (a round-off difference).
/// T: as cholesky_factor's.
template <class T>
inline void cholesky_solve(int n, const T* l, T* x, const T* inverse_diagonal = nullptr) {
    const auto divide = [&](int k) {
        if (inverse_diagonal != nullptr) {
            x[k] *= inverse_diagonal[k];
        } else {
            x[k] /= l[k * n + k];
        }
    };
    for (int k = 0; k < n; ++k) {
        divide(k);
        const T xk = x[k];
        for (int i = k + 1; i < n; ++i) {
            x[i] -= l[i * n + k] * xk;
        }
    }
    // The backward sweep by columns as well (row k of L is column k of L^T, contiguous):
    // each row's sum then runs over k in decreasing order, which moves the result by
    // round-off only, and the rows' updates are independent.
    for (int k = n - 1; k >= 0; --k) {
        divide(k);
        const T xk = x[k];
        const T* row = l + static_cast<std::ptrdiff_t>(k) * n;
        for (int i = 0; i < k; ++i) {
            x[i] -= row[i] * xk;
        }
    }
}

/// Discrete bending energy (B/2) sum_{i=1}^{n-2} |kappa_i|^2 ds of one fiber whose point
/// coordinates are x[n], y[n], z[n] (contiguous), in the fiber's energy unit.
inline double bending_energy(int n, const double* x, const double* y, const double* z, double ds,
                             double bending) {
    double sum = 0.0;
    for (int i = 1; i < n - 1; ++i) {
        const double kx = x[i + 1] - 2.0 * x[i] + x[i - 1];
        const double ky = y[i + 1] - 2.0 * y[i] + y[i - 1];
        const double kz = z[i + 1] - 2.0 * z[i] + z[i - 1];
        sum += kx * kx + ky * ky + kz * kz;
    }
    return 0.5 * bending * sum / (ds * ds * ds);
}

} // namespace fibershear
