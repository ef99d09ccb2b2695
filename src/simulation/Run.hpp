#pragma once
/// \file Run.hpp
/// One complete run of a validated case into a run directory (DESIGN.md section 6): checks the
/// directory and builds the model before writing anything, then writes config.toml, log.txt,
/// timeseries.csv (a row every output.every strain and at the final strain), profile.csv and
/// summary.json. The `fibershear run` command is a thin layer over run_case; resume and sweep
/// (issues 5 and 6) reuse it.

#include "core/Parameters.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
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
};

/// What a finished run reports; `summary` is what summary.json holds.
struct RunResult {
    long steps = 0;
    double strain = 0.0;
    double wall_seconds = 0.0;
    nlohmann::json summary;
};

/// Runs `params` (validated) into options.directory. Throws InputError (a refused directory,
/// a case this build cannot run) before writing anything; InstabilityError after logging the
/// diagnosis in log.txt and writing summary.json with "status": "instability"; IoError.
RunResult run_case(const Parameters& params, const RunOptions& options);

/// The summary printed on stdout: steps, wall time, and every averaged quantity with its
/// standard error.
std::string summary_text(const nlohmann::json& summary);

} // namespace fibershear
