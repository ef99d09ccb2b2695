// Interpolation and spreading on the staggered grid: adjointness with the staggered offsets
// and the periodic wrap, exact transfer of force and first moment, exact interpolation of
// linear fields, thread-count independence, and the wall guard; the transfers at located
// points (Spreader::locate) against the free functions, and the spread added straight into a
// prediction.
#include "core/Error.hpp"
#include "coupling/CouplingTestSupport.hpp"
#include "coupling/DeltaKernel.hpp"
#include "coupling/ImmersedBoundary.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <random>
#include <stdexcept>

using namespace fibershear;

namespace {

template <Location Loc> double dot_fields(const Field<Loc>& a, const Field<Loc>& b) {
    double sum = 0.0;
    for (int k = 0; k < a.nk(); ++k)
        for (int j = 0; j < a.nj(); ++j)
            for (int i = 0; i < a.ni(); ++i)
                sum += a(i, j, k) * b(i, j, k);
    return sum;
}

/// Random points: some straddling the periodic boundaries (and outside [0, L) in x, z),
/// all at least 1.5 h from the walls.
PointArrays random_points(const StaggeredGrid& g, int n, std::mt19937& rng) {
    std::uniform_real_distribution<double> ux(-g.lx(), 2.0 * g.lx());
    std::uniform_real_distribution<double> uy(1.5 * g.dx(), g.ly() - 1.5 * g.dx());
    std::uniform_real_distribution<double> uz(-0.1 * g.lz(), 1.1 * g.lz());
    PointArrays p;
    p.resize(static_cast<std::size_t>(n));
    for (int q = 0; q < n; ++q) {
        p.set(static_cast<std::size_t>(q), {ux(rng), uy(rng), uz(rng)});
    }
    return p;
}

} // namespace

TEST(ImmersedBoundary, InterpolationAndSpreadingAreAdjoint) {
    const StaggeredGrid grid(10, 12, 9, 0.25);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 200;
    const PointArrays x = random_points(grid, n, rng);
    PointArrays force;
    force.resize(n);
    std::vector<double> weight(n);
    for (int q = 0; q < n; ++q) {
        force.set(q, {r(rng), r(rng), r(rng)});
        weight[q] = 0.5 + 0.5 * r(rng);
    }
    VectorField u(grid), f(grid);
    test::fill_velocity(grid, u, [&](const Vec3&) { return Vec3{r(rng), r(rng), r(rng)}; });
    f.fill(0.0);
    Spreader spreader(grid);
    spreader.spread(x, force, weight, f);
    PointArrays ju;
    interpolate(grid, u, x, ju);
    const double h3 = std::pow(grid.dx(), 3);
    const double lhs = h3 * (dot_fields(f.x, u.x) + dot_fields(f.y, u.y) + dot_fields(f.z, u.z));
    double rhs = 0.0;
    for (int q = 0; q < n; ++q)
        rhs += weight[q] * dot(force.get(q), ju.get(q));
    // Both sides are the same sum of 200 * 27 * 3 products of order one in another order.
    EXPECT_NEAR(lhs, rhs, 1e-12 * std::abs(rhs) + 1e-12);
    EXPECT_GT(std::abs(rhs), 1.0);
}

TEST(ImmersedBoundary, SpreadingCarriesTotalForceAndFirstMoment) {
    const StaggeredGrid grid(16, 16, 16, 1.0 / 8.0);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> in(0.5, 1.5); // away from the periodic seams
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 50;
    PointArrays x, force;
    x.resize(n);
    force.resize(n);
    std::vector<double> weight(n, 0.3);
    for (int q = 0; q < n; ++q) {
        x.set(q, {in(rng), in(rng), in(rng)});
        force.set(q, {r(rng), r(rng), r(rng)});
    }
    VectorField f(grid);
    Spreader spreader(grid);
    spreader.spread(x, force, weight, f);
    Vec3 total_points, total_grid;
    double moment_points[3][3] = {}, moment_grid[3][3] = {};
    for (int q = 0; q < n; ++q) {
        total_points += weight[q] * force.get(q);
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                moment_points[a][b] += weight[q] * force.get(q)[a] * x.get(q)[b];
    }
    const double h3 = std::pow(grid.dx(), 3);
    auto accumulate = [&](const auto& field, Location loc, int a) {
        for (int k = 0; k < field.nk(); ++k)
            for (int j = 0; j < field.nj(); ++j)
                for (int i = 0; i < field.ni(); ++i) {
                    const double v = h3 * field(i, j, k);
                    total_grid[a] += v;
                    const double c[3] = {grid.coordinate(loc, 0, i), grid.coordinate(loc, 1, j),
                                         grid.coordinate(loc, 2, k)};
                    for (int b = 0; b < 3; ++b)
                        moment_grid[a][b] += v * c[b];
                }
    };
    accumulate(f.x, Location::FaceX, 0);
    accumulate(f.y, Location::FaceY, 1);
    accumulate(f.z, Location::FaceZ, 2);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(total_grid[a], total_points[a], 1e-13);
        for (int b = 0; b < 3; ++b) {
            EXPECT_NEAR(moment_grid[a][b], moment_points[a][b], 1e-13) << a << b;
        }
    }
}

