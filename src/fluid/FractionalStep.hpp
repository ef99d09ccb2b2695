#pragma once
/// \file FractionalStep.hpp
/// The state and the loops of the flow step (docs/design.md section 3, "Fluid"), written once
/// for the serial solver NavierStokes (fluid/NavierStokes.hpp: its fields are the whole grid)
/// and the slab-decomposed DistributedFlow (src/parallel: its fields are a rank's z-slab, with
/// z ghost planes from the neighbouring ranks). A derived solver supplies only what differs:
/// the Helmholtz and Poisson solves on its plane buffers, where the z plane next to its last
/// (first) plane comes from, the z ghosts, and the reduction of a maximum over its part.
///
/// One step, in this order (the numbers of docs/design.md section 3):
///   1. explicit right-hand sides: AB2 convection in divergence form (Euler on the first
///      step), the old pressure gradient, the body force, the explicit half of Crank-Nicolson,
///      written straight into the plane buffers (fluid/FluidKernels.hpp);
///   2. the three Crank-Nicolson Helmholtz solves;
///   3. div u* / dt, the first half of the pressure update, the Poisson solve;
///   4. u = u* - dt grad phi, p += phi, then the ghosts.

#include "fluid/Boundary.hpp"
#include "fluid/SpectralKernels.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <omp.h>

#include <array>
#include <cstddef>
#include <vector>

namespace fibershear {

/// Timings of the parts of the steps so far, seconds accumulated (wall clock).
struct FluidTimers {
    double convection = 0.0; ///< explicit right-hand sides: convection, diffusion, grad p, f
    double helmholtz = 0.0;  ///< the three Crank-Nicolson solves
    double poisson = 0.0;    ///< div u*, the pressure-correction solve
    double projection = 0.0; ///< u = u* - dt grad phi, pressure update, ghosts
};

/// Accumulates the wall time of a scope into a timer (seconds).
class ScopedTimer {
  public:
    explicit ScopedTimer(double& total) : m_total(total), m_start(omp_get_wtime()) {}
    ~ScopedTimer() { m_total += omp_get_wtime() - m_start; }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

  private:
    double& m_total;
    double m_start;
};

/// Where the values of a solver's plane buffers lie: [p][k][i], x fastest, each x row padded
/// to row_length = 2 (nx/2 + 1) doubles, then the z planes k of the buffer, then the y plane p
/// (p = j for the centre kinds, j - 1 for DirichletFace), as SpectralSolver::plane_index and
/// DistributedSpectralSolver::plane_index.
struct PlaneLayout {
    int row_length = 0; ///< 2 (nx/2 + 1)
    int z_planes = 0;   ///< z planes of the buffer: nz, or the slab's local_nz
    std::size_t index(int i, int p, int k) const {
        return (static_cast<std::size_t>(p) * z_planes + k) * row_length + i;
    }
};

/// The ny x rows of one z plane: row j (nx values) at data + j * row_stride. A plane of a
/// plane buffer (row_stride = z_planes * row_length) or a packed copy from another rank
/// (row_stride = nx).
struct PlaneRows {
    const double* data = nullptr;
    std::size_t row_stride = 0;
    const double* row(int j) const { return data + static_cast<std::size_t>(j) * row_stride; }
};

/// The flow state and the loops of the step. Not used on its own: NavierStokes and
/// DistributedFlow derive from it. Allocates every field and buffer in the constructor; the
/// step allocates nothing here. The loops run on OpenMP threads, with results independent of
/// their count; the derived solver's hooks are called outside parallel regions.
class FractionalStep {
  public:
    FractionalStep(const FractionalStep&) = delete;
    FractionalStep& operator=(const FractionalStep&) = delete;

    void set_couette(); ///< u = y - Ly/2, v = w = 0, p = 0; time and step count zero
    void set_rest();    ///< fluid at rest; walls move at -+Ly/2 from t = 0+
    /// Restarts the clock and the AB2 history (the next step is an Euler step) after the
    /// velocity was set by hand; refills the ghosts.
    void reset_history();
    /// Restores the clock after a checkpoint's velocity, pressure and history were copied in;
    /// refills the ghosts.
    void restore_clock(double time, long steps, bool has_history);
    /// One fractional step (docs/design.md section 3) with body_force() in the momentum
    /// equation: predict() then finish_step().
    void step();
    /// The first half of a step: the explicit right-hand sides (with body_force()) and the
    /// three Crank-Nicolson solves, leaving the predicted velocity u* (not yet projected) in the
    /// solver's plane buffers (prediction()). Collective for DistributedFlow.
    void predict();
    /// A read-only view of the predicted velocity u* after predict(), indexable as the faces of
    /// a VectorField of field_grid() (x periodic through index wrapping; no ghosts are stored;
    /// a slab's z planes only).
    PredictionView prediction() const;
    /// The storage prediction() views, writable (u, v, w), for forces added straight into u*
    /// between predict() and finish_step() (the implicit coupling spreads its increment there,
    /// as NavierStokes::add_to_prediction adds a whole field): only the faces off the walls may
    /// change (v's spare plane after its last unknown stays zero).
    std::array<double*, 3> prediction_storage();
    /// The second half: the pressure Poisson solve and the projection of u* (with whatever was
    /// added to it), the pressure update and the clock. Collective for DistributedFlow.
    void finish_step();

