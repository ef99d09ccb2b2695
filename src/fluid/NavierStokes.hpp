#pragma once
/// \file NavierStokes.hpp
/// The incompressible flow between the sliding walls (docs/design.md section 3, "Fluid"; the
/// paper's eq. NS in code units: du/dt + div(u u) = -grad p + Lap u / Re + f, div u = 0).
/// Staggered MAC grid; convection in divergence form, second order, Adams-Bashforth 2 (Euler
/// on the first step); Crank-Nicolson diffusion (one Helmholtz solve per component);
/// incremental pressure projection (Lap phi = div u* / dt, u = u* - dt grad phi,
/// p += phi - dt/(2 Re) Lap phi). Walls at y = 0 and Ly moving at -Ly/2 and +Ly/2 in x.

#include "fluid/SpectralSolver.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <fftw3.h>

#include <array>
#include <vector>

namespace fibershear {

/// Timings of the parts of the steps so far, seconds accumulated (wall clock).
struct FluidTimers {
    double convection = 0.0; ///< explicit right-hand sides: convection, diffusion, grad p, f
    double helmholtz = 0.0;  ///< the three Crank-Nicolson solves
    double poisson = 0.0;    ///< div u*, the pressure-correction solve
    double projection = 0.0; ///< u = u* - dt grad phi, pressure update, ghosts
};

/// The flow solver. Allocates everything and makes the FFTW plans in the constructor; step()
/// allocates nothing.
class NavierStokes {
  public:
    /// reynolds > 0, dt > 0 (1/gamma_dot). fftw_flags: FFTW planner flags (FFTW_ESTIMATE gives
    /// deterministic plans). Starts from Couette flow (set_couette).
    NavierStokes(const StaggeredGrid& grid, double reynolds, double dt,
                 unsigned fftw_flags = FFTW_ESTIMATE);

    void set_couette(); ///< u = y - Ly/2, v = w = 0, p = 0; time and step count zero
    void set_rest();    ///< fluid at rest; walls move at -+Ly/2 from t = 0+
    /// Restarts the clock and the AB2 history (the next step is an Euler step) after the
    /// velocity was set by hand; refills the ghosts.
    void reset_history();
    /// One fractional step (docs/design.md section 3), with body_force() in the momentum equation:
    /// predict() then finish_step().
    void step();
    /// The first half of a step: the explicit right-hand sides (with body_force()) and the
    /// three Crank-Nicolson solves, leaving the predicted velocity u* (not yet projected) in the
    /// solver's plane buffers (prediction()).
    void predict();
    /// A read-only view of the predicted velocity u* after predict(), indexable as the faces of
    /// a VectorField (x, z periodic through index wrapping; no ghosts are stored).
    PredictionView prediction() const;
    /// The storage prediction() views, writable (u, v, w), for forces added straight into u*
    /// between predict() and finish_step() (the implicit coupling spreads its increment there,
    /// as add_to_prediction adds a whole field): only the faces off the walls may change (v's
    /// spare plane after its last unknown stays zero).
    std::array<double*, 3> prediction_storage();
    /// u* += scale f on every unknown face (f: a body force on the velocity faces, ghosts
    /// ignored), between predict() and finish_step(): a force applied after the viscous solve.
    void add_to_prediction(const VectorField& f, double scale);
    /// The second half: the pressure Poisson solve and the projection of u* (with whatever
    /// add_to_prediction added), the pressure update and the clock.
    void finish_step();

    VectorField& velocity() { return m_velocity; }
    const VectorField& velocity() const { return m_velocity; }
    CenterField& pressure() { return m_pressure; }
    const CenterField& pressure() const { return m_pressure; }
    /// Body force per unit volume (the f of eq. NS, code units) on the velocity faces; filled
    /// by the coupling before each step, zero otherwise; step() reads it and does not clear it.
    VectorField& body_force() { return m_force; }
    const VectorField& body_force() const { return m_force; }

    const StaggeredGrid& grid() const { return m_grid; }
    double reynolds() const { return m_reynolds; }
    double dt() const { return m_dt; }
    double wall_velocity() const { return 0.5 * m_grid.ly(); } ///< Ly/2 (top +, bottom -)
    double time() const { return m_time; }
    long step_count() const { return m_steps; }

    /// Mean over both walls and the wall area of du/dy at the wall, in eta gamma_dot (1 for
    /// Couette).
    double wall_shear_stress() const;
    /// max |div u| dx / max |u| over cells (relative divergence; round-off after a step).
    double max_divergence() const;
    /// max over cells of (|u|/dx + |v|/dx + |w|/dx) dt, each the larger of the cell's two faces.
    double cfl() const;
    /// x-z average of u at each cell centre in y (ny values, gamma_dot L).
    std::vector<double> mean_profile() const;
    /// Re <u'v'> over the volume, u' = u minus its x-z mean, both at cell centres (eta gamma_dot).
    double reynolds_stress() const;
    /// The AB2 history (for checkpoints): div(u u) of the last step at the unknowns of
    /// component c (0: u, 1: v, 2: w), compact [k][j][i] with j over the unknowns (v: j = 1..
    /// ny-1, stored from 0). Meaningful when has_history().
    std::vector<double>& convection_history(int c) { return m_convection[c]; }
    const std::vector<double>& convection_history(int c) const { return m_convection[c]; }
    /// False before the first step after set_couette, set_rest or reset_history (the next step
    /// is then an Euler step).
    bool has_history() const { return !m_first; }
    /// Restores the clock after a checkpoint's velocity, pressure and history were copied in;
    /// refills the ghosts.
    void restore_clock(double time, long steps, bool has_history);

    const FluidTimers& timers() const { return m_timers; }
    void reset_timers() { m_timers = FluidTimers{}; }

    /// The largest dt with cfl <= cfl_limit for the Couette wall speed Ly/2 on this grid
    /// (advective_dt_limit, fluid/FluidKernels.hpp). AB2 with centred convection needs a CFL
    /// well below 1; the Crank-Nicolson diffusion adds no limit.
    static double max_stable_dt(const StaggeredGrid& grid, double cfl_limit);

  private:
    void explicit_terms();
    void solve_helmholtz();
    void solve_poisson();
    void project();

    StaggeredGrid m_grid;
    double m_reynolds;
    double m_dt;
    double m_b; ///< dt / (2 Re): the Crank-Nicolson diffusion coefficient
    SpectralSolver m_solver;
    VectorField m_velocity;
    VectorField m_force;
    CenterField m_pressure;
    /// Convective term div(u u) of the last step at the unknowns, [k][j][i] compact.
    std::vector<double> m_convection[3];
    FftwBuffer m_rhs[3]; ///< Helmholtz rhs, then u*, in the solver's plane layout
    FftwBuffer m_phi;    ///< Poisson rhs, then phi
    double m_time = 0.0;
    long m_steps = 0;
    bool m_first = true;
    FluidTimers m_timers;
};

} // namespace fibershear
