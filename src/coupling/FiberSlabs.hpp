#pragma once
/// \file FiberSlabs.hpp
/// How the coupling shares its work when the flow is split in z-slabs over several ranks
/// (docs/scaling.md, "Fibers across ranks"): every rank holds every fiber; each interpolates
/// the points in its slab's z cells, solves the fibers whose centre is in its slab and spreads
/// onto its slab's faces. The coupling sees the ranks and the flow's slabs only through this
/// interface (no MPI, no flow solver), which the simulation implements over its RunRanks and
/// FlowPartition.

#include "coupling/ImmersedBoundary.hpp"
#include "grid/FieldView.hpp"
#include "interactions/Interactions.hpp"

#include <span>
#include <vector>

namespace fibershear {

/// The ranks of a run whose flow is split in z-slabs, as the coupling needs them: the ranks
/// that every hold every fiber (PairRanks: rank, size, all_gather), and their slabs. Every
/// function but rank, size and slab is collective: every rank calls it, in the same order.
class FiberSlabs : public PairRanks {
  public:
    /// The whole grid's z cells of rank r's slab (contiguous, in rank order, covering 0 .. nz).
    virtual ZCells slab(int r) const = 0;
    /// The largest of every rank's `value`, on every rank.
    virtual double max(double value) const = 0;
    /// A velocity on this rank's slab (`slab`: its faces, local z planes 0 .. count - 1) with
    /// the planes the kernels of the points in its z cells read: `window` gets the whole
    /// grid's planes slab.begin - 1 .. slab.end + 1 (periodic), the neighbours' planes
    /// exchanged.
    virtual void fill_window(const PredictionView& slab, VelocityWindow& window) const = 0;
};

} // namespace fibershear
