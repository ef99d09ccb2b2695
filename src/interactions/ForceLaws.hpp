#pragma once
/// \file ForceLaws.hpp
/// The force laws of the interactions, each a small evaluator (HOOMD EvaluatorPair style,
/// LAMMPS granular sub-models: normal, tangential and friction parts composed per contact) that
/// the one pair loop in Interactions.cpp calls. A new law is a new evaluator here and its
/// choice in the constructor of Interactions.
///
/// Units: a TOTAL force is in the fiber force unit times length, rho (pi d^2/4) gamma_dot^2 L^2
/// (the fiber equation's force per unit length times a length share); a force in
/// eta gamma_dot L^2 becomes one in these units on division by Re (pi/4) r_p^2 (r_p = d/L).
/// Lengths in L, velocities in gamma_dot L. See docs/interactions.md.

#include "core/Parameters.hpp"
#include "core/Vec3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace fibershear {

/// Conversion of a total force in eta gamma_dot L^2 to the fiber unit: 1 / (Re (pi/4) r_p^2).
inline double viscous_to_fiber_force(double reynolds, double slenderness) {
    return 1.0 / (reynolds * 0.25 * std::numbers::pi * slenderness * slenderness);
}

/// Hydrodynamic force scale 6 pi eta d^2 gamma_dot in the fiber unit: 24 / Re
/// (docs/design.md section 2; independent of r_p because both scale with d^2).
inline double hydrodynamic_force_scale(double reynolds, double slenderness) {
    return 6.0 * std::numbers::pi * slenderness * slenderness *
           viscous_to_fiber_force(reynolds, slenderness);
}

/// Friction load scale F0 = c 6 pi eta d^2 gamma_dot / Gamma in the fiber unit: 24 c / (Gamma Re),
/// c = contact.load_scale (the factor on the unit of F0 that the seed paper leaves ambiguous,
/// 1 by default). Gamma and c enter only as c / Gamma, so (c, Gamma) and (1, Gamma / c) are the
/// same run (docs/design.md section 4 point 5).
inline double friction_load_scale(double reynolds, double slenderness, double shear_rate,
                                  double load_scale = 1.0) {
    return hydrodynamic_force_scale(reynolds, slenderness) * (load_scale / shear_rate);
}

/// friction_load_scale of a contact section: contact.shear_rate and contact.load_scale.
inline double friction_load_scale(double reynolds, double slenderness,
                                  const ContactParams& contact) {
    return friction_load_scale(reynolds, slenderness, contact.shear_rate, contact.load_scale);
}

/// The lubrication range d/4 in diameters: the gap below which the correction acts.
inline constexpr double lubrication_range_in_diameters = 0.25;

/// Axis distance d + d/4 below which two segments interact (lubrication range; contact, at
/// d + h_r, is inside it), L. The neighbour search and the pair loop use this one value.
inline double interaction_range(const FiberParams& fibers) {
    return (1.0 + lubrication_range_in_diameters) * fibers.diameter();
}

/// Hertz normal law |F_n| = F_ref (|delta| / ell)^(3/2) for delta = h - h_r <= 0.
/// Default (docs/design.md 4.5): F_ref = K 6 pi eta d^2 gamma_dot, ell = h_r (rate independent).
/// Option "paper" (seed eq. hertz): F_ref = F0 (with contact.load_scale), ell = L = 1.
struct HertzNormalLaw {
    double reference_force = 0.0; ///< F_ref, fiber unit times L
    double length_scale = 1.0;    ///< ell, L

