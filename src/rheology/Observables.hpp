#pragma once
/// \file Observables.hpp
/// Microstructure statistics of one output step (DESIGN.md section 4, points 6 and 8;
/// docs/rheology.md): mean end-to-end distance, mean orbit constant, and contact statistics
/// from the pair records.

#include "core/Vec3.hpp"
#include "fibers/FiberSet.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace fibershear {

/// Cox (1971) equivalent ellipsoid aspect ratio of a cylinder of aspect ratio `aspect_ratio`
/// (> 1): r_e = 1.24 AR / sqrt(ln AR), the large-AR slender-body result that sets the Jeffery
/// period of a rigid rod. 11.92 at AR = 16. Our choice of AR_e for the orbit constant.
double cox_equivalent_aspect_ratio(double aspect_ratio);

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

/// Contact statistics of one step.
struct ContactStatistics {
    std::size_t contacts = 0;      ///< records with in_contact
    double mu_avg = 0.0;           ///< mean mu over active contacts; 0 when there are none
    double friction_ratio = 0.0;   ///< sum |F_t| / sum |F_n| over active contacts; 0 if none
    double contacts_per_fiber = 0.0; ///< 2 contacts / n: each contact touches two fibers
    double max_overlap = 0.0;      ///< max overlap over all records (PairForce's unit, d), >= 0
};

/// Statistics from pair records with fields `in_contact`, `mu`, `normal_force`,
/// `tangential_force` and `overlap` (interactions/PairForce.hpp). `fiber_count` is n.
template <class PairRange>
ContactStatistics contact_statistics(const PairRange& pairs, int fiber_count) {
    ContactStatistics s;
    double mu_sum = 0.0;
    double normal_sum = 0.0;
    double tangential_sum = 0.0;
    for (const auto& pair : pairs) {
        s.max_overlap = std::max(s.max_overlap, static_cast<double>(pair.overlap));
        if (!pair.in_contact) {
            continue;
        }
        ++s.contacts;
        mu_sum += pair.mu;
        normal_sum += std::abs(pair.normal_force);
        tangential_sum += std::abs(pair.tangential_force);
    }
    if (s.contacts > 0) {
        s.mu_avg = mu_sum / static_cast<double>(s.contacts);
    }
    if (normal_sum > 0.0) {
        s.friction_ratio = tangential_sum / normal_sum;
    }
    if (fiber_count > 0) {
        s.contacts_per_fiber = 2.0 * static_cast<double>(s.contacts) / fiber_count;
    }
    return s;
}

} // namespace fibershear
