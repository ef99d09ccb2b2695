#pragma once
/// \file FiberSolver.hpp
/// One time step of every fiber's equation of motion (docs/design.md section 3, "Fiber"; seed paper
/// eqs. (pinal), (Poission), (BC); Huang, Shin and Sung 2007), neutrally buoyant form:
///
///   X_tt = F^a + (T X_s)_s - B X_ssss - F + F^f,
///
/// per unit length in the fiber's force unit rho (pi d^2/4) gamma_dot^2 L. F^a is the fluid
/// acceleration at the point, (U_ib^n - U_ib^(n-1)) / dt; F the coupling force (force of the
/// fiber on the fluid; the fiber feels -F); F^f the interaction force. Per fiber:
///  1. X* = 2 X^n - X^(n-1).
///  2. Predictor without tension, bending implicit: M0 (X^p - X*) = W G - B K X*,
///     M0 = W/dt^2 + B K, G = F^a - F + F^f. M0 is the same for every fiber: factored once.
///  3. Tension: the discrete inextensibility |D_k^(n+1)|^2 = 1 of every segment, linearised
///     about D* = D(X*) (identical to Huang et al.'s tension equation with its penalty term
///     (1 - 2 |D^n|^2 + |D^(n-1)|^2) / (2 dt^2)), with the tension forces T_k D*_k acting
///     through the same implicit operator M0 as the position: P T = b with
///     P_kl = (D*_k . D*_l) Q_kl, Q = E M0^-1 E^T / ds (E: the segment difference). For
///     B = 0 this is Huang et al.'s tridiagonal equation. With implicit bending M0^-1 is not
///     diagonal: the discrete bending energy also resists non-uniform point spacing, by up to
///     B (16/ds^4) dt^2 ~ 6 times the mass term at B~ = 0.2, dt = 1e-4, which a tridiagonal
///     equation built on the mass term ignores. P is a dense SPD (N_p-1)^2 matrix (Schur
///     product of a Gram matrix and the constant SPD Q): one Cholesky factorisation per fiber.
///  4. Position: X^(n+1) = X^p + M0^-1 t(T), t_i = (T_i D*_i - T_(i-1) D*_(i-1)) / ds: tension
///     (a Lagrange multiplier of the constraint at n+1) and bending both implicit.
///     Then up to max_corrections Newton corrections (same factored P) of the quadratic term
///     |D^(n+1) - D*|^2 the linearisation drops, until every |1 - |D_k|^2| < tolerance. That
///     term is (motion per step / ds)^2: for a strongly bent fiber (curvature 2/L) relaxing at
///     B~ = 0.2 it stretched segments by 2e-3 per step without corrections (with either the
///     tridiagonal or the dense tension equation), < 1e-4 with them.
///  5. U = (X^(n+1) - X^n) / dt; previous_position = X^n; position = X^(n+1).
/// All solves are for increments (X^p - X*, X^(n+1) - X^p), so round-off is relative to the
/// motion, not to the coordinates.

#include "fibers/FiberSet.hpp"

#include <vector>

namespace fibershear {

/// Steps the fibers of a FiberSet in time. Allocates its per-thread scratch once.
class FiberSolver {
  public:
    /// points_per_fiber N_p >= 3; bending: B of eq. (pinal) (see bending_coefficient); dt > 0.
    /// The fiber's own mass (W, the trapezoidal weights): for step().
    FiberSolver(int points_per_fiber, double bending, double dt);
    /// A massless fiber that drags the local fluid mass `mass` (one positive value per point,
    /// in the fiber's mass unit (pi/4) r_p^2 ds rho L^3, so that W is the fiber's own): for
    /// step_massless() (the implicit coupling, docs/fibers.md).
    FiberSolver(int points_per_fiber, double bending, double dt, std::vector<double> mass);

    /// One step of every fiber. Reads position, previous_position, coupling_force,
    /// interaction_force, rotation_force, fluid_velocity, previous_fluid_velocity; writes
    /// position, previous_position, velocity and tension.
    void step(FiberSet& fibers);

