#pragma once
/// \file CoupledStep.hpp
/// One time step of the flow and its immersed fibers in the order each coupling scheme needs
/// (docs/fibers.md, "Coupling schemes"); the interactions at X^n come before it. Header only:
/// the Model and the coupling's validation tests take the same path.

#include "coupling/ImmersedFibers.hpp"
#include "fluid/FractionalStep.hpp"

namespace fibershear {

/// implicit: the forces F^(n-1), N^(n-1) at X^n into the predictor u*, the massless fiber solve
/// against J u*, the increment spread at X^n straight into u* (times dt), then the projection;
/// one set of kernel stencils at X^n serves both spreads and the interpolation. explicit: the
/// coupling force at u^n, then the whole fluid step with it. `fluid`: the whole grid's
/// NavierStokes, or a rank's DistributedFlow slab when `fibers` shares its work over the slabs
/// (ImmersedFibers::share_over, the implicit scheme only).
inline void coupled_step(FractionalStep& fluid, ImmersedFibers& fibers) {
    if (fibers.scheme() == CouplingScheme::implicit) {
        fibers.spread_prediction_force(fluid.body_force());
        fluid.predict();
        fibers.correct(PredictionTarget(fluid.prediction(), fluid.prediction_storage()),
                       fluid.dt());
        fluid.finish_step();
    } else {
        fibers.advance(fluid.velocity(), fluid.body_force());
        fluid.step();
    }
}

} // namespace fibershear
