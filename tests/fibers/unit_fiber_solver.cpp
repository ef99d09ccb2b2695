// The fiber solver alone (no fluid): coefficients, the banded solvers, the discrete bending
// operator, and conservation properties of one step of eq. (pinal).
#include "coupling/CouplingTestSupport.hpp"
#include "fibers/FiberKernels.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/FiberSolver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace fibershear;

TEST(FiberKernels, BendingCoefficientFromDimensionalQuantities) {
    // B = EI / (rho_f gamma_dot^2 L^4), rho_f = rho pi d^2 / 4 (seed paper, eq.
    // non-dimensional_fil), against B~ = EI / (eta gamma_dot L^4), Re = rho gamma_dot L^2 / eta.
    const double rho = 1100.0, eta = 0.35, gamma_dot = 7.0, length = 2e-3, d = 1.25e-4;
    const double ei = 3.1e-12;
    const double rho_f = rho * std::numbers::pi * d * d / 4.0;
    const double expected = ei / (rho_f * gamma_dot * gamma_dot * std::pow(length, 4));
    const double b_tilde = ei / (eta * gamma_dot * std::pow(length, 4));
    const double re = rho * gamma_dot * length * length / eta;
    EXPECT_NEAR(bending_coefficient(b_tilde, d / length, re) / expected, 1.0, 1e-13);
    // The paper's case: B~ = 0.07, AR = 16, Re = 0.1.
    EXPECT_NEAR(bending_coefficient(0.07, 1.0 / 16.0, 0.1), 0.07 * 256.0 * 40.0 / std::numbers::pi,
                1e-9);
}

TEST(FiberKernels, BandedSolversHaveRoundOffResiduals) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    for (int n : {3, 4, 5, 9, 17, 33}) {
        std::vector<double> d(n), e(n, 0.0), f(n, 0.0), piv(n), l1(n), l2(n), b(n), x(n);
        for (int i = 0; i < n; ++i) {
            d[i] = 6.0 + r(rng);
            e[i] = r(rng);
            f[i] = r(rng);
            b[i] = r(rng);
        }
        factor_pentadiagonal(n, d.data(), e.data(), f.data(), piv.data(), l1.data(), l2.data());
        x = b;
        solve_pentadiagonal(n, piv.data(), l1.data(), l2.data(), x.data());
        for (int i = 0; i < n; ++i) {
            double ax = d[i] * x[i];
            if (i + 1 < n)
                ax += e[i] * x[i + 1];
            if (i + 2 < n)
                ax += f[i] * x[i + 2];
            if (i >= 1)
                ax += e[i - 1] * x[i - 1];
            if (i >= 2)
                ax += f[i - 2] * x[i - 2];
            EXPECT_NEAR(ax, b[i], 1e-13) << "pentadiagonal n=" << n << " row " << i;
        }
        // Dense Cholesky of an SPD matrix (the tension system's solver).
        const int m = n;
        std::vector<double> a(static_cast<std::size_t>(m * m)), l(a.size());
        for (int i = 0; i < m; ++i)
            for (int j = 0; j <= i; ++j) {
                const double v = (i == j) ? m + 1.0 : r(rng) / m;
                a[static_cast<std::size_t>(i * m + j)] = v;
                a[static_cast<std::size_t>(j * m + i)] = v;
            }
        l = a;
        cholesky_factor(m, l.data());
        x = b;
        cholesky_solve(m, l.data(), x.data());
        for (int i = 0; i < m; ++i) {
            double ax = 0.0;
            for (int j = 0; j < m; ++j)
                ax += a[static_cast<std::size_t>(i * m + j)] * x[j];
            EXPECT_NEAR(ax, b[i], 1e-13) << "cholesky n=" << n << " row " << i;
        }
    }
}

