#include "fluid/NavierStokes.hpp"

#include "fluid/Boundary.hpp"
#include "fluid/FluidKernels.hpp"
#include "fluid/Operators.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fibershear {

NavierStokes::NavierStokes(const StaggeredGrid& grid, double reynolds, double dt,
                           unsigned fftw_flags)
    : FractionalStep(grid, grid, reynolds, dt, "NavierStokes"), m_solver(grid, fftw_flags) {
    set_couette();
}

void NavierStokes::solve(BoundaryKind kind, double a, double b, double* buffer) {
    m_solver.solve_in_place(kind, a, b, buffer);
}

// The z neighbours of the last and first planes are the first and last (periodic).
PlaneRows NavierStokes::w_star_after_last() {
    return {m_rhs[2].get() + m_layout.index(0, 0, 0),
            static_cast<std::size_t>(m_layout.z_planes) * m_layout.row_length};
}

PlaneRows NavierStokes::phi_before_first() {
    return {m_phi.get() + m_layout.index(0, 0, m_layout.z_planes - 1),
            static_cast<std::size_t>(m_layout.z_planes) * m_layout.row_length};
}

void NavierStokes::add_to_prediction(const VectorField& f, double scale) {
    ScopedTimer t(m_timers.convection);
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    double* us = m_rhs[0].get();
    double* vs = m_rhs[1].get();
    double* ws = m_rhs[2].get();
    const SpectralSolver& sol = m_solver;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            double* u = us + sol.plane_index(0, j, k);
            double* w = ws + sol.plane_index(0, j, k);
            const double* fu = f.x.data() + f.x.index(0, j, k);
            const double* fw = f.z.data() + f.z.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                u[i] += scale * fu[i];
                w[i] += scale * fw[i];
            }
            if (j == 0) {
                continue;
            }
            double* v = vs + sol.plane_index(0, j - 1, k);
            const double* fv = f.y.data() + f.y.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                v[i] += scale * fv[i];
            }
        }
    }
}

double NavierStokes::wall_shear_stress() const {
    const FaceXField& u = m_velocity.x;
    const double U = wall_velocity();
    const int ny = m_grid.ny();
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int k = 0; k < u.nk(); ++k) {
        for (int i = 0; i < u.ni(); ++i) {
            // du/dy at the wall from the first value and the wall velocity, half a cell apart.
            sum += (u(i, 0, k) + U) + (U - u(i, ny - 1, k));
        }
    }
    return sum * 2.0 / m_grid.dx() / (2.0 * u.ni() * u.nk());
}

std::vector<double> NavierStokes::mean_profile() const {
    const FaceXField& u = m_velocity.x;
    std::vector<double> profile(static_cast<std::size_t>(m_grid.ny()), 0.0);
    // Each z plane's row summed in x, the plane sums added in z order: the order of
    // DistributedFlow::mean_profile, so that one rank and several give the same bits.
    for (int j = 0; j < m_grid.ny(); ++j) {
        double sum = 0.0;
        for (int k = 0; k < u.nk(); ++k) {
            double row = 0.0;
            for (int i = 0; i < u.ni(); ++i) {
                row += u(i, j, k);
            }
            sum += row;
        }
        profile[static_cast<std::size_t>(j)] = sum / (static_cast<double>(u.ni()) * u.nk());
    }
    return profile;
}

double NavierStokes::reynolds_stress() const {
    const std::vector<double> mean = mean_profile();
    const VectorField& u = m_velocity;
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int k = 0; k < m_grid.nz(); ++k) {
        for (int j = 0; j < m_grid.ny(); ++j) {
            for (int i = 0; i < m_grid.nx(); ++i) {
                const double uc =
                    0.5 * (u.x(i, j, k) + u.x(i + 1, j, k)) - mean[static_cast<std::size_t>(j)];
                const double vc = 0.5 * (u.y(i, j, k) + u.y(i, j + 1, k));
                sum += uc * vc;
            }
        }
    }
    return m_reynolds * sum / static_cast<double>(m_grid.cell_count());
}

double core_shear_rate(const std::vector<double>& profile, double dy) {
    const double ly = static_cast<double>(profile.size()) * dy;
    const double tolerance = 1e-9 * dy;
    const auto centre = [dy](std::size_t j) { return (static_cast<double>(j) + 0.5) * dy; };
    const auto inside = [&](std::size_t j) {
        return centre(j) >= 0.25 * ly - tolerance && centre(j) <= 0.75 * ly + tolerance;
    };
    double sy = 0.0;
    double su = 0.0;
    int n = 0;
    for (std::size_t j = 0; j < profile.size(); ++j) {
        if (inside(j)) {
            sy += centre(j);
            su += profile[j];
            ++n;
        }
    }
    if (n < 2) {
        return std::numeric_limits<double>::quiet_NaN();
    }
    const double mean_y = sy / n;
    const double mean_u = su / n;
    double syy = 0.0;
    double syu = 0.0;
    for (std::size_t j = 0; j < profile.size(); ++j) {
        if (inside(j)) {
            syy += (centre(j) - mean_y) * (centre(j) - mean_y);
            syu += (centre(j) - mean_y) * (profile[j] - mean_u);
        }
    }
    return syu / syy;
}

double NavierStokes::max_stable_dt(const StaggeredGrid& grid, double cfl_limit) {
    return advective_dt_limit(grid.dx(), grid.ly(), cfl_limit);
}

} // namespace fibershear