TEST(ImmersedBoundary, InterpolatesLinearFieldsExactlyWithStaggeredOffsets) {
    // Each component is linear in y and in the non-periodic sense only inside one period, so
    // use fields periodic in x and z: linear in y, plus a constant. Different slopes per
    // component catch a wrong offset (half a cell shifts the value by slope * h / 2).
    const StaggeredGrid grid(8, 10, 6, 0.2);
    auto field = [&](const Vec3& x) { return Vec3{x.y - 1.0, 3.0 * x.y + 0.5, -2.0 * x.y + 0.25}; };
    VectorField u(grid);
    test::fill_velocity(grid, u, field);
    std::mt19937 rng(2);
    const PointArrays x = random_points(grid, 300, rng);
    PointArrays ub;
    interpolate(grid, u, x, ub);
    for (std::size_t q = 0; q < 300; ++q) {
        const Vec3 e = field(x.get(q));
        EXPECT_NEAR(ub.x[q], e.x, 1e-13);
        EXPECT_NEAR(ub.y[q], e.y, 1e-13);
        EXPECT_NEAR(ub.z[q], e.z, 1e-13);
    }
    // Linear in x inside a period (away from the seam): u = x exactly there.
    test::fill_velocity(grid, u, [](const Vec3& p) { return Vec3{p.x, p.z, p.x + p.z}; });
    PointArrays inner;
    inner.resize(1);
    inner.set(0, {0.77, 1.0, 0.61});
    interpolate(grid, u, inner, ub);
    EXPECT_NEAR(ub.x[0], 0.77, 1e-14);
    EXPECT_NEAR(ub.y[0], 0.61, 1e-14);
    EXPECT_NEAR(ub.z[0], 0.77 + 0.61, 1e-14);
}

TEST(ImmersedBoundary, SpreadingIsIndependentOfTheThreadCount) {
    const StaggeredGrid grid(8, 12, 24, 0.125); // 8 slabs of z-cells, 4 of each colour
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 5000;
    const PointArrays x = random_points(grid, n, rng);
    PointArrays force;
    force.resize(n);
    for (int q = 0; q < n; ++q)
        force.set(q, {r(rng), r(rng), r(rng)});
    const std::vector<double> weight(n, 1.0);
    Spreader spreader(grid);
    EXPECT_EQ(spreader.slab_count(), 8);
    const int saved = omp_get_max_threads();
    VectorField one(grid), many(grid);
    omp_set_num_threads(1);
    spreader.spread(x, force, weight, one);
    omp_set_num_threads(4);
    spreader.spread(x, force, weight, many);
    omp_set_num_threads(saved);
    // Bitwise: each face sums its contributions in an order fixed by the point indices.
    for (std::size_t q = 0; q < one.x.size(); ++q)
        ASSERT_EQ(one.x.data()[q], many.x.data()[q]);
    for (std::size_t q = 0; q < one.y.size(); ++q)
        ASSERT_EQ(one.y.data()[q], many.y.data()[q]);
    for (std::size_t q = 0; q < one.z.size(); ++q)
        ASSERT_EQ(one.z.data()[q], many.z.data()[q]);
}

