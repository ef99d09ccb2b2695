#pragma once
/// \file FiberSet.hpp
/// All fibers of a run as structure of arrays, contiguous over all fibers: point p of fiber f
/// is entry f * points_per_fiber() + p of every per-point array, so that loops over all points
/// vectorise and thread. Lengths are in L, velocities in gamma_dot L, forces per unit length in
/// the fiber equation's unit rho (pi d^2 / 4) gamma_dot^2 L (docs/design.md section 2).

#include "core/Vec3.hpp"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace fibershear {

/// Three per-point arrays: the x, y and z components of a quantity.
struct PointArrays {
    std::vector<double> x, y, z;

    void resize(std::size_t n) {
        x.assign(n, 0.0);
        y.assign(n, 0.0);
        z.assign(n, 0.0);
    }
    Vec3 get(std::size_t i) const { return {x[i], y[i], z[i]}; }
    void set(std::size_t i, const Vec3& v) {
        x[i] = v.x;
        y[i] = v.y;
        z[i] = v.z;
    }
    void add(std::size_t i, const Vec3& v) {
        x[i] += v.x;
        y[i] += v.y;
        z[i] += v.z;
    }
    void fill(double value) {
        std::fill(x.begin(), x.end(), value);
        std::fill(y.begin(), y.end(), value);
        std::fill(z.begin(), z.end(), value);
    }
};

/// The state of n fibers of N_p points each.
class FiberSet {
  public:
    FiberSet() = default;
    /// `fiber_count` fibers of `points_per_fiber` points (>= 3), all of length 1 (L).
    FiberSet(int fiber_count, int points_per_fiber);

    int count() const { return m_count; }
    int points_per_fiber() const { return m_points; }
    std::size_t total_points() const { return static_cast<std::size_t>(m_count) * m_points; }
    /// Index of point p of fiber f in the per-point arrays.
    std::size_t index(int fiber, int point) const {
        return static_cast<std::size_t>(fiber) * m_points + point;
    }
    /// Spacing of the Lagrangian points along the fiber, ds = 1 / (N_p - 1).
    double segment_length() const { return 1.0 / (m_points - 1); }

    /// Centre of mass of fiber f (the mean of its points, trapezoidal weights).
    Vec3 center(int fiber) const;
    /// End-to-end vector X_{N-1} - X_0 of fiber f.
    Vec3 end_to_end(int fiber) const;

    PointArrays position;                ///< X^n, [3 x total_points]
    PointArrays previous_position;       ///< X^(n-1)
    PointArrays velocity;                ///< U = (X^n - X^(n-1)) / dt
    PointArrays fluid_velocity;          ///< U_ib^n, the fluid velocity interpolated at the points
    PointArrays previous_fluid_velocity; ///< U_ib^(n-1), for the fluid acceleration term
                                         ///< (explicit scheme only)
    PointArrays coupling_force;          ///< F = (U - U_ib) / dt: force of the fiber on the fluid
    PointArrays interaction_force;       ///< F^f: lubrication + contact + wall, per unit length
    /// Torque of the fiber on the fluid at each point through the rotational coupling (the
    /// strength of the point's rotlet), in the fluid's unit rho gamma_dot^2 L^5; zero when off.
    PointArrays coupling_torque;
    /// Force per unit length of the rotational coupling as the fiber feels it (couples on the
    /// two points of each segment; zero when fibers.rotational_coupling is off). Recomputed
    /// every step before the fiber solve reads it, so not part of a checkpoint.
    PointArrays rotation_force;
    std::vector<double> tension; ///< T on the half-points, (N_p - 1) per fiber

  private:
    int m_count = 0;
    int m_points = 0;
};

} // namespace fibershear
