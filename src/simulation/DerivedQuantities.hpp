#pragma once
/// \file DerivedQuantities.hpp
/// What `fibershear check` prints and log.txt records about a case before it runs: the fiber
/// count, the grid, the coefficients of the equations (docs/design.md section 2) and the
/// stability limits. Each coefficient is the physics modules' own function, not a copy.

#include "core/Parameters.hpp"

#include <string>
#include <vector>

namespace fibershear {

/// One derived quantity printed by `fibershear check`.
struct DerivedQuantity {
    std::string name;
    std::string value;
    std::string note; ///< unit and meaning
};

/// The derived quantities of a validated case: fiber count and volume fraction, grid, B
/// (fibers/FiberKernels.hpp bending_coefficient), F0 and the Hertz scale
/// (interactions/ForceLaws.hpp), memory estimate, the flow's time-step limit
/// (fluid/FluidKernels.hpp advective_dt_limit) and the contact estimate
/// (contact_dt_estimate), and the estimated cost on one thread (simulation/CostModel.hpp).
std::vector<DerivedQuantity> derived_quantities(const Parameters& params);

/// Rough stability limit of the time step set by the Hertz contact, in 1/gamma_dot
/// (docs/design.md section 4 point 5): a spring of stiffness K against a segment's mass at
/// Re = 0.1 and dx = ds = L/16, 1.5e-3 / sqrt(K) at eps_r = 0.05, scaling as sqrt(eps_r).
/// Only for contact.stiffness = K (not "paper").
double contact_dt_estimate(const ContactParams& contact);

/// The largest time step validated for the Hertz contact (docs/performance.md, "Time step"):
/// 1e-4 at K = 100 and eps_r = 0.05, where the contact part of eta_r and mu_avg agree with
/// dt / 2 within their error bars and 2e-4 moves them, scaled to other K and eps_r as
/// contact_dt_estimate. Only for contact.stiffness = K.
double validated_contact_dt(const ContactParams& contact);

/// The largest flow step validated with fiber sub-steps (docs/performance.md, "In the paper's
/// gap"), by the case's volume fraction: up to phi 0.10, 3e-4 at Re = 0.1 and dx = L/16 (the
/// 8 L gap at phi 0.10: in 6 sub-steps it agrees with dt = 1e-4 in 2; 4e-4 stopped on a fiber
/// through a wall), a viscous number nu dt / dx^2 = dt / (Re dx^2) of 0.768; above, 1e-4
/// (0.256: at phi 0.15, against 1e-4 in 2 sub-steps, 2e-4 in 4 moved the contacts per fiber
/// by -0.9 % and N2, beyond two standard errors, and 3e-4 in 6 eta_r by -4 %). Scaled to
/// other Re and dx at that number.
double validated_flow_dt(const Parameters& params);

/// The most fiber sub-steps per flow step validated at the contacts' validated step: 2 (3
/// sub-steps of 1e-4 moved N2 at phi 0.15). More are validated with the contacts at half that
/// step (6 sub-steps of 5e-5 in the 8 L gap), which case_warnings asks of them.
inline constexpr int validated_substeps = 2;

/// Warnings about a valid case with fibers that may not give what its user wants, a step
/// outside what is validated: the contacts' step (time.dt / coupling.substeps) above
/// validated_contact_dt, or more than validated_substeps sub-steps with it above half that
/// (both for the rate-independent Hertz stiffness); the flow step above validated_flow_dt.
/// `fibershear check` prints them and every run logs them.
std::vector<std::string> case_warnings(const Parameters& params);

} // namespace fibershear
