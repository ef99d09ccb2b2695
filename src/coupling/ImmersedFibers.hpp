#pragma once
/// \file ImmersedFibers.hpp
/// The coupled fiber sub-step of one time step (docs/design.md section 3, "Immersed boundary" and
/// "Fiber"): the only place that sees both the fluid's fields and the fibers.
///
/// Per step n, with the fluid velocity u^n and fibers at X^n, U^n = (X^n - X^(n-1))/dt:
///  1. check that no point is within 1.5 dx of a wall (InstabilityError otherwise);
///  2. U_ib^n = J u^n at X^n (previous_fluid_velocity keeps U_ib^(n-1));
///  3. F = (U^n - U_ib^n) / dt, the force of the fiber on the fluid (docs/design.md section 4.2);
///  4. with fibers.rotational_coupling = beta > 0: Omega = (1/2) curl u at X^n; per segment the
///     slip of its rotation against Omega, the torque N = beta I slip / dt it gives the fluid
///     (half at each point, FiberSet::coupling_torque) and the couple -N it feels
///     (FiberSet::rotation_force); docs/fibers.md, "Rotational coupling";
///  5. body_force = S((pi/4) r_p^2 w_p ds F) + rotlets of N at X^n (overwritten): the same F
///     the fiber feels as -F, so the momentum given to the fluid is exactly the one taken
///     from the fibers (and the angular momentum of N likewise);
///  6. the fiber solve (FiberSolver): X^(n+1), U^(n+1).
/// The caller then advances the fluid with that body force: u^(n+1).
///
/// The implicit scheme (the default of runs; docs/fibers.md, "The implicit coupling") splits
/// the step around the fluid's predictor instead: spread_prediction_force() before it,
/// correct() after it, then the fluid's projection.

#include "core/Parameters.hpp"
#include "coupling/FiberSlabs.hpp"
#include "coupling/ImmersedBoundary.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/FiberSolver.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <functional>
#include <memory>
#include <span>
#include <vector>

namespace fibershear {

/// Seconds accumulated in the parts of advance().
struct CouplingTimers {
    double interpolation = 0.0;
    double spreading = 0.0; ///< with the kernel stencils at X^n (stencils)
    double fiber_solve = 0.0;
    /// The kernel stencils at X^n, once a step for both spreads and the interpolation (the
    /// explicit scheme: the interpolation and the spread): counted in `spreading` (implicit)
    /// or `interpolation` (explicit) as well, where the step computes them.
    double stencils = 0.0;
};

/// Couples a FiberSet (not owned: it must outlive this object) to a staggered velocity field.
class ImmersedFibers {
  public:
    /// params: aspect_ratio (r_p = 1/AR), points (must match fibers), bending_rigidity B~;
    /// reynolds Re and dt as the flow solver's. B = B~ / ((pi/4) r_p^2 Re).
    /// scheme: CouplingScheme::explicit_ (the seed's, advance()) or
    /// CouplingScheme::implicit (spread_prediction_force() and correct()).
    /// substeps (implicit scheme only, >= 1): the fiber solve of correct() runs as that many
    /// sub-steps of dt / substeps against the same prediction, the interactions evaluated
    /// again before each but the first (set_substep_interactions; docs/fibers.md,
    /// "Sub-steps of the fibers").
    ImmersedFibers(const StaggeredGrid& grid, FiberSet& fibers, const FiberParams& params,
                   double reynolds, double dt, CouplingScheme scheme = CouplingScheme::explicit_,
                   int substeps = 1);

    /// What runs before each fiber sub-step but the first: recompute fibers.interaction_force
    /// at the current positions for a sub-step of `dt`, with `predicted` the points' velocity
    /// at the sub-step's start (for the implicit lubrication). Needed when substeps > 1.
    using SubstepInteractions = std::function<void(double dt, const PointArrays& predicted)>;
    void set_substep_interactions(SubstepInteractions interactions) {
        m_substep_interactions = std::move(interactions);
    }
    int substeps() const { return m_substeps; }

    /// Shares the coupling's work over the z-slabs of `slabs` (not owned, outliving this
    /// object; docs/scaling.md, "Fibers across ranks"), implicit scheme only
    /// (std::logic_error otherwise): from then on the velocity, body force and prediction
    /// passed in are this rank's slab of the flow (local z planes, the slab's z cells
    /// slabs->slab(rank)). Every rank keeps every fiber's state, the same on every rank after
    /// each call: it interpolates the points in its slab's z cells, solves the fibers it owns
    /// (owner()) and spreads onto its slab's faces every point that reaches them, in the
    /// serial order, so that every value is bitwise the serial one. initialize, the two
    /// halves of the step and slip are then collective.
    void share_over(const FiberSlabs* slabs);
    /// The rank that solves fiber f (with share_over): the one whose slab holds the z cell
    /// of its centre of mass (FiberSet::center, wrapped into the box); 0 without slabs.
    int owner(int fiber) const;

