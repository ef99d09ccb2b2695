#pragma once
/// \file Model.hpp
/// The physical system of a run and its time step (DESIGN.md section 3): the flow between the
/// sliding walls and, with issues 3 and 4, the fibers and their interactions. Model::step()
/// reads top to bottom like the method section of the paper.

#include "core/Parameters.hpp"
#include "fluid/NavierStokes.hpp"
#include "grid/StaggeredGrid.hpp"
#include "simulation/Observables.hpp"

#include <string>
#include <utility>
#include <vector>

namespace fibershear {

/// Owns the solvers of one run; built from validated parameters, allocates everything in the
/// constructor.
class Model {
  public:
    /// `params` validated (io/Config). Throws InputError for a case this build cannot run
    /// (fibers requested before the fiber modules exist).
    explicit Model(const Parameters& params);

    /// One time step of DESIGN.md section 3.
    void step();

    const Parameters& parameters() const { return m_params; }
    const StaggeredGrid& grid() const { return m_grid; }
    const NavierStokes& flow() const { return m_flow; }
    NavierStokes& flow() { return m_flow; }

    long fiber_count() const { return 0; }              ///< fibers placed (realised)
    double fiber_volume_fraction() const { return 0.0; } ///< realised phi

    /// The time-series quantities computable in this build at the current state; the strain
    /// column is left to the caller (the clock owns it).
    Observables observe() const;
    /// The value shown as "eta_r" in the progress line: the wall shear stress until the fiber
    /// stress exists.
    double progress_viscosity() const;

    /// Throws InstabilityError when the state is not finite or the CFL number exceeds
    /// limits.cfl, naming the step, the strain, the quantity and the cell.
    void check_stability(long step, double strain) const;

    /// Accumulated wall seconds per part of the step (name, seconds).
    std::vector<std::pair<std::string, double>> timings() const;

  private:
    Parameters m_params;
    StaggeredGrid m_grid;
    NavierStokes m_flow;
};

} // namespace fibershear
