#include "parallel/DistributedSpectralSolver.hpp"

#include "parallel/MpiEnvironment.hpp"

#include <omp.h>

#include <algorithm>
#include <climits>
#include <cstddef>
#include <stdexcept>

namespace fibershear {

namespace {

fftw_complex* as_complex(double* p) {
    return reinterpret_cast<fftw_complex*>(p);
}

SlabDecomposition decompose(const StaggeredGrid& grid, MPI_Comm comm) {
    return {grid.nx(), grid.nz(), comm_size(comm), comm_rank(comm)};
}

} // namespace

DistributedSpectralSolver::DistributedSpectralSolver(const StaggeredGrid& grid, MPI_Comm comm,
                                                     unsigned fftw_flags)
    : SpectralGrid(grid, "DistributedSpectralSolver"), m_decomposition(decompose(grid, comm)) {
    const int nzl = local_nz();
    const int nkxl = m_decomposition.kx_slab().count;
    // Both halves of a transpose hold every y plane of a slab: ny x local z x all kx before,
    // ny x all z x local kx after, as 2 doubles per complex value. MPI counts and
    // displacements are ints.
    const std::size_t slab = static_cast<std::size_t>(m_ny) * nzl * m_row;
    const std::size_t gathered = 2 * static_cast<std::size_t>(m_ny) * m_nz * nkxl;
    if (slab > static_cast<std::size_t>(INT_MAX) || gathered > static_cast<std::size_t>(INT_MAX)) {
        throw std::invalid_argument("DistributedSpectralSolver: a slab of more than INT_MAX "
                                    "doubles does not fit MPI's int counts: use more ranks");
    }
    init_fftw_threads();
    m_threads = omp_get_max_threads();
    m_slab = make_fftw_buffer(slab);
    m_gathered = make_fftw_buffer(gathered);
    m_modes = make_fftw_buffer(gathered);
    m_pivots = make_fftw_buffer(static_cast<std::size_t>(m_threads) * m_ny * 2 * m_nz);
    m_diagonal_z = make_fftw_buffer(2 * static_cast<std::size_t>(m_nz));
    const auto ranks = static_cast<std::size_t>(m_decomposition.ranks());
    m_slab_counts.assign(ranks, 0);
    m_slab_displs.assign(ranks, 0);
    m_gathered_counts.assign(ranks, 0);
    m_gathered_displs.assign(ranks, 0);

    // Planned on the solver's own buffers (same alignment as any plane of a buffer from
    // fftw_malloc: every x row and every z line starts an even number of doubles in) and
    // executed on each plane or line by the solver's OpenMP loops, so the arithmetic does not
    // depend on the thread count. No buffering: see SpectralSolver.
    const unsigned flags = fftw_flags | FFTW_NO_BUFFERING;
    const int n_x[1] = {m_nx};
    fftw_plan_with_nthreads(1);
    m_forward_x = fftw_plan_many_dft_r2c(1, n_x, nzl, m_slab.get(), nullptr, 1, m_row,
                                         as_complex(m_slab.get()), nullptr, 1, m_row / 2, flags);
    m_backward_x = fftw_plan_many_dft_c2r(1, n_x, nzl, as_complex(m_slab.get()), nullptr, 1,
                                          m_row / 2, m_slab.get(), nullptr, 1, m_row, flags);
    m_forward_z = fftw_plan_dft_1d(m_nz, as_complex(m_modes.get()), as_complex(m_modes.get()),
                                   FFTW_FORWARD, flags);
    m_backward_z = fftw_plan_dft_1d(m_nz, as_complex(m_modes.get()), as_complex(m_modes.get()),
                                    FFTW_BACKWARD, flags);
    if (m_forward_x == nullptr || m_backward_x == nullptr || m_forward_z == nullptr ||
        m_backward_z == nullptr) {
        throw std::runtime_error("DistributedSpectralSolver: FFTW could not make a plan");
    }
    // Planning may have written into the buffers; they are scratch, but start them clean.
    std::fill(m_slab.get(), m_slab.get() + slab, 0.0);
    std::fill(m_modes.get(), m_modes.get() + gathered, 0.0);
    MPI_Comm_dup(comm, &m_comm);
}

DistributedSpectralSolver::~DistributedSpectralSolver() {
    for (fftw_plan plan : {m_forward_x, m_backward_x, m_forward_z, m_backward_z}) {
        if (plan != nullptr) {
            fftw_destroy_plan(plan);
        }
    }
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (m_comm != MPI_COMM_NULL && finalised == 0) {
        MPI_Comm_free(&m_comm);
    }
}

std::size_t DistributedSpectralSolver::buffer_size(BoundaryKind kind) const {
    return static_cast<std::size_t>(planes(kind)) * local_nz() * m_row;
}

FftwBuffer DistributedSpectralSolver::make_buffer(BoundaryKind kind) const {
    return make_fftw_buffer(buffer_size(kind));
}

void DistributedSpectralSolver::set_counts(int np) {
    const int nzl = local_nz();
    const int nkxl = m_decomposition.kx_slab().count;
    for (int r = 0; r < m_decomposition.ranks(); ++r) {
        const auto s = static_cast<std::size_t>(r);
        const IndexRange kx = m_decomposition.kx_slab(r);
        const IndexRange z = m_decomposition.z_slab(r);
        m_slab_counts[s] = 2 * np * nzl * kx.count;
        m_slab_displs[s] = 2 * np * nzl * kx.begin;
        m_gathered_counts[s] = 2 * np * nkxl * z.count;
        m_gathered_displs[s] = 2 * np * nkxl * z.begin;
    }
}

// m_slab holds, for each destination rank d in turn, its kx range of every local row:
// [d][p][k_local][kx - kx_begin(d)]. m_gathered holds, for each source rank r in turn, the
// local kx range of r's rows: [r][p][k - z_begin(r)][kx_local]. Both as pairs of doubles.
void DistributedSpectralSolver::transpose_to_modes(int np, const double* buffer) {
    const int nzl = local_nz();
    const int nkxl = m_decomposition.kx_slab().count;
    const int ranks = m_decomposition.ranks();
    const std::size_t stride = 2 * static_cast<std::size_t>(nkxl); // between z cells of m_gathered
    double* slab = m_slab.get();
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        for (int d = 0; d < ranks; ++d) {
            const IndexRange kx = m_decomposition.kx_slab(d);
            for (int k = 0; k < nzl; ++k) {
                const double* row = buffer + plane_index(2 * kx.begin, p, k);
                double* out = slab + 2 * (static_cast<std::size_t>(np) * nzl * kx.begin +
                                          (static_cast<std::size_t>(p) * nzl + k) * kx.count);
                std::copy_n(row, 2 * kx.count, out);
            }
        }
    }
    MPI_Alltoallv(slab, m_slab_counts.data(), m_slab_displs.data(), MPI_DOUBLE, m_gathered.get(),
                  m_gathered_counts.data(), m_gathered_displs.data(), MPI_DOUBLE, m_comm);
    const double* gathered = m_gathered.get();
    double* modes = m_modes.get();
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int q = 0; q < nkxl; ++q) {
        for (int p = 0; p < np; ++p) {
            double* line = modes + 2 * (static_cast<std::size_t>(q) * np + p) * m_nz;
            for (int r = 0; r < ranks; ++r) {
                const IndexRange z = m_decomposition.z_slab(r);
                const double* in =
                    gathered + 2 * (static_cast<std::size_t>(np) * nkxl * z.begin +
                                    static_cast<std::size_t>(p) * z.count * nkxl + q);
                double* to = line + 2 * static_cast<std::size_t>(z.begin);
                for (std::size_t k = 0; k < static_cast<std::size_t>(z.count); ++k) {
                    to[2 * k] = in[k * stride];
                    to[2 * k + 1] = in[k * stride + 1];
                }
            }
        }
    }
}

