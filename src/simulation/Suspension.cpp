#include "simulation/Suspension.hpp"

#include "core/Error.hpp"
#include "fibers/Placement.hpp"
#include "io/Config.hpp"
#include "rheology/Microstructure.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fibershear {

namespace {

/// The placement, or for a start from a checkpoint the case's number of fibers straight along
/// x at the centre of the box (a valid state for the constructor and Suspension::initialize,
/// overwritten by the checkpoint).
Placement place(const Parameters& params, FiberStart start) {
    if (start == FiberStart::placed) {
        return place_fibers(params.fibers, params.domain, params.contact.roughness);
    }
    const auto count = static_cast<int>(requested_fiber_count(params));
    const int points = params.fibers.points;
    Placement placeholder{FiberSet(count, points), 0.0};
    const std::array<double, 3>& box = params.domain.size;
    for (int f = 0; f < count; ++f) {
        for (int q = 0; q < points; ++q) {
            const double s = static_cast<double>(q) / (points - 1) - 0.5;
            placeholder.fibers.position.set(placeholder.fibers.index(f, q),
                                            {0.5 * box[0] + s, 0.5 * box[1], 0.5 * box[2]});
        }
    }
    placeholder.volume_fraction =
        static_cast<double>(count) * params.fibers.section() / params.domain.volume();
    return placeholder;
}

/// Relative length error of the worst segment of fiber f, and that segment.
double fiber_stretch(const FiberSet& fibers, int f, int& worst_segment) {
    const double ds = fibers.segment_length();
    double worst = 0.0;
    worst_segment = 0;
    for (int p = 0; p + 1 < fibers.points_per_fiber(); ++p) {
        const Vec3 d =
            fibers.position.get(fibers.index(f, p + 1)) - fibers.position.get(fibers.index(f, p));
        const double e = std::abs(norm(d) / ds - 1.0);
        if (!(e <= worst)) { // catches NaN
            worst = e;
            worst_segment = p;
        }
    }
    return worst;
}

} // namespace

Suspension::Suspension(const Parameters& params, const StaggeredGrid& grid, FiberStart start)
    : Suspension(params, grid, place(params, start)) {}

Suspension::Suspension(const Parameters& params, const StaggeredGrid& grid, Placement placement)
    : m_params(params), m_fibers(std::move(placement.fibers)),
      m_volume_fraction(placement.volume_fraction),
      // The Verlet skin run_skin_diameters d: the neighbour list is rebuilt only when a point
      // has moved by more than half of it beyond the Couette drift (docs/interactions.md),
      // bitwise the same forces as a rebuild every step.
      m_interactions(params, {grid.lx(), grid.ly(), grid.lz()},
                     run_skin_diameters * params.fibers.diameter()),
      m_immersed(grid, m_fibers, params.fibers, params.flow.reynolds, params.time.dt,
                 params.coupling.scheme, params.coupling.substeps) {
    if (params.coupling.scheme == CouplingScheme::implicit) {
        // The massless fibers answer a force within a step with the local fluid mass.
        std::vector<double> mass = m_immersed.local_fluid_mass();
        for (double& m : mass) {
            m *= params.fibers.segment_length();
        }
        m_interactions.set_point_mass(std::move(mass));
        // Sub-steps of the fibers: the interactions again before each but the first, at the
        // sub-step's positions, with the local fluid's velocity there as the lubrication's
        // prediction.
        m_immersed.set_substep_interactions([this](double dt, const PointArrays& predicted) {
            const double start = omp_get_wtime();
            m_fibers.interaction_force.fill(0.0);
            m_interactions.compute(m_fibers, dt, &predicted);
            m_timers.interactions += omp_get_wtime() - start;
        });
    }
    m_scales.reynolds = params.flow.reynolds;
    m_scales.section = params.fibers.section();
    m_scales.volume = grid.volume();
    m_scales.box_x = grid.lx();
    m_scales.box_z = grid.lz();
}

void Suspension::initialize(const VectorField& u) {
    m_immersed.initialize(u);
}

void Suspension::interact() {
    // 1. Interactions at X^n. The lubrication is implicit in the relative velocity at the new
    //    level; the prediction is the fluid velocity at the points (fluid_velocity, interpolated
    //    at the last sub-step): the coupling relaxes each point to it within the step.
    const double start = omp_get_wtime();
    m_fibers.interaction_force.fill(0.0);
    m_interactions.compute(m_fibers, m_params.time.dt / m_immersed.substeps(),
                           &m_fibers.fluid_velocity);
    m_timers.interactions += omp_get_wtime() - start;
}