    static HertzNormalLaw from(const ContactParams& contact, const FiberParams& fibers,
                               double reynolds) {
        const double rp = fibers.slenderness();
        if (contact.stiffness_law == ContactStiffness::paper) {
            return {friction_load_scale(reynolds, rp, contact), 1.0};
        }
        return {contact.stiffness * hydrodynamic_force_scale(reynolds, rp),
                contact.roughness * fibers.diameter()};
    }
    /// |F_n| at surface overlap delta (L); 0 for delta >= 0.
    double force(double delta) const {
        if (delta >= 0.0) {
            return 0.0;
        }
        const double x = -delta / length_scale;
        return reference_force * x * std::sqrt(x);
    }
    /// Tangent stiffness d|F_n|/d|delta| = 1.5 |F_n| / |delta| (fiber unit times L per L).
    double stiffness(double delta) const {
        if (delta >= 0.0) {
            return 0.0;
        }
        return 1.5 * reference_force * std::sqrt(-delta / length_scale) / length_scale;
    }
    /// Potential U(delta) = (2/5) F_ref ell (|delta|/ell)^(5/2), so that |F_n| = -dU/dh.
    double energy(double delta) const {
        if (delta >= 0.0) {
            return 0.0;
        }
        const double x = -delta / length_scale;
        return 0.4 * reference_force * length_scale * x * x * std::sqrt(x);
    }
};

/// Coulomb friction limit |F_t| <= mu |F_n| with mu from contact.friction.
struct FrictionLaw {
    using Kind = FrictionModel;
    Kind kind = Kind::load_dependent;
    double coefficient = 0.5; ///< mu for Kind::constant
    double load_scale = 1.0;  ///< F0, fiber unit times L (Kind::load_dependent)

    static FrictionLaw from(const ContactParams& contact, const FiberParams& fibers,
                            double reynolds) {
        FrictionLaw law;
        law.kind = contact.friction_law;
        law.coefficient = contact.friction_coefficient;
        law.load_scale = friction_load_scale(reynolds, fibers.slenderness(), contact);
        return law;
    }

    /// y / tanh(y), finite and smooth at y = 0 (series 1 + y^2/3 - y^4/45 below 1e-3).
    static double y_coth_y(double y) {
        if (y < 1e-3) {
            const double y2 = y * y;
            return 1.0 + y2 / 3.0 - y2 * y2 / 45.0;
        }
        return y / std::tanh(y);
    }
    /// Brizmer et al. (2007), seed eq. frictionlaw: mu = 0.27 coth(0.27 x^0.35), x = |F_n|/F0.
    /// Infinite at x = 0 (no load); use traction_limit() for forces.
    double mu(double normal_force) const {
        switch (kind) {
        case Kind::load_dependent: {
            const double y = 0.27 * std::pow(normal_force / load_scale, 0.35);
            return 0.27 / std::tanh(y);
        }
        case Kind::constant:
            return coefficient;
        case Kind::none:
            return 0.0;
        }
        return 0.0;
    }
    /// mu |F_n| (fiber unit times L). For Brizmer: F0 x^0.65 (y coth y), y = 0.27 x^0.35,
    /// i.e. 0.27 x coth(y) F0 without dividing by a vanishing tanh: tends to F0 x^0.65.
    double traction_limit(double normal_force) const {
        switch (kind) {
        case Kind::load_dependent: {
            if (normal_force <= 0.0) {
                return 0.0;
            }
            const double x = normal_force / load_scale;
            const double y = 0.27 * std::pow(x, 0.35);
            return load_scale * std::pow(x, 0.65) * y_coth_y(y);
        }
        case Kind::constant:
            return coefficient * normal_force;
        case Kind::none:
            return 0.0;
        }
        return 0.0;
    }

    struct Coulomb {
        double mu = 0.0;    ///< mu(normal_force)
        double limit = 0.0; ///< traction_limit(normal_force)
    };
    /// mu and mu |F_n| of one contact, bit for bit those of mu() and traction_limit(), with
    /// Brizmer's power x^0.35 and its tanh computed once for both.
    Coulomb coulomb(double normal_force) const {
        if (kind != Kind::load_dependent) {
            return {mu(normal_force), traction_limit(normal_force)};
        }
        const double x = normal_force / load_scale;
        const double y = 0.27 * std::pow(x, 0.35);
        const double tanh_y = std::tanh(y);
        if (normal_force <= 0.0) {
            return {0.27 / tanh_y, 0.0};
        }
        const double y_coth = y < 1e-3 ? y_coth_y(y) : y / tanh_y;
        return {0.27 / tanh_y, load_scale * std::pow(x, 0.65) * y_coth};
    }
};

