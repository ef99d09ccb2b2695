#pragma once
/// \file CostModel.hpp
/// The estimated compute cost of a case, for planning runs and sweeps (`fibershear check`,
/// log.txt, docs/performance.md "Cost model"): per step, a cost per grid cell (the flow
/// solver, growing with the grid), a cost per fiber point (fiber solve, interpolation, spreading
/// twice), a cost per point for each fiber sub-step beyond the first, and a cost per segment that
/// grows with the volume fraction, once per sub-step (the pair interactions: the neighbours and
/// contacts per segment grow with the number density). The constants are the part timings
/// (summary.json "timings") of whole study runs of 30 strain units on the development machine (a
/// 2-core VM, the release build, one thread per run and two runs at a time, as a sweep with --jobs
/// 2 or two lanes run), which they matched within 5 %, less the 56 ns per point and sub-step that
/// the batched fiber solve took off since; on a machine shared with builds and tests a run takes up
/// to 1.5 times as long. Threads: the measured speed-up of the whole step at the paper's size, 1.50
/// on 2 threads, extrapolated as T^0.58.

#include "core/Parameters.hpp"

namespace fibershear {

/// The model's constants, seconds per step and per item on one thread.
struct CostConstants {
    /// The flow step per cell: per_cell on grids up to small_grid cells (the reduced box,
    /// whose fields stay in cache), per_cell_large from large_grid cells on (the paper's
    /// grid: longer transforms, the fields from memory), log-linear in the cell count between
    /// (bench_fluid BM_FluidStep: 21.3 and 36.7 ns per cell, docs/performance.md "The flow
    /// step against its FFT floor").
    double per_cell = 22e-9;
    double per_cell_large = 37e-9;
    double small_grid = 40960.0;
    double large_grid = 819200.0;
    double per_point_implicit = 250e-9; ///< fiber solve, interpolation, spreading twice
    double per_point_explicit = 295e-9; ///< interpolation with rotation, one spread with rotlets
    /// Each fiber sub-step beyond the first (coupling.substeps): a fiber solve and the
    /// sub-step's bookkeeping (its interactions are counted per segment as well).
    double per_point_substep = 30e-9;
    double per_segment_per_phi = 0.55e-6; ///< interactions: 55 ns per segment at phi = 0.10
    double thread_exponent = 0.58;        ///< wall time / T^exponent on T threads
};

/// A case's estimated cost.
struct CostEstimate {
    double seconds_per_step = 0.0;   ///< one thread
    double seconds_per_strain = 0.0; ///< one thread
    double core_seconds = 0.0;       ///< the whole case (time.strain) on one thread
    /// Wall seconds of the whole case on `threads` threads.
    double wall_seconds(int threads, const CostConstants& k = {}) const;
};

/// The flow step's cost per cell on a grid of `cells` cells (CostConstants::per_cell).
double cost_per_cell(double cells, const CostConstants& k = {});

/// The estimate for a validated case: cells, fiber points and segments from the parameters
/// (the fiber count that placement aims at), the coupling scheme and its sub-steps (each a
/// fiber solve and the interactions again), and time.strain / time.dt steps.
CostEstimate estimate_cost(const Parameters& params, const CostConstants& k = {});

} // namespace fibershear
