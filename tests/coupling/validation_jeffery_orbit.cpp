// Orbit of a stiff fiber in the shear plane (Jeffery 1922; benchmarks.md), with the real flow
// solver, on two grids (fiber 8 and 6 grid spacings long, ds = dx as in the paper).
//
// A line of immersed-boundary points that only interpolates the fluid velocity is a material
// line: nothing resists the rotation of a straight fiber aligned with the flow, the aligned
// state is a fixed point and the period is infinite (r_e -> infinity; checked below with the
// rotational coupling off). The rotational coupling (fibers.rotational_coupling, docs/fibers.md)
// also ties each segment's rotation to the fluid's local rotation (1/2) curl u over the
// kernel's support, which gives the fiber a hydrodynamic thickness of the kernel's scale: it
// flips. The test measures the period T from two successive passages through the gradient
// axis, takes r_e from T = 2 pi (r_e + 1/r_e), and checks that Jeffery's angle law with that
// single r_e follows phi(t) over the whole orbit (the shape, not only the period), and that
// the hydrodynamic width L / (r_e dx) is about the same on both grids.
//
// Measured (beta = 0.5, Re = 1, dt = 2e-3): period 44.0 and r_e = 6.86 at L = 8 dx, 34.9 and
// 5.36 at L = 6 dx: widths 1.17 and 1.12 dx; the angle law with that r_e holds to 1e-3 rad
// over the whole orbit on both. Tolerance 1e-2 rad: ten times that, and well below what an r_e
// 5 % off gives (checked; 20 % off gives 2.6 rad). Re = 1 keeps the run short (Re = 0.1 at
// dt = 5e-4 gives an r_e 5 % larger, measured); r_e also depends on beta (9.5 at 0.25).
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fibers/FiberKernels.hpp"
#include "fluid/NavierStokes.hpp"
#include "simulation/CoupledStep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

using namespace fibershear;

namespace {

struct Sample {
    double t, phi;
};

/// phi(t) (unwrapped) of a fiber started at phi0 from the gradient axis in the shear plane.
std::vector<Sample> run_orbit(int cells_per_length, double phi0, double t_end, double beta,
                              CouplingScheme scheme, double dt = 2e-3) {
    const double reynolds = 1.0;
    const StaggeredGrid grid(3 * cells_per_length, 3 * cells_per_length, 2 * cells_per_length,
                             1.0 / cells_per_length);
    NavierStokes fluid(grid, reynolds, dt);
    fluid.set_couette();
    FiberParams params;
    params.points = cells_per_length + 1;
    params.aspect_ratio = 16.0;
    params.bending_rigidity = 1.0; // stiff: 70 times the buckling threshold
    params.rotational_coupling = beta;
    FiberSet fibers(1, params.points);
    test::place_arc(fibers, 0, {1.5, 1.5, 1.0}, {std::sin(phi0), std::cos(phi0), 0.0},
                    {std::cos(phi0), -std::sin(phi0), 0.0}, 0.0);
    ImmersedFibers immersed(grid, fibers, params, reynolds, dt, scheme);
    immersed.initialize(fluid.velocity());
    std::vector<Sample> samples;
    const int steps = static_cast<int>(std::lround(t_end / dt));
    double previous = phi0;
    for (int step = 1; step <= steps; ++step) {
        coupled_step(fluid, immersed);
        const Vec3 p = fibers.end_to_end(0);
        double phi = std::atan2(p.x, p.y);
        while (phi < previous - 0.5 * M_PI)
            phi += M_PI; // p and -p are the same fiber
        while (phi > previous + 0.5 * M_PI)
            phi -= M_PI;
        previous = phi;
        if (step % std::lround(0.02 / dt) == 0)
            samples.push_back({step * dt, phi});
    }
    return samples;
}

/// Jeffery's angle from the gradient axis for aspect ratio r (r <= 0: r = infinity), from
/// phi0 at t = 0, unwrapped: tan phi = r tan psi with psi = t r / (r^2 + 1) + psi0.
double jeffery(double r, double phi0, double t) {
    if (r <= 0.0)
        return std::atan(std::tan(phi0) + t);
    const double psi = t * r / (r * r + 1.0) + std::atan(std::tan(phi0) / r);
    const double phi = std::atan2(r * std::sin(psi), std::cos(psi));
    return phi + 2.0 * M_PI * std::round((psi - phi) / (2.0 * M_PI));
}

double max_error(const std::vector<Sample>& s, double r, double phi0) {
    double worst = 0.0;
    for (const Sample& x : s)
        worst = std::max(worst, std::abs(x.phi - jeffery(r, phi0, x.t)));
    return worst;
}

/// First time phi reaches `level` (linear between samples); negative if never.
double crossing(const std::vector<Sample>& s, double level) {
    for (std::size_t i = 1; i < s.size(); ++i) {
        if (s[i - 1].phi < level && s[i].phi >= level) {
            const double f = (level - s[i - 1].phi) / (s[i].phi - s[i - 1].phi);
            return s[i - 1].t + f * (s[i].t - s[i - 1].t);
        }
    }
    return -1.0;
}

/// Measured orbit on one grid: r_e from the period, and the angle law's error with it.
struct Orbit {
    double period, r_e, width, error;
};

Orbit measure(int cells_per_length, CouplingScheme scheme, double dt = 2e-3, double t_end = 50.0,
              double tolerance = 1e-2) {
    const double phi0 = 0.3;
    const std::vector<Sample> s = run_orbit(cells_per_length, phi0, t_end, 0.5, scheme, dt);
    // Passages through the gradient axis (phi = pi, 2 pi) are fast and sharp: half a period.
    const double t1 = crossing(s, M_PI);
    const double t2 = crossing(s, 2.0 * M_PI);
    Orbit o{};
    if (t1 < 0.0 || t2 < 0.0) {
        ADD_FAILURE() << "no full flip by t = " << t_end << " on L = " << cells_per_length << " dx";
        return o;
    }
    o.period = 2.0 * (t2 - t1);
    const double tau = o.period / (2.0 * M_PI);
    o.r_e = 0.5 * (tau + std::sqrt(tau * tau - 4.0));
    o.width = cells_per_length / o.r_e;
    o.error = max_error(s, o.r_e, phi0);
    std::printf("%s, dt = %g, L = %d dx: period %.2f, r_e = %.2f, width L / (r_e dx) = %.3f "
                "dx, max |phi - phi_J(r_e)| = %.4f rad over t = %g (with r_e 5%% off: %.3f, "
                "%.3f)\n",
                scheme == CouplingScheme::implicit ? "implicit" : "explicit", dt, cells_per_length,
                o.period, o.r_e, o.width, o.error, t_end, max_error(s, 1.05 * o.r_e, phi0),
                max_error(s, o.r_e / 1.05, phi0));
    EXPECT_LT(o.error, tolerance);
    EXPECT_GT(max_error(s, 1.05 * o.r_e, phi0), tolerance);
    EXPECT_GT(max_error(s, o.r_e / 1.05, phi0), tolerance);
    return o;
}

} // namespace

