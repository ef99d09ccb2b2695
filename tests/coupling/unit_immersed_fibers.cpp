// The coupled fiber sub-step in prescribed (frozen) flows: a fluid at rest and a linear shear
// that the fibers cannot change. These isolate the fiber solver and the bookkeeping of the
// coupling force from the flow solver (the real flow is in the validation tests).
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fibers/FiberKernels.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <stdexcept>

using namespace fibershear;

namespace {

FiberParams fiber_params(double b_tilde) {
    FiberParams p;
    p.aspect_ratio = 16.0;
    p.points = 17;
    p.bending_rigidity = b_tilde;
    return p;
}

const StaggeredGrid grid(32, 32, 32, 1.0 / 16.0); // 2 x 2 x 2 L, the paper's dx

Vec3 shear(const Vec3& x) {
    return {x.y - 1.0, 0.0, 0.0};
}

} // namespace

TEST(ImmersedFibers, SlipNamesTheFirstPointOfItsLargestResidual) {
    // Residuals 0.1, 3, 3, 0.2 at y = 0.5, 1.25, 2, 0.75: rms sqrt((0.01 + 9 + 9 + 0.04) / 4),
    // max 3 at point 1 (the first of the two), which was at y = 1.25.
    PointArrays where;
    where.resize(4);
    const double y[4] = {0.5, 1.25, 2.0, 0.75};
    for (std::size_t p = 0; p < 4; ++p) {
        where.set(p, {0.1 * static_cast<double>(p), y[p], 0.3});
    }
    const ImmersedFibers::Slip s = ImmersedFibers::slip_of({0.1, 3.0, 3.0, 0.2}, where);
    EXPECT_DOUBLE_EQ(s.rms, std::sqrt((0.01 + 9.0 + 9.0 + 0.04) / 4.0));
    EXPECT_EQ(s.max, 3.0);
    EXPECT_EQ(s.worst_point, 1U);
    EXPECT_EQ(s.worst_y, 1.25);
    // No points: no slip.
    const ImmersedFibers::Slip none = ImmersedFibers::slip_of({}, PointArrays{});
    EXPECT_EQ(none.rms, 0.0);
    EXPECT_EQ(none.max, 0.0);
}

TEST(ImmersedFibers, StraightFiberAtRestInFluidAtRestStaysAtRest) {
    FiberSet fibers(1, 17);
    test::place_arc(fibers, 0, {1.03, 0.97, 1.01}, {0.8, 0.0, 0.6}, {0.0, 1.0, 0.0}, 0.0);
    const FiberSet start = fibers;
    VectorField u(grid), force(grid);
    ImmersedFibers immersed(grid, fibers, fiber_params(0.07), 0.1, 1e-4);
    immersed.initialize(u);
    for (int step = 0; step < 1000; ++step) {
        immersed.advance(u, force);
    }
    for (std::size_t q = 0; q < fibers.total_points(); ++q) {
        EXPECT_NEAR(norm(fibers.position.get(q) - start.position.get(q)), 0.0, 1e-13);
    }
    double max_force = 0.0;
    for (std::size_t q = 0; q < force.x.size(); ++q) {
        max_force = std::max({max_force, std::abs(force.x.data()[q]), std::abs(force.y.data()[q])});
    }
    EXPECT_LT(max_force, 1e-8);
}

TEST(ImmersedFibers, BentFiberRelaxesMonotonicallyInFluidAtRest) {
    // A fluid at rest that the fiber cannot move: each step F = U/dt takes the fiber's
    // momentum, so the scheme is an implicit gradient flow of the bending energy (with the
    // length constraint): the energy must fall every step and the fiber straighten.
    for (double b_tilde : {0.005, 0.07, 0.2}) {
        FiberSet fibers(1, 17);
        test::place_arc(fibers, 0, {0.75, 0.75, 0.75}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0);
        const StaggeredGrid small(24, 24, 24, 1.0 / 16.0);
        VectorField u(small), force(small);
        const double b = bending_coefficient(b_tilde, 1.0 / 16.0, 0.1);
        ImmersedFibers immersed(small, fibers, fiber_params(b_tilde), 0.1, 1e-4);
        immersed.initialize(u);
        const double e0 = test::fiber_bending_energy(fibers, 0, b);
        double previous = e0;
        double worst_stretch = 0.0;
        // The slowest mode decays like exp(-2 B lambda_1 dt^2 n) in energy, lambda_1 = 4.73^4
        // (the free-free beam's first mode): 5% is reached after 3 / (2 B lambda_1 dt^2) steps.
        const int steps = static_cast<int>(3.5 / (2.0 * b * 500.0 * 1e-8));
        for (int step = 0; step < steps; ++step) {
            immersed.advance(u, force);
            const double e = test::fiber_bending_energy(fibers, 0, b);
            ASSERT_LE(e, previous * (1.0 + 1e-12)) << "B~ " << b_tilde << " step " << step;
            previous = e;
            worst_stretch = std::max(worst_stretch, immersed.inextensibility_error());
        }
        EXPECT_LT(previous, 0.05 * e0) << "B~ " << b_tilde;
        EXPECT_LT(worst_stretch, 1e-4) << "B~ " << b_tilde;
    }
}

