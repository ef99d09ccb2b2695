#include "simulation/DerivedQuantities.hpp"

#include "fibers/FiberKernels.hpp"
#include "fluid/FluidKernels.hpp"
#include "interactions/ForceLaws.hpp"
#include "io/Config.hpp"
#include "simulation/CostModel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace fibershear {

namespace {

std::string show(const std::array<double, 3>& v) {
    std::ostringstream os;
    os << '[' << format_real(v[0]) << ", " << format_real(v[1]) << ", " << format_real(v[2]) << ']';
    return os.str();
}

std::string show(const std::array<int, 3>& v) {
    std::ostringstream os;
    os << '[' << v[0] << ", " << v[1] << ", " << v[2] << ']';
    return os.str();
}

} // namespace

double contact_dt_estimate(const ContactParams& contact) {
    return 1.5e-3 / std::sqrt(contact.stiffness) * std::sqrt(contact.roughness / 0.05);
}

double validated_contact_dt(const ContactParams& contact) {
    return 1e-4 * std::sqrt(100.0 / contact.stiffness) * std::sqrt(contact.roughness / 0.05);
}

namespace {

/// A step for a message: three significant digits (9.999999999999999e-05 as 1e-04).
std::string format_step(double value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", value);
    return format_real(std::strtod(buf, nullptr));
}

} // namespace

double validated_flow_dt(const Parameters& p) {
    const double h = p.domain.spacing();
    // The volume fraction of the case's fiber count, less half a fiber: the count that
    // volume_fraction = 0.10 rounds to is still phi 0.10.
    const double phi = (static_cast<double>(requested_fiber_count(p)) - 0.5) * p.fibers.section() /
                       p.domain.volume();
    const double viscous_number = phi > 0.10 ? 0.256 : 0.768;
    return viscous_number * p.flow.reynolds * h * h;
}

std::vector<std::string> case_warnings(const Parameters& p) {
    std::vector<std::string> out;
    if (requested_fiber_count(p) == 0) {
        return out;
    }
    const int m = p.coupling.substeps;
    const double contact_step = p.time.dt / m;
    const std::string step = m == 1 ? "time.dt = " + format_step(p.time.dt)
                                    : "time.dt / coupling.substeps = " + format_step(contact_step);
    const bool hertz = p.contact.stiffness_law == ContactStiffness::rate_independent;
    if (hertz && contact_step > validated_contact_dt(p.contact) * (1.0 + 1e-9)) {
        out.push_back(step + " is above the largest step validated for contact.stiffness = " +
                      format_real(p.contact.stiffness) +
                      " and contact.roughness = " + format_real(p.contact.roughness) + ", " +
                      format_step(validated_contact_dt(p.contact)) +
                      " (1e-4 sqrt(100 / K) sqrt(eps_r / 0.05)): the contact part of eta_r and "
                      "mu_avg may depend on dt there (docs/performance.md, \"Time step\")");
    } else if (hertz && m > validated_substeps &&
               contact_step > 0.5 * validated_contact_dt(p.contact) * (1.0 + 1e-9)) {
        out.push_back("coupling.substeps = " + std::to_string(m) + " with " + step +
                      ": more than " + std::to_string(validated_substeps) +
                      " fiber sub-steps are validated only with the contacts at half the "
                      "validated step, " +
                      format_step(0.5 * validated_contact_dt(p.contact)) +
                      " (3 sub-steps of 1e-4 moved N2 at phi 0.15: docs/performance.md, "
                      "\"Fiber sub-steps\")");
    }
    if (p.time.dt > validated_flow_dt(p) * (1.0 + 1e-9)) {
        out.push_back("time.dt = " + format_step(p.time.dt) +
                      " is above the largest flow step validated with fibers, " +
                      format_step(validated_flow_dt(p)) +
                      " (nu dt / dx^2 = 0.768 up to phi 0.10, 0.256 above: 3e-4 and 1e-4 at "
                      "Re 0.1 and dx = L/16; at phi 0.15, 2e-4 moved the contacts per fiber "
                      "by -0.9 % and 3e-4 eta_r by -4 %; 4e-4 stopped on a fiber through a "
                      "wall: docs/performance.md, \"In the paper's gap\")");
    }
    return out;
}

