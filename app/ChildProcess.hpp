#pragma once
/// \file ChildProcess.hpp
/// The child processes of `fibershear sweep`: each point runs as `fibershear run` in its own
/// process group, and SIGINT or SIGTERM sent to the sweep is forwarded to every running point
/// (so that a terminal's Ctrl-C reaches each of them once, through the sweep, which then knows
/// to stop).

#include <signal.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace fibershear {

/// The most points a sweep runs at once (--jobs), the size of the forwarding table.
constexpr std::size_t k_max_jobs = 256;

/// Forwards SIGINT and SIGTERM to the running children while alive; restores the old handlers.
class SignalForwarding {
  public:
    SignalForwarding();
    ~SignalForwarding();
    SignalForwarding(const SignalForwarding&) = delete;
    SignalForwarding& operator=(const SignalForwarding&) = delete;

  private:
    struct sigaction m_old_int {};
    struct sigaction m_old_term {};
};

/// The signal forwarded since the last SignalForwarding was created, 0 for none.
int forwarded_signal();

/// Runs `args` (args[0] the executable) with stdout and stderr redirected to files, in its
/// own process group, registered for signal forwarding; returns its exit status (128 + N when
/// signal N ended it). IoError when it cannot be started.
int spawn_and_wait(const std::vector<std::string>& args, const std::filesystem::path& out_file,
                   const std::filesystem::path& err_file);

} // namespace fibershear