    /// Start every point at the local fluid velocity: U_ib^0 = J u, X^(-1) = X^0 - dt U_ib^0,
    /// U^0 = U_ib^(-1) = U_ib^0, F = 0 (so that the first coupling force does not kick the fluid).
    void initialize(const VectorField& u);

    /// Explicit scheme, steps 1-6 above: reads u = u^n, overwrites body_force with the fibers'
    /// force density for the fluid step that follows.
    void advance(const VectorField& u, VectorField& body_force);

    /// Implicit scheme (docs/fibers.md, "The implicit coupling"), first half, at X^n: checks
    /// the wall clearance, computes the kernel stencils of X^n (kept for correct(): the same
    /// weights serve its interpolation and its spread), and overwrites body_force with the
    /// forces F^(n-1) of the last step spread at X^n, for the fluid's predictor (with its
    /// implicit viscous solve) to carry.
    void spread_prediction_force(VectorField& body_force);
    /// Implicit scheme, second half, after the fluid's predictor u* (and after
    /// spread_prediction_force of the same step; std::logic_error otherwise): interpolates
    /// J u* (and (1/2) curl u*) at X^n into fluid_velocity, turns it to the rod rotation of
    /// thickness_correction() when fibers.rotational_coupling > 0 (fluid_velocity then holds
    /// the points' predicted velocity, which the lubrication also reads as its prediction), solves
    /// every fiber as a massless elastica carried by the local fluid mass
    /// (FiberSolver::step_massless), adds the force increment to coupling_force, and adds
    /// `scale` (the flow's dt) times the increments spread at X^n straight into u*
    /// (Spreader::add; no field in between). The caller then projects u*.
    void correct(const PredictionTarget& prediction, double scale);
    /// The same, but overwrites `correction` with the increments spread at X^n instead (the
    /// caller adds dt * correction to u* before the projection): a pass over a whole field
    /// more, for callers that keep the spread increment.
    void correct(const PredictionView& prediction, VectorField& correction);
    /// The local fluid mass per point the implicit scheme's fiber solve uses, in the fiber's
    /// mass unit (pi/4) r_p^2 ds (docs/fibers.md); empty for the explicit scheme.
    const std::vector<double>& local_fluid_mass() const { return m_fluid_mass; }
    CouplingScheme scheme() const { return m_scheme; }
    /// max and root-mean-square over points of |U - J u| for the fibers' velocity U^(n+1) and
    /// the fluid u = u^(n+1) at the points where the last step applied its forces (X^n): the
    /// no-slip residual at the end of a step, in gamma_dot L.
    struct Slip {
        double max = 0.0;
        double rms = 0.0;
        std::size_t worst_point = 0; ///< the (first) point of the max, f * points_per_fiber + p
        double worst_y = 0.0;        ///< where that point was (X^n in the implicit scheme), L
    };
    Slip slip(const VectorField& u) const;
    /// The rms, the max and its point of per-point residuals `norms` at `where`.
    static Slip slip_of(const std::vector<double>& norms, const PointArrays& where);

    /// Max relative segment-length error after the last step.
    double inextensibility_error() const {
        return m_slabs != nullptr ? m_shared_inextensibility : m_solver.inextensibility_error();
    }
    /// Net force spread to the grid at the last advance, sum_p (pi/4) r_p^2 w_p ds F_p, in the
    /// fluid's force unit rho gamma_dot^2 L^4 (equal to h^3 times the body force summed).
    Vec3 net_coupling_force() const { return m_net_force; }
    /// (pi/4) r_p^2 w_p ds of every point: converts a per-length fiber force to a fluid force.
    const std::vector<double>& point_weights() const { return m_weight; }
    const FiberSolver& solver() const { return m_solver; }
    const CouplingTimers& timers() const { return m_timers; }
    FiberSet& fibers() { return m_fibers; }
    const FiberSet& fibers() const { return m_fibers; }

