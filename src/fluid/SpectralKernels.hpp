#pragma once
/// \file SpectralKernels.hpp
/// The parts of the FFT-tridiagonal solve of (a I - b Lap) phi = rhs (docs/design.md section 3,
/// "Fluid") that the serial SpectralSolver and the slab-decomposed DistributedSpectralSolver
/// (src/parallel) share: the FFTW buffers, the modified wavenumbers, the wall terms and the
/// Thomas sweeps of the tridiagonal systems in y. Only where the modes lie in memory differs
/// between the two (x slots of one z row there, z slots of one kx line here).

#include "fluid/Boundary.hpp"
#include "grid/StaggeredGrid.hpp"

#include <fftw3.h>

#include <cstddef>
#include <memory>
#include <vector>

namespace fibershear {

/// Frees fftw_malloc'd memory.
struct FftwDeleter {
    void operator()(double* p) const { fftw_free(p); }
};
/// A SIMD-aligned array from fftw_malloc.
using FftwBuffer = std::unique_ptr<double[], FftwDeleter>;

/// A new aligned array of `doubles` zeros from fftw_malloc (at least one double); throws
/// std::bad_alloc.
FftwBuffer make_fftw_buffer(std::size_t doubles);

/// Calls fftw_init_threads once per process (thread-safe); before any plan is made.
void init_fftw_threads();

/// Eigenvalues of the periodic second difference for the DFT index m of an n-point transform,
/// 1/L^2: -(4/dx^2) sin^2(pi m / n) (index m holds frequency min(m, n - m), and sin^2 is the
/// same for both); n values.
std::vector<double> modified_wavenumbers(int n, double dx);

/// Number of y planes of the unknowns of `kind` on a grid of ny cells in y (ny, or ny - 1 for
/// DirichletFace).
inline int unknown_planes(BoundaryKind kind, int ny) {
    return kind == BoundaryKind::DirichletFace ? ny - 1 : ny;
}

/// The coefficient k such that a wall value g adds k * g to the rhs of the first (last) plane,
/// for spacing dx: 2 b / dx^2 for DirichletGhost, b / dx^2 for DirichletFace, 0 for
/// NeumannCenter.
double wall_rhs_coefficient(BoundaryKind kind, double b, double dx);

/// What both FFT-tridiagonal solvers (SpectralSolver, DistributedSpectralSolver) know of the
/// whole grid, and the queries that depend on nothing else. A base of the two, not used alone.
class SpectralGrid {
  public:
    /// Number of y planes of the unknowns of `kind` (ny, or ny - 1 for DirichletFace).
    int planes(BoundaryKind kind) const { return unknown_planes(kind, m_ny); }
    /// Doubles per x row of a plane buffer: 2 (nx/2 + 1), for the in-place real transform
    /// (physical values at i < nx; the padding is scratch).
    int row_length() const { return m_row; }
    /// The coefficient k such that a wall value g adds k * g to the rhs of the first (last)
    /// plane: 2 b / dx^2 for DirichletGhost, b / dx^2 for DirichletFace, 0 for NeumannCenter.
    double wall_rhs_coefficient(BoundaryKind kind, double b) const {
        return fibershear::wall_rhs_coefficient(kind, b, m_dx);
    }
    /// modified_wavenumbers in x (nx values) and z (nz values).
    const std::vector<double>& eigenvalues_x() const { return m_lambda_x; }
    const std::vector<double>& eigenvalues_z() const { return m_lambda_z; }

  protected:
    /// grid: the whole grid, ny >= 2 (else std::invalid_argument naming `solver`).
    SpectralGrid(const StaggeredGrid& grid, const char* solver);
    ~SpectralGrid() = default;
    SpectralGrid(const SpectralGrid&) = default;
    SpectralGrid& operator=(const SpectralGrid&) = default;