TEST(FiberKernels, BendingOperatorIsTheFreeFreeFourthDerivative) {
    const int n = 17;
    const double ds = 1.0 / (n - 1);
    std::vector<double> d(n, 0.0), e(n, 0.0), f(n, 0.0);
    add_bending_matrix(n, 1.0, d.data(), e.data(), f.data());
    auto apply = [&](const std::vector<double>& x) {
        std::vector<double> y(n, 0.0);
        for (int i = 0; i < n; ++i) {
            y[i] = d[i] * x[i];
            if (i + 1 < n)
                y[i] += e[i] * x[i + 1];
            if (i + 2 < n)
                y[i] += f[i] * x[i + 2];
            if (i >= 1)
                y[i] += e[i - 1] * x[i - 1];
            if (i >= 2)
                y[i] += f[i - 2] * x[i - 2];
        }
        return y;
    };
    // Rigid motions (constants and linear functions of s) carry no bending force: the free-free
    // beam's null space (no net force or torque from bending).
    std::vector<double> one(n, 1.0), lin(n), quartic(n);
    for (int i = 0; i < n; ++i) {
        lin[i] = i * ds;
        quartic[i] = std::pow(i * ds - 0.3, 4);
    }
    for (double v : apply(one))
        EXPECT_NEAR(v, 0.0, 1e-14);
    for (double v : apply(lin))
        EXPECT_NEAR(v, 0.0, 1e-14);
    // Inside (two points from the ends) A^T A / ds^4 is the 5-point X_ssss: exact for s^4 (= 24).
    const std::vector<double> q4 = apply(quartic);
    for (int i = 2; i < n - 2; ++i) {
        EXPECT_NEAR(q4[i] / std::pow(ds, 4), 24.0, 1e-8) << i;
    }
    // The largest eigenvalue of the free-free operator, 16/ds^4 ~ 1e6 (docs/design.md section 3),
    // by power iteration on the weighted operator W^-1 A^T A / ds^4.
    std::vector<double> v(n);
    for (int i = 0; i < n; ++i)
        v[i] = (i % 2 == 0 ? 1.0 : -1.0);
    double lambda = 0.0;
    for (int it = 0; it < 2000; ++it) {
        std::vector<double> w = apply(v);
        double nv = 0.0, nw = 0.0;
        for (int i = 0; i < n; ++i) {
            w[i] /= point_weight(i, n) * std::pow(ds, 4);
            nv += v[i] * v[i];
            nw += v[i] * w[i];
        }
        lambda = nw / nv;
        double norm_w = 0.0;
        for (double x : w)
            norm_w += x * x;
        norm_w = std::sqrt(norm_w);
        for (int i = 0; i < n; ++i)
            v[i] = w[i] / norm_w;
    }
    EXPECT_GT(lambda, 0.9e6);
    EXPECT_LT(lambda, 2.5e6);
}

namespace {

double total_momentum(const FiberSet& fibers, const PointArrays& u, int c) {
    const int np = fibers.points_per_fiber();
    double sum = 0.0;
    for (int f = 0; f < fibers.count(); ++f) {
        for (int p = 0; p < np; ++p) {
            sum += point_weight(p, np) * u.get(fibers.index(f, p))[c];
        }
    }
    return sum * fibers.segment_length();
}

} // namespace

TEST(FiberSolver, StraightFiberAtRestStaysAtRest) {
    FiberSet fibers(1, 17);
    test::place_arc(fibers, 0, {1.0, 2.0, 3.0}, {0.6, 0.8, 0.0}, {0.0, 0.0, 1.0}, 0.0);
    const std::vector<double> x0 = fibers.position.x, y0 = fibers.position.y;
    FiberSolver solver(17, bending_coefficient(0.07, 1.0 / 16.0, 0.1), 1e-4);
    for (int step = 0; step < 1000; ++step) {
        solver.step(fibers);
    }
    for (std::size_t q = 0; q < x0.size(); ++q) {
        // Only round-off of positions of order 1 accumulates: 1000 steps * 1e-15.
        EXPECT_NEAR(fibers.position.x[q], x0[q], 1e-12);
        EXPECT_NEAR(fibers.position.y[q], y0[q], 1e-12);
        EXPECT_NEAR(fibers.velocity.x[q], 0.0, 1e-8);
    }
    EXPECT_LT(solver.inextensibility_error(), 1e-12);
}

