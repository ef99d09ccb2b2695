#include "coupling/ImmersedFibers.hpp"

#include "coupling/DeltaKernel.hpp"
#include "fibers/FiberKernels.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fibershear {

namespace {

/// The safety factor c of the local mobility (docs/fibers.md, "The implicit coupling"): the
/// implicit scheme's fiber solve takes the fluid's response at a point to be c times the row
/// sum of the kernel overlaps of an isolated straight fiber, so that its per-step correction
/// stays stable (it needs the true response below 4/3 of the modelled one) where the kernels
/// of up to about 2.7 fibers overlap (bundles, contacts); the converged state does not depend
/// on c, only how fast a change of the loads is taken up (about 1 - 1/(2c) per step).
constexpr double local_mobility_safety = 2.0;

/// The kernel's 1-D overlap sum_i phi(i - a) phi(i - a - r) (grid units), averaged over the
/// sub-grid offset a: the correlation of two kernels r grid spacings apart.
double kernel_overlap(double r) {
    const int samples = 64;
    double total = 0.0;
    for (int s = 0; s < samples; ++s) {
        const double a = (s + 0.5) / samples;
        double sum = 0.0;
        for (int i = -3; i <= static_cast<int>(std::ceil(r)) + 3; ++i) {
            sum += roma_kernel(i - a) * roma_kernel(i - a - r);
        }
        total += sum;
    }
    return total / samples;
}

/// The local fluid mass of every point of a fiber (docs/fibers.md): 1 / (c a_p), with a_p the
/// row sum sum_q h^3 sum_faces delta_p delta_q of a straight fiber along a grid axis (its
/// transverse factor (sum phi^2)^2 = 1/4 exactly), in units of the fiber's mass per point
/// (pi/4) r_p^2 ds.
std::vector<double> fluid_mass_per_point(int points, double ds, double h, double section) {
    std::vector<double> mass(static_cast<std::size_t>(points));
    for (int p = 0; p < points; ++p) {
        double row = 0.0;
        for (int q = 0; q < points; ++q) {
            const double r = std::abs(p - q) * ds / h;
            if (r < 3.0) {
                row += 0.25 * kernel_overlap(r) / (h * h * h);
            }
        }
        mass[static_cast<std::size_t>(p)] = 1.0 / (local_mobility_safety * row * section * ds);
    }
    return mass;
}

FiberSolver make_solver(const FiberParams& params, double reynolds, double dt,
                        CouplingScheme scheme, const std::vector<double>& fluid_mass) {
    const double bending =
        bending_coefficient(params.bending_rigidity, params.slenderness(), reynolds);
    if (scheme == CouplingScheme::implicit) {
        return FiberSolver(params.points, bending, dt, fluid_mass);
    }
    return FiberSolver(params.points, bending, dt);
}

} // namespace

ImmersedFibers::ImmersedFibers(const StaggeredGrid& grid, FiberSet& fibers,
                               const FiberParams& params, double reynolds, double dt,
                               CouplingScheme scheme, int substeps)
    : m_grid(grid), m_fibers(fibers), m_dt(dt), m_scheme(scheme), m_substeps(substeps),
      m_fluid_mass(scheme == CouplingScheme::implicit
                       ? fluid_mass_per_point(params.points, params.segment_length(), grid.dx(),
                                              params.section())
                       : std::vector<double>{}),
      m_solver(make_solver(params, reynolds, dt / std::max(substeps, 1), scheme, m_fluid_mass)),
      m_spreader(grid) {
    if (substeps < 1 || (substeps > 1 && scheme != CouplingScheme::implicit)) {
        throw std::invalid_argument(
            "ImmersedFibers: substeps must be >= 1, and 1 with the explicit scheme");
    }
    // The implicit scheme's rod rotation (thickness_correction): Jeffery's lambda for Cox's
    // equivalent aspect ratio of the fiber.
    if (scheme == CouplingScheme::implicit && params.rotational_coupling > 0.0) {
        const double r = cox_equivalent_aspect_ratio(params.aspect_ratio);
        m_jeffery_lambda = (r * r - 1.0) / (r * r + 1.0);
    }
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
    m_force_increment.resize(fibers.total_points());
}