TEST(ImmersedBoundary, WallGuardNamesTheFiberAndPoint) {
    const StaggeredGrid grid(8, 16, 8, 0.125);
    FiberSet fibers(3, 5);
    for (int f = 0; f < 3; ++f)
        for (int p = 0; p < 5; ++p)
            fibers.position.set(fibers.index(f, p), {0.5, 1.0, 0.5});
    EXPECT_NO_THROW(check_wall_clearance(grid, fibers));
    fibers.position.y[fibers.index(2, 3)] = 1.4 * grid.dx();
    try {
        check_wall_clearance(grid, fibers);
        FAIL() << "no error for a point within 1.5 dx of the wall";
    } catch (const InstabilityError& e) {
        EXPECT_NE(std::string(e.what()).find("fiber 2 point 3"), std::string::npos) << e.what();
    }
    fibers.position.y[fibers.index(2, 3)] = grid.ly() - 1.4 * grid.dx();
    EXPECT_THROW(check_wall_clearance(grid, fibers), InstabilityError);
}

TEST(ImmersedBoundary, SpreadingOverwritesTheFieldAndLeavesGhostsZero) {
    // spread() clears each slab's z-planes just ahead of its scatter and wraps the periodic
    // indices: on a field full of stale values (ghosts included) it must give, bit for bit,
    // what it gives on a fresh zero field, with every ghost zero. Points across the seams in x
    // and z; 12 cells in z make 4 slabs (both colours, and the last slab's wrap onto the
    // first).
    const StaggeredGrid grid(8, 10, 12, 0.2);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 400;
    const PointArrays x = random_points(grid, n, rng);
    PointArrays force;
    force.resize(n);
    for (int q = 0; q < n; ++q)
        force.set(q, {r(rng), r(rng), r(rng)});
    const std::vector<double> weight(n, 0.7);
    Spreader spreader(grid);
    EXPECT_EQ(spreader.slab_count(), 4);
    VectorField stale(grid), fresh(grid);
    stale.fill(7.0);
    spreader.spread(x, force, weight, stale);
    Spreader other(grid);
    other.spread(x, force, weight, fresh);
    for (std::size_t q = 0; q < stale.x.size(); ++q)
        ASSERT_EQ(stale.x.data()[q], fresh.x.data()[q]);
    for (std::size_t q = 0; q < stale.y.size(); ++q)
        ASSERT_EQ(stale.y.data()[q], fresh.y.data()[q]);
    for (std::size_t q = 0; q < stale.z.size(); ++q)
        ASSERT_EQ(stale.z.data()[q], fresh.z.data()[q]);
    auto ghosts_zero = [](const auto& field) {
        for (int k = -1; k <= field.nk(); ++k)
            for (int j = -1; j <= field.nj(); ++j)
                for (int i = -1; i <= field.ni(); ++i) {
                    const bool ghost = i < 0 || j < 0 || k < 0 || i == field.ni() ||
                                       j == field.nj() || k == field.nk();
                    if (ghost && field(i, j, k) != 0.0)
                        return false;
                }
        return true;
    };
    EXPECT_TRUE(ghosts_zero(stale.x) && ghosts_zero(stale.y) && ghosts_zero(stale.z));
    // And both equal the definition, sum_p w_p F_p delta_h(x - X_p) with the periodic image
    // nearest to each face, evaluated face by face with roma_kernel: the same products summed
    // in another order (400 points of order-one forces / h^3 = 125), so 1e-12 relative.
    const double h = grid.dx();
    auto check = [&](const auto& field, Location loc, int a) {
        double largest = 0.0, worst = 0.0;
        for (int k = 0; k < field.nk(); ++k)
            for (int j = 0; j < field.nj(); ++j)
                for (int i = 0; i < field.ni(); ++i) {
                    const Vec3 c{grid.coordinate(loc, 0, i), grid.coordinate(loc, 1, j),
                                 grid.coordinate(loc, 2, k)};
                    double expected = 0.0;
                    for (int q = 0; q < n; ++q) {
                        Vec3 d = c - x.get(static_cast<std::size_t>(q));
                        d.x -= grid.lx() * std::round(d.x / grid.lx());
                        d.z -= grid.lz() * std::round(d.z / grid.lz());
                        expected += weight[q] * force.get(static_cast<std::size_t>(q))[a] *
                                    roma_kernel(d.x / h) * roma_kernel(d.y / h) *
                                    roma_kernel(d.z / h) / (h * h * h);
                    }
                    largest = std::max(largest, std::abs(expected));
                    worst = std::max(worst, std::abs(field(i, j, k) - expected));
                }
        EXPECT_GT(largest, 1.0) << a;
        EXPECT_LT(worst, 1e-12 * largest) << a;
    };
    check(fresh.x, Location::FaceX, 0);
    check(fresh.y, Location::FaceY, 1);
    check(fresh.z, Location::FaceZ, 2);
}