TEST(JefferyOrbit, ImplicitSchemeRotatesAsCoxsEquivalentRod) {
    // The implicit coupling turns each fiber as Jeffery's rod of Cox's equivalent aspect ratio
    // of fibers.aspect_ratio (16: r_e = 11.92), on any grid (docs/fibers.md). Measured: period
    // 75.47 and 75.27, r_e = 11.93 and 11.90 at L = 8 and 6 dx; the angle law with the
    // measured r_e to 0.010 and 0.013 rad over t = 90 (r_e 5 % off: 2.1 rad). Tolerances: r_e
    // within 1 % of Cox's, the angle law to 0.02 rad.
    const double cox = cox_equivalent_aspect_ratio(16.0);
    for (int cells : {8, 6}) {
        const Orbit o = measure(cells, CouplingScheme::implicit, 2e-3, 90.0, 0.02);
        EXPECT_NEAR(o.r_e / cox, 1.0, 0.01) << cells;
    }
}

TEST(JefferyOrbit, ImplicitSchemePeriodDoesNotDependOnDt) {
    const Orbit coarse = measure(8, CouplingScheme::implicit, 2e-3, 90.0, 0.02);
    const Orbit fine = measure(8, CouplingScheme::implicit, 1e-3, 90.0, 0.02);
    EXPECT_NEAR(fine.period / coarse.period, 1.0, 0.02);
}

TEST(JefferyOrbit, ExplicitSchemeFollowsJefferysLawToo) {
    const Orbit fine = measure(8, CouplingScheme::explicit_);
    const Orbit coarse = measure(6, CouplingScheme::explicit_);
    EXPECT_GT(fine.r_e, 3.0);
    EXPECT_GT(coarse.r_e, 3.0);
    EXPECT_NEAR(fine.width / coarse.width, 1.0, 0.15);
}

TEST(JefferyOrbit, WithoutRotationalCouplingTheFiberIsAMaterialLine) {
    for (CouplingScheme scheme : {CouplingScheme::implicit, CouplingScheme::explicit_}) {
        const double phi0 = 0.3;
        const std::vector<Sample> s = run_orbit(8, phi0, 16.0, 0.0, scheme);
        const double slender = max_error(s, 0.0, phi0);
        std::printf("%s, beta = 0, L = 8 dx: max |phi - phi_J(r_e = inf)| = %.2e rad, error of "
                    "r_e = 10: %.2e\n",
                    scheme == CouplingScheme::implicit ? "implicit" : "explicit", slender,
                    max_error(s, 10.0, phi0));
        // tan phi = tan phi0 + t to 1e-2 rad (measured 6.8e-4 explicit, 7.4e-3 implicit,
        // whose inextensible line resists the fluid's stretching with the full drag, a small
        // thickness effect), and a finite r_e = 10 is off by seven times that or more
        // (measured 0.066 and 0.073 rad): the aligned state is a fixed point.
        EXPECT_LT(slender, 1e-2);
        EXPECT_GT(max_error(s, 10.0, phi0), 0.05);
        EXPECT_LT(s.back().phi, 0.5 * M_PI);
    }
}
