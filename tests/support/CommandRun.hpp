#pragma once
/// \file CommandRun.hpp
/// Runs the real `fibershear` executable (FIBERSHEAR_EXE, defined for tests/app) from a
/// per-test scratch directory, capturing its exit status, stdout and stderr.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear::testing {

/// The outcome of one command.
struct CommandResult {
    int status = -1; ///< exit status; 128 + N when killed by signal N
    std::string out;
    std::string err;
};

inline std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// The lines of `text`, without their line ends.
inline std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        lines.push_back(line);
    }
    return lines;
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

/// A fixture with its own scratch directory (removed afterwards) that runs fibershear there.
class CommandTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = std::filesystem::temp_directory_path() /
                ("fibershear_cmd_" + std::to_string(::getpid()) + "_" + info->name());
        std::filesystem::remove_all(m_dir);
        std::filesystem::create_directories(m_dir);
    }
    void TearDown() override { std::filesystem::remove_all(m_dir); }

    /// `fibershear ARGS` in the scratch directory (ARGS as shell words).
    CommandResult run(const std::string& args) const {
        const std::filesystem::path out = m_dir / ".stdout";
        const std::filesystem::path err = m_dir / ".stderr";
        const std::string command = "cd '" + m_dir.string() + "' && OMP_NUM_THREADS=1 '" +
                                    FIBERSHEAR_EXE "' " + args + " > '" + out.string() + "' 2> '" +
                                    err.string() + "'";
        const int raw = std::system(command.c_str());
        CommandResult r;
        r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        r.out = read_text(out);
        r.err = read_text(err);
        return r;
    }

    const std::filesystem::path& dir() const { return m_dir; }

  private:
    std::filesystem::path m_dir;
};

} // namespace fibershear::testing
