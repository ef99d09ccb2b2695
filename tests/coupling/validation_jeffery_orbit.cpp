// Orbit of a stiff fiber in the shear plane (Jeffery 1922; benchmarks.md), with the real flow
// solver, on two grids (fiber 8 and 6 grid spacings long, ds = dx as in the paper).
//
// Finding: the immersed-boundary fiber is a line of points that interpolate the fluid velocity
// and carry forces along and across it, with no rotational coupling, so nothing resists the
// rotation of a straight fiber aligned with the flow (it feels neither strain along itself nor
// any force): the aligned state is a fixed point and the orbit period is infinite. The fiber
// follows Jeffery's law in its slender limit r_e -> infinity, tan phi = tan phi0 + gamma_dot t,
// the rotation of a material line; the finite-r_e term sin^2 phi / (r_e^2 + 1) that makes a
// rod flip is absent. The test measures this: the r_e -> infinity law holds to 5e-3 rad over a
// strain of 16 on both grids (measured 6.8e-4 and 6.6e-4 rad), and the best-fitting finite r_e
// is large (> 30; measured: the top of the scanned range, 2900) on both, i.e. the hydrodynamic
// width L / (r_e dx) is 0 to the test's precision on both grids. Re = 1, dt = 2e-3: the
// material-line rotation does not depend on the coupling force's dt error (validation_buckling).
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fluid/NavierStokes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

using namespace fibershear;

namespace {

struct Sample {
    double t, phi;
};

/// phi(t) of a fiber started at phi0 from the gradient axis in the shear plane.
std::vector<Sample> run_orbit(int cells_per_length, double phi0, double t_end) {
    const double dt = 2e-3, reynolds = 1.0;
    const StaggeredGrid grid(3 * cells_per_length, 3 * cells_per_length, 2 * cells_per_length,
                             1.0 / cells_per_length);
    NavierStokes fluid(grid, reynolds, dt);
    fluid.set_couette();
    FiberParams params;
    params.points = cells_per_length + 1;
    params.aspect_ratio = 16.0;
    params.bending_rigidity = 1.0; // stiff: 70 times the buckling threshold
    FiberSet fibers(1, params.points);
    test::place_arc(fibers, 0, {1.5, 1.5, 1.0}, {std::sin(phi0), std::cos(phi0), 0.0},
                    {std::cos(phi0), -std::sin(phi0), 0.0}, 0.0);
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt);
    immersed.initialize(fluid.velocity());
    std::vector<Sample> samples;
    const int steps = static_cast<int>(std::lround(t_end / dt));
    double previous = phi0;
    for (int step = 1; step <= steps; ++step) {
        immersed.advance(fluid.velocity(), fluid.body_force());
        fluid.step();
        const Vec3 p = fibers.end_to_end(0);
        double phi = std::atan2(p.x, p.y);
        while (phi < previous - 0.5 * M_PI) phi += M_PI; // p and -p are the same fiber
        while (phi > previous + 0.5 * M_PI) phi -= M_PI;
        previous = phi;
        if (step % 50 == 0) samples.push_back({step * dt, phi});
    }
    return samples;
}

/// Jeffery's angle for aspect ratio r (r = infinity when r <= 0), from phi0 at t = 0.
double jeffery(double r, double phi0, double t) {
    if (r <= 0.0) return std::atan(std::tan(phi0) + t);
    const double psi = t * r / (r * r + 1.0) + std::atan(std::tan(phi0) / r);
    return std::atan2(r * std::sin(psi), std::cos(psi));
}

double max_error(const std::vector<Sample>& s, double r, double phi0) {
    double worst = 0.0;
    for (const Sample& x : s) worst = std::max(worst, std::abs(x.phi - jeffery(r, phi0, x.t)));
    return worst;
}

void check_grid(int cells_per_length) {
    const double phi0 = 0.3;
    const std::vector<Sample> s = run_orbit(cells_per_length, phi0, 16.0);
    const double slender = max_error(s, 0.0, phi0);
    double best_r = 0.0, best = 1e9;
    for (double r = 2.0; r < 3000.0; r *= 1.05) {
        const double e = max_error(s, r, phi0);
        if (e < best) {
            best = e;
            best_r = r;
        }
    }
    std::printf("L = %d dx: max |phi - phi_J(r_e = inf)| = %.2e rad; best finite r_e = %.1f "
                "(error %.2e); phi(16) = %.4f; error of r_e = 10: %.2e\n",
                cells_per_length, slender, best_r, best, s.back().phi, max_error(s, 10.0, phi0));
    EXPECT_LT(slender, 5e-3);
    EXPECT_GT(best_r, 30.0);
    // The test can tell a finite r_e: Jeffery's law with r_e = 10 (period 63) is off by ten
    // times the tolerance (measured 0.066 rad).
    EXPECT_GT(max_error(s, 10.0, phi0), 0.05);
    EXPECT_LT(s.back().phi, 0.5 * M_PI);
}

} // namespace

TEST(JefferyOrbit, StiffFiberRotatesAsASlenderRodOnAFiberOf8GridSpacings) { check_grid(8); }

TEST(JefferyOrbit, StiffFiberRotatesAsASlenderRodOnAFiberOf6GridSpacings) { check_grid(6); }
