#pragma once
// Builders shared by the interactions tests: straight fibers and random configurations.

#include "core/Parameters.hpp"
#include "core/Vec3.hpp"
#include "fibers/FiberSet.hpp"

#include <cmath>
#include <random>

namespace fibershear::test {

/// Put fiber f straight through `center` along the unit vector `direction` (length 1).
inline void place_straight(FiberSet& fibers, int f, const Vec3& center, const Vec3& direction) {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    const Vec3 p = direction / norm(direction);
    for (int k = 0; k < np; ++k) {
        const Vec3 x = center + (k * ds - 0.5) * p;
        fibers.position.set(fibers.index(f, k), x);
        fibers.previous_position.set(fibers.index(f, k), x);
    }
}

/// Set the velocity of every point of fiber f.
inline void set_velocity(FiberSet& fibers, int f, const Vec3& v) {
    for (int k = 0; k < fibers.points_per_fiber(); ++k) {
        fibers.velocity.set(fibers.index(f, k), v);
    }
}

/// Random unit vector, isotropic.
inline Vec3 random_direction(std::mt19937_64& rng) {
    std::normal_distribution<double> g(0.0, 1.0);
    Vec3 v{g(rng), g(rng), g(rng)};
    return v / norm(v);
}

/// Nearly flow-aligned random direction (angle spread `spread` rad around x).
inline Vec3 aligned_direction(std::mt19937_64& rng, double spread) {
    std::normal_distribution<double> g(0.0, spread);
    Vec3 v{1.0, g(rng), g(rng)};
    return v / norm(v);
}

/// Parameters at the paper's defaults (Re 0.1, AR 16, 17 points, eps_r 0.05, K 100).
inline Parameters default_parameters() {
    return Parameters{};
}

/// Sum over all points of interaction_force times the length share: the total force.
inline Vec3 total_interaction_force(const FiberSet& fibers) {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    Vec3 sum;
    for (std::size_t i = 0; i < fibers.total_points(); ++i) {
        const int p = static_cast<int>(i % static_cast<std::size_t>(np));
        const double share = (p == 0 || p == np - 1) ? 0.5 * ds : ds;
        sum += share * fibers.interaction_force.get(i);
    }
    return sum;
}

} // namespace fibershear::test
