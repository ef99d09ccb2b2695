#pragma once
/// \file Model.hpp
/// The physical system of a run and its time step (docs/design.md section 3): the flow between the
/// sliding walls and, with a suspension, the fibers and their interactions. Model::step()
/// reads top to bottom like the method section of the paper.

#include "core/Parameters.hpp"
#include "fluid/NavierStokes.hpp"
#include "grid/StaggeredGrid.hpp"
#include "simulation/Observables.hpp"
#include "simulation/Suspension.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace fibershear {

/// Owns the solvers of one run; built from validated parameters, allocates everything in the
/// constructor.
class Model {
  public:
    /// `params` validated (io/Config). Places the fibers (InputError when the volume fraction
    /// cannot be placed) and starts them at the local fluid velocity.
    explicit Model(const Parameters& params);

    /// One time step of docs/design.md section 3.
    void step();

    const Parameters& parameters() const { return m_params; }
    const StaggeredGrid& grid() const { return m_grid; }
    const NavierStokes& flow() const { return m_flow; }
    NavierStokes& flow() { return m_flow; }

    /// fibers placed (realised) and their volume fraction
    long fiber_count() const { return m_suspension ? m_suspension->count() : 0; }
    double fiber_volume_fraction() const {
        return m_suspension ? m_suspension->volume_fraction() : 0.0;
    }
    /// The fibers and their interactions; nullptr for a flow-only run.
    const Suspension* suspension() const { return m_suspension.get(); }
    Suspension* suspension() { return m_suspension.get(); }

    /// The time-series quantities computable in this build at the current state; the strain
    /// column is left to the caller (the clock owns it).
    Observables observe() const;
    /// The value shown as "eta_r" in the progress line: 1 + Sigma^f_xy with fibers, the wall
    /// shear stress without.
    double progress_viscosity() const;

    /// Throws InstabilityError when the state is not finite or the CFL number exceeds
    /// limits.cfl (naming the cell), or a fiber is stretched or overlaps beyond limits.*
    /// (naming the fiber); always with the step, the strain and the quantity.
    void check_stability(long step, double strain) const;

    /// Accumulated wall seconds per part of the step (name, seconds).
    std::vector<std::pair<std::string, double>> timings() const;

  private:
    Parameters m_params;
    StaggeredGrid m_grid;
    NavierStokes m_flow;
    std::unique_ptr<Suspension> m_suspension;
};

} // namespace fibershear