void DistributedSpectralSolver::transpose_to_slabs(int np, double* buffer) {
    const int nzl = local_nz();
    const int nkxl = m_decomposition.kx_slab().count;
    const int ranks = m_decomposition.ranks();
    const std::size_t stride = 2 * static_cast<std::size_t>(nkxl); // between z cells of m_gathered
    double* gathered = m_gathered.get();
    const double* modes = m_modes.get();
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int q = 0; q < nkxl; ++q) {
        for (int p = 0; p < np; ++p) {
            const double* line = modes + 2 * (static_cast<std::size_t>(q) * np + p) * m_nz;
            for (int r = 0; r < ranks; ++r) {
                const IndexRange z = m_decomposition.z_slab(r);
                double* out = gathered + 2 * (static_cast<std::size_t>(np) * nkxl * z.begin +
                                              static_cast<std::size_t>(p) * z.count * nkxl + q);
                const double* from = line + 2 * static_cast<std::size_t>(z.begin);
                for (std::size_t k = 0; k < static_cast<std::size_t>(z.count); ++k) {
                    out[k * stride] = from[2 * k];
                    out[k * stride + 1] = from[2 * k + 1];
                }
            }
        }
    }
    double* slab = m_slab.get();
    MPI_Alltoallv(gathered, m_gathered_counts.data(), m_gathered_displs.data(), MPI_DOUBLE, slab,
                  m_slab_counts.data(), m_slab_displs.data(), MPI_DOUBLE, m_comm);
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        for (int d = 0; d < ranks; ++d) {
            const IndexRange kx = m_decomposition.kx_slab(d);
            for (int k = 0; k < nzl; ++k) {
                const double* in = slab + 2 * (static_cast<std::size_t>(np) * nzl * kx.begin +
                                               (static_cast<std::size_t>(p) * nzl + k) * kx.count);
                std::copy_n(in, 2 * kx.count, buffer + plane_index(2 * kx.begin, p, k));
            }
        }
    }
}

