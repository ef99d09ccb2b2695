#pragma once
/// \file Microstructure.hpp
/// Microstructure statistics of one output step (docs/design.md section 4 point 8;
/// docs/rheology.md): mean end-to-end distance and mean orbit constant. The contact
/// statistics (section 4 point 6) are `Interactions::diagnostics`.

#include "core/Vec3.hpp"
#include "fibers/FiberSet.hpp"

#include "fibers/FiberKernels.hpp"

#include <cmath>

namespace fibershear {

// cox_equivalent_aspect_ratio: fibers/FiberKernels.hpp.

/// Orbit-constant kernel (seed paper; reference/benchmarks.md): for a unit vector p,
/// C = |tan theta_z| (r_e^2 cos^2 theta_y + sin^2 theta_y)^(1/2) / r_e with theta_z the angle
/// from z and theta_y the angle of the x-y projection from y, which reduces to
/// C = sqrt(r_e^2 p_y^2 + p_x^2) / (r_e |p_z|); returns C_b = C / (1 + C) in [0, 1], written
/// without division so that p along z gives 0 and p in the x-y plane gives 1. Even in p.
inline double orbit_constant_b(const Vec3& p, double equivalent_aspect_ratio) {
    const double in_plane =
        std::sqrt(equivalent_aspect_ratio * equivalent_aspect_ratio * p.y * p.y + p.x * p.x);
    const double out_of_plane = equivalent_aspect_ratio * std::abs(p.z);
    return in_plane / (in_plane + out_of_plane);
}

/// Mean |X_{N-1} - X_0| / L over all fibers (1 for straight fibers; 0 for an empty set).
/// Assumes fiber points are stored contiguously (not wrapped point by point).
double mean_end_to_end(const FiberSet& fibers);

/// Mean C_b over all fibers, p the end-to-end unit vector (0 for an empty set).
double mean_orbit_constant(const FiberSet& fibers, double equivalent_aspect_ratio);

} // namespace fibershear
