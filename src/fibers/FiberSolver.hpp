#pragma once
/// \file FiberSolver.hpp
/// One time step of every fiber's equation of motion (DESIGN.md section 3, "Fiber"; seed paper
/// eqs. (pinal), (Poission), (BC); Huang, Shin and Sung 2007), neutrally buoyant form:
///
///   X_tt = F^a + (T X_s)_s - B X_ssss - F + F^f,
///
/// per unit length in the fiber's force unit rho (pi d^2/4) gamma_dot^2 L. F^a is the fluid
/// acceleration at the point, (U_ib^n - U_ib^(n-1)) / dt; F the coupling force (force of the
/// fiber on the fluid; the fiber feels -F); F^f the interaction force. Per fiber:
///  1. X* = 2 X^n - X^(n-1).
///  2. Predictor without tension, bending implicit: (W/dt^2 + B K) X^p = W (X*/dt^2 + G),
///     G = F^a - F + F^f; so the bending force the tension must balance is the implicit one,
///     f^b = (X^p - X*)/dt^2 - G (consistent with step 4, where explicit bending at X* would
///     feed the stiff modes' large forces, of eigenvalue ~ 16/ds^4, into T).
///  3. Tension: the discrete constraint |D_k^(n+1)|^2 = 1 on every segment, linearised about
///     D* (identical to Huang et al.'s Poisson equation with its penalty term
///     (1 - 2 |D^n|^2 + |D^(n-1)|^2) / (2 dt^2)): one tridiagonal solve for T on the half-points.
///  4. Position with tension and bending implicit: (W/dt^2 + B K + L_T) X^(n+1) = W (X*/dt^2 + G),
///     one symmetric pentadiagonal solve shared by the three components.
///  5. U = (X^(n+1) - X^n) / dt; previous_position = X^n; position = X^(n+1).

#include "fibers/FiberSet.hpp"

#include <vector>

namespace fibershear {

/// Steps the fibers of a FiberSet in time. Allocates its per-thread scratch once.
class FiberSolver {
  public:
    /// points_per_fiber N_p >= 3; bending: B of eq. (pinal) (see bending_coefficient); dt > 0.
    FiberSolver(int points_per_fiber, double bending, double dt);

    /// One step of every fiber. Reads position, previous_position, coupling_force,
    /// interaction_force, fluid_velocity, previous_fluid_velocity; writes position,
    /// previous_position, velocity and tension.
    void step(FiberSet& fibers);

    /// Max over all segments of | |X_{k+1} - X_k| / ds - 1 | after the last step.
    double inextensibility_error() const { return m_inextensibility_error; }
    double bending() const { return m_bending; }
    double dt() const { return m_dt; }

  private:
    struct Scratch {
        std::vector<double> star, rhs, pred, g; ///< [3 x N]: X*, right side, X^p, G
        std::vector<double> d, e, f, pivots, l1, l2;  ///< pentadiagonal matrix and factors
        std::vector<double> sub, diag, super, tension, work; ///< tension system, [N-1]
        std::vector<double> seg;                ///< [3 x (N-1)] D* on the half-points
        explicit Scratch(int n);
    };
    void step_fiber(FiberSet& fibers, int fiber, Scratch& s, double& max_error) const;

    int m_points;
    double m_bending;
    double m_dt;
    double m_ds;
    // The tension-free matrix W/dt^2 + B K is the same for every fiber: factored once.
    std::vector<double> m_pred_pivots, m_pred_l1, m_pred_l2;
    std::vector<Scratch> m_scratch;
    double m_inextensibility_error = 0.0;
};

/// Max over all segments of | |X_{k+1} - X_k| / ds - 1 | of the current positions.
double inextensibility_error(const FiberSet& fibers);

} // namespace fibershear
