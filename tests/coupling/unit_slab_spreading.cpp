// The Spreader's slab transfers (docs/scaling.md, "Fibers across ranks"): spread_slab and
// add_slab onto the planes of a z-slab give the whole grid's spread and add on those planes bit
// for bit, for slabs of 2 to 7 cells at the start, in the middle and at the end of the z range;
// interpolate_window from the planes around a slab gives the whole grid's velocity and rotation
// at the slab's points bit for bit and leaves the other points alone; points_in names the
// points of the slab's z cells. On 1 and 3 threads.

#include "coupling/ImmersedBoundary.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <vector>

namespace fibershear {
namespace {

PointArrays random_points(const StaggeredGrid& g, int n, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    PointArrays p;
    p.resize(static_cast<std::size_t>(n));
    const double margin = 1.5 * g.dx();
    for (std::size_t q = 0; q < p.x.size(); ++q) {
        p.x[q] = (u(rng) * 1.4 - 0.2) * g.lx(); // also outside the box: wrapped
        p.y[q] = margin + u(rng) * (g.ly() - 2.0 * margin);
        p.z[q] = (u(rng) * 1.4 - 0.2) * g.lz();
    }
    return p;
}

PointArrays random_values(std::size_t n, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    PointArrays f;
    f.resize(n);
    for (std::size_t q = 0; q < n; ++q) {
        f.x[q] = u(rng);
        f.y[q] = u(rng);
        f.z[q] = u(rng);
    }
    return f;
}

template <Location Loc> void randomise(Field<Loc>& f, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = 0; j < f.nj(); ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                f(i, j, k) = u(rng);
            }
        }
    }
}

/// Plane k of `slab` against plane z0 + k of `whole`, every stored point: the count of values
/// that differ (bitwise).
template <Location Loc> int differing(const Field<Loc>& whole, const Field<Loc>& slab, int z0) {
    int bad = 0;
    for (int k = 0; k < slab.nk(); ++k) {
        for (int j = 0; j < slab.nj(); ++j) {
            for (int i = 0; i < slab.ni(); ++i) {
                bad += whole(i, j, z0 + k) != slab(i, j, k) ? 1 : 0;
            }
        }
    }
    return bad;
}

/// The window of `u` around the z cells `slab` as the parallel exchange fills it: the whole
/// grid's planes slab.begin - 1 .. slab.end + 1 (periodic), v's wall row j = 0 zero.
template <Location Loc>
void window_of(const Field<Loc>& u, ZCells slab, std::vector<double>& values,
               WindowView<Loc>& view) {
    const int planes = slab.end - slab.begin + 3;
    const int nz = u.nk();
    values.assign(static_cast<std::size_t>(planes * u.ni() * u.nj()), 0.0);
    for (int w = 0; w < planes; ++w) {
        const int k = ((slab.begin - 1 + w) % nz + nz) % nz;
        for (int j = Loc == Location::FaceY ? 1 : 0; j < u.nj(); ++j) {
            for (int i = 0; i < u.ni(); ++i) {
                values[static_cast<std::size_t>((w * u.nj() + j) * u.ni() + i)] = u(i, j, k);
            }
        }
    }
    view.values = values.data();
    view.ni_ = u.ni();
    view.nj_ = u.nj();
    view.nk_ = nz;
    view.k_first = slab.begin - 1;
}

/// Whether point p has bitwise the same value in a and b.
bool same(const PointArrays& a, const PointArrays& b, std::size_t p) {
    return a.x[p] == b.x[p] && a.y[p] == b.y[p] && a.z[p] == b.z[p];
}

class SlabSpreading : public ::testing::TestWithParam<int> {};

