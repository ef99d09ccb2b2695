// The cell list finds exactly the pairs of an all-pairs search, each once, in the same order
// whatever the thread count, with minimum image in x and z and none in y.
#include "fibers/SegmentGeometry.hpp"
#include "interactions/CellList.hpp"

#include "InteractionTestSupport.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>
#include <set>
#include <utility>

using namespace fibershear;

namespace {

struct Config {
    std::array<double, 3> box;
    FiberSet fibers;
};

Config random_config(int n, std::array<double, 3> box, std::uint64_t seed, bool aligned) {
    Config c{box, FiberSet(n, 17)};
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int f = 0; f < n; ++f) {
        // Centres may lie outside the periodic box (unwrapped fibers), not outside the walls.
        const Vec3 centre{box[0] * (2.0 * u(rng) - 0.5), 0.1 + (box[1] - 0.2) * u(rng),
                          box[2] * (2.0 * u(rng) - 0.5)};
        Vec3 dir = aligned ? test::aligned_direction(rng, 0.3) : test::random_direction(rng);
        dir.y *= 0.2 / std::max(0.2, std::abs(dir.y)); // keep ends inside the channel
        test::place_straight(c.fibers, f, centre, dir);
    }
    return c;
}

std::set<std::pair<int, int>> brute_force(const Config& c, double reach, double cutoff, int sep,
                                          bool by_distance) {
    const FiberSet& F = c.fibers;
    const int per = F.points_per_fiber() - 1;
    const int n = F.count() * per;
    auto seg = [&](int k, int e) {
        const int f = k / per;
        return F.position.get(F.index(f, k - f * per + e));
    };
    std::set<std::pair<int, int>> out;
    for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
            if (i / per == j / per && j - i < sep) {
                continue;
            }
            const Vec3 mi = 0.5 * (seg(i, 0) + seg(i, 1));
            const Vec3 mj = 0.5 * (seg(j, 0) + seg(j, 1));
            Vec3 shift{-c.box[0] * std::round((mj.x - mi.x) / c.box[0]), 0.0,
                       -c.box[2] * std::round((mj.z - mi.z) / c.box[2])};
            if (by_distance) {
                const auto g =
                    closest_points(seg(i, 0), seg(i, 1), seg(j, 0) + shift, seg(j, 1) + shift);
                if (g.distance < cutoff) {
                    out.insert({i, j});
                }
            } else if (norm(mj + shift - mi) < reach) {
                out.insert({i, j});
            }
        }
    }
    return out;
}

} // namespace

TEST(CellList, EqualsAllPairsOnRandomConfigurations) {
    const double d = 1.0 / 16.0;
    const double cutoff = 1.25 * d;
    const double reach = cutoff + 1.0 / 16.0; // straight fibers: every segment is ds long
    int seed = 1;
    for (const auto& box :
         {std::array<double, 3>{3.0, 2.0, 3.0}, std::array<double, 3>{1.6, 3.0, 1.2},
          std::array<double, 3>{0.5, 1.0, 4.0}}) {
        for (bool aligned : {false, true}) {
            Config c =
                random_config(aligned ? 150 : 60, box, static_cast<std::uint64_t>(seed++), aligned);
            CellList cells(box, cutoff, 3);
            cells.build(c.fibers);
            const auto& pairs = cells.pairs();
            std::set<std::pair<int, int>> found;
            for (const SegmentPair& pr : pairs) {
                ASSERT_LT(pr.first, pr.second);
                found.insert({pr.first, pr.second});
            }
            ASSERT_EQ(found.size(), pairs.size()); // each pair once
            // Exactly the all-pairs candidates (midpoints within reach) ...
            const auto all = brute_force(c, reach, cutoff, 3, false);
            EXPECT_EQ(found, all);
            // ... which contain every pair whose segments are within the cutoff.
            const auto close = brute_force(c, reach, cutoff, 3, true);
            EXPECT_FALSE(close.empty());
            for (const auto& p : close) {
                EXPECT_TRUE(found.count(p)) << p.first << " " << p.second;
            }
        }
    }
}