TEST(ImmersedFibers, StableInShearAcrossThePapersRigidities) {
    // Frozen linear shear, dt = 1e-4, Re = 0.1, a slightly bent fiber in the extensional
    // quadrant: 1e4 steps (strain 1). Segment lengths within 1e-4 of ds; bounded motion.
    for (double b_tilde : {0.005, 0.014, 0.07, 0.2}) {
        FiberSet fibers(1, 17);
        const double c = std::sqrt(0.5);
        test::place_arc(fibers, 0, {1.0, 1.0, 1.0}, {c, c, 0.0}, {-c, c, 0.0}, 0.3);
        VectorField u(grid), force(grid);
        test::fill_velocity(grid, u, shear);
        ImmersedFibers immersed(grid, fibers, fiber_params(b_tilde), 0.1, 1e-4);
        immersed.initialize(u);
        double worst = 0.0;
        for (int step = 0; step < 10000; ++step) {
            immersed.advance(u, force);
            worst = std::max(worst, immersed.inextensibility_error());
        }
        EXPECT_LT(worst, 1e-4) << "B~ " << b_tilde;
        const Vec3 c_end = fibers.center(0);
        EXPECT_TRUE(std::isfinite(c_end.x) && std::isfinite(c_end.y));
        // The centre sits near y = 1 where u = 0: it barely moves.
        EXPECT_LT(norm(c_end - Vec3{1.0, 1.0, 1.0}), 0.05) << "B~ " << b_tilde;
        EXPECT_GT(norm(fibers.end_to_end(0)), 0.9);
    }
}

TEST(ImmersedFibers, FiberAlongTheFlowMovesWithTheFlow) {
    // Sign and time-level bookkeeping: a straight fiber along x at height y0 in u = y - 1
    // moves at exactly u(y0) (interpolation of a linear field is exact), with no force.
    FiberSet fibers(1, 17);
    const double y0 = 1.37;
    test::place_arc(fibers, 0, {0.9, y0, 1.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 0.0);
    VectorField u(grid), force(grid);
    test::fill_velocity(grid, u, shear);
    const double dt = 1e-3;
    ImmersedFibers immersed(grid, fibers, fiber_params(0.07), 0.1, dt);
    immersed.initialize(u);
    for (int step = 0; step < 500; ++step) {
        immersed.advance(u, force);
    }
    EXPECT_NEAR(fibers.center(0).x, 0.9 + 500 * dt * (y0 - 1.0), 1e-11);
    EXPECT_NEAR(fibers.center(0).y, y0, 1e-12);
    EXPECT_NEAR(norm(immersed.net_coupling_force()), 0.0, 1e-9);
}

TEST(ImmersedFibers, MomentumExchangeIsExactEveryStep) {
    // What the fluid receives, h^3 sum of the body force, equals (pi/4) r_p^2 sum w ds F, and
    // the fibers' momentum changes by (pi/4) r_p^2 sum w ds (F^a - F): the same F, opposite
    // sign. Two fibers in frozen shear, one crossing the periodic seam in x.
    FiberSet fibers(2, 17);
    const double c = std::sqrt(0.5);
    test::place_arc(fibers, 0, {1.0, 1.0, 1.0}, {c, c, 0.0}, {-c, c, 0.0}, 1.0);
    test::place_arc(fibers, 1, {0.1, 1.4, 0.3}, {0.8, 0.0, 0.6}, {0.0, 1.0, 0.0}, 2.0);
    VectorField u(grid), force(grid);
    test::fill_velocity(grid, u, shear);
    const double dt = 1e-4;
    ImmersedFibers immersed(grid, fibers, fiber_params(0.02), 0.1, dt);
    immersed.initialize(u);
    const std::vector<double>& w = immersed.point_weights();
    for (int step = 0; step < 200; ++step) {
        std::vector<Vec3> u_before(fibers.total_points());
        for (std::size_t q = 0; q < fibers.total_points(); ++q)
            u_before[q] = fibers.velocity.get(q);
        immersed.advance(u, force);
        const Vec3 grid_force{test::integrate(grid, force.x), test::integrate(grid, force.y),
                              test::integrate(grid, force.z)};
        Vec3 momentum_change, coupling, fluid_accel;
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            momentum_change += w[q] * (fibers.velocity.get(q) - u_before[q]) / dt;
            coupling += w[q] * fibers.coupling_force.get(q);
            fluid_accel +=
                w[q] * (fibers.fluid_velocity.get(q) - fibers.previous_fluid_velocity.get(q)) / dt;
        }
        const double scale = 1e-12 * (1.0 + norm(coupling));
        EXPECT_NEAR(norm(grid_force - coupling), 0.0, scale) << step;
        EXPECT_NEAR(norm(immersed.net_coupling_force() - coupling), 0.0, scale) << step;
        // Internal forces cancel: the fibers lose exactly what the fluid gains (plus F^a).
        EXPECT_NEAR(norm(momentum_change - (fluid_accel - grid_force)), 0.0,
                    1e-9 * (1.0 + norm(momentum_change)))
            << step;
    }
}

