#pragma once
/// \file Operators.hpp
/// The discrete operators of the flow solver on the staggered grid (docs/design.md section 3),
/// second order, spacing dx in every direction. They read ghost values, so fill the ghosts
/// first (fill_ghosts, fill_velocity_ghosts). Exposed so that tests check the solvers'
/// residuals against the same operators the step uses.

#include "fluid/Boundary.hpp"
#include "grid/Field.hpp"
#include "grid/Halo.hpp"

#include <algorithm>
#include <cmath>

namespace fibershear {

/// out = (a I - b Lap) phi at the unknowns of `kind` (7-point Laplacian, 1/dx^2), the rest of
/// `out` untouched. phi: ghosts filled for `kind`.
template <Location Loc>
void apply_helmholtz(BoundaryKind kind, double a, double b, double dx, const Field<Loc>& phi,
                     Field<Loc>& out) {
    const double c = b / (dx * dx);
    const int j0 = first_unknown(kind);
    const int j1 = kind == BoundaryKind::DirichletFace ? phi.nj() - 1 : phi.nj();
    const long sj = phi.stride_j();
    const long sk = phi.stride_k();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < phi.nk(); ++k) {
        for (int j = j0; j < j1; ++j) {
            const double* f = phi.data() + phi.index(0, j, k);
            double* o = out.data() + out.index(0, j, k);
            for (int i = 0; i < phi.ni(); ++i) {
                const double lap_dx2 = f[i - 1] + f[i + 1] + f[i - sj] + f[i + sj] + f[i - sk] +
                                       f[i + sk] - 6.0 * f[i];
                o[i] = a * f[i] - c * lap_dx2;
            }
        }
    }
}

/// out = Lap phi at the unknowns of `kind` (1/L^2 times phi's unit); phi: ghosts filled.
template <Location Loc>
void apply_laplacian(BoundaryKind kind, double dx, const Field<Loc>& phi, Field<Loc>& out) {
    apply_helmholtz(kind, 0.0, -1.0, dx, phi, out);
}

/// div u at every cell centre (1/T): (u(i+1)-u(i) + v(j+1)-v(j) + w(k+1)-w(k)) / dx.
/// u: x and z ghosts filled (the faces i = nx and k = nz are periodic copies).
inline void divergence(const VectorField& u, double dx, CenterField& div) {
    const double inv_dx = 1.0 / dx;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < div.nk(); ++k) {
        for (int j = 0; j < div.nj(); ++j) {
            for (int i = 0; i < div.ni(); ++i) {
                div(i, j, k) = (u.x(i + 1, j, k) - u.x(i, j, k) + u.y(i, j + 1, k) - u.y(i, j, k) +
                                u.z(i, j, k + 1) - u.z(i, j, k)) *
                               inv_dx;
            }
        }
    }
}

/// Largest |value| over the stored points of `f` (ghosts excluded).
template <Location Loc> double max_abs(const Field<Loc>& f) {
    double m = 0.0;
#pragma omp parallel for reduction(max : m) schedule(static)
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = 0; j < f.nj(); ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                m = std::max(m, std::abs(f(i, j, k)));
            }
        }
    }
    return m;
}

} // namespace fibershear
