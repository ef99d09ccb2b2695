// The flow step's invariants: the projection leaves a discretely solenoidal field, plane
// Couette flow is an exact steady solution of the discrete equations, and the diagnostics
// measure what they claim on fields where the answer is known by hand.

#include "fluid/NavierStokes.hpp"
#include "fluid/Operators.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fibershear;

namespace {

const StaggeredGrid grid(12, 20, 10, 0.1);

void randomise(NavierStokes& ns, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    VectorField& u = ns.velocity();
    for (int k = 0; k < grid.nz(); ++k) {
        for (int j = 0; j < grid.ny(); ++j) {
            for (int i = 0; i < grid.nx(); ++i) {
                u.x(i, j, k) += 0.3 * uniform(rng);
                u.z(i, j, k) = 0.3 * uniform(rng);
                if (j > 0) {
                    u.y(i, j, k) = 0.3 * uniform(rng);
                }
            }
        }
    }
    ns.reset_history();
}

} // namespace

TEST(NavierStokes, ProjectionMakesTheFieldDivergenceFree) {
    NavierStokes ns(grid, 1.0, 1e-3);
    randomise(ns, 11);
    EXPECT_GT(ns.max_divergence(), 0.1); // the random field is far from solenoidal
    ns.step();
    // The Poisson solve is exact to round-off (unit_spectral_solver), so div u is a few
    // 1e-16 relative to |u|/dx after any step.
    EXPECT_LT(ns.max_divergence(), 1e-10);
    ns.step();
    EXPECT_LT(ns.max_divergence(), 1e-10);
}

TEST(NavierStokes, ProjectionIsDivergenceFreeWithABodyForce) {
    NavierStokes ns(grid, 0.1, 1e-3);
    randomise(ns, 12);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uniform(-10.0, 10.0);
    VectorField& f = ns.body_force();
    for (int k = 0; k < grid.nz(); ++k)
        for (int j = 1; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                f.x(i, j, k) = uniform(rng);
                f.y(i, j, k) = uniform(rng);
                f.z(i, j, k) = uniform(rng);
            }
    for (int n = 0; n < 3; ++n) {
        ns.step();
    }
    EXPECT_LT(ns.max_divergence(), 1e-10);
}

TEST(NavierStokes, CouetteIsKeptToRoundOff) {
    NavierStokes ns(grid, 0.1, 1e-3);
    ns.set_couette();
    for (int n = 0; n < 50; ++n) {
        ns.step();
    }
    // Linear u: convection div(u u) = d(u^2)/dx = 0, the 3-point Laplacian of a linear profile
    // (ghost 2 U - u_0 lies on the line) is zero: the exact solution of the discrete equations.
    double error = 0.0;
    const VectorField& u = ns.velocity();
    for (int k = 0; k < grid.nz(); ++k)
        for (int j = 0; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                const double y = (j + 0.5) * grid.dx();
                error = std::max(error, std::abs(u.x(i, j, k) - (y - 0.5 * grid.ly())));
                error = std::max(error, std::abs(u.y(i, j, k)));
                error = std::max(error, std::abs(u.z(i, j, k)));
            }
    EXPECT_LT(error, 1e-13);
    EXPECT_NEAR(ns.wall_shear_stress(), 1.0, 1e-12);
    EXPECT_NEAR(ns.reynolds_stress(), 0.0, 1e-14);
    EXPECT_LT(max_abs(ns.pressure()), 1e-12);
    EXPECT_EQ(ns.step_count(), 50);
    EXPECT_NEAR(ns.time(), 0.05, 1e-15);
}

TEST(NavierStokes, DiagnosticsOfKnownFields) {
    NavierStokes ns(grid, 1.0, 1e-3);
    ns.set_couette();
    EXPECT_DOUBLE_EQ(ns.wall_velocity(), 1.0);
    EXPECT_NEAR(ns.wall_shear_stress(), 1.0, 1e-12);
    // Largest |u| at a cell is the first cell's, 1 - dx/2 = 0.95, on both faces.
    EXPECT_NEAR(ns.cfl(), 0.95 * 1e-3 / 0.1, 1e-14);
    const std::vector<double> profile = ns.mean_profile();
    ASSERT_EQ(profile.size(), 20u);
    EXPECT_NEAR(profile[0], -0.95, 1e-14);
    EXPECT_NEAR(profile[19], 0.95, 1e-14);
    EXPECT_DOUBLE_EQ(NavierStokes::max_stable_dt(grid, 0.5), 0.05);
    ns.set_rest();
    EXPECT_EQ(max_abs(ns.velocity().x), 0.0);
    // At rest with moving walls, du/dy at the wall is U / (dx/2) = 20.
    EXPECT_NEAR(ns.wall_shear_stress(), 20.0, 1e-12);
}