TEST(FiberSolver, InternalForcesConserveMomentum) {
    // Tension and bending telescope over the trapezoidal weights (FiberKernels.hpp), so the
    // weighted acceleration of a fiber equals the weighted external force G every step.
    FiberSet fibers(2, 17);
    test::place_arc(fibers, 0, {0.5, 0.5, 0.5}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 3.0);
    test::place_arc(fibers, 1, {0.2, 0.1, 0.9}, {0.0, 0.6, 0.8}, {1.0, 0.0, 0.0}, 1.0);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const double dt = 1e-4;
    for (std::size_t q = 0; q < fibers.total_points(); ++q) {
        fibers.previous_position.add(q, -dt * Vec3{r(rng), r(rng), r(rng)});
    }
    FiberSolver solver(17, bending_coefficient(0.01, 1.0 / 16.0, 0.1), dt);
    for (int step = 0; step < 20; ++step) {
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            fibers.coupling_force.set(q, 50.0 * Vec3{r(rng), r(rng), r(rng)});
            fibers.interaction_force.set(q, 20.0 * Vec3{r(rng), r(rng), r(rng)});
        }
        // Velocity at level n from the positions (the solver's U^n).
        PointArrays un;
        un.resize(fibers.total_points());
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            un.set(q, (fibers.position.get(q) - fibers.previous_position.get(q)) / dt);
        }
        solver.step(fibers);
        PointArrays accel, external;
        accel.resize(fibers.total_points());
        external.resize(fibers.total_points());
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            accel.set(q, (fibers.velocity.get(q) - un.get(q)) / dt);
            external.set(q, fibers.interaction_force.get(q) - fibers.coupling_force.get(q));
        }
        for (int c = 0; c < 3; ++c) {
            // Accelerations are of order 1e2..1e6 (bending of a curved fiber, B ~ 3e2); the
            // solve's round-off relative to them is 1e-12.
            EXPECT_NEAR(total_momentum(fibers, accel, c), total_momentum(fibers, external, c), 1e-6)
                << "step " << step << " component " << c;
        }
    }
}

TEST(FiberSolver, SpinningBentFiberKeepsItsSegmentLengthsOver1e4Steps) {
    // A bent fiber spinning freely (no fluid) at angular velocity 1 about its centre: the
    // centripetal load is carried by tension. Inextensibility: 1e-4 relative over 1e4 steps.
    for (double b_tilde : {0.005, 0.2}) {
        FiberSet fibers(1, 17);
        test::place_arc(fibers, 0, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0);
        const double dt = 1e-4;
        for (int p = 0; p < 17; ++p) {
            const std::size_t q = fibers.index(0, p);
            const Vec3 x = fibers.position.get(q);
            fibers.previous_position.set(q, x - dt * cross(Vec3{0.0, 0.0, 1.0}, x));
        }
        FiberSolver solver(17, bending_coefficient(b_tilde, 1.0 / 16.0, 0.1), dt);
        double worst = 0.0;
        for (int step = 0; step < 10000; ++step) {
            solver.step(fibers);
            worst = std::max(worst, solver.inextensibility_error());
        }
        EXPECT_LT(worst, 1e-4) << "B~ = " << b_tilde;
        EXPECT_NEAR(inextensibility_error(fibers), solver.inextensibility_error(), 1e-14);
        EXPECT_TRUE(std::isfinite(fibers.position.x[0]));
    }
}

