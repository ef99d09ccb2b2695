#pragma once
/// \file Boundary.hpp
/// The y boundary conditions of the flow (docs/design.md section 3: walls at y = 0 and y = Ly on
/// the v-faces, no-slip through ghost cells for u and w) and the ghost filling they imply.

#include "grid/Field.hpp"
#include "grid/Halo.hpp"

namespace fibershear {

/// The three y boundary conditions the flow needs.
enum class BoundaryKind {
    /// Cell centres j = 0..ny-1, zero normal derivative at the walls (ghost = first value):
    /// the pressure correction. The singular (0,0) mode of a = 0 is pinned (phi_0 = 0 there).
    NeumannCenter,
    /// Cell centres j = 0..ny-1, Dirichlet at the walls through the ghost cell,
    /// ghost = 2 g - first value: u and w.
    DirichletGhost,
    /// Wall faces j = 0..ny, unknowns j = 1..ny-1, the wall values g stored at j = 0 and ny: v.
    DirichletFace,
};

/// Sets the y ghosts (or wall values) of `f` for boundary `kind` with wall values g_bottom
/// (y = 0) and g_top (y = Ly), then the periodic x and z ghosts:
///   NeumannCenter:  f(-1) = f(0), f(ny) = f(ny-1);
///   DirichletGhost: f(-1) = 2 g_bottom - f(0), f(ny) = 2 g_top - f(ny-1);
///   DirichletFace:  f(0) = g_bottom, f(ny) = g_top, and the outer ghosts equal to these.
template <Location Loc>
void fill_ghosts(Field<Loc>& f, BoundaryKind kind, double g_bottom = 0.0, double g_top = 0.0) {
    const int ni = f.ni();
    const int nj = f.nj();
    const int nk = f.nk();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nk; ++k) {
        for (int i = 0; i < ni; ++i) {
            switch (kind) {
            case BoundaryKind::NeumannCenter:
                f(i, -1, k) = f(i, 0, k);
                f(i, nj, k) = f(i, nj - 1, k);
                break;
            case BoundaryKind::DirichletGhost:
                f(i, -1, k) = 2.0 * g_bottom - f(i, 0, k);
                f(i, nj, k) = 2.0 * g_top - f(i, nj - 1, k);
                break;
            case BoundaryKind::DirichletFace:
                f(i, 0, k) = g_bottom;
                f(i, -1, k) = g_bottom;
                f(i, nj - 1, k) = g_top;
                f(i, nj, k) = g_top;
                break;
            }
        }
    }
    fill_periodic_ghosts(f);
}

/// Ghosts of the velocity for walls moving at -wall_velocity (y = 0) and +wall_velocity
/// (y = Ly) in x: u DirichletGhost (-U, +U), v DirichletFace (0, 0), w DirichletGhost (0, 0).
inline void fill_velocity_ghosts(VectorField& u, double wall_velocity) {
    fill_ghosts(u.x, BoundaryKind::DirichletGhost, -wall_velocity, wall_velocity);
    fill_ghosts(u.y, BoundaryKind::DirichletFace, 0.0, 0.0);
    fill_ghosts(u.z, BoundaryKind::DirichletGhost, 0.0, 0.0);
}

/// First y index of the unknowns of a boundary kind (1 for DirichletFace, else 0).
inline int first_unknown(BoundaryKind kind) {
    return kind == BoundaryKind::DirichletFace ? 1 : 0;
}

} // namespace fibershear
