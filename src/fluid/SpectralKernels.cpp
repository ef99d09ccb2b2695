#include "fluid/SpectralKernels.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <new>
#include <numbers>
#include <stdexcept>
#include <string>

namespace fibershear {

FftwBuffer make_fftw_buffer(std::size_t doubles) {
    auto* p = static_cast<double*>(fftw_malloc(sizeof(double) * std::max<std::size_t>(doubles, 1)));
    if (p == nullptr) {
        throw std::bad_alloc();
    }
    std::fill(p, p + doubles, 0.0);
    return FftwBuffer(p);
}

void init_fftw_threads() {
    static std::once_flag once;
    std::call_once(once, [] {
        if (fftw_init_threads() == 0) {
            throw std::runtime_error("fftw_init_threads failed");
        }
    });
}

std::vector<double> modified_wavenumbers(int n, double dx) {
    std::vector<double> lambda(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m) {
        const double s = std::sin(std::numbers::pi * m / n);
        lambda[static_cast<std::size_t>(m)] = -4.0 / (dx * dx) * s * s;
    }
    return lambda;
}

double wall_rhs_coefficient(BoundaryKind kind, double b, double dx) {
    const double c = b / (dx * dx);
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

SpectralGrid::SpectralGrid(const StaggeredGrid& grid, const char* solver)
    : m_nx(grid.nx()), m_row(2 * (grid.nx() / 2 + 1)), m_ny(grid.ny()), m_nz(grid.nz()),
      m_dx(grid.dx()), m_lambda_x(modified_wavenumbers(grid.nx(), grid.dx())),
      m_lambda_z(modified_wavenumbers(grid.nz(), grid.dx())) {
    if (m_ny < 2) {
        throw std::invalid_argument(std::string(solver) + ": ny must be >= 2");
    }
}

TridiagonalRows tridiagonal_rows(BoundaryKind kind, double b, double dx, int np) {
    TridiagonalRows t;
    t.planes = np;
    t.c = b / (dx * dx);
    if (kind == BoundaryKind::NeumannCenter) {
        t.wall_diagonal = -t.c;
    } else if (kind == BoundaryKind::DirichletGhost) {
        t.wall_diagonal = t.c;
    }
    t.last_wall = np == 1 ? 2.0 * t.wall_diagonal : t.wall_diagonal;
    return t;
}

} // namespace fibershear