TEST(ImmersedFibers, ResultsDoNotDependOnTheThreadCount) {
    // Every part is per fiber or per point, and spreading sums each face in a fixed order:
    // positions and body force are bitwise equal on 1 and 3 threads.
    auto run = [](int threads, FiberSet& fibers, VectorField& force) {
        const int saved = omp_get_max_threads();
        omp_set_num_threads(threads);
        const double c = std::sqrt(0.5);
        for (int f = 0; f < fibers.count(); ++f) {
            test::place_arc(fibers, f, {0.13 * f, 0.5 + 0.05 * f, 0.07 * f}, {c, c, 0.0},
                            {-c, c, 0.0}, 1.0);
        }
        VectorField u(grid);
        test::fill_velocity(grid, u, shear);
        ImmersedFibers immersed(grid, fibers, fiber_params(0.02), 0.1, 1e-4);
        immersed.initialize(u);
        for (int step = 0; step < 20; ++step)
            immersed.advance(u, force);
        omp_set_num_threads(saved);
    };
    FiberSet one(20, 17), three(20, 17);
    VectorField force_one(grid), force_three(grid);
    run(1, one, force_one);
    run(3, three, force_three);
    for (std::size_t q = 0; q < one.total_points(); ++q) {
        ASSERT_EQ(one.position.x[q], three.position.x[q]);
        ASSERT_EQ(one.position.y[q], three.position.y[q]);
        ASSERT_EQ(one.position.z[q], three.position.z[q]);
    }
    for (std::size_t q = 0; q < force_one.x.size(); ++q) {
        ASSERT_EQ(force_one.x.data()[q], force_three.x.data()[q]);
        ASSERT_EQ(force_one.y.data()[q], force_three.y.data()[q]);
    }
}

// The implicit scheme's second half spreads its force increment straight into the prediction
// (correct(PredictionTarget, scale)); correct(PredictionView, correction) spreads it into a
// field for the caller to add. Both from the stencils located by spread_prediction_force.
namespace {

/// Two bent fibers (their bending gives increments), one across the periodic seam in x, and
/// a frozen shear as the "prediction".
struct ImplicitCase {
    FiberSet fibers{2, 17};
    VectorField body_force{grid};
    ImmersedFibers immersed;

    explicit ImplicitCase(double beta, int substeps = 1, double dt = 1e-4)
        : immersed(grid, fibers, params(beta), 0.1, dt, CouplingScheme::implicit, substeps) {
        const double c = std::sqrt(0.5);
        test::place_arc(fibers, 0, {1.0, 1.0, 1.0}, {c, c, 0.0}, {-c, c, 0.0}, 1.5);
        test::place_arc(fibers, 1, {0.1, 1.4, 0.3}, {0.8, 0.0, 0.6}, {0.0, 1.0, 0.0}, 2.0);
        VectorField u(grid);
        test::fill_velocity(grid, u, shear);
        immersed.initialize(u);
    }
    static FiberParams params(double beta) {
        FiberParams p = fiber_params(0.02);
        p.rotational_coupling = beta;
        return p;
    }
};

} // namespace

