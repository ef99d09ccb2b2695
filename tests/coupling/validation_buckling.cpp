// Buckling of a flexible fiber in shear (Becker and Shelley 2001), bracketed from both sides of
// the threshold B~_c ~ 0.014 at AR 16 (benchmarks.md), with the real flow solver, at the
// paper's settings: AR 16, 17 points, dx = L/16, Re = 0.1, dt = 1e-4, the default implicit
// coupling (docs/fibers.md, "Coupling schemes").
//
// A fiber slightly bent (curvature 0.5/L, end-to-end 0.990) starts along the compressional
// axis of the shear at mid-height of a 1.5 x 1.5 x 1.25 L box. Well above the threshold
// (B~ = 0.1, 7 B~_c) the compression cannot amplify the bend: the fiber straightens
// (end-to-end above 0.999). Well below (B~ = 0.002, B~_c / 7) it amplifies it: the
// end-to-end distance falls below 0.95.
//
// The drive of buckling is the mid-fiber compression that the shear's compressional axis puts
// on the fiber. With the seed's explicit coupling it depends on the viscous number
// dt / (Re dx^2) (0.119 eta gamma_dot L^2 at t = 0.25 at the paper's settings against 0.295 at
// a tenth of the viscous number, not converged: docs/fibers.md, "Findings"); with the implicit
// coupling it is converged: the test compares dt = 1e-4 with 5e-5 and 2.5e-5 (5 %).
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"
#include "simulation/CoupledStep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace fibershear;

namespace {

struct BucklingRun {
    double start_end_to_end;
    double min_end_to_end;
    double end_to_end_at_half; // at t = 0.5
    double max_end_to_end;
    double max_stretch;
    double compression; // -T at mid-fiber at t = 0.25, eta gamma_dot L^2
};

BucklingRun run_buckling(double b_tilde, double t_end, double dt,
                         CouplingScheme scheme = CouplingScheme::implicit, int substeps = 1) {
    const double reynolds = 0.1;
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
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt, scheme, substeps);
    immersed.set_substep_interactions([](double, const PointArrays&) {}); // a lone fiber
    immersed.initialize(fluid.velocity());
    BucklingRun run{norm(fibers.end_to_end(0)), 1.0, 0.0, 0.0, 0.0, 0.0};
    const long steps = std::lround(t_end / dt);
    for (long step = 1; step <= steps; ++step) {
        coupled_step(fluid, immersed);
        const double e = norm(fibers.end_to_end(0));
        run.min_end_to_end = std::min(run.min_end_to_end, e);
        run.max_end_to_end = std::max(run.max_end_to_end, e);
        run.max_stretch = std::max(run.max_stretch, immersed.inextensibility_error());
        if (step == std::lround(0.5 / dt)) {
            run.end_to_end_at_half = e;
        }
        if (step == std::lround(0.25 / dt)) {
            // Tension in the fiber's force unit rho (pi/4) d^2 gamma_dot^2 L^2; times
            // Re (pi/4) r_p^2 it is in eta gamma_dot L^2. Mid-fiber: half-points 7.5, 8.5.
            run.compression =
                -0.5 * (fibers.tension[7] + fibers.tension[8]) * reynolds * params.section();
        }
    }
    std::printf(
        "%s, dt = %g, %d sub-step(s), B~ = %g: end-to-end start %.5f, min %.5f, at t = 0.5 %.5f; "
        "max %.5f; max stretch %.2e; mid-fiber compression at t = 0.25: %.4f\n",
        scheme == CouplingScheme::implicit ? "implicit" : "explicit", dt, substeps, b_tilde,
        run.start_end_to_end, run.min_end_to_end, run.end_to_end_at_half, run.max_end_to_end,
        run.max_stretch, run.compression);
    return run;
}

} // namespace

TEST(Buckling, StiffFiberWellAboveThresholdStraightens) {
    const BucklingRun run = run_buckling(0.1, 1.0, 1e-4);
    // Never bent further than its start (1e-4: the first step's adjustment of the lengths),
    // and straight by t = 1 (measured 0.99875 at t = 0.5: the converged coupling resists the
    // relaxation with the fluid's full drag, where the explicit one straightened it by 0.5).
    EXPECT_GT(run.min_end_to_end, run.start_end_to_end - 1e-4);
    EXPECT_GT(run.end_to_end_at_half, run.start_end_to_end + 0.005);
    EXPECT_GT(run.max_end_to_end, 0.999);
    EXPECT_LT(run.max_stretch, 1e-4);
}

TEST(Buckling, FlexibleFiberWellBelowThresholdBuckles) {
    const BucklingRun run = run_buckling(0.002, 1.5, 1e-4);
    EXPECT_LT(run.min_end_to_end, 0.95);
    EXPECT_LT(run.max_stretch, 1e-4);
}

TEST(Buckling, MidFiberCompressionIsConvergedAtThePapersTimeStep) {
    const double paper = run_buckling(0.1, 0.25, 1e-4).compression;
    const double half = run_buckling(0.1, 0.25, 5e-5).compression;
    const double quarter = run_buckling(0.1, 0.25, 2.5e-5).compression;
    const double seed = run_buckling(0.1, 0.25, 1e-4, CouplingScheme::explicit_).compression;
    EXPECT_GT(paper, 0.0); // compressed along the compressional axis
    EXPECT_NEAR(paper / quarter, 1.0, 0.05);
    EXPECT_NEAR(half / quarter, 1.0, 0.05);
    // The explicit scheme at the paper's dt carries well under the converged compression
    // (measured 0.119 against the small-dt 0.295 of docs/fibers.md).
    EXPECT_LT(seed, 0.6 * quarter);
}

TEST(Buckling, MidFiberCompressionIsTheConvergedOneWithFourSubSteps) {
    // The studies' flow step with fiber sub-steps (docs/performance.md, "Time step"): dt =
    // 4e-4 in four fiber sub-steps of 1e-4 carries the converged compression of dt = 2.5e-5,
    // within the same 5 % as the paper's dt does without sub-steps.
    const double quarter = run_buckling(0.1, 0.25, 2.5e-5).compression;
    const double substepped =
        run_buckling(0.1, 0.25, 4e-4, CouplingScheme::implicit, 4).compression;
    EXPECT_NEAR(substepped / quarter, 1.0, 0.05);
}
