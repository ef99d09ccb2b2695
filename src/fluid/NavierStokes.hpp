#pragma once
/// \file NavierStokes.hpp
/// The incompressible flow between the sliding walls (docs/design.md section 3, "Fluid"; the
/// paper's eq. NS in code units: du/dt + div(u u) = -grad p + Lap u / Re + f, div u = 0).
/// Staggered MAC grid; convection in divergence form, second order, Adams-Bashforth 2 (Euler
/// on the first step); Crank-Nicolson diffusion (one Helmholtz solve per component);
/// incremental pressure projection (Lap phi = div u* / dt, u = u* - dt grad phi,
/// p += phi - dt/(2 Re) Lap phi). Walls at y = 0 and Ly moving at -Ly/2 and +Ly/2 in x.

#include "fluid/FractionalStep.hpp"
#include "fluid/SpectralSolver.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <fftw3.h>

#include <array>
#include <vector>

namespace fibershear {

/// The flow solver on the whole grid: the step of FractionalStep (fluid/FractionalStep.hpp)
/// with the serial SpectralSolver, periodic z ghosts, and the coupling's access to the
/// predicted velocity. Allocates everything and makes the FFTW plans in the constructor;
/// step() allocates nothing.
class NavierStokes final : public FractionalStep {
  public:
    /// reynolds > 0, dt > 0 (1/gamma_dot). fftw_flags: FFTW planner flags (FFTW_ESTIMATE gives
    /// deterministic plans). Starts from Couette flow (set_couette).
    NavierStokes(const StaggeredGrid& grid, double reynolds, double dt,
                 unsigned fftw_flags = FFTW_ESTIMATE);

    /// u* += scale f on every unknown face (f: a body force on the velocity faces, ghosts
    /// ignored), between predict() and finish_step(): a force applied after the viscous solve.
    void add_to_prediction(const VectorField& f, double scale);

    /// Mean over both walls and the wall area of du/dy at the wall, in eta gamma_dot (1 for
    /// Couette).
    double wall_shear_stress() const;
    /// x-z average of u at each cell centre in y (ny values, gamma_dot L).
    std::vector<double> mean_profile() const;
    /// Re <u'v'> over the volume, u' = u minus its x-z mean, both at cell centres (eta gamma_dot).
    double reynolds_stress() const;

    /// The largest dt with cfl <= cfl_limit for the Couette wall speed Ly/2 on this grid
    /// (advective_dt_limit, fluid/FluidKernels.hpp). AB2 with centred convection needs a CFL
    /// well below 1; the Crank-Nicolson diffusion adds no limit.
    static double max_stable_dt(const StaggeredGrid& grid, double cfl_limit);

  private:
    void solve(BoundaryKind kind, double a, double b, double* buffer) override;
    PlaneRows w_star_after_last() override;
    PlaneRows phi_before_first() override;

    SpectralSolver m_solver;
};

/// The mean shear rate du/dy of the middle half of the gap, in gamma_dot: the least-squares
/// slope of `profile` (mean_profile: the x-z mean of u at the cell centres y = (j + 1/2) dy)
/// over the centres with Ly/4 <= y <= 3 Ly/4. 1 for Couette flow; 0 for a plug that moves as
/// one body while the shear is confined to layers at the walls. NaN with fewer than two centres
/// there.
double core_shear_rate(const std::vector<double>& profile, double dy);

} // namespace fibershear