TEST(ImmersedFibers, ImplicitIncrementGoesStraightIntoThePrediction) {
    // Step by step, the direct path adds dt S(dF) to the prediction (the field path's dt times
    // correction, to round-off), with the same fiber motion bit for bit; the fluid receives
    // dt sum w dF, and the v faces on the walls are left alone.
    for (double beta : {0.5, 0.0}) {
        ImplicitCase direct(beta), field(beta);
        const double dt = 1e-4;
        VectorField correction(grid);
        for (int step = 0; step < 20; ++step) {
            VectorField target(grid), reference(grid);
            test::fill_velocity(grid, target, shear);
            test::fill_velocity(grid, reference, shear);
            const VectorField start = target;
            const Vec3 before = direct.immersed.net_coupling_force();
            direct.immersed.spread_prediction_force(direct.body_force);
            direct.immersed.correct(PredictionTarget(target), dt);
            field.immersed.spread_prediction_force(field.body_force);
            field.immersed.correct(PredictionView(reference), correction);
            for (std::size_t q = 0; q < direct.fibers.total_points(); ++q) {
                ASSERT_EQ(direct.fibers.position.x[q], field.fibers.position.x[q]) << step;
                ASSERT_EQ(direct.fibers.position.y[q], field.fibers.position.y[q]) << step;
                ASSERT_EQ(direct.fibers.position.z[q], field.fibers.position.z[q]) << step;
            }
            const Vec3 increment = direct.immersed.net_coupling_force() - before;
            const double h3 = std::pow(grid.dx(), 3);
            double largest = 0.0, worst = 0.0;
            Vec3 received;
            auto compare = [&](const auto& t, const auto& s, const auto& c, int a) {
                for (int k = 0; k < t.nk(); ++k)
                    for (int j = 0; j < t.nj(); ++j)
                        for (int i = 0; i < t.ni(); ++i) {
                            const double added = t(i, j, k) - s(i, j, k);
                            if (a == 1 && (j == 0 || j == t.nj() - 1)) {
                                ASSERT_EQ(added, 0.0);
                                continue;
                            }
                            received[a] += h3 * added / dt;
                            largest = std::max(largest, std::abs(dt * c(i, j, k)));
                            worst = std::max(worst, std::abs(added - dt * c(i, j, k)));
                        }
            };
            compare(target.x, start.x, correction.x, 0);
            compare(target.y, start.y, correction.y, 1);
            compare(target.z, start.z, correction.z, 2);
            ASSERT_GT(largest, 0.0) << step;
            // The prediction's values (order one) round the added increments.
            EXPECT_LT(worst, 1e-15 + 1e-12 * largest) << step;
            EXPECT_NEAR(norm(received - increment), 0.0, 1e-9 * (1.0 + norm(increment))) << step;
        }
    }
}

TEST(ImmersedFibers, ImplicitStepNeedsItsFirstHalfFirst) {
    ImplicitCase c(0.5);
    VectorField target(grid);
    EXPECT_THROW(c.immersed.correct(PredictionTarget(target), 1e-4), std::logic_error);
    c.immersed.spread_prediction_force(c.body_force);
    EXPECT_NO_THROW(c.immersed.correct(PredictionTarget(target), 1e-4));
    EXPECT_THROW(c.immersed.correct(PredictionTarget(target), 1e-4), std::logic_error);
}

TEST(ImmersedFibers, ImplicitResultsDoNotDependOnTheThreadCount) {
    auto run = [](int threads, ImplicitCase& c, VectorField& target) {
        const int saved = omp_get_max_threads();
        omp_set_num_threads(threads);
        for (int step = 0; step < 20; ++step) {
            test::fill_velocity(grid, target, shear);
            c.immersed.spread_prediction_force(c.body_force);
            c.immersed.correct(PredictionTarget(target), 1e-4);
        }
        omp_set_num_threads(saved);
    };
    ImplicitCase one(0.5), three(0.5);
    VectorField target_one(grid), target_three(grid);
    run(1, one, target_one);
    run(3, three, target_three);
    for (std::size_t q = 0; q < one.fibers.total_points(); ++q) {
        ASSERT_EQ(one.fibers.position.x[q], three.fibers.position.x[q]);
        ASSERT_EQ(one.fibers.position.y[q], three.fibers.position.y[q]);
        ASSERT_EQ(one.fibers.position.z[q], three.fibers.position.z[q]);
    }
    for (std::size_t q = 0; q < target_one.x.size(); ++q) {
        ASSERT_EQ(one.body_force.x.data()[q], three.body_force.x.data()[q]);
        ASSERT_EQ(target_one.x.data()[q], target_three.x.data()[q]);
        ASSERT_EQ(target_one.y.data()[q], target_three.y.data()[q]);
        ASSERT_EQ(target_one.z.data()[q], target_three.z.data()[q]);
    }
}

