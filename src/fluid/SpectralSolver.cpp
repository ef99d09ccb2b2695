#include "fluid/SpectralSolver.hpp"

#include <omp.h>

#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>

namespace fibershear {

void init_fftw_threads() {
    static std::once_flag once;
    std::call_once(once, [] {
        if (fftw_init_threads() == 0) {
            throw std::runtime_error("fftw_init_threads failed");
        }
    });
}

namespace {

/// Eigenvalues of the periodic second difference for the DFT index m of an n-point transform:
/// index m holds frequency min(m, n - m), and sin^2 is the same for both.
std::vector<double> modified_wavenumbers(int n, double dx) {
    std::vector<double> lambda(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m) {
        const double s = std::sin(std::numbers::pi * m / n);
        lambda[static_cast<std::size_t>(m)] = -4.0 / (dx * dx) * s * s;
    }
    return lambda;
}

} // namespace

SpectralSolver::SpectralSolver(const StaggeredGrid& grid, unsigned fftw_flags)
    : m_nx(grid.nx()), m_row(2 * (grid.nx() / 2 + 1)), m_ny(grid.ny()), m_nz(grid.nz()),
      m_dx(grid.dx()), m_lambda_x(modified_wavenumbers(grid.nx(), grid.dx())),
      m_lambda_z(modified_wavenumbers(grid.nz(), grid.dx())) {
    if (m_ny < 2) {
        throw std::invalid_argument("SpectralSolver: ny must be >= 2");
    }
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
int SpectralSolver::planes(BoundaryKind kind) const {
    return kind == BoundaryKind::DirichletFace ? m_ny - 1 : m_ny;
}

std::size_t SpectralSolver::buffer_size(BoundaryKind kind) const {
    return static_cast<std::size_t>(planes(kind)) * m_row * m_nz;
}

FftwBuffer SpectralSolver::make_buffer(BoundaryKind kind) const {
    const std::size_t n = buffer_size(kind);
    auto* p = static_cast<double*>(fftw_malloc(sizeof(double) * n));
    if (p == nullptr) {
        throw std::bad_alloc();
    }
    std::fill(p, p + n, 0.0);
    return FftwBuffer(p);
}

double SpectralSolver::wall_rhs_coefficient(BoundaryKind kind, double b) const {
    const double c = b / (m_dx * m_dx);
    switch (kind) {
    case BoundaryKind::DirichletGhost:
        return 2.0 * c;
    case BoundaryKind::DirichletFace:
        return c;
    case BoundaryKind::NeumannCenter:
        break;
    }
    return 0.0;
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
    // Row p of mode (mx, mz): -c phi_{p-1} + (a - b (lx + lz) + 2c) phi_p - c phi_{p+1},
    // c = b / dx^2; the wall rows fold the boundary into the diagonal: Neumann ghost = first
    // (-c), Dirichlet ghost = 2 g - first (+c), Dirichlet face: the wall value is known (0).
    const double c = b / (m_dx * m_dx);
    double wall_diagonal = 0.0;
    if (kind == BoundaryKind::NeumannCenter) {
        wall_diagonal = -c;
    } else if (kind == BoundaryKind::DirichletGhost) {
        wall_diagonal = c;
    }
    // c2r(r2c(x)) = nx nz x: the normalisation goes into the forward sweep.
    const double scale = 1.0 / (static_cast<double>(m_nx) * m_nz);
    const int row = m_row;
    const double* lambda_x = m_lambda_slot.data();
    // Thomas algorithm, one system per (mx, mz) and real or imaginary part, vectorised across
    // the row (x fastest). The pivots are recomputed (one division per unknown is cheaper than
    // streaming a stored factorisation) into a per-thread plane that stays in cache.
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int k = 0; k < m_nz; ++k) {
        double* inv = m_pivots.get() + static_cast<std::size_t>(omp_get_thread_num()) * m_ny * row;
        const double base = a + 2.0 * c - b * m_lambda_z[static_cast<std::size_t>(k)];
        // The (0,0) mode of the Neumann Poisson problem is singular: any change of row 0
        // alone makes the solution satisfy the other rows, hence (for a zero-sum rhs) all
        // rows, with phi_0 = 0. Adding c to its first diagonal does that.
        const bool singular = kind == BoundaryKind::NeumannCenter && a == 0.0 && k == 0;
        const double last_wall = np == 1 ? 2.0 * wall_diagonal : wall_diagonal;
        {
            double* x = buffer + plane_index(0, 0, k);
#pragma omp simd
            for (int i = 0; i < row; ++i) {
                inv[i] = 1.0 / (base - b * lambda_x[i] + (np == 1 ? last_wall : wall_diagonal));
                x[i] *= scale;
            }
            if (singular) {
                inv[0] = 1.0 / (base + wall_diagonal + c);
                inv[1] = inv[0];
            }
        }
        for (int p = 1; p < np; ++p) {
            double* x = buffer + plane_index(0, p, k);
            const double* xm = buffer + plane_index(0, p - 1, k);
            const double* im = inv + static_cast<std::size_t>(p - 1) * row;
            double* ip = inv + static_cast<std::size_t>(p) * row;
            const double wall = (p == np - 1) ? last_wall : 0.0;
#pragma omp simd
            for (int i = 0; i < row; ++i) {
                ip[i] = 1.0 / (base - b * lambda_x[i] + wall - c * c * im[i]);
                x[i] = scale * x[i] + c * xm[i] * im[i];
            }
        }
        {
            double* x = buffer + plane_index(0, np - 1, k);
            const double* ip = inv + static_cast<std::size_t>(np - 1) * row;
#pragma omp simd
            for (int i = 0; i < row; ++i) {
                x[i] *= ip[i];
            }
        }
        for (int p = np - 2; p >= 0; --p) {
            double* x = buffer + plane_index(0, p, k);
            const double* xp = buffer + plane_index(0, p + 1, k);
            const double* ip = inv + static_cast<std::size_t>(p) * row;
#pragma omp simd
            for (int i = 0; i < row; ++i) {
                x[i] = (x[i] + c * xp[i]) * ip[i];
            }
        }
    }
#pragma omp parallel for schedule(static) num_threads(m_threads)
    for (int p = 0; p < np; ++p) {
        double* x = buffer + p * plane;
        fftw_execute_dft_c2r(m_backward, reinterpret_cast<fftw_complex*>(x), x);
    }
}

} // namespace fibershear