void ImmersedFibers::share_over(const FiberSlabs* slabs) {
    if (slabs != nullptr && (m_scheme != CouplingScheme::implicit || m_substeps != 1)) {
        throw std::logic_error(
            "ImmersedFibers::share_over: the implicit scheme only, without sub-steps");
    }
    m_slabs = slabs;
    if (slabs == nullptr) {
        return;
    }
    m_cell_owner.assign(static_cast<std::size_t>(m_grid.nz()), 0);
    for (int r = 0; r < slabs->size(); ++r) {
        const ZCells cells = slabs->slab(r);
        for (int k = cells.begin; k < cells.end; ++k) {
            m_cell_owner[static_cast<std::size_t>(k)] = r;
        }
    }
    m_slip_spread = std::make_unique<Spreader>(m_grid);
}

int ImmersedFibers::owner(int fiber) const {
    if (m_slabs == nullptr) {
        return 0;
    }
    const double lz = m_grid.lz();
    double z = m_fibers.center(fiber).z;
    z -= lz * std::floor(z / lz);
    const int cell = std::clamp(static_cast<int>(std::floor(z / m_grid.dx())), 0, m_grid.nz() - 1);
    return m_cell_owner[static_cast<std::size_t>(cell)];
}

void ImmersedFibers::gather_by_slab(const Spreader& spreader, std::size_t per) const {
    // Every rank knows which points each rank sends (those of its slab's z cells, in the
    // bucket order every rank has located), so no indices and no counts travel.
    const int ranks = m_slabs->size();
    m_share_counts.resize(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
        m_share_counts[static_cast<std::size_t>(r)] =
            static_cast<int>(per * spreader.points_in(m_slabs->slab(r)).size());
    }
    m_slabs->all_gather(m_share_buffer, m_share_counts, m_gathered);
}

void ImmersedFibers::share_points(const Spreader& spreader, PointArrays& a, PointArrays* b) {
    const std::size_t per = b != nullptr ? 6 : 3;
    const int me = m_slabs->rank();
    std::vector<double>& mine = m_share_buffer; // kept: no allocation once it has grown
    mine.clear();
    for (const std::size_t p : spreader.points_in(m_slabs->slab(me))) {
        mine.insert(mine.end(), {a.x[p], a.y[p], a.z[p]});
        if (b != nullptr) {
            mine.insert(mine.end(), {b->x[p], b->y[p], b->z[p]});
        }
    }
    gather_by_slab(spreader, per);
    std::size_t e = 0;
    for (int r = 0; r < m_slabs->size(); ++r) {
        const std::span<const std::size_t> points = spreader.points_in(m_slabs->slab(r));
        if (r == me) {
            e += per * points.size();
            continue;
        }
        for (const std::size_t p : points) {
            a.set(p, {m_gathered[e], m_gathered[e + 1], m_gathered[e + 2]});
            if (b != nullptr) {
                b->set(p, {m_gathered[e + 3], m_gathered[e + 4], m_gathered[e + 5]});
            }
            e += per;
        }
    }
}

void ImmersedFibers::assign_owners() {
    // Owner by the centre at X^n, which every rank holds alike: a counting sort of the
    // fibers by owner, in fiber order within each rank.
    const FiberSet& f = m_fibers;
    const int ranks = m_slabs->size();
    m_fiber_owner.resize(static_cast<std::size_t>(f.count()));
    m_owner_start.assign(static_cast<std::size_t>(ranks) + 1, 0);
    for (int fiber = 0; fiber < f.count(); ++fiber) {
        const int r = owner(fiber);
        m_fiber_owner[static_cast<std::size_t>(fiber)] = r;
        ++m_owner_start[static_cast<std::size_t>(r) + 1];
    }
    for (std::size_t r = 1; r < m_owner_start.size(); ++r) {
        m_owner_start[r] += m_owner_start[r - 1];
    }
    m_by_owner.resize(static_cast<std::size_t>(f.count()));
    m_owner_fill.assign(m_owner_start.begin(), m_owner_start.end() - 1);
    for (int fiber = 0; fiber < f.count(); ++fiber) {
        const auto r = static_cast<std::size_t>(m_fiber_owner[static_cast<std::size_t>(fiber)]);
        m_by_owner[m_owner_fill[r]++] = fiber;
    }
    const auto me = static_cast<std::size_t>(m_slabs->rank());
    m_owned.assign(m_by_owner.begin() + static_cast<std::ptrdiff_t>(m_owner_start[me]),
                   m_by_owner.begin() + static_cast<std::ptrdiff_t>(m_owner_start[me + 1]));
}