// The rotational coupling's pair (interpolate_rotation, rotlets in Spreader::spread): (1/2)
// curl u is exact for linear fields, the rotlets are its adjoint, they carry their torque and
// no force, and the spreading stays bitwise independent of the thread count.
TEST(ImmersedBoundary, InterpolatedRotationIsExactForLinearFields) {
    const StaggeredGrid grid(8, 10, 6, 0.2);
    VectorField u(grid);
    // Linear in y (periodic in x and z): du/dy = 1, dw/dy = -2, so
    // (1/2) curl u = ((dw/dy - dv/dz)/2, (du/dz - dw/dx)/2, (dv/dx - du/dy)/2) = (-1, 0, -1/2).
    test::fill_velocity(grid, u, [](const Vec3& x) {
        return Vec3{x.y - 1.0, 3.0 * x.y + 0.5, -2.0 * x.y + 0.25};
    });
    std::mt19937 rng(3);
    const PointArrays x = random_points(grid, 300, rng);
    PointArrays omega;
    interpolate_rotation(grid, u, x, omega);
    for (std::size_t q = 0; q < 300; ++q) {
        EXPECT_NEAR(omega.x[q], -1.0, 1e-12);
        EXPECT_NEAR(omega.y[q], 0.0, 1e-12);
        EXPECT_NEAR(omega.z[q], -0.5, 1e-12);
    }
    // Linear in x and z inside a period: u = (x, z, x + z) gives (-1/2, -1/2, 0).
    test::fill_velocity(grid, u, [](const Vec3& p) { return Vec3{p.x, p.z, p.x + p.z}; });
    PointArrays inner;
    inner.resize(1);
    inner.set(0, {0.77, 1.0, 0.61});
    interpolate_rotation(grid, u, inner, omega);
    EXPECT_NEAR(omega.x[0], -0.5, 1e-12);
    EXPECT_NEAR(omega.y[0], -0.5, 1e-12);
    EXPECT_NEAR(omega.z[0], 0.0, 1e-12);
}

TEST(ImmersedBoundary, RotletsAreTheAdjointOfTheInterpolatedRotation) {
    const StaggeredGrid grid(10, 12, 9, 0.25);
    std::mt19937 rng(6);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 200;
    const PointArrays x = random_points(grid, n, rng);
    PointArrays force, torque;
    force.resize(n);
    torque.resize(n);
    std::vector<double> weight(n);
    for (int q = 0; q < n; ++q) {
        force.set(q, {r(rng), r(rng), r(rng)});
        torque.set(q, {r(rng), r(rng), r(rng)});
        weight[q] = 0.5 + 0.5 * r(rng);
    }
    VectorField u(grid), f(grid);
    test::fill_velocity(grid, u, [&](const Vec3&) { return Vec3{r(rng), r(rng), r(rng)}; });
    Spreader spreader(grid);
    spreader.spread(x, force, weight, f, &torque);
    PointArrays ju, omega;
    interpolate(grid, u, x, ju);
    interpolate_rotation(grid, u, x, omega);
    const double h3 = std::pow(grid.dx(), 3);
    const double lhs = h3 * (dot_fields(f.x, u.x) + dot_fields(f.y, u.y) + dot_fields(f.z, u.z));
    double forces = 0.0, torques = 0.0;
    for (int q = 0; q < n; ++q) {
        forces += weight[q] * dot(force.get(q), ju.get(q));
        torques += dot(torque.get(q), omega.get(q));
    }
    // Sums of 200 * 27 * 3 * 4 products; the rotlet terms are 1/h = 4 times larger.
    EXPECT_NEAR(lhs, forces + torques, 1e-12 * (std::abs(forces) + std::abs(torques)));
    EXPECT_GT(std::abs(torques), 1.0);
}

