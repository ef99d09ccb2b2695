#include "StopSignals.hpp"

#include "core/Error.hpp"

#include <signal.h>
#include <unistd.h>

#include <csignal>

namespace fibershear {

namespace {

/// The signal that asked the run to stop (0: none); set only by on_stop_signal.
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int sig) {
    if (g_stop_signal != 0) {
        _exit(interrupted_status(sig)); // a second signal: the user insists, stop at once
    }
    g_stop_signal = sig;
}

} // namespace

void install_stop_signals() {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

int stop_signal() {
    return static_cast<int>(g_stop_signal);
}

} // namespace fibershear
