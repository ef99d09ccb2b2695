#pragma once
/// \file Error.hpp
/// The error types of fibershear and the exit status each maps to (DESIGN.md section 6):
/// 2 bad input or a refused run directory, 3 an instability, 4 an I/O failure.

#include <stdexcept>
#include <string>

namespace fibershear {

/// Exit statuses of the `fibershear` command (DESIGN.md section 6).
enum class ExitStatus : int {
    ok = 0,
    bad_input = 2,
    instability = 3,
    io_failure = 4,
};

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