void ImmersedFibers::share_solved_fibers() {
    // The owners send each fiber's new position, force increment and tensions, nothing else:
    // every rank holds X^n, so that the previous position (X^n) and the velocity
    // (X^(n+1) - X^n) / dt follow as the solver forms them, bit for bit, and the fluid
    // velocity (J u* with the rod rotation) is every rank's already.
    FiberSet& f = m_fibers;
    const int np = f.points_per_fiber();
    const auto nt = static_cast<std::size_t>(np - 1); // tensions per fiber
    const std::size_t per = 6 * static_cast<std::size_t>(np) + nt;
    const int me = m_slabs->rank();
    std::vector<double>& mine = m_share_buffer;
    mine.clear();
    for (const int fiber : m_owned) {
        for (int q = 0; q < np; ++q) {
            const std::size_t k = f.index(fiber, q);
            mine.insert(mine.end(),
                        {f.position.x[k], f.position.y[k], f.position.z[k], m_force_increment.x[k],
                         m_force_increment.y[k], m_force_increment.z[k]});
        }
        const auto t0 = static_cast<std::size_t>(fiber) * nt;
        mine.insert(mine.end(), f.tension.begin() + static_cast<std::ptrdiff_t>(t0),
                    f.tension.begin() + static_cast<std::ptrdiff_t>(t0 + nt));
    }
    const int ranks = m_slabs->size();
    m_share_counts.resize(static_cast<std::size_t>(ranks));
    for (std::size_t r = 0; r < static_cast<std::size_t>(ranks); ++r) {
        m_share_counts[r] = static_cast<int>(per * (m_owner_start[r + 1] - m_owner_start[r]));
    }
    m_slabs->all_gather(mine, m_share_counts, m_gathered);
    const double inv_dt = 1.0 / m_solver.dt();
    const auto own_first = m_owner_start[static_cast<std::size_t>(me)];
    const auto own_last = m_owner_start[static_cast<std::size_t>(me) + 1];
    const long count = static_cast<long>(m_by_owner.size());
#pragma omp parallel for schedule(static)
    for (long e = 0; e < count; ++e) {
        const auto slot = static_cast<std::size_t>(e);
        if (slot >= own_first && slot < own_last) {
            continue; // this rank's own fibers: solved here
        }
        const int fiber = m_by_owner[slot];
        std::size_t v = slot * per;
        for (int q = 0; q < np; ++q) {
            const std::size_t k = f.index(fiber, q);
            const Vec3 now = f.position.get(k);
            const Vec3 next{m_gathered[v], m_gathered[v + 1], m_gathered[v + 2]};
            f.previous_position.set(k, now);
            f.position.set(k, next);
            f.velocity.set(k, {(next.x - now.x) * inv_dt, (next.y - now.y) * inv_dt,
                               (next.z - now.z) * inv_dt});
            m_force_increment.set(k, {m_gathered[v + 3], m_gathered[v + 4], m_gathered[v + 5]});
            v += 6;
        }
        std::copy(m_gathered.begin() + static_cast<std::ptrdiff_t>(v),
                  m_gathered.begin() + static_cast<std::ptrdiff_t>(v + nt),
                  f.tension.begin() +
                      static_cast<std::ptrdiff_t>(static_cast<std::size_t>(fiber) * nt));
    }
}

