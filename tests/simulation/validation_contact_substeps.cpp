// The stiff Hertz contact in the coupled step, with and without fiber sub-steps
// (coupling.substeps; docs/performance.md, "Time step"). Two crossing fibers at mid-height of
// a sheared box (the real flow solver, the implicit coupling, Re 0.1, dx = L/16), pressed
// together by a constant external load of 1 eta gamma_dot L^2 (no lubrication, no friction),
// from first touch. The contact force is explicit within a fiber solve, so its stable step is
// that of the contact against the local fluid mass: 1e-4 at K = 100 (the bracket of the
// contact's own test, Interactions.HertzContactStabilityLimitBracketsTheEstimate). Sub-steps
// give the contact the step dt / m.
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"
#include "interactions/Interactions.hpp"
#include "simulation/CoupledStep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

using namespace fibershear;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double re = 0.1;
constexpr double d = 1.0 / 16.0;
constexpr double hr = 0.05 * d;

struct ContactRun {
    double largest = 0.0; ///< largest |delta| / h_r over the run (infinite if it ran away)
    double last = 0.0;    ///< |delta| / h_r at the end
};

void place(FiberSet& f, int fiber, const Vec3& centre, const Vec3& direction) {
    for (int k = 0; k < 17; ++k) {
        const Vec3 x = centre + (k / 16.0 - 0.5) * direction;
        f.position.set(f.index(fiber, k), x);
        f.previous_position.set(f.index(fiber, k), x);
    }
}

ContactRun pressed_in_shear(double dt, int substeps, double t_end) {
    Parameters p;
    p.time.dt = dt;
    p.lubrication.enabled = false;
    p.contact.friction_law = FrictionModel::none;
    p.walls.cutoff = 1e-12;
    p.coupling.substeps = substeps;
    const StaggeredGrid grid(24, 24, 20, 1.0 / 16.0);
    NavierStokes fluid(grid, re, dt);
    fluid.set_couette();
    FiberSet f(2, 17);
    // Fiber a along x at mid-height, fiber b along z just above it, surfaces h_r apart: at
    // first touch. Each point of a is pushed up, each of b down: a total load per fiber of
    // 1 eta gamma_dot L^2 in the fiber's force unit (per unit length, fiber length 1).
    place(f, 0, {0.75, 0.75, 0.625}, {1.0, 0.0, 0.0});
    place(f, 1, {0.75 + 0.5 / 16.0, 0.75 + d + hr, 0.625 + 0.5 / 16.0}, {0.0, 0.0, 1.0});
    const double load = 1.0 / (re * 0.25 * pi * d * d);
    ImmersedFibers immersed(grid, f, p.fibers, re, dt, CouplingScheme::implicit, substeps);
    Interactions inter(p, {grid.lx(), grid.ly(), grid.lz()}, 0.5 * d);
    std::vector<double> mass = immersed.local_fluid_mass();
    for (double& m : mass) {
        m /= 16.0;
    }
    inter.set_point_mass(mass);
    ContactRun run;
    auto interact = [&](double step, const PointArrays& predicted) {
        f.interaction_force.fill(0.0);
        inter.compute(f, step, &predicted);
        for (int k = 0; k < 17; ++k) {
            f.interaction_force.y[f.index(0, k)] += load;
            f.interaction_force.y[f.index(1, k)] -= load;
        }
        for (const PairForce& pf : inter.pairs()) {
            run.largest = std::max(run.largest, pf.overlap * d / hr);
        }
    };
    immersed.set_substep_interactions(interact);
    immersed.initialize(fluid.velocity());
    const long steps = std::lround(t_end / dt);
    for (long step = 0; step < steps; ++step) {
        interact(dt / substeps, f.fluid_velocity);
        coupled_step(fluid, immersed);
        if (!(run.largest < 100.0)) {
            run.largest = std::numeric_limits<double>::infinity();
            return run;
        }
    }
    interact(dt / substeps, f.fluid_velocity);
    for (const PairForce& pf : inter.pairs()) {
        run.last = std::max(run.last, pf.overlap * d / hr);
    }
    std::printf("dt = %g, %d sub-step(s): largest |delta|/h_r %.4f, at t = %g %.4f\n", dt, substeps,
                run.largest, t_end, run.last);
    return run;
}

} // namespace

TEST(ContactSubSteps, FourSubStepsHoldTheContactAFlowStepOf4e4AloneBreaks) {
    // Within the run the fibers approach slowly (the fluid between them, one kernel width,
    // resists it), so the overlap is still growing at t = 0.1 (measured 0.179 h_r at
    // dt = 1e-4, against the static 0.264). At dt = 4e-4 without sub-steps the explicit
    // contact overshoots (0.28) and throws the fibers apart (no contact at the end: measured);
    // in four sub-steps it follows dt = 1e-4 (0.174, 2.6 % low, a sub-step's first-order
    // error in the overlap's slow growth), as do eight sub-steps of a flow step of 8e-4
    // (0.179).
    const ContactRun reference = pressed_in_shear(1e-4, 1, 0.1);
    const ContactRun four = pressed_in_shear(4e-4, 4, 0.1);
    const ContactRun eight = pressed_in_shear(8e-4, 8, 0.1);
    const ContactRun plain = pressed_in_shear(4e-4, 1, 0.1);
    ASSERT_GT(reference.last, 0.1);
    EXPECT_NEAR(four.last / reference.last, 1.0, 0.05);
    EXPECT_NEAR(four.largest / reference.largest, 1.0, 0.05);
    EXPECT_NEAR(eight.last / reference.last, 1.0, 0.05);
    EXPECT_GT(plain.largest, 1.3 * reference.largest);
    EXPECT_EQ(plain.last, 0.0);
}
