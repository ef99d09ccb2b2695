#pragma once
// One stiff fiber of the paper's resolution in shear (the Batchelor set-up): the amplitude of
// its stress over a window of its orbit, for the coupling-convergence validations.
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"
#include "rheology/Stress.hpp"
#include "simulation/CoupledStep.hpp"

#include <cmath>
#include <cstdio>

namespace fibershear::test {

/// The amplitude A V of Sigma_xy = A sin^2 phi cos^2 phi of one stiff fiber, fitted over
/// strain [0.25, t_end].
inline double stress_amplitude(CouplingScheme scheme, double dt, double reynolds, double t_end) {
    const StaggeredGrid grid(32, 32, 24, 1.0 / 16.0);
    NavierStokes fluid(grid, reynolds, dt);
    fluid.set_couette();
    FiberParams params;
    params.points = 17;
    params.aspect_ratio = 16.0;
    params.bending_rigidity = 1.0;
    FiberSet fibers(1, params.points);
    const double phi0 = 0.3;
    place_arc(fibers, 0, {1.0, 1.0, 0.75}, {std::sin(phi0), std::cos(phi0), 0.0},
              {std::cos(phi0), -std::sin(phi0), 0.0}, 0.0);
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt, scheme);
    immersed.initialize(fluid.velocity());
    StressScales scales;
    scales.reynolds = reynolds;
    scales.section = params.section();
    scales.volume = 2.0 * 2.0 * 1.5;
    scales.box_x = 2.0;
    scales.box_z = 1.5;
    const long steps = std::lround(t_end / dt);
    const long every = std::lround(0.05 / dt);
    double num = 0.0, den = 0.0;
    for (long s = 1; s <= steps; ++s) {
        coupled_step(fluid, immersed);
        if (s % every == 0 && static_cast<double>(s) * dt > 0.2) {
            const Vec3 p = fibers.end_to_end(0);
            const double phi = std::atan2(p.x, p.y);
            const double g = std::pow(std::sin(phi) * std::cos(phi), 2);
            const Tensor3 t = hydrodynamic_moment_stress(fibers, scales);
            num += g * 0.5 * (t(0, 1) + t(1, 0));
            den += g * g;
        }
    }
    const double a = num / den * scales.volume;
    std::printf("%s, dt = %g, Re = %g: A V = %.4f\n",
                scheme == CouplingScheme::implicit ? "implicit" : "explicit", dt, reynolds, a);
    return a;
}

} // namespace fibershear::test