void ImmersedFibers::initialize(const VectorField& u) {
    check_wall_clearance(m_grid, m_fibers);
    if (m_slabs != nullptr) {
        // The points of this rank's z cells from the velocity around its slab, then everyone's.
        const ZCells mine = m_slabs->slab(m_slabs->rank());
        m_spreader.locate(m_fibers.position, false);
        m_slabs->fill_window(PredictionView(u), m_window);
        m_spreader.interpolate_window(m_window, mine, m_fibers.fluid_velocity, nullptr);
        share_points(m_spreader, m_fibers.fluid_velocity, nullptr);
    } else {
        interpolate(m_grid, u, m_fibers.position, m_fibers.fluid_velocity);
    }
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
    if (m_scheme != CouplingScheme::explicit_) {
        throw std::logic_error("ImmersedFibers::advance: not the explicit scheme");
    }
    FiberSet& f = m_fibers;
    check_wall_clearance(m_grid, f);

    double t0 = omp_get_wtime();
    std::swap(f.previous_fluid_velocity, f.fluid_velocity);
    // One stencil per point at X^n for the interpolation and the spreading.
    m_spreader.locate(f.position, m_rotational);
    m_timers.stencils += omp_get_wtime() - t0;
    interpolate_located(PredictionView(u));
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

    m_spreader.spread(f.coupling_force, m_weight, body_force,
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

void ImmersedFibers::interpolate_located(const PredictionView& u) {
    FiberSet& f = m_fibers;
    if (m_slabs != nullptr) {
        const ZCells mine = m_slabs->slab(m_slabs->rank());
        PointArrays* rotation = m_rotational ? &m_fluid_rotation : nullptr;
        m_slabs->fill_window(u, m_window);
        m_spreader.interpolate_window(m_window, mine, f.fluid_velocity, rotation);
        share_points(m_spreader, f.fluid_velocity, rotation);
        return;
    }
    if (m_rotational) {
        m_spreader.interpolate_with_rotation(u, f.fluid_velocity, m_fluid_rotation);
    } else {
        m_spreader.interpolate(u, f.fluid_velocity);
    }
}

void ImmersedFibers::spread_prediction_force(VectorField& body_force) {
    if (m_scheme != CouplingScheme::implicit) {
        throw std::logic_error("ImmersedFibers::spread_prediction_force: not the implicit scheme");
    }
    FiberSet& f = m_fibers;
    check_wall_clearance(m_grid, f);
    const double t0 = omp_get_wtime();
    // The stencils at X^n, for this spread, the interpolation of u* and the increment's spread.
    m_spreader.locate(f.position, m_rotational);
    m_located = true;
    m_timers.stencils += omp_get_wtime() - t0;
    if (m_slabs != nullptr) {
        m_spreader.spread_slab(f.coupling_force, m_weight, body_force,
                               m_slabs->slab(m_slabs->rank()));
    } else {
        m_spreader.spread(f.coupling_force, m_weight, body_force);
    }
    m_timers.spreading += omp_get_wtime() - t0;
}

void ImmersedFibers::correct(const PredictionTarget& prediction, double scale) {
    const double t2 = solve_against(prediction.layout());
    if (m_slabs != nullptr) {
        m_spreader.add_slab(m_force_increment, m_weight, scale, prediction,
                            m_slabs->slab(m_slabs->rank()));
    } else {
        m_spreader.add(m_force_increment, m_weight, scale, prediction);
    }
    m_timers.spreading += omp_get_wtime() - t2;
}

void ImmersedFibers::correct(const PredictionView& prediction, VectorField& correction) {
    const double t2 = solve_against(prediction);
    if (m_slabs != nullptr) {
        m_spreader.spread_slab(m_force_increment, m_weight, correction,
                               m_slabs->slab(m_slabs->rank()));
    } else {
        m_spreader.spread(m_force_increment, m_weight, correction);
    }
    m_timers.spreading += omp_get_wtime() - t2;
}

double ImmersedFibers::solve_against(const PredictionView& prediction) {
    if (m_scheme != CouplingScheme::implicit) {
        throw std::logic_error("ImmersedFibers::correct: not the implicit scheme");
    }
    if (!m_located) {
        throw std::logic_error("ImmersedFibers::correct: without spread_prediction_force first");
    }
    m_located = false;
    FiberSet& f = m_fibers;
    const double t0 = omp_get_wtime();
    interpolate_located(prediction);
    if (m_slabs != nullptr) {
        // The fibers this rank solves: those whose centre at X^n is in its slab.
        assign_owners();
    }
    if (m_rotational) {
        // Every fiber on every rank (each rank has every point's J u* and rotation): the
        // corrected fluid velocity is then every rank's without being sent.
        thickness_correction();
    }
    const double t1 = omp_get_wtime();
    m_timers.interpolation += t1 - t0;

    // The fiber solve moves the points to X^(n+1); the increments go to the fluid at X^n,
    // where the stencils were located (previous_position is X^n, bit for bit).
    if (m_slabs != nullptr) {
        // Sub-steps are refused on several ranks (Model::refuse_fibers_on_ranks).
        m_solver.step_massless(f, f.fluid_velocity, m_force_increment, m_owned);
        m_shared_inextensibility = m_slabs->max(m_solver.inextensibility_error());
        share_solved_fibers();
        m_timers.fiber_solve += omp_get_wtime() - t1;
    } else if (m_substeps == 1) {
        m_solver.step_massless(f, f.fluid_velocity, m_force_increment);
        m_timers.fiber_solve += omp_get_wtime() - t1;
    } else {
        solve_in_substeps();
    }
    const double t2 = omp_get_wtime();

    const long n = static_cast<long>(f.total_points());
    double fx = 0.0, fy = 0.0, fz = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : fx, fy, fz)
    for (long q = 0; q < n; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        f.coupling_force.add(p, m_force_increment.get(p));
        fx += m_weight[p] * f.coupling_force.x[p];
        fy += m_weight[p] * f.coupling_force.y[p];
        fz += m_weight[p] * f.coupling_force.z[p];
    }
    m_net_force = {fx, fy, fz};
    return t2;
}

void ImmersedFibers::solve_in_substeps() {
    if (!m_substep_interactions) {
        throw std::logic_error("ImmersedFibers: sub-steps without set_substep_interactions");
    }
    FiberSet& f = m_fibers;
    const std::size_t n = f.total_points();
    if (m_step_start.x.size() != n) {
        m_step_start.resize(n);
        m_lump_velocity.resize(n);
        m_substep_increment.resize(n);
        m_force_increment.resize(n);
    }
    const long count = static_cast<long>(n);
    // Each point's local fluid starts at the (rod-rotated) prediction J u* and takes up each
    // sub-step's increment: its velocity after a sub-step is the point's, (X^(s+1) - X^s) / dt_s
    // (FiberSolver::step_massless). The fluid receives the mean increment over the step.
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        m_step_start.set(p, f.position.get(p));
        m_lump_velocity.set(p, f.fluid_velocity.get(p));
        m_force_increment.set(p, Vec3{});
    }
    const double sub_dt = m_solver.dt();
    for (int s = 0; s < m_substeps; ++s) {
        if (s > 0) {
            m_substep_interactions(sub_dt, m_lump_velocity);
        }
        const double t0 = omp_get_wtime();
        m_solver.step_massless(f, m_lump_velocity, m_substep_increment);
#pragma omp parallel for schedule(static)
        for (long q = 0; q < count; ++q) {
            const std::size_t p = static_cast<std::size_t>(q);
            m_force_increment.add(p, m_substep_increment.get(p));
            m_lump_velocity.set(p, f.velocity.get(p));
        }
        m_timers.fiber_solve += omp_get_wtime() - t0;
    }
    const double t0 = omp_get_wtime();
    const double inv_m = 1.0 / m_substeps;
    const double inv_dt = 1.0 / m_dt;
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        m_force_increment.set(p, inv_m * m_force_increment.get(p));
        f.previous_position.set(p, m_step_start.get(p));
        f.velocity.set(p, inv_dt * (f.position.get(p) - m_step_start.get(p)));
    }
    m_timers.fiber_solve += omp_get_wtime() - t0;
}

