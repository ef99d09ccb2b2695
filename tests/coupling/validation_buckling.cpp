// Buckling of a flexible fiber in shear (Becker and Shelley 2001), bracketed from both sides of
// the threshold B~_c ~ 0.014 at AR 16 (benchmarks.md), with the real flow solver.
//
// A fiber of AR 16 (17 points, dx = L/16: the paper's resolution), slightly bent (curvature
// 0.5/L, end-to-end 0.990), starts along the compressional axis of the shear at mid-height of
// a 1.5 x 1.5 x 1.25 L box. Well above the threshold (B~ = 0.1, 7 B~_c) the compression cannot
// amplify the bend: the fiber straightens (end-to-end -> 1). Well below (B~ = 0.002, B~_c / 7)
// it amplifies it: the end-to-end distance falls clearly below its start (measured 0.941;
// the converged value is lower still: 0.953, 0.941, 0.934 at dt = 1e-3, 5e-4, 2.5e-4).
//
// Re = 1, dt = 5e-4. The explicit coupling force F = (U - U_ib)/dt makes the fiber's tension
// depend on the viscous number nu dt / dx^2 = dt / (Re dx^2) (measured mid-fiber compression at
// t = 0.25 in eta gamma_dot L^2: 0.119 at Re = 0.1, dt = 1e-4 (0.26); 0.177 at Re = 0.1,
// dt = 5e-5 and 0.176 at Re = 1, dt = 5e-4 (both 0.13); 0.228 at 0.064; 0.295 at 0.026). Re = 1
// gives this test the small viscous number of a dt ten times smaller at Re = 0.1, which it
// could not afford. The threshold is an inertia-free result; at Re = 1 the fiber's inertia (its
// mass is the displaced fluid's) stays small.
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace fibershear;

namespace {

struct BucklingRun {
    double start_end_to_end;
    double min_end_to_end;
    double end_to_end_at_half; // at t = 0.5
    double max_stretch;
};

BucklingRun run_buckling(double b_tilde) {
    const double dt = 5e-4, reynolds = 1.0;
    const StaggeredGrid grid(24, 24, 20, 1.0 / 16.0);
    NavierStokes fluid(grid, reynolds, dt);
    fluid.set_couette();
    FiberParams params;
    params.points = 17;
    params.aspect_ratio = 16.0;
    params.bending_rigidity = b_tilde;
    FiberSet fibers(1, 17);
    const double c = std::sqrt(0.5);
    test::place_arc(fibers, 0, {0.75, 0.75, 0.625}, {c, -c, 0.0}, {c, c, 0.0}, 0.5);
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt);
    immersed.initialize(fluid.velocity());
    BucklingRun run{norm(fibers.end_to_end(0)), 1.0, 0.0, 0.0};
    const int steps = static_cast<int>(std::lround(1.5 / dt));
    for (int step = 1; step <= steps; ++step) {
        immersed.advance(fluid.velocity(), fluid.body_force());
        fluid.step();
        const double e = norm(fibers.end_to_end(0));
        run.min_end_to_end = std::min(run.min_end_to_end, e);
        run.max_stretch = std::max(run.max_stretch, immersed.inextensibility_error());
        if (step == static_cast<int>(std::lround(0.5 / dt))) {
            run.end_to_end_at_half = e;
        }
    }
    std::printf("B~ = %g: end-to-end start %.5f, min %.5f, at t = 0.5 %.5f; max stretch %.2e\n",
                b_tilde, run.start_end_to_end, run.min_end_to_end, run.end_to_end_at_half,
                run.max_stretch);
    return run;
}

} // namespace

TEST(Buckling, StiffFiberWellAboveThresholdStraightens) {
    const BucklingRun run = run_buckling(0.1);
    // Never bent further than its start (1e-4: the first step's adjustment of the lengths).
    EXPECT_GT(run.min_end_to_end, run.start_end_to_end - 1e-4);
    // Straight by t = 0.5 (measured 0.99999).
    EXPECT_GT(run.end_to_end_at_half, 0.999);
    EXPECT_LT(run.max_stretch, 1e-4);
}

TEST(Buckling, FlexibleFiberWellBelowThresholdBuckles) {
    const BucklingRun run = run_buckling(0.002);
    // Clearly below its start: at least 3 % shorter end to end (measured 5 %).
    EXPECT_LT(run.min_end_to_end, run.start_end_to_end - 0.03);
    EXPECT_LT(run.max_stretch, 1e-4);
}
