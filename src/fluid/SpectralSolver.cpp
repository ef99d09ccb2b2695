#include "fluid/SpectralSolver.hpp"

#include <omp.h>

#include <cstddef>
#include <new>
#include <stdexcept>

namespace fibershear {

SpectralSolver::SpectralSolver(const StaggeredGrid& grid, unsigned fftw_flags)
    : SpectralGrid(grid, "SpectralSolver") {
    init_fftw_threads();
    m_threads = omp_get_max_threads();
    m_lambda_slot.resize(static_cast<std::size_t>(m_row));
    for (int i = 0; i < m_row; ++i) {
        m_lambda_slot[static_cast<std::size_t>(i)] = m_lambda_x[static_cast<std::size_t>(i / 2)];
    }
    {
        const std::size_t n = static_cast<std::size_t>(m_threads) * m_ny * m_row;
        m_pivots.reset(static_cast<double*>(fftw_malloc(sizeof(double) * n)));
        if (!m_pivots) {
            throw std::bad_alloc();
        }
    }
    m_scratch = make_buffer(BoundaryKind::NeumannCenter);
    // The 2-D real transform of each x-z plane, in place: the x rows become nx/2 + 1 complex
    // modes, then a complex transform in z. Mode (mx, mz) has eigenvalue
    // lambda_x[mx] + lambda_z[mz]; the real and imaginary parts see the same real tridiagonal
    // system, so the y solve treats them as two real unknowns.
    const int n[2] = {m_nz, m_nx};
    const int real_embed[2] = {m_nz, m_row};
    const int complex_embed[2] = {m_nz, m_row / 2};
    const int real_plane = m_row * m_nz;
    const int complex_plane = real_plane / 2;
    double* real = m_scratch.get();
    auto* complex = reinterpret_cast<fftw_complex*>(m_scratch.get());
    // FFTW's buffered solvers allocate their buffers inside fftw_execute (tens of thousands of
    // mallocs per step for these plans in estimate mode); without them the plans allocate
    // nothing and are faster.
    const unsigned flags = fftw_flags | FFTW_NO_BUFFERING;
    // One plan for one x-z plane, executed on every plane by the solver's own OpenMP loop:
    // coarse-grained (one parallel region per transform, not FFTW's fine-grained splits) and
    // the same arithmetic on each plane whatever the thread count. Every plane starts an even
    // number of doubles after the buffer, so it has the planned alignment
    // (fftw_alignment_of) when the buffer comes from fftw_malloc.
    fftw_plan_with_nthreads(1);
    m_forward = fftw_plan_many_dft_r2c(2, n, 1, real, real_embed, 1, real_plane, complex,
                                       complex_embed, 1, complex_plane, flags);
    fftw_plan_with_nthreads(1);
    m_backward = fftw_plan_many_dft_c2r(2, n, 1, complex, complex_embed, 1, complex_plane, real,
                                        real_embed, 1, real_plane, flags);
    if (m_forward == nullptr || m_backward == nullptr) {
        throw std::runtime_error("SpectralSolver: FFTW could not make a plan");
    }
}

SpectralSolver::~SpectralSolver() {
    if (m_forward != nullptr) {
        fftw_destroy_plan(m_forward);
    }
    if (m_backward != nullptr) {
        fftw_destroy_plan(m_backward);
    }
}
std::size_t SpectralSolver::buffer_size(BoundaryKind kind) const {
    return static_cast<std::size_t>(planes(kind)) * m_row * m_nz;
}

FftwBuffer SpectralSolver::make_buffer(BoundaryKind kind) const {
    return make_fftw_buffer(buffer_size(kind));
}

void SpectralSolver::solve_in_place(BoundaryKind kind, double a, double b, double* buffer) {
    if (a == 0.0 && b == 0.0) {
        throw std::invalid_argument("SpectralSolver: a and b are both zero");
    }
    const int np = planes(kind);
    const std::size_t plane = static_cast<std::size_t>(m_row) * m_nz;
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        double* x = buffer + p * plane;
        fftw_execute_dft_r2c(m_forward, x, reinterpret_cast<fftw_complex*>(x));
    }
    const TridiagonalRows rows = tridiagonal_rows(kind, b, m_dx, np);
    const double c = rows.c;
    // c2r(r2c(x)) = nx nz x: the normalisation goes into the forward sweep.
    const double scale = 1.0 / (static_cast<double>(m_nx) * m_nz);
    const int row = m_row;
    const double* lambda_x = m_lambda_slot.data();
    // One system per (mx, mz) and real or imaginary part, vectorised across the row (x
    // fastest), with the inverse pivots in a per-thread plane that stays in cache.
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int k = 0; k < m_nz; ++k) {
        double* inv = m_pivots.get() + static_cast<std::size_t>(omp_get_thread_num()) * m_ny * row;
        const double base = a + 2.0 * c - b * m_lambda_z[static_cast<std::size_t>(k)];
        const bool singular = kind == BoundaryKind::NeumannCenter && a == 0.0 && k == 0;
        solve_tridiagonal_slots(
            rows, row, scale, [base, b, lambda_x](int i) { return base - b * lambda_x[i]; },
            singular, base, buffer + plane_index(0, 0, k), plane, inv);
    }
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        double* x = buffer + p * plane;
        fftw_execute_dft_c2r(m_backward, reinterpret_cast<fftw_complex*>(x), x);
    }
}

} // namespace fibershear