// The massless solve of the implicit coupling (FiberSolver::step_massless): a fiber with no
// force on it goes where the predicted fluid velocity carries it, with no force increment;
// in a predicted extension along itself it stays inextensible, and the increment is the
// tension's: the local fluid mass times the extension it stops, pointing back to the centre,
// with no net force.
TEST(FiberSolver, MasslessFiberMovesWithTheFluidAndResistsItsExtension) {
    const int n = 17;
    const double dt = 1e-4;
    const double ds = 1.0 / (n - 1);
    const std::vector<double> mass(static_cast<std::size_t>(n), 2.5);
    FiberSolver solver(n, 228.0, dt, mass);
    FiberSet other(1, n);
    EXPECT_THROW(solver.step(other), std::logic_error);

    FiberSet fibers(1, n);
    const Vec3 t{0.6, 0.8, 0.0};
    const Vec3 c{1.0, 1.0, 1.0};
    for (int p = 0; p < n; ++p) {
        fibers.position.set(static_cast<std::size_t>(p), c + (p * ds - 0.5) * t);
    }
    fibers.previous_position = fibers.position;
    PointArrays prediction, increment;
    prediction.resize(static_cast<std::size_t>(n));
    // Translation with a rotation about z: a rigid motion.
    const Vec3 v{0.3, -0.2, 0.1};
    for (int p = 0; p < n; ++p) {
        const Vec3 r = fibers.position.get(static_cast<std::size_t>(p)) - c;
        prediction.set(static_cast<std::size_t>(p), v + Vec3{-0.5 * r.y, 0.5 * r.x, 0.0});
    }
    const FiberSet start = fibers;
    solver.step_massless(fibers, prediction, increment);
    for (int p = 0; p < n; ++p) {
        const std::size_t q = static_cast<std::size_t>(p);
        // The rigid rotation stretches the chord by O((dt omega)^2); the solve removes that.
        EXPECT_LT(norm(fibers.position.get(q) - start.position.get(q) - dt * prediction.get(q)),
                  1e-9);
        // Only the O((dt omega)^2) chord correction (measured up to 0.31 at the ends), against
        // 1.25e4 for the extension below.
        EXPECT_LT(norm(increment.get(q)), 1.0);
    }

    // Extension at rate 1 along t: u = ((x - c) . t) t.
    fibers = start;
    for (int p = 0; p < n; ++p) {
        const Vec3 r = fibers.position.get(static_cast<std::size_t>(p)) - c;
        prediction.set(static_cast<std::size_t>(p), dot(r, t) * t);
    }
    solver.step_massless(fibers, prediction, increment);
    EXPECT_LT(inextensibility_error(fibers), 1e-8);
    Vec3 net{};
    for (int p = 0; p < n; ++p) {
        const std::size_t q = static_cast<std::size_t>(p);
        const double w = point_weight(p, n);
        const double s = p * ds - 0.5;
        // The fiber holds its points still: dF = (M/W)(0 - dt u)/dt^2 = -(M/W) s t / dt, to
        // the Newton tolerance on the lengths (|1 - |D|^2| < 1e-8: positions within 8 ds
        // 5e-9 = 2.5e-9 L, 1e-4 of the increment).
        const Vec3 expected = -(2.5 / w) * s / dt * t;
        EXPECT_LT(norm(increment.get(q) - expected), 1e-4 * norm(expected) + 1e-3) << p;
        net += w * increment.get(q);
        EXPECT_LT(norm(fibers.position.get(q) - start.position.get(q)), 1e-8) << p;
    }
    EXPECT_LT(norm(net), 1e-6);
}

