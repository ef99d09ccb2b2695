#pragma once
/// \file StaggeredGrid.hpp
/// The MAC grid of the Couette cell (docs/design.md section 3, "Fluid"): uniform spacing
/// dx = dy = dz, walls on the v-faces y = 0 and y = Ly, periodic in x and z.
///
/// Where each quantity lives (cell (i, j, k) spans [i dx, (i+1) dx] x ...):
///   Center  p      at ((i+1/2) dx, (j+1/2) dx, (k+1/2) dx), i < nx, j < ny,  k < nz
///   FaceX   u, fx  at ( i      dx, (j+1/2) dx, (k+1/2) dx), i < nx, j < ny,  k < nz
///   FaceY   v, fy  at ((i+1/2) dx,  j      dx, (k+1/2) dx), i < nx, j <= ny, k < nz
///   FaceZ   w, fz  at ((i+1/2) dx, (j+1/2) dx,  k      dx), i < nx, j < ny,  k < nz
/// FaceY has ny + 1 planes in y: j = 0 and j = ny are the walls (v = 0 there).

#include "core/Parameters.hpp"

#include <array>

namespace fibershear {

/// Where a field's values sit on the staggered grid.
enum class Location { Center, FaceX, FaceY, FaceZ };

/// Geometry of the staggered grid: cell counts, spacing, box size, and for each location the
/// number of stored points and their coordinates. Holds no field data.
class StaggeredGrid {
  public:
    /// Builds the grid of `domain`; the caller has validated that dx divides every side.
    explicit StaggeredGrid(const DomainParams& domain);
    StaggeredGrid(int nx, int ny, int nz, double dx);

    int nx() const { return m_n[0]; }
    int ny() const { return m_n[1]; }
    int nz() const { return m_n[2]; }
    std::array<int, 3> cells() const { return m_n; }
    double dx() const { return m_dx; }
    double lx() const { return m_n[0] * m_dx; }
    double ly() const { return m_n[1] * m_dx; }
    double lz() const { return m_n[2] * m_dx; }
    double volume() const { return lx() * ly() * lz(); }
    long cell_count() const { return static_cast<long>(m_n[0]) * m_n[1] * m_n[2]; }

    /// Number of stored (non-ghost) points of a location in direction d (0, 1, 2).
    int points(Location loc, int d) const {
        return (loc == Location::FaceY && d == 1) ? m_n[1] + 1 : m_n[d];
    }
    /// Offset of a location's points from the cell corner in direction d, in units of dx:
    /// 0 on the faces normal to d, 1/2 otherwise.
    static double offset(Location loc, int d) {
        const bool on_face = (loc == Location::FaceX && d == 0) ||
                             (loc == Location::FaceY && d == 1) ||
                             (loc == Location::FaceZ && d == 2);
        return on_face ? 0.0 : 0.5;
    }
    /// Coordinate of index `index` of location `loc` in direction d, in L.
    double coordinate(Location loc, int d, int index) const {
        return (index + offset(loc, d)) * m_dx;
    }

  private:
    std::array<int, 3> m_n;
    double m_dx;
};

} // namespace fibershear
