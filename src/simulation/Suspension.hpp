#pragma once
/// \file Suspension.hpp
/// The fibers of a run and everything that acts on them: initial placement, interactions
/// (lubrication, contact, friction, walls) and the coupled immersed-boundary sub-step; plus the
/// fiber side of the statistics (bulk stress, microstructure, contacts). The Model owns one when
/// the run has fibers and calls it between the fluid steps.

#include "core/Parameters.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/Placement.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"
#include "interactions/Interactions.hpp"
#include "rheology/Stress.hpp"
#include "simulation/Observables.hpp"

#include <string>
#include <utility>
#include <vector>

namespace fibershear {

/// Where a run's fibers come from: the placement (a fresh run), or a checkpoint that the caller
/// loads before the first step (a resume, a warm start), for which the placement, seconds to
/// minutes for a dense grown one, would be thrown away.
enum class FiberStart { placed, from_checkpoint };

/// Seconds accumulated in the fiber parts of the step.
struct SuspensionTimers {
    double interactions = 0.0;
};

class Suspension {
  public:
    /// Places the fibers of `params.fibers` (random lattice or explicit list; InputError when
    /// the volume fraction cannot be placed) in the box of `grid`. With `start` =
    /// FiberStart::from_checkpoint the placement is skipped: the case's number of fibers
    /// (requested_fiber_count) stand straight at the box's centre until a checkpoint (a resume
    /// or a warm start) gives them their state, which must follow before any step.
    Suspension(const Parameters& params, const StaggeredGrid& grid,
               FiberStart start = FiberStart::placed);
    Suspension(const Suspension&) = delete;
    Suspension& operator=(const Suspension&) = delete;

    /// Starts every fiber at the local fluid velocity u (docs/design.md section 3).
    void initialize(const VectorField& u);

    /// Steps 1 and 2 of the time step (docs/design.md section 3): the interaction forces at X^n,
    /// then the coupled fiber sub-step, which overwrites `body_force` with the fibers' force
    /// density for the fluid step that follows.
    void step(const VectorField& u, VectorField& body_force);
    /// Step 1 alone: the interaction forces at X^n (the implicit scheme then drives the
    /// coupling through immersed()).
    void interact();

    int count() const { return m_fibers.count(); }
    double volume_fraction() const { return m_volume_fraction; }
    const FiberSet& fibers() const { return m_fibers; }
    FiberSet& fibers() { return m_fibers; }
    const Interactions& interactions() const { return m_interactions; }
    Interactions& interactions() { return m_interactions; }
    const ImmersedFibers& immersed() const { return m_immersed; }
    ImmersedFibers& immersed() { return m_immersed; }
    double inextensibility_error() const { return m_immersed.inextensibility_error(); }
    /// The no-slip residual of the last step against the fluid velocity u = u^(n+1)
    /// (ImmersedFibers::slip).
    ImmersedFibers::Slip slip(const VectorField& u) const { return m_immersed.slip(u); }
    /// " at fiber F point P, y = Y, D L from a wall": where the slip's max is (empty when
    /// there is no slip), for the log and the instability's diagnosis.
    std::string where(const ImmersedFibers::Slip& slip) const;

    /// The fiber stress of the current state (stresslet + pair virial), eta gamma_dot.
    BulkStress stress() const;
    /// Fills the fiber columns of a time-series row: eta_r and its parts, N1, N2 and their
    /// contact parts, mu_avg, friction_ratio, contacts_per_fiber, end_to_end, orbit_constant,
    /// max_overlap. `reynolds_stress` is -Re <u'v'> from the fluid.
    void observe(Observables& row, double reynolds_stress) const;

    /// Throws InstabilityError when a fiber is stretched beyond limits.max_stretch, a surface
    /// overlap exceeds limits.max_overlap (in d) or a position is not finite, naming the step,
    /// the strain, the quantity and the fiber.
    void check_stability(long step, double strain) const;
    /// Throws InstabilityError when the coupling's rms no-slip residual against u = u^(n+1)
    /// exceeds limits.max_slip: the fibers no longer move with the fluid.
    void check_coupling(long step, double strain, const VectorField& u) const;

    std::vector<std::pair<std::string, double>> timings() const;

  private:
    Suspension(const Parameters& params, const StaggeredGrid& grid, Placement placement);

    Parameters m_params;
    FiberSet m_fibers;
    double m_volume_fraction = 0.0;
    Interactions m_interactions;
    ImmersedFibers m_immersed;
    StressScales m_scales;
    SuspensionTimers m_timers;
};

} // namespace fibershear
