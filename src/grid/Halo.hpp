#pragma once
/// \file Halo.hpp
/// Periodic ghost layers in x and z of a staggered field (docs/design.md section 3: the box is
/// periodic in x and z). The y ghosts (walls) are the owner's business and must be set first:
/// the x copy runs over every j, ghosts included, and the z copy over whole x-y planes, ghosts
/// included, so the edge and corner ghosts that the convective stencils read are right.

#include "grid/Field.hpp"

#include <algorithm>

namespace fibershear {

/// Fills the x and z ghost layers of `f` with periodic copies of its stored points; the y
/// ghost rows are copied along, so set them before calling.
template <Location Loc> void fill_periodic_ghosts(Field<Loc>& f) {
    const int ni = f.ni();
    const int nj = f.nj();
    const int nk = f.nk();
    double* data = f.data();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nk; ++k) {
        for (int j = -1; j <= nj; ++j) {
            double* row = data + f.index(0, j, k);
            row[-1] = row[ni - 1];
            row[ni] = row[0];
        }
    }
    const long plane = f.stride_k();
    std::copy_n(data + f.index(-1, -1, nk - 1), plane, data + f.index(-1, -1, -1));
    std::copy_n(data + f.index(-1, -1, 0), plane, data + f.index(-1, -1, nk));
}

} // namespace fibershear