TEST(ImmersedFibers, SubStepsGiveTheFluidTheMeanOfTheirForces) {
    // With m sub-steps the fibers are solved m times per flow step against the same
    // prediction, the interaction forces recomputed before each sub-step but the first (here
    // springs pulling fiber 0's points toward a fixed point, so that the force changes as they
    // move). Massless fibers pass on what acts on them (tension and bending telescope): the
    // fluid receives sum w F^n = the mean over the sub-steps of sum w F^f, to round-off. The
    // step ends with previous_position at X^n, bit for bit (the increments go to the fluid
    // there), and the velocity the step's mean, (X^(n+1) - X^n) / dt.
    const int m = 4;
    const double dt = 4e-4;
    ImplicitCase c(0.5, m, dt);
    FiberSet& f = c.fibers;
    const std::vector<double>& w = c.immersed.point_weights();
    const Vec3 anchor{1.2, 1.1, 0.9};
    const double stiffness = 2e4;
    auto pull = [&] {
        f.interaction_force.fill(0.0);
        Vec3 total;
        for (int k = 0; k < f.points_per_fiber(); ++k) {
            const std::size_t q = f.index(0, k);
            const Vec3 force = stiffness * (anchor - f.position.get(q));
            f.interaction_force.set(q, force);
            total += w[q] * force;
        }
        return total;
    };
    int calls = 0;
    double sub_dt = 0.0;
    Vec3 applied;
    c.immersed.set_substep_interactions([&](double step, const PointArrays& predicted) {
        ++calls;
        sub_dt = step;
        EXPECT_EQ(predicted.x.size(), f.total_points());
        applied += pull();
    });
    VectorField target(grid);
    Vec3 first_only;
    for (int step = 0; step < 10; ++step) {
        test::fill_velocity(grid, target, shear);
        const PointArrays start = f.position;
        calls = 0;
        applied = pull(); // the step's interactions at X^n
        first_only = applied;
        c.immersed.spread_prediction_force(c.body_force);
        c.immersed.correct(PredictionTarget(target), dt);
        EXPECT_EQ(calls, m - 1);
        EXPECT_EQ(sub_dt, dt / m);
        const Vec3 mean = applied / m;
        const double scale = 1e-10 * norm(mean);
        EXPECT_NEAR(norm(c.immersed.net_coupling_force() - mean), 0.0, scale) << step;
        // The forces did change between sub-steps: far more than the tolerance above.
        EXPECT_GT(norm(first_only - mean), 1e3 * scale) << step;
        for (std::size_t q = 0; q < f.total_points(); ++q) {
            ASSERT_EQ(f.previous_position.get(q).x, start.x[q]);
            ASSERT_EQ(f.previous_position.get(q).y, start.y[q]);
            ASSERT_EQ(f.previous_position.get(q).z, start.z[q]);
            const Vec3 mean_velocity = (f.position.get(q) - start.get(q)) / dt;
            ASSERT_NEAR(norm(f.velocity.get(q) - mean_velocity), 0.0, 1e-12);
        }
    }
}

TEST(ImmersedFibers, SubStepsNeedTheImplicitSchemeAndTheirInteractions) {
    FiberSet fibers(1, 17);
    EXPECT_THROW(
        ImmersedFibers(grid, fibers, fiber_params(0.02), 0.1, 1e-4, CouplingScheme::explicit_, 2),
        std::invalid_argument);
    EXPECT_THROW(
        ImmersedFibers(grid, fibers, fiber_params(0.02), 0.1, 1e-4, CouplingScheme::implicit, 0),
        std::invalid_argument);
    ImplicitCase c(0.5, 2);
    VectorField target(grid);
    c.immersed.spread_prediction_force(c.body_force);
    EXPECT_THROW(c.immersed.correct(PredictionTarget(target), 1e-4), std::logic_error);
}
