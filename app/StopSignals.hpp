#pragma once
/// \file StopSignals.hpp
/// SIGINT and SIGTERM during `fibershear run` and `resume`: the first one asks the run to stop
/// (run_case finishes the step, writes a checkpoint and summary.json with "status":
/// "interrupted", and the command exits with 128 + the signal's number); a second one ends the
/// process at once with _exit(128 + signal).

namespace fibershear {

/// Installs the handler (sigaction) for SIGINT and SIGTERM.
void install_stop_signals();

/// The signal received since install_stop_signals, 0 for none (RunOptions::stop_signal).
int stop_signal();

} // namespace fibershear
