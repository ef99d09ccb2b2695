#include "parallel/MpiEnvironment.hpp"

#include <stdexcept>

namespace fibershear {

MpiEnvironment::MpiEnvironment(int& argc, char**& argv) {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (initialised == 0) {
        int provided = MPI_THREAD_SINGLE;
        if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
            throw std::runtime_error("MpiEnvironment: MPI_Init_thread failed");
        }
        m_owns = true;
        if (provided < MPI_THREAD_FUNNELED) {
            MPI_Finalize();
            throw std::runtime_error("MpiEnvironment: MPI does not provide MPI_THREAD_FUNNELED");
        }
    }
    m_rank = comm_rank(MPI_COMM_WORLD);
    m_size = comm_size(MPI_COMM_WORLD);
}

MpiEnvironment::~MpiEnvironment() {
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (m_owns && finalised == 0) {
        MPI_Finalize();
    }
}

int comm_rank(MPI_Comm comm) {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    return rank;
}

int comm_size(MPI_Comm comm) {
    int size = 1;
    MPI_Comm_size(comm, &size);
    return size;
}

} // namespace fibershear