TEST_P(SlabSpreading, SlabTransfersAreTheWholeGridsOnTheSlab) {
    omp_set_num_threads(GetParam());
    const StaggeredGrid grid(10, 12, 15, 0.25);
    std::mt19937 rng(7);
    const PointArrays points = random_points(grid, 400, rng);
    const PointArrays force = random_values(points.x.size(), rng);
    std::vector<double> weight(points.x.size());
    std::uniform_real_distribution<double> u(0.5, 1.5);
    for (double& w : weight) {
        w = u(rng);
    }
    Spreader spreader(grid);
    spreader.locate(points, true);
    VectorField whole(grid);
    spreader.spread(force, weight, whole);
    VectorField whole_added(grid);
    spreader.add(force, weight, 0.3, PredictionTarget(whole_added));
    VectorField velocity(grid);
    randomise(velocity.x, rng);
    randomise(velocity.y, rng);
    randomise(velocity.z, rng);
    PointArrays whole_u;
    PointArrays whole_rotation;
    spreader.interpolate_with_rotation(PredictionView(velocity), whole_u, whole_rotation);

    for (const ZCells slab : {ZCells{0, 5}, ZCells{5, 12}, ZCells{12, 15}, ZCells{13, 15},
                              ZCells{0, 2}, ZCells{7, 9}}) {
        SCOPED_TRACE("slab " + std::to_string(slab.begin) + ".." + std::to_string(slab.end));
        const StaggeredGrid local(grid.nx(), grid.ny(), slab.end - slab.begin, grid.dx());
        VectorField spread(local);
        spread.x(0, 0, 0) = 99.0; // overwritten
        spreader.spread_slab(force, weight, spread, slab);
        EXPECT_EQ(differing(whole.x, spread.x, slab.begin), 0);
        EXPECT_EQ(differing(whole.y, spread.y, slab.begin), 0);
        EXPECT_EQ(differing(whole.z, spread.z, slab.begin), 0);
        VectorField added(local);
        spreader.add_slab(force, weight, 0.3, PredictionTarget(added), slab);
        EXPECT_EQ(differing(whole_added.x, added.x, slab.begin), 0);
        EXPECT_EQ(differing(whole_added.y, added.y, slab.begin), 0);
        EXPECT_EQ(differing(whole_added.z, added.z, slab.begin), 0);

        VelocityWindow window;
        window_of(velocity.x, slab, window.values[0], window.x);
        window_of(velocity.y, slab, window.values[1], window.y);
        window_of(velocity.z, slab, window.values[2], window.z);
        PointArrays at = random_values(points.x.size(), rng);
        PointArrays rotation = random_values(points.x.size(), rng);
        const PointArrays before = at;
        spreader.interpolate_window(window, slab, at, &rotation);
        std::vector<char> in_slab(points.x.size(), 0);
        for (const std::size_t p : spreader.points_in(slab)) {
            in_slab[p] = 1;
            const int k = static_cast<int>(std::floor(points.z[p] / grid.dx()));
            const int cell = (k % grid.nz() + grid.nz()) % grid.nz();
            EXPECT_TRUE(cell >= slab.begin && cell < slab.end) << "point " << p;
        }
        int inside = 0;
        for (std::size_t p = 0; p < points.x.size(); ++p) {
            const int k = static_cast<int>(std::floor(points.z[p] / grid.dx()));
            const int cell = (k % grid.nz() + grid.nz()) % grid.nz();
            EXPECT_EQ(in_slab[p] != 0, cell >= slab.begin && cell < slab.end) << "point " << p;
            if (in_slab[p] != 0) {
                ++inside;
                EXPECT_TRUE(same(at, whole_u, p)) << "point " << p;
                EXPECT_TRUE(same(rotation, whole_rotation, p)) << "point " << p;
            } else {
                EXPECT_TRUE(same(at, before, p)) << "point " << p;
            }
        }
        EXPECT_GT(inside, 0);
        PointArrays plain = at;
        spreader.interpolate_window(window, slab, plain, nullptr);
        for (const std::size_t p : spreader.points_in(slab)) {
            EXPECT_TRUE(same(plain, whole_u, p)) << "point " << p;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Threads, SlabSpreading, ::testing::Values(1, 3));

} // namespace
} // namespace fibershear