    /// The velocity, the pressure and the body force (the f of eq. NS per unit volume, code
    /// units, on the velocity faces; read on the unknown faces, not cleared by the step) on
    /// field_grid(): the whole grid for NavierStokes, this rank's z-slab for DistributedFlow.
    VectorField& velocity() { return m_velocity; }
    const VectorField& velocity() const { return m_velocity; }
    CenterField& pressure() { return m_pressure; }
    const CenterField& pressure() const { return m_pressure; }
    VectorField& body_force() { return m_force; }
    const VectorField& body_force() const { return m_force; }

    const StaggeredGrid& grid() const { return m_grid; }             ///< the whole grid
    const StaggeredGrid& field_grid() const { return m_field_grid; } ///< the fields' grid
    double reynolds() const { return m_reynolds; }
    double dt() const { return m_dt; }
    double wall_velocity() const { return 0.5 * m_grid.ly(); } ///< Ly/2 (top +, bottom -)
    double time() const { return m_time; }
    long step_count() const { return m_steps; }
    /// False before the first step after set_couette, set_rest or reset_history (the next step
    /// is then an Euler step).
    bool has_history() const { return !m_first; }
    /// The AB2 history (for checkpoints): div(u u) of the last step at the unknowns of
    /// component c (0: u, 1: v, 2: w) of field_grid(), compact [k][j][i] with j over the
    /// unknowns (v: j = 1..ny-1, stored from 0). Meaningful when has_history().
    std::vector<double>& convection_history(int c) { return m_convection[c]; }
    const std::vector<double>& convection_history(int c) const { return m_convection[c]; }

    /// max |div u| dx / max |u| over all cells (relative divergence; round-off after a step).
    /// Collective for DistributedFlow (exactly the serial value for the same velocity).
    double max_divergence() const;
    /// max over all cells of (|u|/dx + |v|/dx + |w|/dx) dt, each the larger of the cell's two
    /// faces. Collective for DistributedFlow.
    double cfl() const;

    const FluidTimers& timers() const { return m_timers; }
    void reset_timers() { m_timers = FluidTimers{}; }

  protected:
    /// grid: the whole grid. field_grid: the fields' grid (nx x ny x nz, or a slab's
    /// nx x ny x local_nz). reynolds > 0, dt > 0 (1/gamma_dot), else std::invalid_argument
    /// naming `solver`. Leaves the fields zero: the derived constructor calls set_couette().
    FractionalStep(const StaggeredGrid& grid, const StaggeredGrid& field_grid, double reynolds,
                   double dt, const char* solver);
    ~FractionalStep() = default;

    /// The y and x ghosts of u, v, w (moving walls) and p (Neumann), then fill_z_ghosts().
    void fill_all_ghosts();

    StaggeredGrid m_grid;
    StaggeredGrid m_field_grid;
    PlaneLayout m_layout; ///< of m_rhs and m_phi: field_grid()'s z planes
    double m_reynolds;
    double m_dt;
    double m_b; ///< dt / (2 Re): the Crank-Nicolson diffusion coefficient
    VectorField m_velocity;
    VectorField m_force;
    CenterField m_pressure;
    /// Convective term div(u u) of the last step at the unknowns, [k][j][i] compact.
    std::vector<double> m_convection[3];
    FftwBuffer m_rhs[3]; ///< Helmholtz rhs, then u*, in the plane layout m_layout
    FftwBuffer m_phi;    ///< Poisson rhs, then phi
    double m_time = 0.0;
    long m_steps = 0;
    bool m_first = true;
    FluidTimers m_timers;

  private:
    /// Solves (a I - b Lap) phi = rhs in place on a plane buffer of `kind` (the derived
    /// solver's solve_in_place; collective for DistributedFlow).
    virtual void solve(BoundaryKind kind, double a, double b, double* buffer) = 0;
    /// Step 3's neighbour: w* of the z plane after the fields' last (periodic).
    virtual PlaneRows w_star_after_last() = 0;
    /// Step 4's neighbour: phi of the z plane before the fields' first (periodic).
    virtual PlaneRows phi_before_first() = 0;
    /// The fields' z ghost planes after fill_ghosts made them periodic copies: nothing more on
    /// the whole grid (this default), the neighbouring ranks' planes on a slab.
    virtual void fill_z_ghosts() {}
    /// values[0..count) = their maxima over every part of the grid, in place: as they are on
    /// the whole grid (this default), reduced over the ranks on a slab.
    virtual void reduce_max(double* /*values*/, int /*count*/) const {}

    void explicit_terms();  ///< step 1
    void solve_helmholtz(); ///< step 2
    void solve_poisson();   ///< step 3
    void project();         ///< step 4
};

} // namespace fibershear