// The systems and their arithmetic are SpectralSolver::solve_in_place's
// (solve_tridiagonal_slots, fluid/SpectralKernels.hpp); only the vectorised direction differs
// (z slots of one kx line here, x slots of one z row there).
void DistributedSpectralSolver::solve_tridiagonal(BoundaryKind kind, double a, double b, int np) {
    const TridiagonalRows rows = tridiagonal_rows(kind, b, m_dx, np);
    const double c = rows.c;
    const double scale = 1.0 / (static_cast<double>(m_nx) * m_nz);
    const int slots = 2 * m_nz; // real and imaginary part of each z mode
    double* diagonal_z = m_diagonal_z.get();
    for (int s = 0; s < slots; ++s) {
        diagonal_z[s] = a + 2.0 * c - b * m_lambda_z[static_cast<std::size_t>(s / 2)];
    }
    const IndexRange kx_slab = m_decomposition.kx_slab();
    double* modes = m_modes.get();
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int q = 0; q < kx_slab.count; ++q) {
        const int kx = kx_slab.begin + q;
        const double bx = b * m_lambda_x[static_cast<std::size_t>(kx)];
        double* inv =
            m_pivots.get() + static_cast<std::size_t>(omp_get_thread_num()) * m_ny * slots;
        const bool singular = kind == BoundaryKind::NeumannCenter && a == 0.0 && kx == 0;
        solve_tridiagonal_slots(
            rows, slots, scale, [diagonal_z, bx](int s) { return diagonal_z[s] - bx; }, singular,
            diagonal_z[0], modes + static_cast<std::size_t>(q) * np * slots,
            static_cast<std::size_t>(slots), inv);
    }
}

void DistributedSpectralSolver::solve_in_place(BoundaryKind kind, double a, double b,
                                               double* buffer) {
    if (a == 0.0 && b == 0.0) {
        throw std::invalid_argument("DistributedSpectralSolver: a and b are both zero");
    }
    const int np = planes(kind);
    set_counts(np);
    const std::size_t plane = static_cast<std::size_t>(local_nz()) * m_row;
    // 1. r2c in x, row by row of the local z-slab.
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        double* x = buffer + p * plane;
        fftw_execute_dft_r2c(m_forward_x, x, as_complex(x));
    }
    // 2. to kx-slabs.
    transpose_to_modes(np, buffer);
    // 3. forward c2c in z, one line per (kx, p).
    const int lines = m_decomposition.kx_slab().count * np;
    double* modes = m_modes.get();
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int line = 0; line < lines; ++line) {
        fftw_complex* z = as_complex(modes + 2 * static_cast<std::size_t>(line) * m_nz);
        fftw_execute_dft(m_forward_z, z, z);
    }
    // 4. tridiagonal in y per (kx, kz), normalised.
    solve_tridiagonal(kind, a, b, np);
    // 5. backward c2c in z.
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int line = 0; line < lines; ++line) {
        fftw_complex* z = as_complex(modes + 2 * static_cast<std::size_t>(line) * m_nz);
        fftw_execute_dft(m_backward_z, z, z);
    }
    // 6. back to z-slabs.
    transpose_to_slabs(np, buffer);
    // 7. c2r in x.
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        double* x = buffer + p * plane;
        fftw_execute_dft_c2r(m_backward_x, as_complex(x), x);
    }
}

} // namespace fibershear
