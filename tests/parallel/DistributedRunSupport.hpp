#pragma once
// What the MPI tests that run whole cases share (tests/parallel/unit_distributed_run.cpp and
// unit_distributed_fibers.cpp): the ranks of MPI_COMM_WORLD, a scratch directory the same on
// every rank, a run on every rank or on rank 0 alone, and the files it writes read back.

#include "core/Error.hpp"
#include "parallel/MpiRun.hpp"
#include "parallel/MpiTestMain.hpp"
#include "simulation/Run.hpp"

#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear::testing {

namespace fs = std::filesystem;

/// The ranks of MPI_COMM_WORLD (MPI is already initialised by the test's main). The runs take
/// one OpenMP thread per rank: 3 ranks of 2 threads, each spinning in its waits, on a 2-core
/// machine take minutes for what takes a second (the thread count's results are
/// unit_distributed_flow's).
inline const MpiRanks& world() {
    static int argc = 0;
    static char** argv = nullptr;
    static const MpiRanks ranks(argc, argv);
    omp_set_num_threads(1);
    return ranks;
}

/// A fresh directory for a test, the same on every rank (rank 0's pid and the rank count in
/// its name, after `prefix`).
inline fs::path scratch(const std::string& prefix, const std::string& name) {
    double pid = on_rank_zero() ? static_cast<double>(getpid()) : 0.0;
    MPI_Bcast(&pid, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    const fs::path dir =
        fs::temp_directory_path() / (prefix + "_" + std::to_string(static_cast<long>(pid)) + "_" +
                                     std::to_string(comm_size(MPI_COMM_WORLD)) + "_" + name);
    if (on_rank_zero()) {
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    return dir;
}

inline void remove_scratch(const fs::path& dir) {
    MPI_Barrier(MPI_COMM_WORLD);
    if (on_rank_zero()) {
        fs::remove_all(dir);
    }
}

/// Runs `params` into `dir` on every rank (ranks = world()) or, with `serial`, on rank 0 alone
/// while the others wait.
inline RunResult run(const Parameters& params, const fs::path& dir, bool serial,
                     bool resume = false) {
    RunOptions options;
    options.directory = dir;
    options.resume = resume;
    RunResult result;
    if (!serial) {
        options.ranks = &world();
        result = run_case(params, options);
    } else if (on_rank_zero()) {
        result = run_case(params, options);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    return result;
}

inline std::string text_of(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

/// The rows of a CSV file, each split into its cells.
inline std::vector<std::vector<std::string>> csv_rows(const fs::path& file) {
    std::ifstream in(file);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) {
            cells.push_back(cell);
        }
        if (!line.empty() && line.back() == ',') {
            cells.emplace_back();
        }
        rows.push_back(cells);
    }
    return rows;
}

/// run_case of `params` on every rank into `dir`/run is refused with an InputError naming
/// `expected` and "run it on one rank", before anything is written; `dir` is removed after.
inline void expect_run_refused(const Parameters& params, const fs::path& dir,
                               const std::string& expected) {
    RunOptions options;
    options.directory = dir / "run";
    options.ranks = &world();
    try {
        run_case(params, options);
        ADD_FAILURE() << "ran on " << world().size() << " ranks: " << expected;
    } catch (const InputError& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find(expected), std::string::npos) << message;
        EXPECT_NE(message.find("run it on one rank"), std::string::npos) << message;
    }
    MPI_Barrier(MPI_COMM_WORLD);
    EXPECT_FALSE(fs::exists(dir / "run"));
    remove_scratch(dir);
}

} // namespace fibershear::testing