TEST(ImmersedBoundary, RotletsCarryTheirTorqueAndNoForce) {
    const StaggeredGrid grid(16, 16, 16, 1.0 / 8.0);
    std::mt19937 rng(10);
    std::uniform_real_distribution<double> in(0.5, 1.5); // away from the periodic seams
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 50;
    PointArrays x, force, torque;
    x.resize(n);
    force.resize(n);
    torque.resize(n);
    const std::vector<double> weight(n, 0.0); // rotlets alone
    Vec3 total_torque;
    for (int q = 0; q < n; ++q) {
        x.set(q, {in(rng), in(rng), in(rng)});
        torque.set(q, {r(rng), r(rng), r(rng)});
        total_torque += torque.get(q);
    }
    VectorField f(grid);
    Spreader spreader(grid);
    spreader.spread(x, force, weight, f, &torque);
    const double h3 = std::pow(grid.dx(), 3);
    Vec3 net, moment;
    auto accumulate = [&](const auto& field, Location loc, int a) {
        for (int k = 0; k < field.nk(); ++k)
            for (int j = 0; j < field.nj(); ++j)
                for (int i = 0; i < field.ni(); ++i) {
                    Vec3 fv;
                    fv[a] = h3 * field(i, j, k);
                    const Vec3 c{grid.coordinate(loc, 0, i), grid.coordinate(loc, 1, j),
                                 grid.coordinate(loc, 2, k)};
                    net += fv;
                    moment += cross(c, fv);
                }
    };
    accumulate(f.x, Location::FaceX, 0);
    accumulate(f.y, Location::FaceY, 1);
    accumulate(f.z, Location::FaceZ, 2);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(net[a], 0.0, 1e-12) << a;
        EXPECT_NEAR(moment[a], total_torque[a], 1e-12) << a;
    }
}

TEST(ImmersedBoundary, RotletSpreadingIsIndependentOfTheThreadCount) {
    const StaggeredGrid grid(8, 12, 24, 0.125);
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 5000;
    const PointArrays x = random_points(grid, n, rng);
    PointArrays force, torque;
    force.resize(n);
    torque.resize(n);
    for (int q = 0; q < n; ++q) {
        force.set(q, {r(rng), r(rng), r(rng)});
        torque.set(q, {r(rng), r(rng), r(rng)});
    }
    const std::vector<double> weight(n, 1.0);
    Spreader spreader(grid);
    const int saved = omp_get_max_threads();
    VectorField one(grid), many(grid);
    omp_set_num_threads(1);
    spreader.spread(x, force, weight, one, &torque);
    omp_set_num_threads(4);
    spreader.spread(x, force, weight, many, &torque);
    omp_set_num_threads(saved);
    for (std::size_t q = 0; q < one.x.size(); ++q)
        ASSERT_EQ(one.x.data()[q], many.x.data()[q]);
    for (std::size_t q = 0; q < one.y.size(); ++q)
        ASSERT_EQ(one.y.data()[q], many.y.data()[q]);
    for (std::size_t q = 0; q < one.z.size(); ++q)
        ASSERT_EQ(one.z.data()[q], many.z.data()[q]);
}

TEST(ImmersedBoundary, FusedInterpolationGivesTheSameVelocityAndRotation) {
    const StaggeredGrid grid(10, 12, 9, 0.25);
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const PointArrays x = random_points(grid, 300, rng);
    VectorField u(grid);
    test::fill_velocity(grid, u, [&](const Vec3&) { return Vec3{r(rng), r(rng), r(rng)}; });
    PointArrays v1, w1, v2, w2;
    interpolate(grid, u, x, v1);
    interpolate_rotation(grid, u, x, w1);
    interpolate_with_rotation(grid, u, x, v2, w2);
    for (std::size_t q = 0; q < 300; ++q) {
        // The velocity sums are the same operations in the same order: bitwise.
        ASSERT_EQ(v1.get(q).x, v2.get(q).x);
        ASSERT_EQ(v1.get(q).y, v2.get(q).y);
        ASSERT_EQ(v1.get(q).z, v2.get(q).z);
        EXPECT_NEAR(w1.get(q).x, w2.get(q).x, 1e-13);
        EXPECT_NEAR(w1.get(q).y, w2.get(q).y, 1e-13);
        EXPECT_NEAR(w1.get(q).z, w2.get(q).z, 1e-13);
    }
}

