#pragma once
/// \file DistributedFlow.hpp
/// The flow step of NavierStokes (fluid/NavierStokes.hpp, docs/design.md section 3) on a
/// z-slab decomposition over MPI ranks (docs/scaling.md): each rank holds only its slab of u,
/// v, w, p and of the body force, as Fields of its local grid (nx x ny x local_nz cells) with
/// one ghost plane each side in z, filled from the neighbouring ranks (periodic in z;
/// parallel/SlabFields.hpp), and the y ghosts and x periodic ghosts of the serial fields.
///
/// The step is FractionalStep's (fluid/FractionalStep.hpp), the loops NavierStokes runs, on the
/// slab's planes; this class supplies the slab's part: the DistributedSpectralSolver for the
/// Helmholtz and Poisson solves, w* of the first plane above the slab from the rank above
/// (step 3) and phi of the last plane below it from the rank below (step 4), one plane
/// exchange each, the z halos of u, v, w and p after the ghosts, and MPI max reductions.
/// Each rank's slab equals the serial solver's (tests/parallel/unit_distributed_flow.cpp: 0
/// difference on Debian 12's FFTW). Not distributed: fibers, the coupling (no prediction view,
/// no add_to_prediction); checkpoints and snapshots gather the slabs to one rank
/// (parallel/MpiRun.hpp).

#include "fluid/FractionalStep.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"
#include "parallel/DistributedSpectralSolver.hpp"
#include "parallel/SlabDecomposition.hpp"

#include <fftw3.h>
#include <mpi.h>

#include <vector>

namespace fibershear {

/// The slab-decomposed flow solver. Allocates every field and buffer and makes the FFTW plans
/// in the constructor; step() allocates nothing in this code (MPI may). Every public function
/// except the accessors is collective over the communicator (set_couette, set_rest,
/// reset_history, restore_clock, step, max_divergence and cfl of FractionalStep included).
/// The velocity, pressure and body force of FractionalStep are this rank's slab: Fields of
/// field_grid() = local_grid(), local z cell k being the global z_begin() + k. After changing
/// the velocity or pressure by hand, call reset_history() or update_ghosts(). Local loops run
/// on OpenMP threads with results independent of their count; MPI is called outside parallel
/// regions.
class DistributedFlow final : public FractionalStep {
  public:
    /// grid: the whole grid, the same on every rank; ny >= 2. reynolds > 0, dt > 0
    /// (1/gamma_dot). comm: the ranks that share the flow (duplicated; collective). Throws
    /// std::invalid_argument if comm has more ranks than SlabDecomposition::max_ranks(nx, nz)
    /// (every rank needs one z cell and one kx mode). Starts from Couette flow.
    DistributedFlow(const StaggeredGrid& grid, double reynolds, double dt, MPI_Comm comm,
                    unsigned fftw_flags = FFTW_ESTIMATE);
    ~DistributedFlow();
    DistributedFlow(const DistributedFlow&) = delete;
    DistributedFlow& operator=(const DistributedFlow&) = delete;

    /// Fills the y ghosts and x periodic ghosts of u, v, w (moving walls) and p (Neumann) as
    /// NavierStokes does, then their z ghost planes from the neighbouring ranks.
    void update_ghosts() { fill_all_ghosts(); }

    const StaggeredGrid& local_grid() const { return field_grid(); } ///< nx x ny x local_nz
    const SlabDecomposition& decomposition() const { return m_solver.decomposition(); }
    MPI_Comm communicator() const { return m_comm; }
    int z_begin() const { return m_solver.z_begin(); }
    int local_nz() const { return m_solver.local_nz(); }

    /// As NavierStokes::wall_shear_stress(), over the whole walls: each z plane's sum in x on
    /// its rank, the nz plane sums gathered to every rank and added in z order, so the result
    /// does not depend on the rank or thread count. Collective.
    double wall_shear_stress() const;
    /// As NavierStokes::mean_profile(), over the whole x-z planes, on every rank: each z
    /// plane's sums in x of every y row on its rank, gathered to every rank and added in z
    /// order, as NavierStokes::mean_profile adds them, so the result does not depend on the
    /// rank or thread count. Collective.
    std::vector<double> mean_profile() const;
    /// As NavierStokes::reynolds_stress(), over the whole volume, on every rank: with
    /// mean_profile(), each z plane's sum on its rank, the nz plane sums added in z order (so
    /// independent of the rank and thread count). Collective.
    double reynolds_stress() const;

  private:
    /// Every z plane's `values` (per_plane doubles for each of this rank's local_nz() planes,
    /// one plane after the other) gathered to every rank in z order: nz * per_plane doubles.
    std::vector<double> all_planes(const std::vector<double>& values, int per_plane) const;
    /// The sum of every rank's local_nz() plane sums, added in z order on every rank (the same
    /// value whatever the rank and thread count). Collective.
    double sum_in_z_order(const std::vector<double>& plane_sums) const;
    /// DistributedSpectralSolver::solve_in_place (collective).
    void solve(BoundaryKind kind, double a, double b, double* buffer) override;
    /// Sends the slab's first plane of w* to the rank below, returns the rank above's.
    PlaneRows w_star_after_last() override;
    /// Sends the slab's last plane of phi to the rank above, returns the rank below's.
    PlaneRows phi_before_first() override;
    /// The halo exchange of u, v, w and p (parallel/SlabFields.hpp).
    void fill_z_ghosts() override;
    /// MPI_Allreduce (max) over the communicator.
    void reduce_max(double* values, int count) const override;
    /// Step 3's and step 4's plane exchange: `send` (ny rows of nx doubles, packed from the
    /// plane buffer's local z plane k_send) to rank `to`, `receive` from rank `from`.
    void exchange_plane(const double* buffer, int k_send, int to, int from, double* receive);

    DistributedSpectralSolver m_solver;
    MPI_Comm m_comm = MPI_COMM_NULL;  ///< duplicate of the constructor's communicator
    std::vector<double> m_send_plane; ///< ny x nx: a packed plane for exchange_plane
    std::vector<double> m_w_above;    ///< ny x nx: w* of global plane z_end (rank above)
    std::vector<double> m_phi_below;  ///< ny x nx: phi of global plane z_begin - 1 (below)
};

} // namespace fibershear
