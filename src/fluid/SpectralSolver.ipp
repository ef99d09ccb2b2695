#pragma once
/// \file SpectralSolver.ipp
/// The template SpectralSolver::solve (included by SpectralSolver.hpp).

#include "fluid/Boundary.hpp"

namespace fibershear {

template <Location Loc>
void SpectralSolver::solve(BoundaryKind kind, double a, double b, const Field<Loc>& rhs,
                           Field<Loc>& phi, double g_bottom, double g_top) {
    const int j0 = first_unknown(kind);
    const int np = planes(kind);
    const double wall = wall_rhs_coefficient(kind, b);
    double* buffer = m_scratch.get();
    for (int p = 0; p < np; ++p) {
        for (int k = 0; k < m_nz; ++k) {
            for (int i = 0; i < m_nx; ++i) {
                double r = rhs(i, p + j0, k);
                if (p == 0) {
                    r += wall * g_bottom;
                }
                if (p == np - 1) {
                    r += wall * g_top;
                }
                buffer[plane_index(i, p, k)] = r;
            }
        }
    }
    solve_in_place(kind, a, b, buffer);
    for (int p = 0; p < np; ++p) {
        for (int k = 0; k < m_nz; ++k) {
            for (int i = 0; i < m_nx; ++i) {
                phi(i, p + j0, k) = buffer[plane_index(i, p, k)];
            }
        }
    }
    fill_ghosts(phi, kind, g_bottom, g_top);
}

} // namespace fibershear
