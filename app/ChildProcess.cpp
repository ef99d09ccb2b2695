#include "ChildProcess.hpp"

#include "core/Error.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace fibershear {

namespace {

namespace fs = std::filesystem;

volatile std::sig_atomic_t g_stop_signal = 0;
/// Running children: 0 free, -1 reserved, > 0 a pid. The handler forwards the signal to
/// each, since the children run in their own process groups (so that a terminal's Ctrl-C
/// reaches each of them once, through us, and we know to stop).
std::array<std::atomic<pid_t>, k_max_jobs> g_children{};

extern "C" void forward_signal(int signal_number) {
    g_stop_signal = signal_number;
    for (auto& child : g_children) {
        const pid_t pid = child.load();
        if (pid > 0) {
            ::kill(pid, signal_number);
        }
    }
}

} // namespace

SignalForwarding::SignalForwarding() {
    g_stop_signal = 0;
    struct sigaction action {};
    action.sa_handler = forward_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGINT, &action, &m_old_int);
    sigaction(SIGTERM, &action, &m_old_term);
}
SignalForwarding::~SignalForwarding() {
    sigaction(SIGINT, &m_old_int, nullptr);
    sigaction(SIGTERM, &m_old_term, nullptr);
}

int forwarded_signal() {
    return static_cast<int>(g_stop_signal);
}

int spawn_and_wait(const std::vector<std::string>& args, const fs::path& out_file,
                   const fs::path& err_file) {
    std::size_t slot = k_max_jobs;
    for (std::size_t s = 0; s < k_max_jobs; ++s) {
        pid_t expected = 0;
        if (g_children[s].compare_exchange_strong(expected, -1)) {
            slot = s;
            break;
        }
    }
    if (slot == k_max_jobs) {
        throw std::runtime_error("more than " + std::to_string(k_max_jobs) + " running points");
    }
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (const std::string& a : args) {
        argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_file.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_file.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setpgroup(&attributes, 0);
    posix_spawnattr_setflags(&attributes,
                             static_cast<short>(POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF));
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &actions, &attributes, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (rc != 0) {
        g_children[slot].store(0);
        throw IoError("cannot start " + args[0] + ": " + std::strerror(rc));
    }
    g_children[slot].store(pid);
    if (g_stop_signal != 0) {
        ::kill(pid, g_stop_signal); // the signal came between the spawn and the store
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    g_children[slot].store(0);
    if (WIFSIGNALED(status)) {
        return interrupted_status(WTERMSIG(status));
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : static_cast<int>(ExitStatus::internal_error);
}

} // namespace fibershear