TEST(CellList, IndependentOfThreadCount) {
    Config c = random_config(300, {3.0, 2.0, 3.0}, 7, true);
    CellList one({3.0, 2.0, 3.0}, 1.25 / 16.0, 3);
    CellList two({3.0, 2.0, 3.0}, 1.25 / 16.0, 3);
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    one.build(c.fibers);
    omp_set_num_threads(3);
    two.build(c.fibers);
    omp_set_num_threads(saved);
    ASSERT_EQ(one.pairs().size(), two.pairs().size());
    for (std::size_t k = 0; k < one.pairs().size(); ++k) {
        EXPECT_EQ(one.pairs()[k].first, two.pairs()[k].first);
        EXPECT_EQ(one.pairs()[k].second, two.pairs()[k].second);
    }
}

TEST(CellList, MinimumImageInXAndZNotInY) {
    // Two fibers across the periodic x boundary interact; across the y extent they do not.
    const std::array<double, 3> box{2.0, 2.0, 2.0};
    FiberSet f(4, 17);
    test::place_straight(f, 0, {0.01, 1.0, 1.0}, {0, 0, 1});  // near x = 0
    test::place_straight(f, 1, {1.96, 1.0, 1.0}, {0, 0, 1});  // near x = Lx: 0.05 away
    test::place_straight(f, 2, {1.0, 0.03, -1.0}, {1, 0, 0}); // near y = 0, z image of z = 1
    test::place_straight(f, 3, {1.0, 1.97, 1.0}, {1, 0, 0});  // near y = Ly: 0.06 if periodic
    CellList cells(box, 1.25 / 16.0, 3);
    cells.build(f);
    bool across_x = false;
    for (const auto& p : cells.pairs()) {
        const int fa = p.first / 16;
        const int fb = p.second / 16;
        across_x = across_x || (fa == 0 && fb == 1);
        EXPECT_FALSE(fa == 2 && fb == 3) << "no periodic image in y";
    }
    EXPECT_TRUE(across_x);
    const Vec3 s = cells.image_shift({0.01, 1.0, 1.0}, {1.96, 1.0, 1.0});
    EXPECT_NEAR(s.x, -2.0, 1e-15);
    EXPECT_EQ(s.y, 0.0);
}

TEST(CellList, SkinKeepsASupersetUntilHalfTheSkinIsUsed) {
    const std::array<double, 3> box{3.0, 2.0, 3.0};
    const double cutoff = 1.25 / 16.0;
    const double skin = 1.0 / 32.0;
    Config c = random_config(150, box, 11, true);
    CellList cells(box, cutoff, 3, skin);
    EXPECT_TRUE(cells.update(c.fibers)); // first call builds
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    // Move every fiber rigidly by less than skin/2 (midpoints move by the same amount).
    for (int f = 0; f < c.fibers.count(); ++f) {
        const Vec3 step = Vec3{u(rng), u(rng), u(rng)} * (0.45 * skin / std::sqrt(3.0));
        for (int k = 0; k < 17; ++k) {
            c.fibers.position.add(c.fibers.index(f, k), step);
        }
    }
    EXPECT_FALSE(cells.update(c.fibers));
    std::set<std::pair<int, int>> found;
    for (const SegmentPair& pr : cells.pairs()) {
        found.insert({pr.first, pr.second});
    }
    const auto close = brute_force(c, 0.0, cutoff, 3, true);
    EXPECT_FALSE(close.empty());
    for (const auto& p : close) {
        EXPECT_TRUE(found.count(p)) << p.first << " " << p.second;
    }
    // One fiber moving by more than skin/2 forces a rebuild.
    for (int k = 0; k < 17; ++k) {
        c.fibers.position.x[c.fibers.index(3, k)] += 0.8 * skin;
    }
    EXPECT_TRUE(cells.update(c.fibers));
}
