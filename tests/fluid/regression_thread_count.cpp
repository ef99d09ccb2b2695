// Results independent of the thread count. The step splits work across threads only by
// whole planes (transforms), whole rows of modes (tridiagonal sweeps) and points (stencils);
// nothing is summed across threads, and each plane's transform is the same FFTW plan. So 1 and
// 2 threads must give bit-for-bit the same fields, which is what a checkpoint resumed on a
// different thread count needs. A perturbed Couette flow on a non-cubic grid, 20 steps.

#include "fluid/NavierStokes.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <vector>

using namespace fibershear;

namespace {

std::vector<double> run(int threads) {
    omp_set_num_threads(threads);
    const StaggeredGrid grid(12, 20, 10, 0.1);
    NavierStokes ns(grid, 5.0, 2e-3);
    VectorField& u = ns.velocity();
    for (int k = 0; k < grid.nz(); ++k)
        for (int j = 0; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                u.x(i, j, k) += 0.1 * std::sin(0.7 * i + 0.3 * j) * std::cos(0.5 * k);
                u.z(i, j, k) = 0.1 * std::cos(0.4 * i - 0.9 * j + 0.2 * k);
                if (j > 0) {
                    u.y(i, j, k) = 0.1 * std::sin(0.2 * i + 1.1 * k) * std::sin(0.3 * j);
                }
            }
    ns.reset_history();
    for (int s = 0; s < 20; ++s) {
        ns.step();
    }
    std::vector<double> out;
    for (int k = 0; k < grid.nz(); ++k)
        for (int j = 0; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                out.push_back(u.x(i, j, k));
                out.push_back(u.y(i, j, k));
                out.push_back(u.z(i, j, k));
                out.push_back(ns.pressure()(i, j, k));
            }
    return out;
}

} // namespace

TEST(NavierStokesThreads, OneAndTwoThreadsAgreeBitForBit) {
    const int saved = omp_get_max_threads();
    const std::vector<double> one = run(1);
    const std::vector<double> two = run(2);
    omp_set_num_threads(saved);
    double diff = 0.0;
    double size = 0.0;
    for (std::size_t n = 0; n < one.size(); ++n) {
        diff = std::max(diff, std::abs(one[n] - two[n]));
        size = std::max(size, std::abs(one[n]));
    }
    std::printf("1 vs 2 threads: max difference %.3e of %.3e\n", diff, size);
    EXPECT_EQ(diff, 0.0);
}

TEST(NavierStokesRestart, CopiedStateAndHistoryContinueBitForBit) {
    // What a checkpoint must hold: u, v, w, p, the AB2 history and the clock. A run of 10 steps
    // equals 5 steps, a copy of that state into a fresh solver, and 5 more, exactly.
    omp_set_num_threads(1);
    const StaggeredGrid grid(8, 12, 6, 0.125);
    auto perturb = [&](NavierStokes& ns) {
        VectorField& u = ns.velocity();
        for (int k = 0; k < grid.nz(); ++k)
            for (int j = 1; j < grid.ny(); ++j)
                for (int i = 0; i < grid.nx(); ++i) {
                    u.y(i, j, k) = 0.2 * std::sin(0.9 * i + 0.4 * j + 0.3 * k);
                }
        ns.reset_history();
    };
    NavierStokes whole(grid, 3.0, 5e-3);
    perturb(whole);
    NavierStokes first(grid, 3.0, 5e-3);
    perturb(first);
    for (int s = 0; s < 10; ++s)
        whole.step();
    for (int s = 0; s < 5; ++s)
        first.step();
    NavierStokes second(grid, 3.0, 5e-3);
    second.velocity() = first.velocity();
    second.pressure() = first.pressure();
    for (int c = 0; c < 3; ++c)
        second.convection_history(c) = first.convection_history(c);
    second.restore_clock(first.time(), first.step_count(), first.has_history());
    for (int s = 0; s < 5; ++s)
        second.step();
    EXPECT_EQ(second.step_count(), 10);
    EXPECT_EQ(second.time(), whole.time());
    double diff = 0.0;
    for (int k = 0; k < grid.nz(); ++k)
        for (int j = 0; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                diff = std::max(
                    diff, std::abs(second.velocity().x(i, j, k) - whole.velocity().x(i, j, k)));
                diff = std::max(
                    diff, std::abs(second.velocity().y(i, j, k) - whole.velocity().y(i, j, k)));
                diff = std::max(diff,
                                std::abs(second.pressure()(i, j, k) - whole.pressure()(i, j, k)));
            }
    EXPECT_EQ(diff, 0.0);
}
