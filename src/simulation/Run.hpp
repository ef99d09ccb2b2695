#pragma once
/// \file Run.hpp
/// One complete run of a validated case into a run directory (docs/design.md section 6): checks the
/// directory and builds the model before writing anything, then writes config.toml, log.txt,
/// timeseries.csv (a row every output.every strain and at the final strain), profile.csv and
/// summary.json. The `fibershear run` and `resume` commands are thin layers over run_case.

#include "core/Parameters.hpp"
#include "fluid/FlowPartition.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

namespace fibershear {

/// Where and how to run.
struct RunOptions {
    std::filesystem::path directory;  ///< the run directory
    bool force = false;               ///< write into an existing non-empty directory
    std::string command_line;         ///< recorded in log.txt
    std::ostream* progress = nullptr; ///< progress lines (stderr), nullptr for none
    double progress_interval = 2.0;   ///< wall seconds between progress lines
    /// Continue the run in `directory` from its newest checkpoint (`fibershear resume`):
    /// timeseries.csv and trajectories.csv keep their rows up to the checkpoint's strain and
    /// are appended to, log.txt is appended to, config.toml rewritten (a longer time.strain).
    bool resume = false;
    /// Asked after each step: the number of the signal that asks the run to stop (it finishes
    /// the step, writes a checkpoint and summary.json with "status": "interrupted" and returns
    /// with RunResult::signal set), 0 to go on. Empty: never stop. On several ranks each asks
    /// its own, and the largest answer is every rank's (a signal to one rank stops them all).
    std::function<int()> stop_signal;
    /// The processes that run the case together (docs/scaling.md, "Running on several
    /// ranks"); nullptr: this process alone (single_rank()). On several ranks every rank calls
    /// run_case with the same parameters and options; rank 0 writes every file (the same files
    /// as a serial run) and alone gets the summary and the progress lines; fibers are refused.
    const RunRanks* ranks = nullptr;
};

/// What a finished run reports; `summary` is what summary.json holds.
// The implicit moves are noexcept; clang-tidy flags nlohmann::json's assert_invariant in them.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct RunResult {
    long steps = 0;
    double strain = 0.0;
    double wall_seconds = 0.0;
    nlohmann::json summary;
    /// The signal (SIGINT, SIGTERM) that stopped the run after a checkpoint; 0: it finished.
    int signal = 0;
};

/// Runs `params` (validated) into options.directory. Throws InputError (a refused directory,
/// a case this build cannot run) before writing anything; InstabilityError after logging the
/// diagnosis in log.txt, writing a last fiber and flow snapshot and summary.json with
/// "status": "instability"; IoError. summary.json "averages" are block averages
/// (rheology/Averaging) from time.average_from, with their warnings (also in log.txt and on
/// `progress`), "wall_stress_check" compares eta_r with wall_shear_stress - reynolds_stress
/// (docs/design.md section 4 point 3), and "flow_check" says whether the middle half of the
/// gap shears (core_shear_rate; a plug is a warning in log.txt and on `progress`). A checkpoint
/// goes to RUN/checkpoint every output.checkpoint_every strain, every output.checkpoint_wall
/// minutes and at the end. On several ranks (options.ranks) every error is thrown on every rank,
/// and RunResult::summary is empty on the ranks other than 0.
RunResult run_case(const Parameters& params, const RunOptions& options);

/// The summary printed on stdout: steps, wall time, and every averaged quantity with its
/// standard error and its state (steady, drifting, or short: too short a window for its error
/// bar), then one line of advice (averaging_advice).
std::string summary_text(const nlohmann::json& summary);

/// The line after the summary table: "all M quantities steady", or how many of the
/// `quantities` drift or have too short a window at `strain` (and whether the window holds
/// fewer than 10 rows), with what to do about it.
std::string averaging_advice(int quantities, int drifting, int short_window, double strain,
                             long samples);

} // namespace fibershear