    /// One step of every fiber as a massless inextensible elastica carried by the fluid
    /// (the implicit coupling): with the local fluid mass M per point and the predicted fluid
    /// velocity J u* at the points (`fluid_prediction`), solves
    ///   M (X^(n+1) - X^n - dt J u*) / dt^2 = W (F^f + rotation_force - F^(n-1)) + tension
    ///                                        - bending(X^(n+1)),   |D_k^(n+1)| = 1,
    /// (F^(n-1) = coupling_force) with tension and bending implicit, and writes the force
    /// increment dF = (M / W) (X^(n+1) - X^n - dt J u*) / dt^2 per unit fiber mass into
    /// `force_increment` (resized to the point count). Writes position, previous_position,
    /// velocity and tension; does not change coupling_force.
    void step_massless(FiberSet& fibers, const PointArrays& fluid_prediction,
                       PointArrays& force_increment);
    /// The same for the fibers `subset` alone (indices into fibers, each once), the others'
    /// points and increments untouched: a rank's own fibers (docs/scaling.md, "Fibers across
    /// ranks"). inextensibility_error() is then over those fibers.
    void step_massless(FiberSet& fibers, const PointArrays& fluid_prediction,
                       PointArrays& force_increment, const std::vector<int>& subset);

    /// Max over all segments of | |X_{k+1} - X_k| / ds - 1 | after the last step.
    double inextensibility_error() const { return m_inextensibility_error; }
    double bending() const { return m_bending; }
    double dt() const { return m_dt; }

    /// Fibers stepped together by step_lanes: one per lane of the CPU's vector registers.
    static constexpr int batch = 8;

  private:
    /// Every fiber, or those of `subset` when it is not nullptr.
    void run(FiberSet& fibers, const PointArrays* prediction, PointArrays* increment,
             const std::vector<int>* subset = nullptr);
    /// The values of W fibers at one entry, one fiber per lane: a vector of the compiler's
    /// (GCC and Clang vector extensions), whose arithmetic is the scalar arithmetic lane by
    /// lane (IEEE rounding of each; with -ffp-contract=off nothing is fused), and its mask.
    template <int W> struct LaneTypes {
        typedef double Value __attribute__((vector_size(W * sizeof(double))));
        typedef long Mask __attribute__((vector_size(W * sizeof(long))));
    };
    /// The scratch of step_lanes for W fibers.
    template <int W> struct LaneScratch {
        using V = typename LaneTypes<W>::Value;
        std::vector<V> star, pred, g, t, bend; ///< [3 x N]: X*, X^p - X*, G, tension, bending
        std::vector<V> seg;                    ///< [3 x (N-1)] D* on the half-points
        std::vector<V> schur;                  ///< [(N-1) x (N-1)] P, then its Cholesky factor
        std::vector<V> tension, correction, residual; ///< [N-1]
        std::vector<V> inverse_diagonal;              ///< [N-1] 1 / diag of P's factor
        explicit LaneScratch(int n);
    };
    /// One step of the W fibers fiber[0..W), each in a lane: every lane does one fiber's
    /// operations in the same order whatever W is, so a fiber's result does not depend on the
    /// batch it is stepped in (W = batch, and W = 1 for the fibers left over), bit for bit;
    /// with W = batch the lanes go through the vector units together where one fiber's
    /// recurrences would wait on each other.
    template <int W>
    void step_lanes(FiberSet& fibers, const int* fiber, LaneScratch<W>& s, double& max_error,
                    const PointArrays* prediction, PointArrays* increment) const;

    /// Newton corrections stop when every |1 - |D_k|^2| is below this (length error 5e-9).
    static constexpr double tolerance = 1e-8;
    static constexpr int max_corrections = 4;

    int m_points;
    double m_bending;
    double m_dt;
    double m_ds;
    std::vector<double> m_mass; ///< per-point mass of M0 (W for step, the fluid's for massless)
    bool m_massless = false;
    std::vector<double> m_pivots, m_l1, m_l2; ///< LDL^T factors of M0 (per ds)
    std::vector<double> m_q;                  ///< Q = E M0^-1 E^T / ds, [(N-1) x (N-1)]
    std::vector<LaneScratch<1>> m_scratch;
    std::vector<LaneScratch<batch>> m_batch_scratch;
    double m_inextensibility_error = 0.0;
};

/// Max over all segments of | |X_{k+1} - X_k| / ds - 1 | of the current positions.
double inextensibility_error(const FiberSet& fibers);

} // namespace fibershear
