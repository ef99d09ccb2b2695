#pragma once
/// \file Periodic.hpp
/// The minimum image of the Couette cell's periodic directions (x and z; y is bounded by the
/// walls): the one kernel for the placement, the stress and the pair search.

#include "core/Vec3.hpp"

#include <cmath>

namespace fibershear {

/// The component `d` of a separation in a direction of period `period` brought to the
/// nearest image, in [-period/2, period/2]; `period` 0 means not periodic (d unchanged).
inline double minimum_image(double d, double period) {
    return period > 0.0 ? d - period * std::round(d / period) : d;
}

/// The separation `r` with its x and z components at their nearest images (periods lx, lz).
inline Vec3 minimum_image(Vec3 r, double lx, double lz) {
    r.x = minimum_image(r.x, lx);
    r.z = minimum_image(r.z, lz);
    return r;
}

} // namespace fibershear
