// Start-up plane Couette flow (benchmarks.md): the fluid at rest, the walls moving at -+U from
// t = 0+, against the Fourier-series solution
//   u(y, t) = U (2y/H - 1) + sum_m (2U / (m pi)) sin(2 m pi y / H) exp(-4 m^2 pi^2 t / (Re H^2)).
// The problem is one-dimensional, so the grids are thin in x and z (nx = nz = 4; the x-z
// modes of the solver stay at round-off). Re = 1, H = 1, U = 1/2.

#include "fluid/NavierStokes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

using namespace fibershear;

namespace {

constexpr double re = 1.0;

double series(double y, double t) {
    const double h = 1.0;
    const double wall = 0.5;
    double u = wall * (2.0 * y / h - 1.0);
    for (int m = 1; m <= 2000; ++m) {
        const double decay =
            std::exp(-4.0 * m * m * std::numbers::pi * std::numbers::pi * t / (re * h * h));
        if (decay < 1e-20) {
            break;
        }
        u += 2.0 * wall / (m * std::numbers::pi) * std::sin(2.0 * m * std::numbers::pi * y / h) *
             decay;
    }
    return u;
}

/// Mean profiles at the given times (multiples of dt) from rest on ny cells.
std::vector<std::vector<double>> profiles(int ny, double dt, const std::vector<double>& times) {
    const StaggeredGrid grid(4, ny, 4, 1.0 / ny);
    NavierStokes ns(grid, re, dt);
    ns.set_rest();
    std::vector<std::vector<double>> out;
    for (double t : times) {
        const long steps = std::lround(t / dt);
        while (ns.step_count() < steps) {
            ns.step();
        }
        out.push_back(ns.mean_profile());
    }
    return out;
}

/// max |u - series| / U over the cell centres.
double error_vs_series(const std::vector<double>& u, double t) {
    const int ny = static_cast<int>(u.size());
    double e = 0.0;
    for (int j = 0; j < ny; ++j) {
        e = std::max(e, std::abs(u[static_cast<std::size_t>(j)] - series((j + 0.5) / ny, t)));
    }
    return e / 0.5;
}

/// max |a - b| / U.
double difference(const std::vector<double>& a, const std::vector<double>& b) {
    double e = 0.0;
    for (std::size_t j = 0; j < a.size(); ++j) {
        e = std::max(e, std::abs(a[j] - b[j]));
    }
    return e / 0.5;
}

} // namespace

TEST(StartupCouette, SecondOrderInSpaceAgainstTheSeries) {
    const std::vector<double> times{0.01, 0.025, 0.05};
    // dt = 5e-5 as in benchmarks.md's 1-D reference: the time error (~1e-7) is far below the
    // space error on these grids.
    const double dt = 5e-5;
    std::vector<std::vector<double>> errors;
    for (int ny : {16, 32, 64}) {
        const auto u = profiles(ny, dt, times);
        std::vector<double> e;
        for (std::size_t n = 0; n < times.size(); ++n) {
            e.push_back(error_vs_series(u[n], times[n]));
        }
        errors.push_back(e);
    }
    for (std::size_t n = 0; n < times.size(); ++n) {
        const double order_1 = std::log2(errors[0][n] / errors[1][n]);
        const double order_2 = std::log2(errors[1][n] / errors[2][n]);
        std::printf("t = %.3f: errors %.3e %.3e %.3e, orders %.3f %.3f\n", times[n], errors[0][n],
                    errors[1][n], errors[2][n], order_1, order_2);
        // Second order: a 1.8-2.2 window separates it from the 1.6 of a wall value averaged
        // over the first step and from first order.
        EXPECT_NEAR(order_1, 2.0, 0.2);
        EXPECT_NEAR(order_2, 2.0, 0.2);
    }
    // benchmarks.md: a 1-D Crank-Nicolson solve of the same discretisation has 2.8e-3, 7.0e-4,
    // 1.8e-4 of U at t = 0.05; "no worse", with 5 % for the reference's rounding.
    EXPECT_LT(errors[0][2], 2.8e-3 * 1.05);
    EXPECT_LT(errors[1][2], 7.0e-4 * 1.05);
    EXPECT_LT(errors[2][2], 1.8e-4 * 1.05);
}

TEST(StartupCouette, SecondOrderInTimeAgainstAFineStep) {
    // On one grid, against dt = 1.25e-5 (whose own error is 1/64 of the coarsest here): the
    // series cannot serve, its distance is the space error.
    const std::vector<double> times{0.02, 0.05};
    const int ny = 32;
    const auto reference = profiles(ny, 1.25e-5, times);
    std::vector<std::vector<double>> errors;
    for (double dt : {4e-4, 2e-4, 1e-4}) {
        const auto u = profiles(ny, dt, times);
        errors.push_back({difference(u[0], reference[0]), difference(u[1], reference[1])});
    }
    for (std::size_t n = 0; n < times.size(); ++n) {
        const double order_1 = std::log2(errors[0][n] / errors[1][n]);
        const double order_2 = std::log2(errors[1][n] / errors[2][n]);
        std::printf("t = %.3f: errors %.3e %.3e %.3e, orders %.3f %.3f\n", times[n], errors[0][n],
                    errors[1][n], errors[2][n], order_1, order_2);
        EXPECT_NEAR(order_1, 2.0, 0.2);
        EXPECT_NEAR(order_2, 2.0, 0.2);
    }
}

TEST(StartupCouette, SteadyStateIsReachedFromRest) {
    // The slowest mode decays as exp(-4 pi^2 t / Re): at t = 1 it is e^-39 of U; what is left
    // is round-off in the solver and the exact linear profile of the discrete equations.
    const int ny = 16;
    const StaggeredGrid grid(4, ny, 4, 1.0 / ny);
    NavierStokes ns(grid, re, 2e-3);
    ns.set_rest();
    while (ns.step_count() < 500) {
        ns.step();
    }
    const std::vector<double> u = ns.mean_profile();
    double e = 0.0;
    for (int j = 0; j < ny; ++j) {
        e = std::max(e, std::abs(u[static_cast<std::size_t>(j)] - ((j + 0.5) / ny - 0.5)));
    }
    EXPECT_LT(e, 1e-12);
    EXPECT_NEAR(ns.wall_shear_stress(), 1.0, 1e-11);
    EXPECT_LT(ns.max_divergence(), 1e-12);
}
