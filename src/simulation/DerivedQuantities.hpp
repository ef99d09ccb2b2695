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

} // namespace fibershear