    int m_nx;
    int m_row; ///< 2 (nx/2 + 1)
    int m_ny;
    int m_nz;
    double m_dx;
    std::vector<double> m_lambda_x;
    std::vector<double> m_lambda_z;
};

/// The y systems of one solve: row p of mode (mx, mz) is
/// -c phi_{p-1} + (a - b (lx + lz) + 2c) phi_p - c phi_{p+1}, c = b / dx^2, over `planes` rows;
/// the wall rows fold the boundary into the diagonal: Neumann ghost = first (-c), Dirichlet
/// ghost = 2 g - first (+c), Dirichlet face: the wall value is known (0).
struct TridiagonalRows {
    int planes = 0;             ///< unknown planes np (>= 1)
    double c = 0.0;             ///< b / dx^2
    double wall_diagonal = 0.0; ///< added to the first row's diagonal
    double last_wall = 0.0;     ///< added to the last row's (twice wall_diagonal when np = 1)
};

/// The TridiagonalRows of `kind` for (a I - b Lap), spacing dx, np unknown planes.
TridiagonalRows tridiagonal_rows(BoundaryKind kind, double b, double dx, int np);

/// Thomas algorithm for `slots` independent systems side by side (vectorised across the
/// slots), in place. x: the first plane's slots; plane p's slots start at x + p * stride.
/// Each value is multiplied by `scale` (the transforms' normalisation) in the forward sweep.
/// diagonal(s): slot s's diagonal without the wall terms, a + 2c - b (lx + lz). pin_first:
/// slot 0 and 1 (real and imaginary part of the (0, 0) mode) are the singular Neumann mode,
/// whose first diagonal is then pinned_diagonal + wall_diagonal + c: any change of row 0 alone
/// makes the solution satisfy the other rows, hence (for a zero-sum rhs) all rows, with
/// phi_0 = 0. inv: scratch of planes * slots doubles (the inverse pivots, recomputed: one
/// division per unknown is cheaper than streaming a stored factorisation).
template <class Diagonal>
void solve_tridiagonal_slots(const TridiagonalRows& t, int slots, double scale,
                             const Diagonal& diagonal, bool pin_first, double pinned_diagonal,
                             double* x, std::size_t stride, double* inv) {
    const int np = t.planes;
    const double c = t.c;
    {
#pragma omp simd
        for (int s = 0; s < slots; ++s) {
            inv[s] = 1.0 / (diagonal(s) + (np == 1 ? t.last_wall : t.wall_diagonal));
            x[s] *= scale;
        }
        if (pin_first) {
            inv[0] = 1.0 / (pinned_diagonal + t.wall_diagonal + c);
            inv[1] = inv[0];
        }
    }
    for (int p = 1; p < np; ++p) {
        double* xp = x + static_cast<std::size_t>(p) * stride;
        const double* xm = xp - stride;
        const double* im = inv + static_cast<std::size_t>(p - 1) * slots;
        double* ip = inv + static_cast<std::size_t>(p) * slots;
        const double wall = (p == np - 1) ? t.last_wall : 0.0;
#pragma omp simd
        for (int s = 0; s < slots; ++s) {
            ip[s] = 1.0 / (diagonal(s) + wall - c * c * im[s]);
            xp[s] = scale * xp[s] + c * xm[s] * im[s];
        }
    }
    {
        double* xl = x + static_cast<std::size_t>(np - 1) * stride;
        const double* il = inv + static_cast<std::size_t>(np - 1) * slots;
#pragma omp simd
        for (int s = 0; s < slots; ++s) {
            xl[s] *= il[s];
        }
    }
    for (int p = np - 2; p >= 0; --p) {
        double* xp = x + static_cast<std::size_t>(p) * stride;
        const double* xn = xp + stride;
        const double* ip = inv + static_cast<std::size_t>(p) * slots;
#pragma omp simd
        for (int s = 0; s < slots; ++s) {
            xp[s] = (xp[s] + c * xn[s]) * ip[s];
        }
    }
}

} // namespace fibershear