/// Cundall-Strack tangential spring with a Coulomb cap (the "linear history" tangential model
/// of LAMMPS's granular sub-models): the spring xi (L) of a contact is carried from step to
/// step, rotated onto the current tangent plane keeping its length, and advanced by the
/// tangential relative velocity times dt; F_t = -k_t xi with k_t = ratio x the normal law's
/// tangent stiffness. Beyond the traction limit mu |F_n| the contact slips: F_t sits on the
/// limit and xi shrinks to -F_t / k_t. Forces in the fiber unit times L.
struct TangentialSpringLaw {
    double stiffness_ratio = 2.0 / 7.0; ///< k_t / k_n (contact.tangential_stiffness)

    static TangentialSpringLaw from(const ContactParams& contact) {
        return {contact.tangential_stiffness};
    }

    struct Result {
        Vec3 force;  ///< F_t on a (b gets -F_t)
        Vec3 spring; ///< xi after this step, to keep for the next
    };
    /// old_spring: xi of the last step (nullptr for a new contact); normal: unit normal from b
    /// to a; relative_velocity: v_a - v_b at the contact points (gamma_dot L); dt in 1 /
    /// gamma_dot; normal_stiffness: d|F_n|/d|delta|; traction_limit: mu |F_n|.
    Result evaluate(const Vec3* old_spring, const Vec3& normal, const Vec3& relative_velocity,
                    double dt, double normal_stiffness, double traction_limit) const {
        Vec3 spring;
        if (old_spring != nullptr) {
            // Rotate the old spring into the current tangent plane, keeping its length.
            const Vec3 old = *old_spring;
            spring = old - dot(old, normal) * normal;
            const double len = norm(spring);
            if (len > 0.0) {
                spring *= norm(old) / len;
            }
        }
        const Vec3& vrel = relative_velocity;
        spring += (vrel - dot(vrel, normal) * normal) * dt;
        const double kt = stiffness_ratio * normal_stiffness;
        Vec3 tangential = -kt * spring;
        const double magnitude = norm(tangential);
        if (magnitude > traction_limit) {
            // Slip: the force sits on the Coulomb limit and the spring shrinks to match.
            tangential *= magnitude > 0.0 ? traction_limit / magnitude : 0.0;
            spring = kt > 0.0 ? tangential * (-1.0 / kt) : Vec3{};
        }
        return {tangential, spring};
    }
};

/// Lubrication correction of Lindstrom and Uesaka (2008), seed eqs. lub1, lub2 and the min
/// rule. All coefficients C give a TOTAL force F = -C hdot on the pair (fiber unit times L per
/// gamma_dot L), hdot the relative normal velocity of the closest points.
struct LubricationLaw {
    bool enabled = true;
    bool theory = false; ///< "theory": exact lubrication limits; "paper": seed formulas
    double reynolds = 0.1;
    double slenderness = 1.0 / 16.0; ///< r_p = d/L
    double diameter = 1.0 / 16.0;    ///< d, L
    double roughness = 0.05 / 16.0;  ///< h_r, L: the gap floor
    double range = 0.25 / 16.0;      ///< d/4, L: the correction acts for h < d/4

    static LubricationLaw from(const LubricationParams& lub, const ContactParams& contact,
                               const FiberParams& fibers, double reynolds) {
        LubricationLaw law;
        law.enabled = lub.enabled;
        law.theory = lub.prefactor_set == LubricationPrefactors::theory;
        law.reynolds = reynolds;
        law.slenderness = fibers.slenderness();
        law.diameter = fibers.diameter();
        law.roughness = contact.roughness * fibers.diameter();
        law.range = lubrication_range_in_diameters * fibers.diameter();
        return law;
    }