void ImmersedFibers::thickness_correction() {
    FiberSet& f = m_fibers;
    const int np = f.points_per_fiber();
    const int count = f.count();
    const double ds = f.segment_length();
    const double shortfall = 1.0 - m_jeffery_lambda;
#pragma omp parallel for schedule(static)
    for (int e = 0; e < count; ++e) {
        const std::size_t base = f.index(e, 0);
        // The fiber's axis p (end to end) and centre, and the rigid rotation of the predicted
        // flow at its points about the centre, across p: omega_line = p x sum w s (U - U_c) /
        // sum w s^2 (s the distance along p), the rotation of the material line.
        Vec3 centre{};
        Vec3 mean_velocity{};
        Vec3 mean_rotation{};
        double total = 0.0;
        for (int q = 0; q < np; ++q) {
            const std::size_t k = base + static_cast<std::size_t>(q);
            const double w = point_weight(q, np) * ds;
            centre += w * f.position.get(k);
            mean_velocity += w * f.fluid_velocity.get(k);
            mean_rotation += w * m_fluid_rotation.get(k);
            total += w;
        }
        centre = centre / total;
        mean_velocity = mean_velocity / total;
        mean_rotation = mean_rotation / total;
        Vec3 axis = f.position.get(base + static_cast<std::size_t>(np - 1)) - f.position.get(base);
        axis = axis / norm(axis);
        Vec3 moment{};
        double inertia = 0.0;
        for (int q = 0; q < np; ++q) {
            const std::size_t k = base + static_cast<std::size_t>(q);
            const double w = point_weight(q, np) * ds;
            const double s = dot(f.position.get(k) - centre, axis);
            moment += (w * s) * (f.fluid_velocity.get(k) - mean_velocity);
            inertia += w * s * s;
        }
        const Vec3 line = cross(axis, moment) / inertia;
        // The strain's share of it: the material line turns at Omega + (E p - (p E p) p), a
        // rod of equivalent aspect ratio r_e at Omega + lambda (E p - (p E p) p) (Jeffery
        // 1922), lambda = (r_e^2 - 1)/(r_e^2 + 1). The points are given the rod's rotation.
        const Vec3 fluid = mean_rotation - dot(mean_rotation, axis) * axis;
        const Vec3 strain = line - fluid;
        const Vec3 correction = -shortfall * strain;
        for (int q = 0; q < np; ++q) {
            const std::size_t k = base + static_cast<std::size_t>(q);
            f.fluid_velocity.add(k, cross(correction, f.position.get(k) - centre));
        }
    }
}

