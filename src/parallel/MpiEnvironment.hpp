#pragma once
/// \file MpiEnvironment.hpp
/// The MPI run time of one process, initialised and finalised by RAII (docs/scaling.md). Only
/// the parallel module includes mpi.h (docs/design.md section 5); the serial build needs no MPI.

#include <mpi.h>

namespace fibershear {

/// Calls MPI_Init_thread (MPI_THREAD_FUNNELED: OpenMP threads inside a rank, MPI calls only
/// from the thread that made the environment, outside parallel regions) unless MPI is already
/// initialised, and MPI_Finalize at destruction if it did the initialisation. One per process,
/// made before and destroyed after every object that communicates.
class MpiEnvironment {
  public:
    /// argc, argv: main's, passed on to MPI_Init_thread. Throws std::runtime_error if MPI
    /// cannot give MPI_THREAD_FUNNELED.
    MpiEnvironment(int& argc, char**& argv);
    ~MpiEnvironment();
    MpiEnvironment(const MpiEnvironment&) = delete;
    MpiEnvironment& operator=(const MpiEnvironment&) = delete;

    /// This process's rank in MPI_COMM_WORLD, 0..size()-1.
    int rank() const { return m_rank; }
    /// Number of processes in MPI_COMM_WORLD.
    int size() const { return m_size; }

  private:
    bool m_owns = false; ///< this object called MPI_Init_thread, so it finalises
    int m_rank = 0;
    int m_size = 1;
};

/// Rank of this process in `comm`.
int comm_rank(MPI_Comm comm);
/// Number of processes in `comm`.
int comm_size(MPI_Comm comm);

} // namespace fibershear
