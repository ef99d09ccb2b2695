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

/// Eigenvalues of the periodic second difference for the halfcomplex index m of an n-point
/// r2hc transform: index m holds frequency min(m, n - m), and sin^2 is the same for both.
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
    : m_nx(grid.nx()), m_ny(grid.ny()), m_nz(grid.nz()), m_dx(grid.dx()),
      m_lambda_x(modified_wavenumbers(grid.nx(), grid.dx())),
      m_lambda_z(modified_wavenumbers(grid.nz(), grid.dx())) {
    if (m_ny < 2) {
        throw std::invalid_argument("SpectralSolver: ny must be >= 2");
    }
    init_fftw_threads();
    m_scratch = make_buffer(BoundaryKind::NeumannCenter);
    // The 2-D transform of each x-z plane: FFTW's multi-dimensional r2r is the separable
    // product of the 1-D halfcomplex transforms, so mode (mx, mz) has eigenvalue
    // lambda_x[mx] + lambda_z[mz].
    const int n[2] = {m_nz, m_nx};
    const fftw_r2r_kind forward[2] = {FFTW_R2HC, FFTW_R2HC};
    const fftw_r2r_kind backward[2] = {FFTW_HC2R, FFTW_HC2R};
    const int plane = m_nx * m_nz;
    for (int s = 0; s < 2; ++s) {
        const int howmany = s == 0 ? m_ny : m_ny - 1;
        fftw_plan_with_nthreads(omp_get_max_threads());
        m_forward[s] = fftw_plan_many_r2r(2, n, howmany, m_scratch.get(), nullptr, 1, plane,
                                          m_scratch.get(), nullptr, 1, plane, forward, fftw_flags);
        fftw_plan_with_nthreads(omp_get_max_threads());
        m_backward[s] =
            fftw_plan_many_r2r(2, n, howmany, m_scratch.get(), nullptr, 1, plane, m_scratch.get(),
                               nullptr, 1, plane, backward, fftw_flags);
        if (m_forward[s] == nullptr || m_backward[s] == nullptr) {
            throw std::runtime_error("SpectralSolver: FFTW could not make a plan");
        }
    }
}

SpectralSolver::~SpectralSolver() {
    for (int s = 0; s < 2; ++s) {
        if (m_forward[s] != nullptr) {
            fftw_destroy_plan(m_forward[s]);
        }
        if (m_backward[s] != nullptr) {
            fftw_destroy_plan(m_backward[s]);
        }
    }
}

int SpectralSolver::planes(BoundaryKind kind) const {
    return kind == BoundaryKind::DirichletFace ? m_ny - 1 : m_ny;
}

std::size_t SpectralSolver::buffer_size(BoundaryKind kind) const {
    return static_cast<std::size_t>(planes(kind)) * m_nx * m_nz;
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

void SpectralSolver::prepare(BoundaryKind kind, double a, double b) {
    factorisation(kind, a, b);
}

const SpectralSolver::Factorisation& SpectralSolver::factorisation(BoundaryKind kind, double a,
                                                                   double b) {
    for (const Factorisation& f : m_factors) {
        if (f.kind == kind && f.a == a && f.b == b) {
            return f;
        }
    }
    if (a == 0.0 && b == 0.0) {
        throw std::invalid_argument("SpectralSolver: a and b are both zero");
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
    const int np = planes(kind);
    Factorisation f{kind, a, b, std::vector<double>(buffer_size(kind))};
    double* inv = f.inverse_pivot.data();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < m_nz; ++k) {
        for (int i = 0; i < m_nx; ++i) {
            const double diagonal = a -
                                    b * (m_lambda_x[static_cast<std::size_t>(i)] +
                                         m_lambda_z[static_cast<std::size_t>(k)]) +
                                    2.0 * c;
            // The (0,0) mode of the Neumann Poisson problem is singular: any change of row 0
            // alone makes the solution satisfy the other rows, hence (for a zero-sum rhs) all
            // rows, with phi_0 = 0. Adding c does that.
            const bool singular =
                kind == BoundaryKind::NeumannCenter && a == 0.0 && i == 0 && k == 0;
            double w = 0.0;
            for (int p = 0; p < np; ++p) {
                double d = diagonal;
                if (p == 0 || p == np - 1) {
                    d += wall_diagonal;
                }
                if (p == 0 && singular) {
                    d += c;
                }
                w = (p == 0) ? d : d - c * c / w;
                inv[plane_index(i, p, k)] = 1.0 / w;
            }
        }
    }
    m_factors.push_back(std::move(f));
    return m_factors.back();
}

void SpectralSolver::solve_in_place(BoundaryKind kind, double a, double b, double* buffer) {
    const Factorisation& f = factorisation(kind, a, b);
    const int s = shape(kind);
    fftw_execute_r2r(m_forward[s], buffer, buffer);
    const double c = b / (m_dx * m_dx);
    // HC2R(R2HC(x)) = nx nz x: the normalisation goes into the forward sweep.
    const double scale = 1.0 / (static_cast<double>(m_nx) * m_nz);
    const int np = planes(kind);
    const int nx = m_nx;
    const double* inv = f.inverse_pivot.data();
    // Thomas algorithm, one system per (mx, mz), vectorised across mx (x fastest).
#pragma omp parallel for schedule(static)
    for (int k = 0; k < m_nz; ++k) {
        double* x0 = buffer + plane_index(0, 0, k);
        for (int i = 0; i < nx; ++i) {
            x0[i] *= scale;
        }
        for (int p = 1; p < np; ++p) {
            double* x = buffer + plane_index(0, p, k);
            const double* xm = buffer + plane_index(0, p - 1, k);
            const double* im = inv + plane_index(0, p - 1, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                x[i] = scale * x[i] + c * xm[i] * im[i];
            }
        }
        {
            double* x = buffer + plane_index(0, np - 1, k);
            const double* ip = inv + plane_index(0, np - 1, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                x[i] *= ip[i];
            }
        }
        for (int p = np - 2; p >= 0; --p) {
            double* x = buffer + plane_index(0, p, k);
            const double* xp = buffer + plane_index(0, p + 1, k);
            const double* ip = inv + plane_index(0, p, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                x[i] = (x[i] + c * xp[i]) * ip[i];
            }
        }
    }
    fftw_execute_r2r(m_backward[s], buffer, buffer);
}

} // namespace fibershear
