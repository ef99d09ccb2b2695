#pragma once
/// \file SpectralSolver.hpp
/// Direct solver of (a I - b Lap) phi = rhs on the staggered grid (DESIGN.md section 3,
/// "Fluid"): FFTW real-to-halfcomplex transforms in the periodic x and z directions turn the
/// discrete Laplacian into its modified wavenumbers -(4/dx^2) sin^2(pi l / N), then one
/// tridiagonal solve in y per (kx, kz) mode. The eigenvalues come from the discrete operator,
/// so the solve is exact to round-off for the second-order 7-point Laplacian.

#include "fluid/Boundary.hpp"
#include "grid/Field.hpp"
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

/// Calls fftw_init_threads once per process (thread-safe); before any plan is made.
void init_fftw_threads();

/// The FFT-tridiagonal solver. Works on compact "plane" buffers laid out [p][k][i] (x fastest,
/// then z, then the y plane p), p = j for the centre kinds and p = j - 1 for DirichletFace.
/// Plans are made once in the constructor with fftw_plan_with_nthreads(omp_get_max_threads());
/// factorisations once per (kind, a, b) by prepare(). solve_in_place() allocates nothing.
class SpectralSolver {
  public:
    /// grid: ny >= 2. fftw_flags: FFTW planner flags (FFTW_ESTIMATE gives deterministic plans).
    explicit SpectralSolver(const StaggeredGrid& grid, unsigned fftw_flags = FFTW_ESTIMATE);
    ~SpectralSolver();
    SpectralSolver(const SpectralSolver&) = delete;
    SpectralSolver& operator=(const SpectralSolver&) = delete;

    /// Number of y planes of the unknowns of `kind` (ny, or ny - 1 for DirichletFace).
    int planes(BoundaryKind kind) const;
    /// Doubles in a plane buffer of `kind`: planes(kind) * nx * nz.
    std::size_t buffer_size(BoundaryKind kind) const;
    /// A new aligned plane buffer for `kind` (call outside the time loop).
    FftwBuffer make_buffer(BoundaryKind kind) const;
    /// Index of (i, p, k) in a plane buffer.
    std::size_t plane_index(int i, int p, int k) const {
        return (static_cast<std::size_t>(p) * m_nz + k) * m_nx + i;
    }

    /// Factorises the tridiagonal systems of (a I - b Lap) for `kind` (all modes) and keeps
    /// them; a repeated call with the same arguments does nothing. a, b: real, not both zero.
    void prepare(BoundaryKind kind, double a, double b);

    /// Solves (a I - b Lap) phi = rhs in place: `buffer` (a plane buffer of `kind`, aligned as
    /// from make_buffer) holds rhs on entry, with any wall terms already added (see
    /// wall_rhs_coefficient), and phi on exit. Prepares (kind, a, b) if not yet done; with
    /// prepared arguments it allocates nothing. For a = 0 and NeumannCenter the rhs must have
    /// zero sum (to round-off).
    void solve_in_place(BoundaryKind kind, double a, double b, double* buffer);

    /// The coefficient k such that a wall value g adds k * g to the rhs of the first (last)
    /// plane: 2 b / dx^2 for DirichletGhost, b / dx^2 for DirichletFace, 0 for NeumannCenter.
    double wall_rhs_coefficient(BoundaryKind kind, double b) const;

    /// Convenience for tests and set-up: solves (a I - b Lap) phi = rhs with the walls at
    /// g_bottom, g_top (DirichletGhost: the value at the wall; DirichletFace: phi at j = 0, ny;
    /// ignored for NeumannCenter). Reads rhs at the unknowns, writes phi at the unknowns, the
    /// boundary values and every ghost (fill_ghosts). Uses an internal buffer.
    template <Location Loc>
    void solve(BoundaryKind kind, double a, double b, const Field<Loc>& rhs, Field<Loc>& phi,
               double g_bottom = 0.0, double g_top = 0.0);

    /// Modified wavenumbers (eigenvalues of the periodic second difference), 1/L^2:
    /// -(4/dx^2) sin^2(pi m / n) for halfcomplex index m in x (nx values) and z (nz values).
    const std::vector<double>& eigenvalues_x() const { return m_lambda_x; }
    const std::vector<double>& eigenvalues_z() const { return m_lambda_z; }

  private:
    struct Factorisation {
        BoundaryKind kind;
        double a;
        double b;
        std::vector<double> inverse_pivot; ///< [p][k][i], 1 / w_p of the Thomas algorithm
    };
    const Factorisation& factorisation(BoundaryKind kind, double a, double b);
    int shape(BoundaryKind kind) const { return kind == BoundaryKind::DirichletFace ? 1 : 0; }

    int m_nx;
    int m_ny;
    int m_nz;
    double m_dx;
    std::vector<double> m_lambda_x;
    std::vector<double> m_lambda_z;
    fftw_plan m_forward[2]{nullptr, nullptr};
    fftw_plan m_backward[2]{nullptr, nullptr};
    std::vector<Factorisation> m_factors;
    FftwBuffer m_scratch;
};

} // namespace fibershear

#include "fluid/SpectralSolver.ipp"