ImmersedFibers::Slip ImmersedFibers::slip(const VectorField& u) const {
    const FiberSet& f = m_fibers;
    PointArrays& at_points = m_slip_scratch;
    const PointArrays& where =
        m_scheme == CouplingScheme::implicit ? f.previous_position : f.position;
    if (m_slabs != nullptr) {
        // Each rank's points, then every |U - J u| on every rank, summed in point order.
        const ZCells mine = m_slabs->slab(m_slabs->rank());
        m_slip_spread->locate(where, false);
        m_slabs->fill_window(PredictionView(u), m_window);
        m_slip_spread->interpolate_window(m_window, mine, at_points, nullptr);
        m_share_buffer.clear();
        for (const std::size_t p : m_slip_spread->points_in(mine)) {
            m_share_buffer.push_back(norm(f.velocity.get(p) - at_points.get(p)));
        }
        gather_by_slab(*m_slip_spread, 1);
        std::vector<double>& slip = m_slip_norms;
        slip.assign(f.total_points(), 0.0);
        std::size_t e = 0;
        for (int r = 0; r < m_slabs->size(); ++r) {
            for (const std::size_t p : m_slip_spread->points_in(m_slabs->slab(r))) {
                slip[p] = m_gathered[e++];
            }
        }
        return slip_of(m_slip_norms, where);
    }
    interpolate(m_grid, u, where, at_points);
    const long n = static_cast<long>(f.total_points());
    m_slip_norms.resize(f.total_points());
#pragma omp parallel for schedule(static)
    for (long q = 0; q < n; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        m_slip_norms[p] = norm(f.velocity.get(p) - at_points.get(p));
    }
    return slip_of(m_slip_norms, where);
}

ImmersedFibers::Slip ImmersedFibers::slip_of(const std::vector<double>& norms,
                                             const PointArrays& where) {
    // In point order, so that the sum and the worst point do not depend on the threads or
    // the ranks.
    Slip out;
    double sum = 0.0;
    for (std::size_t p = 0; p < norms.size(); ++p) {
        if (norms[p] > out.max) {
            out.max = norms[p];
            out.worst_point = p;
        }
        sum += norms[p] * norms[p];
    }
    out.rms = norms.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(norms.size()));
    out.worst_y = norms.empty() ? 0.0 : where.y[out.worst_point];
    return out;
}

} // namespace fibershear
