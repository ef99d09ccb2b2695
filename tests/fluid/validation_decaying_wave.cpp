// The decaying wave on top of Couette flow (benchmarks.md), an exact Navier-Stokes solution
// with no-slip walls: convection vanishes (u depends on y and z only, v = w = 0), p = 0,
//   u = (y - Ly/2) + A sin(pi y / Ly) sin(2 pi z / Lz) exp(-(pi^2/Ly^2 + 4 pi^2/Lz^2) t / Re).
// On the MAC grid the sampled wave is an eigenvector of the discrete Laplacian with the ghost
// walls (its values are odd about each wall), with eigenvalue
//   lambda_h = -(4/dx^2) (sin^2(pi dx / (2 Ly)) + sin^2(pi dx / Lz)),
// and Crank-Nicolson multiplies it by G = (1 + b lambda_h)/(1 - b lambda_h), b = dt/(2 Re), per
// step. So the discretisation error is known: A |G^n - exp(lambda t / Re)|. The tests require
// (1) the computed field to be that discrete solution to round-off (nothing else moves: the
// convection, pressure and cross-velocity stay at zero), (2) its distance to the exact
// solution to shrink at second order when dx and dt are halved together.

#include "fluid/NavierStokes.hpp"
#include "fluid/Operators.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace fibershear;

namespace {

constexpr double amplitude = 0.2;

struct WaveResult {
    double error_vs_exact;    ///< max |u - exact| / A
    double error_vs_discrete; ///< max |u - discrete prediction| / A
    double cross_velocity;    ///< max |v|, |w|
    double pressure;          ///< max |p|
    double divergence;
};

WaveResult decaying_wave(int n, double re, double dt, int steps) {
    // Ly = Lz = 1, thin in x.
    const StaggeredGrid grid(4, n, n, 1.0 / n);
    NavierStokes ns(grid, re, dt);
    ns.set_couette();
    const double pi = std::numbers::pi;
    const double dx = grid.dx();
    auto shape = [&](int j, int k) {
        return std::sin(pi * (j + 0.5) * dx) * std::sin(2.0 * pi * (k + 0.5) * dx);
    };
    FaceXField& u = ns.velocity().x;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < 4; ++i)
                u(i, j, k) += amplitude * shape(j, k);
    ns.reset_history();
    for (int s = 0; s < steps; ++s) {
        ns.step();
    }
    const double t = ns.time();
    const double exact = std::exp(-(pi * pi + 4.0 * pi * pi) * t / re);
    const double sy = std::sin(pi * dx / 2.0);
    const double sz = std::sin(pi * dx);
    const double lambda_h = -4.0 / (dx * dx) * (sy * sy + sz * sz);
    const double b = dt / (2.0 * re);
    const double discrete = std::pow((1.0 + b * lambda_h) / (1.0 - b * lambda_h), steps);
    WaveResult r{0.0, 0.0, 0.0, 0.0, ns.max_divergence()};
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < 4; ++i) {
                const double base = (j + 0.5) * dx - 0.5;
                const double value = u(i, j, k) - base;
                r.error_vs_exact =
                    std::max(r.error_vs_exact, std::abs(value - amplitude * exact * shape(j, k)));
                r.error_vs_discrete = std::max(
                    r.error_vs_discrete, std::abs(value - amplitude * discrete * shape(j, k)));
            }
    r.error_vs_exact /= amplitude;
    r.error_vs_discrete /= amplitude;
    r.cross_velocity = std::max(max_abs(ns.velocity().y), max_abs(ns.velocity().z));
    r.pressure = max_abs(ns.pressure());
    return r;
}

void check(double re, double t_end) {
    // Two e-folding times of the wave, 100 steps on the coarse grid, dt halved with dx.
    const WaveResult coarse = decaying_wave(16, re, t_end / 100, 100);
    const WaveResult medium = decaying_wave(32, re, t_end / 200, 200);
    const WaveResult fine = decaying_wave(64, re, t_end / 400, 400);
    const double order_1 = std::log2(coarse.error_vs_exact / medium.error_vs_exact);
    const double order_2 = std::log2(medium.error_vs_exact / fine.error_vs_exact);
    std::printf("Re = %g: errors vs exact %.3e %.3e %.3e (of A), orders %.3f %.3f; vs discrete "
                "%.1e %.1e %.1e\n",
                re, coarse.error_vs_exact, medium.error_vs_exact, fine.error_vs_exact, order_1,
                order_2, coarse.error_vs_discrete, medium.error_vs_discrete,
                fine.error_vs_discrete);
    for (const WaveResult& r : {coarse, medium, fine}) {
        // Round-off: 1e-13 of A after a few hundred steps of transforms of size ~1e3.
        EXPECT_LT(r.error_vs_discrete, 1e-12);
        EXPECT_LT(r.cross_velocity, 1e-13);
        EXPECT_LT(r.pressure, 1e-12);
        EXPECT_LT(r.divergence, 1e-12);
    }
    // The discretisation error itself: (pi dx)^2 / 12 relative in the decay rate times
    // rate * t = 2, i.e. about 2e-3 of A on 16 cells, and second order.
    EXPECT_LT(coarse.error_vs_exact, 5e-3);
    EXPECT_NEAR(order_1, 2.0, 0.1);
    EXPECT_NEAR(order_2, 2.0, 0.1);
}

} // namespace

TEST(DecayingWave, ViscousReynolds0p1) {
    check(0.1, 2.0 * 0.1 / (5.0 * std::numbers::pi * std::numbers::pi));
}

TEST(DecayingWave, Reynolds10) {
    check(10.0, 2.0 * 10.0 / (5.0 * std::numbers::pi * std::numbers::pi));
}
