// AB2 convection checked on its own by a manufactured solution driven through the body force.
// A time-dependent, divergence-free 2-D flow on top of Couette flow that satisfies the walls:
//   psi = eps(t) cos(k x) s(y),  s = sin^2(pi y / Ly)   (s = s' = 0 at both walls),
//   u = (y - Ly/2) + eps cos(kx) s'(y),  v = eps k sin(kx) s(y),  w = 0,  p = 0,
// with eps(t) = eps0 (1 + sin(omega t) / 2); the body force is what the exact solution needs:
//   f = du/dt + (u . grad) u - Lap u / Re, evaluated at t^(n+1/2) for step n (time-centred).
// At Re = 100 convection dominates the force. The tests measure the order in space and time
// together (dt halved with dx) and in time alone (against a fine-dt run on the same grid).

#include "fluid/NavierStokes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

using namespace fibershear;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double re = 100.0;
constexpr double eps0 = 0.2;
constexpr double omega = 2.0 * pi;
constexpr double t_end = 0.5;
constexpr double kx = 2.0 * pi; // Lx = 1
constexpr double ay = pi;       // Ly = 1

double eps(double t) {
    return eps0 * (1.0 + 0.5 * std::sin(omega * t));
}
double eps_dot(double t) {
    return eps0 * 0.5 * omega * std::cos(omega * t);
}

struct Exact {
    double u, v, fx, fy;
};

Exact exact(double x, double y, double t) {
    const double e = eps(t);
    const double c = std::cos(kx * x);
    const double s_x = std::sin(kx * x);
    const double s = std::sin(ay * y) * std::sin(ay * y);
    const double s1 = ay * std::sin(2.0 * ay * y);
    const double s2 = 2.0 * ay * ay * std::cos(2.0 * ay * y);
    const double s3 = -4.0 * ay * ay * ay * std::sin(2.0 * ay * y);
    const double u = (y - 0.5) + e * c * s1;
    const double v = e * kx * s_x * s;
    const double conv_x = u * (-e * kx * s_x * s1) + v * (1.0 + e * c * s2);
    const double conv_y = u * (e * kx * kx * c * s) + v * (e * kx * s_x * s1);
    const double lap_u = e * c * (s3 - kx * kx * s1);
    const double lap_v = e * kx * s_x * (s2 - kx * kx * s);
    return {u, v, eps_dot(t) * c * s1 + conv_x - lap_u / re,
            eps_dot(t) * kx * s_x * s + conv_y - lap_v / re};
}

struct MmsRun {
    std::vector<double> u, v; ///< final u and v at the unknown faces
    double error;             ///< max |u - exact|, |v - exact| / eps0 at t_end
};

MmsRun run(int n, int steps) {
    const StaggeredGrid grid(n, n, 4, 1.0 / n);
    const double dt = t_end / steps;
    NavierStokes ns(grid, re, dt);
    const double dx = grid.dx();
    VectorField& u = ns.velocity();
    VectorField& f = ns.body_force();
    auto set = [&](double t, bool velocity) {
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j <= n; ++j)
                for (int i = 0; i < n; ++i) {
                    if (j < n) {
                        const Exact e = exact(i * dx, (j + 0.5) * dx, t);
                        (velocity ? u.x : f.x)(i, j, k) = velocity ? e.u : e.fx;
                    }
                    if (j > 0 && j < n) {
                        const Exact e = exact((i + 0.5) * dx, j * dx, t);
                        (velocity ? u.y : f.y)(i, j, k) = velocity ? e.v : e.fy;
                    }
                }
    };
    set(0.0, true);
    ns.reset_history();
    for (int s = 0; s < steps; ++s) {
        set((s + 0.5) * dt, false);
        ns.step();
    }
    MmsRun r{{}, {}, 0.0};
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Exact eu = exact(i * dx, (j + 0.5) * dx, t_end);
                r.u.push_back(u.x(i, j, k));
                r.error = std::max(r.error, std::abs(u.x(i, j, k) - eu.u));
                if (j > 0) {
                    const Exact ev = exact((i + 0.5) * dx, j * dx, t_end);
                    r.v.push_back(u.y(i, j, k));
                    r.error = std::max(r.error, std::abs(u.y(i, j, k) - ev.v));
                }
                r.error = std::max(r.error, std::abs(u.z(i, j, k)));
            }
    r.error /= eps0;
    EXPECT_LT(ns.max_divergence(), 1e-10);
    return r;
}

double distance(const MmsRun& a, const MmsRun& b) {
    double d = 0.0;
    for (std::size_t i = 0; i < a.u.size(); ++i)
        d = std::max(d, std::abs(a.u[i] - b.u[i]));
    for (std::size_t i = 0; i < a.v.size(); ++i)
        d = std::max(d, std::abs(a.v[i] - b.v[i]));
    return d / eps0;
}

} // namespace

TEST(ConvectionManufactured, SecondOrderInSpaceAndTime) {
    // CFL about 0.2 on every grid (dt = dx / 4 at |u| up to ~0.8).
    const MmsRun coarse = run(16, 32);
    const MmsRun medium = run(32, 64);
    const MmsRun fine = run(64, 128);
    const double order_1 = std::log2(coarse.error / medium.error);
    const double order_2 = std::log2(medium.error / fine.error);
    std::printf("errors %.3e %.3e %.3e (of eps0), orders %.3f %.3f\n", coarse.error, medium.error,
                fine.error, order_1, order_2);
    // Second-order stencils and AB2/CN: order 2; 0.25 allows the pre-asymptotic coarse grid
    // (16 cells per wavelength) while excluding first order.
    EXPECT_NEAR(order_1, 2.0, 0.25);
    EXPECT_NEAR(order_2, 2.0, 0.25);
    // Size check only (the order is the test): on 64 cells the wave's third derivatives,
    // eps k^3 ~ 50, times dx^2 / 6 and the convective time scale give ~1 % of eps0.
    EXPECT_LT(fine.error, 1e-2);
}

TEST(ConvectionManufactured, AdamsBashforthIsSecondOrderInTime) {
    const int n = 32;
    const MmsRun reference = run(n, 1280);
    const MmsRun a = run(n, 40);
    const MmsRun b = run(n, 80);
    const MmsRun c = run(n, 160);
    const double e1 = distance(a, reference);
    const double e2 = distance(b, reference);
    const double e3 = distance(c, reference);
    const double order_1 = std::log2(e1 / e2);
    const double order_2 = std::log2(e2 / e3);
    std::printf("time errors %.3e %.3e %.3e (of eps0), orders %.3f %.3f\n", e1, e2, e3, order_1,
                order_2);
    // The reference's own error is (40/1280)^2 = 1e-3 of the coarsest: invisible at 0.15.
    EXPECT_NEAR(order_1, 2.0, 0.15);
    EXPECT_NEAR(order_2, 2.0, 0.15);
}
