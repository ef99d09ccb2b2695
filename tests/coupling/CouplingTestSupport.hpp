#pragma once
/// \file CouplingTestSupport.hpp
/// Header-only helpers of the fiber and coupling tests: fiber shapes and prescribed velocity
/// fields.

#include "core/Vec3.hpp"
#include "fibers/FiberKernels.hpp"
#include "fibers/FiberSet.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <cmath>
#include <functional>

namespace fibershear::test {

/// Places fiber f as a circular arc whose chords are exactly ds (so that it starts
/// inextensible in the discrete sense), centred at `center` (mean of the points), tangent
/// `t` at its middle and bending toward the unit normal `n` (t . n = 0), with curvature
/// `curvature` in 1/L (0: straight). Also sets previous_position = position (at rest).
inline void place_arc(FiberSet& fibers, int f, Vec3 center, Vec3 t, Vec3 n, double curvature) {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    std::vector<Vec3> pts(static_cast<std::size_t>(np));
    if (curvature == 0.0) {
        for (int p = 0; p < np; ++p) {
            pts[static_cast<std::size_t>(p)] = (p - 0.5 * (np - 1)) * ds * t;
        }
    } else {
        const double radius = 1.0 / curvature;
        const double step = 2.0 * std::asin(ds / (2.0 * radius));
        for (int p = 0; p < np; ++p) {
            const double angle = (p - 0.5 * (np - 1)) * step;
            pts[static_cast<std::size_t>(p)] =
                radius * std::sin(angle) * t + radius * (1.0 - std::cos(angle)) * n;
        }
    }
    Vec3 mean;
    for (const Vec3& p : pts) {
        mean += p;
    }
    mean = mean / np;
    for (int p = 0; p < np; ++p) {
        const Vec3 x = pts[static_cast<std::size_t>(p)] - mean + center;
        fibers.position.set(fibers.index(f, p), x);
        fibers.previous_position.set(fibers.index(f, p), x);
    }
}

/// Fills a staggered velocity field from a function of position, each component at its own
/// location (including ghost layers, which the coupling never reads).
inline void fill_velocity(const StaggeredGrid& grid, VectorField& u,
                          const std::function<Vec3(const Vec3&)>& velocity) {
    auto fill = [&](auto& field, Location loc, int component) {
        for (int k = -1; k <= field.nk(); ++k) {
            for (int j = -1; j <= field.nj(); ++j) {
                for (int i = -1; i <= field.ni(); ++i) {
                    const Vec3 x{grid.coordinate(loc, 0, i), grid.coordinate(loc, 1, j),
                                 grid.coordinate(loc, 2, k)};
                    field(i, j, k) = velocity(x)[component];
                }
            }
        }
    };
    fill(u.x, Location::FaceX, 0);
    fill(u.y, Location::FaceY, 1);
    fill(u.z, Location::FaceZ, 2);
}

/// Bending energy of fiber f, (B/2) sum |kappa|^2 ds.
inline double fiber_bending_energy(const FiberSet& fibers, int f, double bending) {
    const std::size_t b = fibers.index(f, 0);
    return bending_energy(fibers.points_per_fiber(), fibers.position.x.data() + b,
                          fibers.position.y.data() + b, fibers.position.z.data() + b,
                          fibers.segment_length(), bending);
}

/// Sum over the faces of a field (stored points only) times h^3.
template <Location Loc> double integrate(const StaggeredGrid& grid, const Field<Loc>& field) {
    double sum = 0.0;
    for (int k = 0; k < field.nk(); ++k) {
        for (int j = 0; j < field.nj(); ++j) {
            for (int i = 0; i < field.ni(); ++i) {
                sum += field(i, j, k);
            }
        }
    }
    const double h = grid.dx();
    return sum * h * h * h;
}

} // namespace fibershear::test
