#pragma once
/// \file SpectralSolver.hpp
/// Direct solver of (a I - b Lap) phi = rhs on the staggered grid (docs/design.md section 3,
/// "Fluid"): a real 2-D FFT in the periodic x and z directions (FFTW r2c / c2r, in place) turns
/// the discrete Laplacian into its modified wavenumbers -(4/dx^2) sin^2(pi l / N), then one
/// tridiagonal solve in y per (kx, kz) mode. (The real-to-halfcomplex r2r transforms diagonalise
/// the operator the same way, but FFTW's r2c is twice as fast for 80 x 80 planes.) The eigenvalues
/// come from the discrete operator, so the solve is exact to round-off for the second-order 7-point
/// Laplacian.

#include "fluid/Boundary.hpp"
#include "fluid/SpectralKernels.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <fftw3.h>

#include <cstddef>
#include <vector>

namespace fibershear {

/// The FFT-tridiagonal solver. Works on "plane" buffers laid out [p][k][i] (x fastest, then z,
/// then the y plane p), p = j for the centre kinds and p = j - 1 for DirichletFace; each x row
/// is padded to row_length() = 2 (nx/2 + 1) doubles for the in-place real transform (physical
/// values at i < nx; the padding is scratch).
/// One FFTW plan each way for a single x-z plane, made once in the constructor and executed
/// plane by plane in the solver's own OpenMP loop over omp_get_max_threads() (at construction)
/// threads, so results do not depend on the thread count; solve_in_place() allocates nothing.
/// Not to be called from inside a parallel region.
/// planes(), row_length(), wall_rhs_coefficient() and the eigenvalues: SpectralGrid
/// (fluid/SpectralKernels.hpp).
class SpectralSolver : public SpectralGrid {
  public:
    /// grid: ny >= 2. fftw_flags: FFTW planner flags (FFTW_ESTIMATE gives deterministic plans).
    explicit SpectralSolver(const StaggeredGrid& grid, unsigned fftw_flags = FFTW_ESTIMATE);
    ~SpectralSolver();
    SpectralSolver(const SpectralSolver&) = delete;
    SpectralSolver& operator=(const SpectralSolver&) = delete;

    /// Doubles in a plane buffer of `kind`: planes(kind) * nz * row_length().
    std::size_t buffer_size(BoundaryKind kind) const;
    /// A new aligned plane buffer for `kind` (call outside the time loop).
    FftwBuffer make_buffer(BoundaryKind kind) const;
    /// Index of (i, p, k) in a plane buffer.
    std::size_t plane_index(int i, int p, int k) const {
        return (static_cast<std::size_t>(p) * m_nz + k) * m_row + i;
    }

    /// Solves (a I - b Lap) phi = rhs in place: `buffer` (a plane buffer of `kind`, aligned as
    /// from make_buffer) holds rhs on entry, with any wall terms already added (see
    /// wall_rhs_coefficient), and phi on exit. a, b: not both zero. Allocates nothing; runs on
    /// the thread count the solver was made with. For a = 0 and NeumannCenter the rhs must
    /// have zero sum (to round-off).
    void solve_in_place(BoundaryKind kind, double a, double b, double* buffer);

    /// Convenience for tests and set-up: solves (a I - b Lap) phi = rhs with the walls at
    /// g_bottom, g_top (DirichletGhost: the value at the wall; DirichletFace: phi at j = 0, ny;
    /// ignored for NeumannCenter). Reads rhs at the unknowns, writes phi at the unknowns, the
    /// boundary values and every ghost (fill_ghosts). Uses an internal buffer.
    template <Location Loc>
    void solve(BoundaryKind kind, double a, double b, const Field<Loc>& rhs, Field<Loc>& phi,
               double g_bottom = 0.0, double g_top = 0.0);

  private:
    fftw_plan m_forward = nullptr;     ///< r2c of one x-z plane, in place
    fftw_plan m_backward = nullptr;    ///< c2r of one x-z plane, in place
    std::vector<double> m_lambda_slot; ///< lambda_x of each slot of a mode-space row
    int m_threads = 1;                 ///< omp_get_max_threads() at construction
    FftwBuffer m_pivots;               ///< per thread: ny x row_length() inverse pivots
    FftwBuffer m_scratch;
};

} // namespace fibershear

#include "fluid/SpectralSolver.ipp"