void Suspension::step(const VectorField& u, VectorField& body_force) {
    interact();
    // 2. Coupled sub-step: interpolate U_ib, coupling force, tension and position solves,
    //    spreading onto the body force.
    m_immersed.advance(u, body_force);
}

BulkStress Suspension::stress() const {
    return bulk_stress(m_fibers, m_interactions.pairs(), m_scales);
}

void Suspension::observe(Observables& row, double reynolds_stress) const {
    const StressSummary s = summarize_stress(stress(), reynolds_stress);
    row.set(Column::eta_r, s.eta_r);
    row.set(Column::eta_hydro, s.eta_hydro);
    row.set(Column::eta_contact, s.eta_contact);
    row.set(Column::N1, s.N1);
    row.set(Column::N2, s.N2);
    row.set(Column::N1_contact, s.N1_contact);
    row.set(Column::N2_contact, s.N2_contact);
    const InteractionDiagnostics d = m_interactions.diagnostics();
    row.set(Column::mu_avg, d.mu_avg);
    row.set(Column::friction_ratio, d.friction_ratio);
    row.set(Column::mu_load, d.mu_load);
    row.set(Column::sliding_fraction, d.sliding_fraction);
    row.set(Column::contacts_per_fiber, d.contacts_per_fiber);
    row.set(Column::max_overlap, d.max_overlap);
    row.set(Column::end_to_end, mean_end_to_end(m_fibers));
    row.set(
        Column::orbit_constant,
        mean_orbit_constant(m_fibers, cox_equivalent_aspect_ratio(m_params.fibers.aspect_ratio)));
}

void Suspension::check_stability(long step, double strain) const {
    std::ostringstream at;
    at << "step " << step << ", strain " << strain << ": ";
    const double limit = m_params.limits.max_stretch;
    if (!(inextensibility_error() <= limit)) {
        for (int f = 0; f < m_fibers.count(); ++f) {
            int segment = 0;
            const double e = fiber_stretch(m_fibers, f, segment);
            if (!(e <= limit)) {
                std::ostringstream os;
                os << at.str() << "fiber " << f << " segment " << segment
                   << " has a relative length error of " << e
                   << ", above limits.max_stretch = " << limit;
                throw InstabilityError(os.str());
            }
        }
    }
    const double overlap_limit = m_params.limits.max_overlap;
    for (const PairForce& pair : m_interactions.pairs()) {
        if (pair.in_contact && !(pair.overlap <= overlap_limit)) {
            std::ostringstream os;
            os << at.str() << "fibers " << pair.fiber_a << " and " << pair.fiber_b << " overlap by "
               << pair.overlap << " d, above limits.max_overlap = " << overlap_limit << " d";
            throw InstabilityError(os.str());
        }
    }
}

void Suspension::check_coupling(long step, double strain, const VectorField& u) const {
    const ImmersedFibers::Slip s = slip(u);
    if (!(s.rms <= m_params.limits.max_slip)) {
        std::ostringstream os;
        os << "step " << step << ", strain " << strain
           << ": the coupling's no-slip residual |U - J u| has an rms of " << s.rms
           << " gamma_dot L (max " << s.max << where(s)
           << "), above limits.max_slip = " << m_params.limits.max_slip
           << ": the fibers no longer move with the fluid";
        throw InstabilityError(os.str());
    }
}

std::string Suspension::where(const ImmersedFibers::Slip& slip) const {
    if (slip.max <= 0.0) {
        return "";
    }
    const auto np = static_cast<std::size_t>(m_fibers.points_per_fiber());
    const double ly = m_params.domain.size[1];
    std::ostringstream os;
    os << " at fiber " << slip.worst_point / np << " point " << slip.worst_point % np
       << ", y = " << slip.worst_y << ", " << std::min(slip.worst_y, ly - slip.worst_y)
       << " L from a wall";
    return os.str();
}

std::vector<std::pair<std::string, double>> Suspension::timings() const {
    const CouplingTimers& c = m_immersed.timers();
    return {{"fibers: interactions", m_timers.interactions},
            {"fibers: interpolation", c.interpolation},
            {"fibers: spreading", c.spreading},
            {"fibers: fiber solve", c.fiber_solve}};
}

} // namespace fibershear