    /// Non-parallel (crossed) cylinders, total force per hdot: seed eq. lub1 (Yamane 1994),
    /// 12 / (Re sin(alpha) h); "theory": 6 pi eta a^2 / (h sin alpha), i.e. 6 / (Re sin alpha h).
    double crossed(double gap, double sin_angle) const {
        const double prefactor = theory ? 6.0 : 12.0;
        return prefactor / (reynolds * std::max(sin_angle, 1e-300) * gap);
    }
    /// Parallel cylinders, force per unit length per hdot: seed eq. lub2 (Kromkamp 2005),
    /// 4 / (pi Re r_p^2) (A1 + A2 h/a) (h/a)^(-3/2), a = d/2; "theory": (3 pi/2) eta (a/h)^(3/2)
    /// per length, i.e. 6 / (Re r_p^2) (a/h)^(3/2).
    double parallel_per_length(double gap) const {
        const double a = 0.5 * diameter;
        const double x = gap / a;
        const double rp2 = slenderness * slenderness;
        if (theory) {
            return 6.0 / (reynolds * rp2 * x * std::sqrt(x));
        }
        constexpr double a1 = 3.0 * std::numbers::pi * std::numbers::sqrt2 / 8.0;
        constexpr double a2 = 207.0 * std::numbers::pi * std::numbers::sqrt2 / 160.0;
        return 4.0 / (std::numbers::pi * reynolds * rp2) * (a1 + a2 * x) / (x * std::sqrt(x));
    }
    /// The min rule F^l = min(F1/ds, F2) per length, as a total over the pair's length share
    /// `length` (ds for crossing segments): min(F1, F2 length).
    double full(double gap, double sin_angle, double length) const {
        return std::min(crossed(gap, sin_angle), parallel_per_length(gap) * length);
    }
    /// Correction coefficient F^lc = F^l(max(h, h_r)) - F^l(d/4) for h < d/4, else 0.
    double correction(double gap, double sin_angle, double length) const {
        if (!enabled || gap >= range) {
            return 0.0;
        }
        const double h = std::max(gap, roughness);
        return std::max(full(h, sin_angle, length) - full(range, sin_angle, length), 0.0);
    }
};

/// Repulsive part of the Morse potential between a fiber point and a wall (seed, walls):
/// U(r) = D_e (1 - exp(-beta (r - r_e)))^2 for r < r_e, 0 beyond (the Morse potential shifted
/// by D_e and cut at its minimum), so F = -dU/dr = 2 beta D_e (exp(-2 beta (r - r_e)) -
/// exp(-beta (r - r_e))) >= 0 pushes the point away from the wall. r: distance to the wall, L.
struct WallLaw {
    double strength = 0.0; ///< D_e in fiber force unit times L^2 (converted from WallParams)
    double beta = 50.0;    ///< 1 / range, 1/L
    double cutoff = 0.15;  ///< r_e, L

    static WallLaw from(const WallParams& walls, const FiberParams& fibers, double reynolds) {
        return {walls.strength * viscous_to_fiber_force(reynolds, fibers.slenderness()),
                1.0 / walls.range, walls.cutoff};
    }
    /// Total repulsive force on one point at distance r from the wall (fiber unit times L).
    double force(double r) const {
        if (r >= cutoff) {
            return 0.0;
        }
        const double e = std::exp(-beta * (r - cutoff));
        return 2.0 * beta * strength * (e * e - e);
    }
    /// U(r), fiber unit times L^2.
    double energy(double r) const {
        if (r >= cutoff) {
            return 0.0;
        }
        const double u = 1.0 - std::exp(-beta * (r - cutoff));
        return strength * u * u;
    }
};

} // namespace fibershear