// The transfers through stored stencils (Spreader::locate, then interpolate and spread at the
// located points) against the free functions, and the spread added into a prediction
// (Spreader::add, the implicit coupling's increment) against spread-then-add.
namespace {

/// Random points as random_points, and two at exactly 1.5 h from a wall, where the kernel's
/// weight on the wall's v faces is exactly zero.
PointArrays points_with_wall_cases(const StaggeredGrid& g, int n, std::mt19937& rng) {
    PointArrays x = random_points(g, n, rng);
    x.set(0, {0.3 * g.lx(), 1.5 * g.dx(), 0.6 * g.lz()});
    x.set(1, {0.7 * g.lx(), g.ly() - 1.5 * g.dx(), 0.2 * g.lz()});
    return x;
}

/// Random forces in [-1, 1] and weights in [0, 1] for n points.
struct RandomLoad {
    PointArrays force;
    std::vector<double> weight;
};
RandomLoad random_load(int n, std::mt19937& rng) {
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    RandomLoad load;
    load.force.resize(static_cast<std::size_t>(n));
    load.weight.resize(static_cast<std::size_t>(n));
    for (std::size_t q = 0; q < static_cast<std::size_t>(n); ++q) {
        load.force.set(q, {r(rng), r(rng), r(rng)});
        load.weight[q] = 0.5 + 0.5 * r(rng);
    }
    return load;
}

template <Location Loc> bool bitwise_equal(const Field<Loc>& a, const Field<Loc>& b) {
    for (std::size_t q = 0; q < a.size(); ++q)
        if (a.data()[q] != b.data()[q])
            return false;
    return true;
}

} // namespace

TEST(ImmersedBoundary, LocatedTransfersAreBitwiseTheFreeFunctions) {
    const StaggeredGrid grid(10, 12, 9, 0.25);
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 300;
    const PointArrays x = points_with_wall_cases(grid, n, rng);
    VectorField u(grid);
    test::fill_velocity(grid, u, [&](const Vec3&) { return Vec3{r(rng), r(rng), r(rng)}; });
    const auto [force, weight] = random_load(n, rng);
    const PointArrays torque = random_load(n, rng).force;
    PointArrays v1, w1, v2, w2, v3;
    interpolate_with_rotation(grid, u, x, v1, w1);
    Spreader located(grid);
    located.locate(x, true);
    ASSERT_EQ(located.located(), static_cast<std::size_t>(n));
    located.interpolate_with_rotation(PredictionView(u), v2, w2);
    located.interpolate(PredictionView(u), v3);
    for (std::size_t q = 0; q < static_cast<std::size_t>(n); ++q) {
        ASSERT_EQ(v1.x[q], v2.x[q]);
        ASSERT_EQ(v1.y[q], v2.y[q]);
        ASSERT_EQ(v1.z[q], v2.z[q]);
        ASSERT_EQ(w1.x[q], w2.x[q]);
        ASSERT_EQ(w1.y[q], w2.y[q]);
        ASSERT_EQ(w1.z[q], w2.z[q]);
        ASSERT_EQ(v1.x[q], v3.x[q]);
        ASSERT_EQ(v1.y[q], v3.y[q]);
        ASSERT_EQ(v1.z[q], v3.z[q]);
    }
    // Spreading at the located points is the one-shot spread, forces and rotlets alike, and
    // they can be spread any number of times.
    VectorField once(grid), twice(grid), shot(grid);
    Spreader other(grid);
    other.spread(x, force, weight, shot, &torque);
    located.spread(force, weight, once, &torque);
    located.spread(force, weight, twice, &torque);
    EXPECT_TRUE(bitwise_equal(once.x, shot.x) && bitwise_equal(once.y, shot.y) &&
                bitwise_equal(once.z, shot.z));
    EXPECT_TRUE(bitwise_equal(once.x, twice.x) && bitwise_equal(once.y, twice.y) &&
                bitwise_equal(once.z, twice.z));
    // Rotlets and the rotation need the derivatives.
    Spreader plain(grid);
    plain.locate(x);
    EXPECT_FALSE(plain.has_derivatives());
    EXPECT_THROW(plain.spread(force, weight, once, &torque), std::logic_error);
    EXPECT_THROW(plain.interpolate_with_rotation(PredictionView(u), v2, w2), std::logic_error);
    PointArrays fewer;
    fewer.resize(n - 1);
    EXPECT_THROW(plain.spread(fewer, weight, once), std::invalid_argument);
}

