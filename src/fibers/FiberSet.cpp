#include "fibers/FiberSet.hpp"

#include <stdexcept>

namespace fibershear {

FiberSet::FiberSet(int fiber_count, int points_per_fiber)
    : m_count(fiber_count), m_points(points_per_fiber) {
    if (fiber_count < 0 || points_per_fiber < 3) {
        throw std::invalid_argument("FiberSet: need fiber_count >= 0 and points_per_fiber >= 3");
    }
    const std::size_t n = total_points();
    position.resize(n);
    previous_position.resize(n);
    velocity.resize(n);
    fluid_velocity.resize(n);
    previous_fluid_velocity.resize(n);
    coupling_force.resize(n);
    interaction_force.resize(n);
    rotation_force.resize(n);
    coupling_torque.resize(n);
    tension.assign(static_cast<std::size_t>(fiber_count) * (points_per_fiber - 1), 0.0);
}

Vec3 FiberSet::center(int fiber) const {
    // Trapezoidal rule over s in [0, 1]: end points carry half weight.
    Vec3 sum;
    for (int p = 0; p < m_points; ++p) {
        const double w = (p == 0 || p == m_points - 1) ? 0.5 : 1.0;
        sum += w * position.get(index(fiber, p));
    }
    return sum * segment_length();
}

Vec3 FiberSet::end_to_end(int fiber) const {
    return position.get(index(fiber, m_points - 1)) - position.get(index(fiber, 0));
}

} // namespace fibershear
