#pragma once
/// \file FlowPartition.hpp
/// The flow of one run as the run sees it, whether one process steps it or several share it
/// (docs/scaling.md, "Running on several ranks"), without MPI in sight: the parallel module
/// implements these interfaces over MPI ranks (parallel/MpiRun.hpp), this file for one process.
///
/// RunRanks: the processes (ranks) that run one case together, the few collective operations
/// the run needs besides the flow's own (a maximum, a gather of a few values, a broadcast) and
/// the flow they share. FlowPartition: that flow on this rank (the serial NavierStokes on one
/// rank, a z-slab of it on each of several), its diagnostics as reductions over the ranks, and
/// its whole-grid state on rank 0 for checkpoints and snapshots.

#include "fluid/FractionalStep.hpp"
#include "fluid/NavierStokes.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <array>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fibershear {

/// The whole-grid state of a flow on rank 0, read-only (checkpoints, snapshots): fields of the
/// whole grid, ghosts included, as NavierStokes holds them, and the AB2 history in
/// FractionalStep::convection_history's layout. Every pointer is nullptr on the other ranks.
struct WholeFlowView {
    const VectorField* velocity = nullptr;
    const CenterField* pressure = nullptr;
    std::array<const std::vector<double>*, 3> convection{};
};

/// The same, writable: where rank 0 reads a checkpoint's state before FlowPartition::scatter.
struct WholeFlowTarget {
    VectorField* velocity = nullptr;
    CenterField* pressure = nullptr;
    std::array<std::vector<double>*, 3> convection{};
};

/// The flow of a run on this rank. Every function but the accessors is collective over the
/// ranks that share the flow (on one rank they communicate with no one).
class FlowPartition {
  public:
    FlowPartition() = default;
    virtual ~FlowPartition() = default;
    FlowPartition(const FlowPartition&) = delete;
    FlowPartition& operator=(const FlowPartition&) = delete;

    /// The solver of this rank's part: the whole grid's NavierStokes on one rank, this rank's
    /// z-slab (cells z_begin() .. z_begin() + field_grid().nz() - 1) on several.
    virtual FractionalStep& flow() = 0;
    virtual const FractionalStep& flow() const = 0;
    /// The serial solver when one rank holds the whole flow, nullptr otherwise (the fibers'
    /// coupling needs it).
    virtual NavierStokes* serial() { return nullptr; }
    virtual const NavierStokes* serial() const { return nullptr; }
    /// The global z index of this rank's first z cell (0 on one rank).
    virtual int z_begin() const = 0;

    /// NavierStokes::wall_shear_stress over the whole walls, on every rank.
    virtual double wall_shear_stress() const = 0;
    /// NavierStokes::mean_profile over the whole x-z planes, on every rank.
    virtual std::vector<double> mean_profile() const = 0;
    /// NavierStokes::reynolds_stress over the whole volume, on every rank.
    virtual double reynolds_stress() const = 0;

    /// The whole velocity and pressure (and, with `history`, the AB2 history) on rank 0: on one
    /// rank the solver's own fields (no copy), on several gathered into buffers this object
    /// keeps until the next gather or scatter. Empty views on the other ranks.
    virtual WholeFlowView gather(bool history) const = 0;
    /// Where rank 0 puts a whole state to load (the solver's own fields on one rank); empty on
    /// the other ranks. Then scatter().
    virtual WholeFlowTarget load_target() = 0;
    /// Hands every rank its part of what load_target() received on rank 0 (nothing to do on
    /// one rank). The caller then calls flow().restore_clock, which fills the ghosts.
    virtual void scatter() = 0;
    /// A velocity of this rank's slab (`slab`: a view of its faces, local z planes 0 ..
    /// field_grid().nz() - 1, e.g. flow().prediction()) with the planes around it that the
    /// kernels of the points in its z cells read, the neighbours' planes exchanged
    /// (docs/scaling.md, "Fibers across ranks"; parallel/SlabFields.hpp). Collective on
    /// several ranks; std::logic_error on one (the serial coupling reads the whole field).
    virtual void fill_window(const PredictionView& slab, VelocityWindow& window) const;
};

/// The processes that run one case together: one (SingleRank) or MPI's ranks
/// (parallel/MpiRun.hpp). Every function but rank() and size() is collective: every rank
/// calls it, in the same order.
class RunRanks {
  public:
    RunRanks() = default;
    virtual ~RunRanks() = default;
    RunRanks(const RunRanks&) = delete;
    RunRanks& operator=(const RunRanks&) = delete;

    /// This process's rank, 0 .. size() - 1; rank 0 writes the run's files.
    virtual int rank() const = 0;
    /// The number of ranks.
    virtual int size() const = 0;
    /// The largest of every rank's `value`, on every rank.
    virtual double max(double value) const = 0;
    /// Every rank's `values` (the same count on every rank), one after the other in rank
    /// order, on every rank.
    virtual std::vector<double> all_gather(std::span<const double> values) const = 0;
    /// Every rank's `values` (a count of its own, which may differ between ranks), one after
    /// the other in rank order, on every rank.
    virtual std::vector<double> all_gather_varying(std::span<const double> values) const = 0;
    /// The same when every rank knows every rank's count beforehand (counts[r], the same on
    /// every rank; values.size() == counts[rank()]): into `all`, resized to their sum, with no
    /// exchange of counts and no allocation once `all` has grown. For the time loop.
    virtual void all_gather_counted(std::span<const double> values, std::span<const int> counts,
                                    std::vector<double>& all) const = 0;
    /// Rank 0's `values` on every rank (the same count on every rank).
    virtual void broadcast(std::span<double> values) const = 0;
    /// Rank 0's `text` on every rank.
    virtual void broadcast(std::string& text) const = 0;
    /// The flow of `grid` (NavierStokes' reynolds and dt) shared by these ranks, starting from
    /// Couette flow: NavierStokes on one rank, a z-slab each on several. InputError when the
    /// grid cannot be split over size() ranks.
    virtual std::unique_ptr<FlowPartition> make_flow(const StaggeredGrid& grid, double reynolds,
                                                     double dt) const = 0;
};

/// One process running the case alone: the collectives are identities, the flow is
/// NavierStokes.
class SingleRank final : public RunRanks {
  public:
    int rank() const override { return 0; }
    int size() const override { return 1; }
    double max(double value) const override { return value; }
    std::vector<double> all_gather(std::span<const double> values) const override {
        return {values.begin(), values.end()};
    }
    std::vector<double> all_gather_varying(std::span<const double> values) const override {
        return {values.begin(), values.end()};
    }
    void all_gather_counted(std::span<const double> values, std::span<const int> /*counts*/,
                            std::vector<double>& all) const override {
        all.assign(values.begin(), values.end());
    }
    void broadcast(std::span<double> /*values*/) const override {}
    void broadcast(std::string& /*text*/) const override {}
    std::unique_ptr<FlowPartition> make_flow(const StaggeredGrid& grid, double reynolds,
                                             double dt) const override;
};

/// A SingleRank shared by every serial run (it holds no state).
const RunRanks& single_rank();

/// Runs `work` on rank 0 only, and makes its outcome every rank's: an InputError, IoError or
/// InstabilityError it throws there is thrown on every rank with the same message, any other
/// std::exception as a std::runtime_error. On one rank `work` runs as a plain call (its
/// exceptions pass unchanged). Collective. For the run's writes and reads of files, which rank 0
/// does alone, so that every rank stops together when one of them fails.
void run_on_root(const RunRanks& ranks, const std::function<void()>& work);

} // namespace fibershear