// The solver steps fibers in batches of FiberSolver::batch, lane by lane in the operations of
// the single fiber's step: 11 fibers (a batch and 3 single ones), stepped together and each
// alone in a FiberSet of its own, must agree bit for bit, in both forms of the step, over
// steps in which some fibers need Newton corrections of their lengths and others none.
TEST(FiberSolver, BatchedFibersAreEachTheSingleFiberBitForBit) {
    const int n = 17;
    const int count = 11;
    const double dt = 1e-4;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const auto unit = [](const Vec3& v) { return v / norm(v); };
    FiberSet all(count, n);
    for (int f = 0; f < count; ++f) {
        const Vec3 centre{0.5 + 0.3 * r(rng), 0.5 + 0.3 * r(rng), 0.5 + 0.3 * r(rng)};
        const Vec3 axis = unit(Vec3{r(rng), r(rng), r(rng)} + Vec3{2.0, 0.0, 0.0});
        const Vec3 bend = unit(cross(axis, Vec3{0.0, 0.0, 1.0}));
        test::place_arc(all, f, centre, axis, bend, 0.2 * f);
        // Relative motions of the points from none to 30 L per unit time (up to 3e-3 L a
        // step against ds = 0.0625): the fast ones need corrections of their lengths, the
        // slow ones none.
        const double speed = f % 3 == 0 ? 0.0 : 3.0 * f;
        for (int p = 0; p < n; ++p) {
            const std::size_t q = all.index(f, p);
            all.previous_position.set(q, all.position.get(q) -
                                             dt * speed * Vec3{r(rng), r(rng), r(rng)});
        }
    }
    const auto forces = [&](FiberSet& fibers, std::mt19937& g) {
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            fibers.coupling_force.set(q, 50.0 * Vec3{u(g), u(g), u(g)});
            fibers.interaction_force.set(q, 20.0 * Vec3{u(g), u(g), u(g)});
            fibers.rotation_force.set(q, 5.0 * Vec3{u(g), u(g), u(g)});
            fibers.fluid_velocity.set(q, Vec3{u(g), u(g), u(g)});
            fibers.previous_fluid_velocity.set(q, Vec3{u(g), u(g), u(g)});
        }
    };
    // One FiberSet per fiber, with that fiber's state.
    const auto split = [&](const FiberSet& source) {
        std::vector<FiberSet> single(static_cast<std::size_t>(count), FiberSet(1, n));
        for (int f = 0; f < count; ++f) {
            for (int p = 0; p < n; ++p) {
                const std::size_t q = source.index(f, p);
                const auto to = static_cast<std::size_t>(p);
                FiberSet& s = single[static_cast<std::size_t>(f)];
                s.position.set(to, source.position.get(q));
                s.previous_position.set(to, source.previous_position.get(q));
                s.coupling_force.set(to, source.coupling_force.get(q));
                s.interaction_force.set(to, source.interaction_force.get(q));
                s.rotation_force.set(to, source.rotation_force.get(q));
                s.fluid_velocity.set(to, source.fluid_velocity.get(q));
                s.previous_fluid_velocity.set(to, source.previous_fluid_velocity.get(q));
            }
        }
        return single;
    };
    const auto expect_same = [&](const FiberSet& together, const std::vector<FiberSet>& single,
                                 int step) {
        for (int f = 0; f < count; ++f) {
            const FiberSet& s = single[static_cast<std::size_t>(f)];
            for (int p = 0; p < n; ++p) {
                const std::size_t q = together.index(f, p);
                const auto at = static_cast<std::size_t>(p);
                ASSERT_EQ(together.position.x[q], s.position.x[at]) << f << " " << p << " " << step;
                ASSERT_EQ(together.position.y[q], s.position.y[at]) << f << " " << p << " " << step;
                ASSERT_EQ(together.position.z[q], s.position.z[at]) << f << " " << p << " " << step;
                ASSERT_EQ(together.velocity.z[q], s.velocity.z[at]) << f << " " << p << " " << step;
            }
            for (int k = 0; k + 1 < n; ++k) {
                ASSERT_EQ(together.tension[static_cast<std::size_t>(f * (n - 1) + k)],
                          s.tension[static_cast<std::size_t>(k)])
                    << f << " " << k << " " << step;
            }
        }
    };

    // The fiber's own mass (step).
    {
        FiberSet fibers = all;
        std::mt19937 g(11);
        forces(fibers, g);
        std::vector<FiberSet> single = split(fibers);
        FiberSolver solver(n, bending_coefficient(0.07, 1.0 / 16.0, 0.1), dt);
        std::vector<FiberSolver> alone(static_cast<std::size_t>(count), solver);
        double corrected = 0.0;
        for (int step = 0; step < 10; ++step) {
            solver.step(fibers);
            for (int f = 0; f < count; ++f) {
                alone[static_cast<std::size_t>(f)].step(single[static_cast<std::size_t>(f)]);
            }
            expect_same(fibers, single, step);
            corrected = std::max(corrected, solver.inextensibility_error());
        }
        EXPECT_LT(corrected, 1e-6);
    }
    // Massless, with a predicted fluid velocity (step_massless), and its force increment.
    {
        FiberSet fibers = all;
        std::mt19937 g(13);
        forces(fibers, g);
        std::vector<FiberSet> single = split(fibers);
        const std::vector<double> mass(static_cast<std::size_t>(n), 2.5);
        FiberSolver solver(n, 228.0, dt, mass);
        std::vector<FiberSolver> alone(static_cast<std::size_t>(count), solver);
        PointArrays prediction, increment, one_prediction, one_increment;
        prediction.resize(fibers.total_points());
        one_prediction.resize(static_cast<std::size_t>(n));
        for (int step = 0; step < 10; ++step) {
            for (std::size_t q = 0; q < fibers.total_points(); ++q) {
                const double scale = 3.0 * static_cast<double>(q / static_cast<std::size_t>(n));
                prediction.set(q, scale * Vec3{r(rng), r(rng), r(rng)});
            }
            solver.step_massless(fibers, prediction, increment);
            for (int f = 0; f < count; ++f) {
                for (int p = 0; p < n; ++p) {
                    one_prediction.set(static_cast<std::size_t>(p),
                                       prediction.get(fibers.index(f, p)));
                }
                alone[static_cast<std::size_t>(f)].step_massless(
                    single[static_cast<std::size_t>(f)], one_prediction, one_increment);
                for (int p = 0; p < n; ++p) {
                    const std::size_t q = fibers.index(f, p);
                    ASSERT_EQ(increment.x[q], one_increment.x[static_cast<std::size_t>(p)])
                        << f << " " << p << " " << step;
                }
            }
            expect_same(fibers, single, step);
        }
    }
}
