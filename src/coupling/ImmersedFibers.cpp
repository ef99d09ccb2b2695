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
    }
    m_net_force = Vec3{};
}

void ImmersedFibers::advance(const VectorField& u, VectorField& body_force) {
    FiberSet& f = m_fibers;
    check_wall_clearance(m_grid, f);

    double t0 = omp_get_wtime();
    std::swap(f.previous_fluid_velocity, f.fluid_velocity);
    interpolate(m_grid, u, f.position, f.fluid_velocity);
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

    m_spreader.spread(f.position, f.coupling_force, m_weight, body_force);
    double t2 = omp_get_wtime();
    m_timers.spreading += t2 - t1;

    m_solver.step(f);
    m_timers.fiber_solve += omp_get_wtime() - t2;
}

} // namespace fibershear