TEST(NavierStokes, CoreShearRateOfKnownProfiles) {
    // The Couette profile of the 20 centres of `grid` (Ly = 2): slope 1 everywhere.
    NavierStokes ns(grid, 1.0, 1e-3);
    ns.set_couette();
    EXPECT_NEAR(core_shear_rate(ns.mean_profile(), grid.dx()), 1.0, 1e-12);
    // A plug: the middle half (centres 0.55 to 1.45, j = 5..14) at one speed, the shear in
    // the wall layers: 0 to round-off, whatever the layers do.
    std::vector<double> plug(20, 0.3);
    for (std::size_t j = 0; j < 5; ++j) {
        plug[j] = -1.0 + 0.2 * static_cast<double>(j);
        plug[19 - j] = 1.0 - 0.05 * static_cast<double>(j);
    }
    EXPECT_NEAR(core_shear_rate(plug, 0.1), 0.0, 1e-13);
    // Slope 0.25 in the middle plus a part even about the centre, which has no slope, and
    // wall layers that least squares over the middle half does not see.
    std::vector<double> band(20, 0.0);
    for (std::size_t j = 0; j < 20; ++j) {
        const double y = (static_cast<double>(j) + 0.5) * 0.1;
        band[j] = 0.25 * y + 0.3 * (y - 1.0) * (y - 1.0) + (j < 5 ? -2.0 : (j > 14 ? 3.0 : 0.0));
    }
    EXPECT_NEAR(core_shear_rate(band, 0.1), 0.25, 1e-13);
    // Fewer than two centres in the middle half: no value.
    // (3 centres, 1/6, 1/2 and 5/6 of Ly: one between Ly/4 and 3 Ly/4.)
    EXPECT_TRUE(std::isnan(core_shear_rate({-0.3, 0.0, 0.3}, 1.0 / 3.0)));
}

TEST(NavierStokes, ReynoldsStressOfAShearWave) {
    // u' = a cos(2 pi z / Lz) with v = b cos(2 pi z / Lz) (uniform in x and y, u'v' averages to
    // a b / 2 over z). v is forced to 0 on the walls, so the first and last cell centres see
    // v = b/2 cos: the y average of v is b (ny - 1) / ny.
    NavierStokes ns(grid, 2.0, 1e-3);
    ns.set_rest();
    VectorField& u = ns.velocity();
    for (int k = 0; k < grid.nz(); ++k) {
        const double c = std::cos(2.0 * M_PI * (k + 0.5) / grid.nz());
        for (int j = 0; j <= grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                if (j < grid.ny()) {
                    u.x(i, j, k) = 0.4 * c;
                }
                u.y(i, j, k) = 0.5 * c;
            }
    }
    ns.reset_history();
    EXPECT_NEAR(ns.reynolds_stress(), 2.0 * 0.4 * 0.5 * 0.5 * 19.0 / 20.0, 1e-14);
}

namespace fibershear {
namespace {

// The split step (predict, prediction view, add_to_prediction, finish_step) that the implicit
// coupling drives: the view reads u* at the faces of a VectorField's indices (v's planes are
// shifted by one: the walls are not unknowns), and a force added after the viscous solve
// reaches the velocity as dt f, up to the projection.
TEST(NavierStokes, PredictionViewReadsTheCouetteProfileAtEveryFace) {
    const StaggeredGrid grid(8, 6, 4, 0.25);
    NavierStokes flow(grid, 0.1, 1e-3);
    flow.set_couette();
    flow.predict();
    const PredictionView v = flow.prediction();
    // Couette flow is steady: u* = y - Ly/2 on the u faces, v* = w* = 0.
    for (int k = 0; k < grid.nz(); ++k) {
        for (int j = 0; j < grid.ny(); ++j) {
            for (int i = 0; i < grid.nx(); ++i) {
                const double y = grid.coordinate(Location::FaceX, 1, j);
                EXPECT_NEAR(v.x.data()[v.x.index(i, j, k)], y - 0.5 * grid.ly(), 1e-13);
                EXPECT_NEAR(v.z.data()[v.z.index(i, j, k)], 0.0, 1e-13);
            }
            for (int i = 0; i < grid.nx(); ++i) {
                // v faces j = 1 .. ny (ny: the spare zero plane of the top wall).
                EXPECT_EQ(v.y.data()[v.y.index(i, j + 1, k)], 0.0);
            }
        }
    }
    flow.finish_step();
    EXPECT_NEAR(flow.velocity().x(3, 2, 1), grid.coordinate(Location::FaceX, 1, 2) - 1.5 * 0.5,
                1e-13);
}

TEST(NavierStokes, ForceAddedToThePredictionActsAfterTheViscousSolve) {
    // A uniform force in z (divergence free, periodic): the projection leaves it alone, so
    // the velocity gains exactly dt f on every w face.
    const StaggeredGrid grid(8, 6, 4, 0.25);
    NavierStokes a(grid, 0.1, 1e-3);
    a.set_couette();
    VectorField f(grid);
    f.z.fill(2.0);
    a.predict();
    a.add_to_prediction(f, a.dt());
    a.finish_step();
    for (int j = 0; j < grid.ny(); ++j) {
        EXPECT_NEAR(a.velocity().z(2, j, 1), 2e-3, 1e-14) << j;
    }
    // And predict() + finish_step() is step() (same bits).
    NavierStokes b(grid, 0.1, 1e-3), c(grid, 0.1, 1e-3);
    b.set_rest();
    c.set_rest();
    b.step();
    c.predict();
    c.finish_step();
    EXPECT_EQ(b.velocity().x(3, 0, 1), c.velocity().x(3, 0, 1));
    EXPECT_EQ(b.velocity().x(3, 2, 2), c.velocity().x(3, 2, 2));
}

} // namespace
} // namespace fibershear
