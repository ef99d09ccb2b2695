#pragma once
/// \file Model.hpp
/// The physical system of a run and its time step (docs/design.md section 3): the flow between the
/// sliding walls and, with a suspension, the fibers and their interactions. Model::step()
/// reads top to bottom like the method section of the paper. The flow goes through the
/// FlowPartition of its RunRanks (fluid/FlowPartition.hpp): NavierStokes on one rank, a
/// DistributedFlow slab on each of several MPI ranks, where the fibers' coupling shares its
/// work over the slabs (ImmersedFibers::share_over; docs/scaling.md, "Fibers across ranks").

#include "core/Parameters.hpp"
#include "fluid/FlowPartition.hpp"
#include "fluid/NavierStokes.hpp"
#include "grid/StaggeredGrid.hpp"
#include "simulation/Observables.hpp"
#include "simulation/Suspension.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace fibershear {

/// Owns the solvers of one run; built from validated parameters, allocates everything in the
/// constructor. On several ranks every function is collective but the accessors, fiber_count,
/// fiber_volume_fraction, progress_viscosity and timings.
class Model {
  public:
    /// `params` validated (io/Config). Places the fibers (InputError when the volume fraction
    /// cannot be placed) and starts them at the local fluid velocity. `ranks`: the processes
    /// that share the run (outliving the model); on more than one, InputError for a case with
    /// fibers that cannot run there (refuse_fibers_on_ranks) and for a grid the slabs cannot
    /// split.
    /// With `start` = FiberStart::from_checkpoint the placement is skipped (Suspension): the
    /// caller loads a checkpoint before the first step.
    explicit Model(const Parameters& params, const RunRanks& ranks = single_rank(),
                   FiberStart start = FiberStart::placed);

    /// InputError, before anything is built or written, when `params` has fibers and `ranks`
    /// more than one rank, and the case needs what is not distributed yet: the explicit
    /// coupling scheme, fiber sub-steps, or a z-slab of fewer than 2 cells (nz < 2 x ranks).
    static void refuse_fibers_on_ranks(const Parameters& params, const RunRanks& ranks);
    /// The same for a run on `ranks` processes (e.g. a sweep's --ntasks, before it starts any).
    static void refuse_fibers_on_ranks(const Parameters& params, int ranks);

    /// One time step of docs/design.md section 3.
    void step();

    const Parameters& parameters() const { return m_params; }
    const StaggeredGrid& grid() const { return m_grid; }
    const RunRanks& ranks() const { return m_ranks; }
    /// The flow on this rank (its diagnostics are collective, and gather it to rank 0).
    const FlowPartition& partition() const { return *m_partition; }
    FlowPartition& partition() { return *m_partition; }
    /// The serial solver of a run on one rank; std::logic_error on several (partition()).
    const NavierStokes& flow() const;
    NavierStokes& flow();
    /// The mean velocity profile over the whole grid (NavierStokes::mean_profile), on every rank.
    std::vector<double> mean_profile() const { return m_partition->mean_profile(); }

    /// fibers placed (realised) and their volume fraction
    long fiber_count() const { return m_suspension ? m_suspension->count() : 0; }
    double fiber_volume_fraction() const {
        return m_suspension ? m_suspension->volume_fraction() : 0.0;
    }
    /// The fibers and their interactions; nullptr for a flow-only run.
    const Suspension* suspension() const { return m_suspension.get(); }
    Suspension* suspension() { return m_suspension.get(); }

    /// The time-series quantities computable in this build at the current state; the strain
    /// column is left to the caller (the clock owns it).
    Observables observe() const;
    /// The value shown as "eta_r" in the progress line: 1 + Sigma^f_xy with fibers, the wall
    /// shear stress without (on several ranks the one of the last observe(), as it is a
    /// reduction and the progress line a rank's own affair).
    double progress_viscosity() const;

    /// Throws InstabilityError when the state is not finite or the CFL number exceeds
    /// limits.cfl (naming the cell of the whole grid), or a fiber is stretched or overlaps
    /// beyond limits.* (naming the fiber); always with the step, the strain and the quantity.
    /// On several ranks every rank throws the same error.
    void check_stability(long step, double strain) const;

    /// Accumulated wall seconds per part of the step (name, seconds).
    std::vector<std::pair<std::string, double>> timings() const;

  private:
    Parameters m_params;
    StaggeredGrid m_grid;
    const RunRanks& m_ranks;
    std::unique_ptr<FlowPartition> m_partition;
    FractionalStep& m_flow; ///< m_partition's solver
    NavierStokes* m_serial; ///< m_partition's serial solver; nullptr on several ranks
    mutable double m_last_wall_stress = 0.0; ///< of the last observe() (progress line)
    std::unique_ptr<Suspension> m_suspension;
    /// The slabs the coupling shares its work over, on several ranks; nullptr on one.
    std::unique_ptr<FiberSlabs> m_fiber_slabs;
};

} // namespace fibershear
