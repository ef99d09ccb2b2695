#include "coupling/ImmersedFibers.hpp"

#include "fibers/FiberKernels.hpp"

#include <omp.h>

#include <stdexcept>

namespace fibershear {

ImmersedFibers::ImmersedFibers(const StaggeredGrid& grid, FiberSet& fibers,
                               const FiberParams& params, double reynolds, double dt)
    : m_grid(grid), m_fibers(fibers), m_dt(dt),
      m_solver(params.points, bending_coefficient(params.bending_rigidity, params.slenderness(),
                                                  reynolds),
               dt),
      m_spreader(grid) {
    m_relaxation = params.rotational_coupling;
    m_rotational = m_relaxation > 0.0;
    if (fibers.points_per_fiber() != params.points) {
        throw std::invalid_argument("ImmersedFibers: fibers.points differs from the FiberSet's");
    }
    const int np = fibers.points_per_fiber();
    const double factor = params.section() * fibers.segment_length();
    m_weight.resize(fibers.total_points());
    for (int f = 0; f < fibers.count(); ++f) {
        for (int p = 0; p < np; ++p) {
            m_weight[fibers.index(f, p)] = factor * point_weight(p, np);
        }
    }
    if (m_rotational) {
        m_fluid_rotation.resize(fibers.total_points());
    }
}

void ImmersedFibers::initialize(const VectorField& u) {
    check_wall_clearance(m_grid, m_fibers);
    interpolate(m_grid, u, m_fibers.position, m_fibers.fluid_velocity);
    FiberSet& f = m_fibers;
    const long n = static_cast<long>(f.total_points());
#pragma omp parallel for schedule(static)
    for (long q = 0; q < n; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const Vec3 ub = f.fluid_velocity.get(p);
        f.previous_fluid_velocity.set(p, ub);
        f.velocity.set(p, ub);
        f.previous_position.set(p, f.position.get(p) - m_dt * ub);
        f.coupling_force.set(p, Vec3{});
        f.rotation_force.set(p, Vec3{});
        f.coupling_torque.set(p, Vec3{});
    }
    m_net_force = Vec3{};
}

void ImmersedFibers::advance(const VectorField& u, VectorField& body_force) {
    FiberSet& f = m_fibers;
    check_wall_clearance(m_grid, f);

    double t0 = omp_get_wtime();
    std::swap(f.previous_fluid_velocity, f.fluid_velocity);
    if (m_rotational) {
        interpolate_with_rotation(m_grid, u, f.position, f.fluid_velocity, m_fluid_rotation);
    } else {
        interpolate(m_grid, u, f.position, f.fluid_velocity);
    }
    const long n = static_cast<long>(f.total_points());
    const double inv_dt = 1.0 / m_dt;
    double fx = 0.0, fy = 0.0, fz = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : fx, fy, fz)
    for (long q = 0; q < n; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const Vec3 force = (f.velocity.get(p) - f.fluid_velocity.get(p)) * inv_dt;
        f.coupling_force.set(p, force);
        fx += m_weight[p] * force.x;
        fy += m_weight[p] * force.y;
        fz += m_weight[p] * force.z;
    }
    m_net_force = {fx, fy, fz};
    double t1 = omp_get_wtime();
    m_timers.interpolation += t1 - t0;

    if (m_rotational) {
        rotational_coupling();
    }
    double t1r = omp_get_wtime();
    m_timers.interpolation += t1r - t1;

    m_spreader.spread(f.position, f.coupling_force, m_weight, body_force,
                      m_rotational ? &f.coupling_torque : nullptr);
    double t2 = omp_get_wtime();
    m_timers.spreading += t2 - t1r;

    m_solver.step(f);
    m_timers.fiber_solve += omp_get_wtime() - t2;
}

void ImmersedFibers::rotational_coupling() {
    FiberSet& f = m_fibers;
    const int np = f.points_per_fiber();
    const int count = f.count();
    const double ds = f.segment_length();
    const double inv_dt = 1.0 / m_dt;
    const double beta = m_relaxation;
#pragma omp parallel for schedule(static)
    for (int fiber = 0; fiber < count; ++fiber) {
        const std::size_t base = f.index(fiber, 0);
        for (int p = 0; p < np; ++p) {
            f.coupling_torque.set(base + static_cast<std::size_t>(p), Vec3{});
            f.rotation_force.set(base + static_cast<std::size_t>(p), Vec3{});
        }
        for (int k = 0; k + 1 < np; ++k) {
            const std::size_t a = base + static_cast<std::size_t>(k);
            const std::size_t b = a + 1;
            const Vec3 d = f.position.get(b) - f.position.get(a);
            const double length = norm(d);
            const Vec3 t = d / length;
            // The segment's angular velocity (across it; no twist) and the fluid's at its
            // midpoint, the mean of the two points' (1/2) curl u without its twist part.
            const Vec3 spin = cross(t, f.velocity.get(b) - f.velocity.get(a)) / length;
            const Vec3 fluid = 0.5 * (m_fluid_rotation.get(a) + m_fluid_rotation.get(b));
            const Vec3 slip = spin - fluid + dot(fluid, t) * t;
            // Torque on the fluid N = c slip / dt; c relaxes a beta share of the slip in one
            // step through the fiber's couple: ma mb / (ma + mb) ds^2 is the segment's
            // moment of inertia about its midpoint (two masses ds apart).
            const double ma = m_weight[a], mb = m_weight[b];
            const double inertia = ma * mb / (ma + mb) * ds * ds;
            const Vec3 torque = (beta * inertia * inv_dt) * slip;
            // Half at each point (the adjoint of the midpoint mean above).
            f.coupling_torque.set(a, f.coupling_torque.get(a) + 0.5 * torque);
            f.coupling_torque.set(b, f.coupling_torque.get(b) + 0.5 * torque);
            // The fiber feels -N as the couple +Q at b, -Q at a: length t x Q = -N.
            const Vec3 couple = cross(t, torque) / length;
            f.rotation_force.set(b, f.rotation_force.get(b) + couple / mb);
            f.rotation_force.set(a, f.rotation_force.get(a) - couple / ma);
        }
    }
}

} // namespace fibershear
