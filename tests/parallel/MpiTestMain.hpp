#pragma once
// The main() of every MPI test (tests/parallel/unit_*.cpp, each includes this header once):
// MPI_Init through MpiEnvironment, gtest's printer on rank 0 only, each failed assertion of
// another rank printed with its rank, and a failure on any rank failing every rank (so mpiexec
// and CTest see it); and the helpers the tests share.

#include "parallel/MpiEnvironment.hpp"

#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace fibershear::testing {

/// The maximum of `local` over the ranks of MPI_COMM_WORLD (collective).
inline double max_over_ranks(double local) {
    double global = 0.0;
    MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return global;
}

inline bool on_rank_zero() {
    return comm_rank(MPI_COMM_WORLD) == 0;
}

/// Calls make() and expects it to throw std::invalid_argument with every string of `expected`
/// in its message; `what` names what make() builds (for the failure message). Returns the
/// message ("" when nothing was thrown).
template <class Make>
std::string expect_refused(const Make& make, std::initializer_list<std::string> expected,
                           const std::string& what) {
    try {
        make();
    } catch (const std::invalid_argument& e) {
        const std::string message = e.what();
        for (const std::string& part : expected) {
            EXPECT_NE(message.find(part), std::string::npos) << message;
        }
        return message;
    }
    ADD_FAILURE() << what << " was accepted";
    return "";
}

/// On ranks other than 0 (whose output gtest's own printer gives): prints each failed
/// assertion with its rank, nothing else.
class RankFailurePrinter : public ::testing::EmptyTestEventListener {
  public:
    explicit RankFailurePrinter(int rank) : m_rank(rank) {}
    void OnTestPartResult(const ::testing::TestPartResult& result) override {
        if (result.failed()) {
            std::fprintf(stderr, "[rank %d] %s:%d: failure\n%s\n", m_rank,
                         result.file_name() != nullptr ? result.file_name() : "?",
                         result.line_number(), result.summary());
        }
    }

  private:
    int m_rank;
};

/// Runs every test on every rank; returns 0 if no rank failed, 1 otherwise.
inline int run_mpi_tests(int argc, char** argv) {
    MpiEnvironment mpi(argc, argv);
    ::testing::InitGoogleTest(&argc, argv);
    if (mpi.rank() != 0) {
        ::testing::TestEventListeners& listeners = ::testing::UnitTest::GetInstance()->listeners();
        delete listeners.Release(listeners.default_result_printer());
        listeners.Append(new RankFailurePrinter(mpi.rank()));
    }
    if (mpi.rank() == 0) {
        std::printf("%d MPI ranks, %d OpenMP threads each\n", mpi.size(), omp_get_max_threads());
    }
    int failed = RUN_ALL_TESTS() != 0 ? 1 : 0;
    int any_failed = 0;
    MPI_Allreduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (mpi.rank() == 0 && any_failed != 0 && failed == 0) {
        std::printf("FAILED on another rank (see its [rank N] lines)\n");
    }
    return any_failed;
}

} // namespace fibershear::testing

int main(int argc, char** argv) {
    return fibershear::testing::run_mpi_tests(argc, argv);
}
