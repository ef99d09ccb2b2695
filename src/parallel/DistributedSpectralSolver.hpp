#pragma once
/// \file DistributedSpectralSolver.hpp
/// The FFT-tridiagonal solver of (a I - b Lap) phi = rhs (fluid/SpectralSolver.hpp) on a
/// z-slab decomposition over MPI ranks (parallel/SlabDecomposition.hpp, docs/scaling.md): the
/// same modified wavenumbers, the same tridiagonal systems in y and the same pinning of the
/// singular Neumann mode as the serial solver, so each rank's slab of phi equals the serial
/// solution to round-off.
///
/// One solve, on each rank:
///   1. r2c in x of every (p, k) row of the rank's z-slab (local);
///   2. transpose to kx-slabs: pack per destination rank, MPI_Alltoallv, unpack to
///      [kx_local][p][k] complex (all y planes p and all z cells k of the rank's kx range);
///   3. c2c in z (forward), 4. one tridiagonal solve in y per (kx, kz) and real or imaginary
///      part, 5. c2c in z (backward) (local);
///   6. transpose back to z-slabs, 7. c2r in x (local).
/// The normalisation 1/(nx nz) goes into the forward sweep of step 4, as in the serial solver.

#include "fluid/Boundary.hpp"
#include "fluid/SpectralKernels.hpp"
#include "grid/StaggeredGrid.hpp"
#include "parallel/SlabDecomposition.hpp"

#include <fftw3.h>
#include <mpi.h>

#include <cstddef>
#include <vector>

namespace fibershear {

/// The slab-decomposed solver. Works on a rank's part of a serial plane buffer: laid out
/// [p][k][i] like SpectralSolver's (x fastest, each x row padded to row_length() =
/// 2 (nx/2 + 1) doubles, p = j for the centre kinds and j - 1 for DirichletFace) but with only
/// the local z cells k = 0..local_nz()-1, which are the global cells z_begin() + k.
/// Makes every buffer and FFTW plan (one per 1-D transform batch, planned once) in the
/// constructor; solve_in_place() allocates nothing in this code (MPI may, inside
/// MPI_Alltoallv). The local loops run on omp_get_max_threads() (at construction) OpenMP
/// threads with results independent of the thread count. MPI calls are made from the calling
/// thread only, outside parallel regions (MPI_THREAD_FUNNELED).
/// planes(), row_length(), wall_rhs_coefficient() and the eigenvalues: SpectralGrid
/// (fluid/SpectralKernels.hpp), as SpectralSolver's.
class DistributedSpectralSolver : public SpectralGrid {
  public:
    /// grid: the whole grid, the same on every rank of `comm`; ny >= 2. comm: the ranks that
    /// share the solve (duplicated; collective). Throws std::invalid_argument if comm has more
    /// ranks than SlabDecomposition::max_ranks(nx, nz). fftw_flags: FFTW planner flags
    /// (FFTW_ESTIMATE gives deterministic plans).
    DistributedSpectralSolver(const StaggeredGrid& grid, MPI_Comm comm,
                              unsigned fftw_flags = FFTW_ESTIMATE);
    ~DistributedSpectralSolver();
    DistributedSpectralSolver(const DistributedSpectralSolver&) = delete;
    DistributedSpectralSolver& operator=(const DistributedSpectralSolver&) = delete;

    const SlabDecomposition& decomposition() const { return m_decomposition; }
    /// First global z cell of this rank's slab.
    int z_begin() const { return m_decomposition.z_slab().begin; }
    /// Number of z cells of this rank's slab (>= 1).
    int local_nz() const { return m_decomposition.z_slab().count; }

    /// Doubles in this rank's plane buffer of `kind`: planes(kind) * local_nz() * row_length().
    std::size_t buffer_size(BoundaryKind kind) const;
    /// A new aligned, zeroed local plane buffer for `kind` (call outside the time loop).
    FftwBuffer make_buffer(BoundaryKind kind) const;
    /// Index of (i, p, local z cell k) in a local plane buffer.
    std::size_t plane_index(int i, int p, int k) const {
        return (static_cast<std::size_t>(p) * local_nz() + k) * m_row + i;
    }

    /// Solves (a I - b Lap) phi = rhs in place on the whole grid; collective over the
    /// communicator, every rank passing the same kind, a and b. `buffer`: this rank's local
    /// plane buffer of `kind` (aligned as from make_buffer), rhs on entry with any wall terms
    /// added (wall_rhs_coefficient), phi on exit. a, b: not both zero. For a = 0 and
    /// NeumannCenter the global rhs must have zero sum (to round-off); the singular (0, 0)
    /// mode is pinned as in SpectralSolver (its phi_0 = 0).
    void solve_in_place(BoundaryKind kind, double a, double b, double* buffer);

  private:
    /// Step 2: the x modes of the local z-slab in `buffer` to m_modes ([kx_local][p][k]).
    void transpose_to_modes(int np, const double* buffer);
    /// Step 6: m_modes back to the x modes of the local z-slab in `buffer`.
    void transpose_to_slabs(int np, double* buffer);
    /// Step 4 on m_modes.
    void solve_tridiagonal(BoundaryKind kind, double a, double b, int np);
    /// Per-rank counts and displacements (doubles) of the two all-to-alls for np planes.
    void set_counts(int np);

    SlabDecomposition m_decomposition;
    MPI_Comm m_comm = MPI_COMM_NULL;  ///< duplicate of the constructor's communicator
    int m_threads = 1;                ///< omp_get_max_threads() at construction
    fftw_plan m_forward_x = nullptr;  ///< r2c of the local_nz() rows of one plane, in place
    fftw_plan m_backward_x = nullptr; ///< c2r of the local_nz() rows of one plane, in place
    fftw_plan m_forward_z = nullptr;  ///< c2c (forward) of one z line of nz modes, in place
    fftw_plan m_backward_z = nullptr; ///< c2c (backward) of one z line of nz modes, in place
    FftwBuffer m_modes;      ///< [kx_local][p][k] complex: the kx-slab, all y planes and z cells
    FftwBuffer m_slab;       ///< the z-slab's modes packed by kx-slab of the destination rank
    FftwBuffer m_gathered;   ///< the kx-slab's modes as received, by z-slab of the source rank
    FftwBuffer m_pivots;     ///< per thread: ny x 2 nz inverse pivots
    FftwBuffer m_diagonal_z; ///< 2 nz: a + 2 b/dx^2 - b lambda_z of each slot of a z line
    std::vector<int> m_slab_counts; ///< doubles per rank in m_slab
    std::vector<int> m_slab_displs;
    std::vector<int> m_gathered_counts; ///< doubles per rank in m_gathered
    std::vector<int> m_gathered_displs;
};

} // namespace fibershear