  private:
    /// Fills fibers.coupling_torque (the rotlets for the fluid) and fibers.rotation_force (the
    /// couples the fibers feel) from the rotational slip of every segment. Reads m_fluid_rotation,
    /// which advance() interpolated with the velocity.
    void rotational_coupling();
    /// The implicit scheme's rod rotation (docs/fibers.md, "Hydrodynamic thickness"): turns
    /// the predicted velocity J u* at every fiber's points (fluid_velocity) from the material
    /// line's rotation to Jeffery's rod of Cox's equivalent aspect ratio, removing the share
    /// 1 - lambda of the strain's part of the rotation. Reads m_fluid_rotation.
    void thickness_correction();
    /// With slabs: all-gathers m_share_buffer, `per` values for each point that `spreader`
    /// located in this rank's slab (in its bucket order), into m_gathered, rank after rank.
    void gather_by_slab(const Spreader& spreader, std::size_t per) const;
    /// With slabs: every rank's values of `a` (and `b`) at the points it interpolated (those
    /// `spreader` located in its slab), into every rank's arrays.
    void share_points(const Spreader& spreader, PointArrays& a, PointArrays* b);
    /// With slabs: each fiber's owner (the rank whose slab holds its centre at X^n), the
    /// fibers by owner and this rank's own (m_owned).
    void assign_owners();
    /// With slabs: the state each rank's fiber solve wrote for its own fibers (position,
    /// previous position, velocity, force increment, tension), into every rank's arrays.
    void share_solved_fibers();
    /// J u (and (1/2) curl u) at the located points into fluid_velocity (m_fluid_rotation).
    void interpolate_located(const PredictionView& u);
    /// correct() up to the increment's spread: interpolation, rod rotation, fiber solve, the
    /// new coupling force. Returns the wall time at which the solve ended.
    double solve_against(const PredictionView& prediction);
    /// The fiber solve of one flow step as m_substeps sub-steps (docs/fibers.md, "Sub-steps of
    /// the fibers"): the local fluid mass carried from one to the next, the mean increment
    /// into m_force_increment, previous_position back to X^n and velocity the step's mean.
    void solve_in_substeps();

    StaggeredGrid m_grid;
    FiberSet& m_fibers;
    double m_dt;
    CouplingScheme m_scheme;
    int m_substeps = 1;
    SubstepInteractions m_substep_interactions;
    PointArrays m_step_start;         ///< sub-steps: X^n
    PointArrays m_lump_velocity;      ///< sub-steps: the local fluid's velocity at the points
    PointArrays m_substep_increment;  ///< sub-steps: dF of one sub-step
    std::vector<double> m_fluid_mass; ///< implicit: local fluid mass per point (fiber units)
    FiberSolver m_solver;
    PointArrays m_force_increment;      ///< implicit: dF of the step, per unit fiber mass
    mutable PointArrays m_slip_scratch; ///< J u at the points for slip() (sized on first use)
    double m_jeffery_lambda = 1.0;      ///< implicit: (r_e^2 - 1)/(r_e^2 + 1); 1 = material line
    Spreader m_spreader;                ///< with the stencils of X^n once a step has located them
    bool m_located = false; ///< implicit: spread_prediction_force located X^n for correct()
    std::vector<double> m_weight;
    bool m_rotational = false;
    double m_relaxation = 0.0;    ///< beta: share of a segment's rotational slip removed per step
    PointArrays m_fluid_rotation; ///< (1/2) curl u at the points
    Vec3 m_net_force;
    CouplingTimers m_timers;

    // Shared over z-slabs (share_over); unused otherwise.
    const FiberSlabs* m_slabs = nullptr;
    std::vector<int> m_cell_owner;              ///< the rank of each z cell
    mutable std::vector<double> m_share_buffer; ///< this rank's values to all-gather
    mutable std::vector<double> m_gathered;     ///< every rank's, after the all-gather
    mutable std::vector<int> m_share_counts;    ///< values per rank of the all-gather
    mutable std::vector<double> m_slip_norms;   ///< slip(): |U - J u| per point
    std::vector<int> m_fiber_owner;             ///< the rank of each fiber, at the last solve
    std::vector<std::size_t> m_owner_start;     ///< first entry of each rank in m_by_owner
    std::vector<std::size_t> m_owner_fill;
    std::vector<int> m_by_owner;     ///< the fibers sorted by owner (fiber order within)
    std::vector<int> m_owned;        ///< this rank's fibers, at the last solve
    mutable VelocityWindow m_window; ///< the velocity around the slab
    mutable std::unique_ptr<Spreader> m_slip_spread; ///< the stencils of slip()
    double m_shared_inextensibility = 0.0;           ///< over every rank's fibers
};

} // namespace fibershear
