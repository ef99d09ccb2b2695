#pragma once
/// \file MpiRun.hpp
/// One run on MPI's ranks (docs/scaling.md, "Running on several ranks"): the RunRanks of
/// fluid/FlowPartition.hpp over MPI_COMM_WORLD, whose flow is a DistributedFlow z-slab on each
/// rank (NavierStokes when there is one rank), with its diagnostics by reductions and its
/// whole state gathered to rank 0 for checkpoints and snapshots. This header does not include
/// mpi.h, so that the `fibershear` command can use it (docs/design.md section 5: only the
/// parallel module includes mpi.h).

#include "fluid/FlowPartition.hpp"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fibershear {

class MpiEnvironment;

/// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun): one of the
/// variables Open MPI, MPICH (Hydra), PMI or PMIx put in every rank's environment is set.
/// Without one, `fibershear` runs serially and never initialises MPI.
bool launched_by_mpi();

/// MPI_COMM_WORLD's ranks as the RunRanks of one run. MPI is initialised by the constructor
/// (MpiEnvironment: MPI_THREAD_FUNNELED) unless it already is, and finalised by the destructor
/// if the constructor initialised it. The collectives are called from the thread that made the
/// object, outside parallel regions.
class MpiRanks final : public RunRanks {
  public:
    /// argc, argv: main's, for MPI_Init_thread. std::runtime_error if MPI cannot start.
    MpiRanks(int& argc, char**& argv);
    ~MpiRanks() override;

    int rank() const override { return m_rank; }
    int size() const override { return m_size; }
    double max(double value) const override;
    std::vector<double> all_gather(std::span<const double> values) const override;
    std::vector<double> all_gather_varying(std::span<const double> values) const override;
    void all_gather_counted(std::span<const double> values, std::span<const int> counts,
                            std::vector<double>& all) const override;
    void broadcast(std::span<double> values) const override;
    void broadcast(std::string& text) const override;
    /// NavierStokes on one rank; a DistributedFlow slab on each of several. InputError when
    /// size() > min(nz, nx/2 + 1) (SlabDecomposition::max_ranks), naming the grid and the
    /// limit.
    std::unique_ptr<FlowPartition> make_flow(const StaggeredGrid& grid, double reynolds,
                                             double dt) const override;

    /// Ends every rank at once with `status` (MPI_Abort): for an error met by one rank alone,
    /// which the others, waiting in a collective, would never see.
    [[noreturn]] void abort(int status) const;

  private:
    std::unique_ptr<MpiEnvironment> m_environment;
    int m_rank = 0;
    int m_size = 1;
    mutable std::vector<int> m_displacements; ///< all_gather_counted's, kept between calls
};

} // namespace fibershear
