#pragma once
/// \file Error.hpp
/// The error types of fibershear and the exit status each maps to (docs/design.md section 6):
/// 2 bad input or a refused run directory, 3 an instability, 4 an I/O failure, 1 anything
/// else (an internal error), 128 + N when signal N stopped the command.

#include <stdexcept>
#include <string>

namespace fibershear {

/// Exit statuses of the `fibershear` command (docs/design.md section 6).
enum class ExitStatus : int {
    ok = 0,
    internal_error = 1,
    bad_input = 2,
    instability = 3,
    io_failure = 4,
};

/// The exit status of a command stopped by signal `signal_number`: 128 + N (SIGINT 130,
/// SIGTERM 143), as a shell reports it.
constexpr int interrupted_status(int signal_number) {
    return 128 + signal_number;
}

/// Bad input: an unknown key, a wrong type, an out-of-range value, a refused run directory.
/// The message names the key and the allowed range. Exit status 2.
class InputError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// The run became unstable (NaN, CFL, stretching, overlap). The message names the step, the
/// strain, the quantity and the fiber or cell concerned. Exit status 3.
class InstabilityError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// A file could not be read or written (missing file, full disk). Exit status 4.
class IoError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

} // namespace fibershear