std::vector<DerivedQuantity> derived_quantities(const Parameters& p) {
    std::vector<DerivedQuantity> out;
    const DomainParams& d = p.domain;
    const long n_fibers = requested_fiber_count(p);
    const double r_p = p.fibers.slenderness();
    const double cells = static_cast<double>(d.cells[0]) * d.cells[1] * d.cells[2];
    const double points = static_cast<double>(n_fibers) * p.fibers.points;

    out.push_back(
        {"fibers", std::to_string(n_fibers),
         p.fibers.list.empty() ? "placed at fibers.volume_fraction" : "explicit fibers.list"});
    out.push_back({"volume fraction",
                   format_real(static_cast<double>(n_fibers) * p.fibers.section() / d.volume()),
                   "n (pi/4) r_p^2 / V of that count"});
    out.push_back({"grid", show(d.cells), std::to_string(static_cast<long>(cells)) + " cells"});
    out.push_back({"box", show(d.size), "L"});
    out.push_back({"dx", format_real(d.spacing()), "L"});
    out.push_back({"ds / dx", format_real(p.fibers.segment_length() / d.spacing()),
                   "fiber point spacing over grid spacing"});
    out.push_back({"steps",
                   std::to_string(std::llround(std::ceil(p.time.strain / p.time.dt - 1e-9))),
                   "time.strain / time.dt"});
    const double re = p.flow.reynolds;
    const double f0 = friction_load_scale(re, r_p, p.contact);
    out.push_back({"B", format_real(bending_coefficient(p.fibers.bending_rigidity, r_p, re)),
                   "bending coefficient B~ / ((pi/4) r_p^2 Re), fiber force unit"});
    out.push_back({"F0", format_real(f0),
                   "friction load scale 24 c / (Gamma Re), c = contact.load_scale, fiber force "
                   "unit rho (pi d^2/4) "
                   "gamma_dot^2 L^2"});
    out.push_back({"F0 (viscous units)", format_real(f0 / viscous_to_fiber_force(re, r_p)),
                   "6 pi r_p^2 c / Gamma, eta gamma_dot L^2"});
    if (p.contact.stiffness_law == ContactStiffness::rate_independent) {
        out.push_back({"Hertz scale",
                       format_real(p.contact.stiffness * hydrodynamic_force_scale(re, r_p) /
                                   viscous_to_fiber_force(re, r_p)),
                       "6 pi r_p^2 K, eta gamma_dot L^2"});
    }
    // Fluid: u, v, w, p, body force (3), previous convection (3), right-hand sides and
    // transform work arrays (about 8): some 18 doubles per cell. Fibers: some 40 per point.
    const double bytes = 8.0 * (18.0 * cells + 40.0 * points);
    out.push_back(
        {"memory", format_real(std::round(bytes / 1048576.0 * 10.0) / 10.0), "MiB, estimate"});
    out.push_back({"dt limit (flow)", format_real(stable_dt_limit(d, p.limits.cfl)),
                   "advective CFL limit at limits.cfl and the wall speed Ly/2"});
    if (n_fibers > 0 && p.contact.stiffness_law == ContactStiffness::rate_independent) {
        out.push_back({"dt limit (contact, estimate)", format_real(contact_dt_estimate(p.contact)),
                       "1.5e-3 / sqrt(K) sqrt(eps_r / 0.05), a rough estimate"});
    }
    out.push_back({"time.dt", format_real(p.time.dt), "1/gamma_dot"});
    const CostEstimate cost = estimate_cost(p);
    char text[160];
    std::snprintf(text, sizeof text, "%.3g s per strain unit, %.3g core-hours in all",
                  cost.seconds_per_strain, cost.core_seconds / 3600.0);
    out.push_back({"cost (1 thread)", text,
                   "estimate, docs/performance.md \"Cost model\"; within about 30 % on the "
                   "development machine"});
    return out;
}

} // namespace fibershear
