#pragma once
/// \file DenseSuspension.hpp
/// A dense suspension whose first 100 steps exercise lubrication, contact and friction: the
/// case of the thread-count and load-scale regression tests, and the comparisons they make.

#include "fibers/Placement.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <iomanip>
#include <sstream>
#include <string>

namespace fibershear::testing {

/// 2 x 1.5 x 1.5 L on 32 x 24 x 24 cells, phi = 0.15, AR 16, dt = 1e-4, Hertz K = 100 and
/// Brizmer friction: n = round(0.15 V / ((pi/4) / 16^2)) = 220 fibers. `contact_extra` is
/// TOML appended to the [contact] section (e.g. "load_scale = 8\n").
inline Parameters dense_case(double shear_rate = 10.0, const std::string& contact_extra = "") {
    std::ostringstream gamma;
    gamma << std::setprecision(17) << shear_rate;
    return parse_config("[flow]\nreynolds = 0.1\n"
                        "[domain]\nsize = [2.0, 1.5, 1.5]\ncells = [32, 24, 24]\n"
                        "[time]\ndt = 1e-4\nstrain = 0.01\n"
                        "[fibers]\nvolume_fraction = 0.15\naspect_ratio = 16\npoints = 17\n"
                        "bending_rigidity = 0.07\nseed = 3\n"
                        "[contact]\nshear_rate = " +
                        gamma.str() +
                        "\nroughness = 0.05\n"
                        "friction = \"load-dependent\"\nstiffness = 100\n" +
                        contact_extra);
}

/// The linear index of the first entry where a and b differ, or -1.
template <Location Loc> long first_difference(const Field<Loc>& a, const Field<Loc>& b) {
    for (int k = 0; k < a.nk(); ++k) {
        for (int j = 0; j < a.nj(); ++j) {
            for (int i = 0; i < a.ni(); ++i) {
                if (a(i, j, k) != b(i, j, k)) {
                    return (static_cast<long>(k) * a.nj() + j) * a.ni() + i;
                }
            }
        }
    }
    return -1;
}

/// The lattice placement keeps gaps of at least 0.43 d at phi = 0.15 in this box, and in 100
/// steps (strain 0.01) no pair comes within the lubrication range d/4. To exercise the
/// interactions, every fiber is moved rigidly towards the mid-plane, its centre's distance
/// from y = Ly/2 scaled by `squeeze`: the fibers then fill the middle 2/3 of the channel
/// (locally phi ~ 0.23), about 300 pairs are within d/4 and the closest start at about
/// 0.04 d, inside the roughness h_r = 0.05 d (a Hertz overlap of 0.2 h_r): contact and
/// friction run too. The fibers restart at the fluid velocity.
inline void squeeze_to_mid_plane(Model& model) {
    constexpr double squeeze = 0.655;
    FiberSet& fibers = model.suspension()->fibers();
    const double mid = 0.5 * model.grid().ly();
    const int np = fibers.points_per_fiber();
    for (int f = 0; f < fibers.count(); ++f) {
        const double shift = (squeeze - 1.0) * (fibers.center(f).y - mid);
        for (int p = 0; p < np; ++p) {
            const std::size_t q = fibers.index(f, p);
            fibers.position.set(q, fibers.position.get(q) + Vec3{0.0, shift, 0.0});
        }
    }
    const double d = model.parameters().fibers.diameter();
    const double h_r = model.parameters().contact.roughness * d;
    double closest = 1e30;
    for (int a = 0; a < fibers.count(); ++a) {
        for (int b = a + 1; b < fibers.count(); ++b) {
            closest = std::min(closest, placement_geometry::fiber_axis_distance(
                                            fibers, a, b, model.grid().lx(), model.grid().lz()));
        }
    }
    ASSERT_GE(closest - d, 0.5 * h_r) << "the squeeze made a deep overlap";
    ASSERT_LT(closest - d, 0.25 * d) << "the squeeze brought no pair into lubrication range";
    model.suspension()->initialize(model.flow().velocity());
}

/// Fiber points at which two runs' positions differ, and by how much at most (L).
struct PointDifference {
    long count = 0;
    double largest = 0.0;
};

inline PointDifference position_difference(const FiberSet& a, const FiberSet& b) {
    PointDifference out;
    for (std::size_t q = 0; q < a.total_points(); ++q) {
        const Vec3 d = a.position.get(q) - b.position.get(q);
        if (!(d.x == 0.0 && d.y == 0.0 && d.z == 0.0)) {
            ++out.count;
            out.largest = std::max(out.largest, norm(d));
        }
    }
    return out;
}

} // namespace fibershear::testing