TEST(ImmersedBoundary, AddingIntoAPredictionIsTheScaledSpread) {
    // add() into a target full of values (ghosts and v's wall faces included) adds scale times
    // what spread() puts into a field on every face off the walls, to round-off (the same
    // products, scaled before instead of after the sum), and leaves the ghosts and v's walls
    // bit for bit as they were; points across the seams and at 1.5 h from each wall.
    const StaggeredGrid grid(10, 12, 9, 0.25);
    std::mt19937 rng(22);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 400;
    const PointArrays x = points_with_wall_cases(grid, n, rng);
    const auto [force, weight] = random_load(n, rng);
    VectorField before(grid), spread(grid);
    for (std::size_t q = 0; q < before.x.size(); ++q)
        before.x.data()[q] = r(rng);
    for (std::size_t q = 0; q < before.y.size(); ++q)
        before.y.data()[q] = r(rng);
    for (std::size_t q = 0; q < before.z.size(); ++q)
        before.z.data()[q] = r(rng);
    VectorField target = before;
    const double scale = 0.3;
    Spreader spreader(grid);
    spreader.locate(x);
    spreader.add(force, weight, scale, PredictionTarget(target));
    spreader.spread(force, weight, spread);
    auto check = [&](const auto& t, const auto& b, const auto& f, int a) {
        const bool v = a == 1;
        double largest = 0.0, worst = 0.0;
        for (int k = -1; k <= t.nk(); ++k)
            for (int j = -1; j <= t.nj(); ++j)
                for (int i = -1; i <= t.ni(); ++i) {
                    const bool ghost =
                        i < 0 || j < 0 || k < 0 || i == t.ni() || j == t.nj() || k == t.nk();
                    const bool wall = v && (j == 0 || j == t.nj() - 1);
                    if (ghost || wall) {
                        ASSERT_EQ(t(i, j, k), b(i, j, k)) << a << " " << i << " " << j << " " << k;
                        continue;
                    }
                    largest = std::max(largest, std::abs(scale * f(i, j, k)));
                    worst = std::max(worst, std::abs(t(i, j, k) - b(i, j, k) - scale * f(i, j, k)));
                }
        EXPECT_GT(largest, 1.0) << a;
        EXPECT_LT(worst, 1e-12 * largest) << a;
    };
    check(target.x, before.x, spread.x, 0);
    check(target.y, before.y, spread.y, 1);
    check(target.z, before.z, spread.z, 2);
}

TEST(ImmersedBoundary, AddingIsIndependentOfTheThreadCount) {
    const StaggeredGrid grid(8, 12, 24, 0.125);
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> r(-1.0, 1.0);
    const int n = 5000;
    const PointArrays x = random_points(grid, n, rng);
    const auto [force, weight] = random_load(n, rng);
    const int saved = omp_get_max_threads();
    VectorField one(grid), many(grid);
    one.fill(0.25);
    many.fill(0.25);
    Spreader spreader(grid);
    omp_set_num_threads(1);
    spreader.locate(x);
    spreader.add(force, weight, 1e-3, PredictionTarget(one));
    omp_set_num_threads(4);
    spreader.locate(x);
    spreader.add(force, weight, 1e-3, PredictionTarget(many));
    omp_set_num_threads(saved);
    EXPECT_TRUE(bitwise_equal(one.x, many.x) && bitwise_equal(one.y, many.y) &&
                bitwise_equal(one.z, many.z));
}

TEST(ImmersedBoundary, PredictionTargetNeedsTheViewsStorage) {
    const StaggeredGrid grid(8, 8, 8, 0.25);
    VectorField a(grid), b(grid);
    EXPECT_NO_THROW(PredictionTarget(PredictionView(a), {a.x.data(), a.y.data(), a.z.data()}));
    EXPECT_THROW(PredictionTarget(PredictionView(a), {a.x.data(), b.y.data(), a.z.data()}),
                 std::invalid_argument);
}
