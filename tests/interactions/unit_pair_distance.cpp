// The vectorised early-rejection distance (interactions/PairDistance.hpp) against the scalar
// kernel it transcribes (fibers/SegmentGeometry.hpp, segment_distance_squared), pair by pair.
#include "fibers/SegmentGeometry.hpp"
#include "interactions/PairDistance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fibershear;

namespace {

struct Pair {
    Vec3 a0, a1, b0, b1;
};

/// Random pairs of unit-box segments, every fourth of each kind: skew, nearly parallel (angles
/// 1e-3 to 1e-9 rad), exactly parallel, touching at an end; every 50th has a zero-length
/// segment.
Pair random_pair(std::mt19937_64& rng, int trial) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Pair p{{u(rng), u(rng), u(rng)},
           {u(rng), u(rng), u(rng)},
           {u(rng), u(rng), u(rng)},
           {u(rng), u(rng), u(rng)}};
    const int kind = trial % 4;
    if (kind == 1) {
        const Vec3 tilt{u(rng), u(rng), u(rng)};
        p.b1 = p.b0 + (0.3 + 0.5 * (u(rng) + 1.0)) * (p.a1 - p.a0) +
               std::pow(10.0, -3 - trial % 7) * tilt;
    } else if (kind == 2) {
        p.b1 = p.b0 + (p.a1 - p.a0);
    } else if (kind == 3) {
        p.a1 = p.b0;
    }
    if (trial % 50 == 7) {
        p.b1 = p.b0;
    }
    return p;
}

/// Pair j of a block: its end points into the block's columns.
void set_pair(PairBlockEnds& ends, int j, const Pair& p) {
    const Vec3 points[4] = {p.a0, p.a1, p.b0, p.b1};
    double* columns[4][3] = {{ends.a0x, ends.a0y, ends.a0z},
                             {ends.a1x, ends.a1y, ends.a1z},
                             {ends.b0x, ends.b0y, ends.b0z},
                             {ends.b1x, ends.b1y, ends.b1z}};
    for (int q = 0; q < 4; ++q) {
        columns[q][0][j] = points[q].x;
        columns[q][1][j] = points[q].y;
        columns[q][2][j] = points[q].z;
    }
}

} // namespace

TEST(PairDistance, BlockKernelIsTheScalarKernelPairByPair) {
    std::mt19937_64 rng(11);
    PairBlockEnds ends;
    alignas(64) double distance2[pair_block];
    int trial = 0;
    // A full block and a partial one whose size is not a multiple of the lane count.
    for (const int size : {pair_block, pair_block - 5}) {
        Pair pairs[pair_block];
        for (int j = 0; j < size; ++j, ++trial) {
            const Pair p = random_pair(rng, trial);
            pairs[j] = p;
            set_pair(ends, j, p);
        }
        ends.pad(size);
        alignas(64) double node_flags[pair_block];
        alignas(64) double block_s[pair_block];
        alignas(64) double block_t[pair_block];
        block_distances_squared(ends, size, distance2, node_flags, block_s, block_t);
        for (int j = 0; j < size; ++j) {
            const Pair& p = pairs[j];
            const double scalar =
                segment_distance_squared(p.a0.x, p.a0.y, p.a0.z, p.a1.x, p.a1.y, p.a1.z, p.b0.x,
                                         p.b0.y, p.b0.z, p.b1.x, p.b1.y, p.b1.z);
            // The same operations: equal bits, unless the compiler contracts them differently
            // into FMAs (builds with -march=native). Skew pairs are well conditioned; nearly
            // parallel ones then agree to |sin alpha| times the length, as the scalar kernel
            // does with the exact one (unit_segment_geometry.cpp).
            if (scalar < 0.0) {
                EXPECT_LT(distance2[j], 0.0) << "pair " << j << " of a block of " << size;
                continue;
            }
            const int kind = (trial - size + j) % 4;
            const double length = norm(p.a1 - p.a0) + norm(p.b1 - p.b0);
            const double tolerance = kind == 1 || kind == 2 ? 1e-6 * length : 1e-12;
            EXPECT_NEAR(std::sqrt(distance2[j]), std::sqrt(scalar), tolerance)
                << "pair " << j << " of a block of " << size;
        }
    }
}

TEST(PairDistance, NodeFlagsAreCertainAndTheClosestPointsTheExactOnes) {
    // Segments of fiber length 1/16 within a cube of side 0.2 (a dense suspension's pairs),
    // and every fourth block random_pair()'s kinds (nearly and exactly parallel, touching at
    // an end, of zero length): wherever a flag says that closest_points() puts P_a or P_b on a
    // node, it does so exactly, and the block's s and t are closest_points()'s to round-off
    // there. Each flag is set for a good share of the pairs, so that the check is not empty.
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double ds = 1.0 / 16.0;
    PairBlockEnds ends;
    alignas(64) double distance2[pair_block];
    alignas(64) double node_flags[pair_block];
    alignas(64) double block_s[pair_block];
    alignas(64) double block_t[pair_block];
    int counts[4] = {0, 0, 0, 0};
    int pairs = 0;
    int trial = 0;
    for (int block = 0; block < 200; ++block) {
        Pair p[pair_block];
        for (int j = 0; j < pair_block; ++j) {
            if (block % 4 == 3) {
                p[j] = random_pair(rng, trial++);
                set_pair(ends, j, p[j]);
                continue;
            }
            const auto direction = [&] {
                const Vec3 d{u(rng), u(rng), u(rng)};
                return (ds / norm(d)) * d;
            };
            p[j].a0 = 0.1 * Vec3{u(rng), u(rng), u(rng)};
            p[j].a1 = p[j].a0 + direction();
            p[j].b0 = 0.1 * Vec3{u(rng), u(rng), u(rng)};
            p[j].b1 = p[j].b0 + direction();
            set_pair(ends, j, p[j]);
        }
        block_distances_squared(ends, pair_block, distance2, node_flags, block_s, block_t);
        for (int j = 0; j < pair_block; ++j, ++pairs) {
            const int flags = static_cast<int>(node_flags[j]);
            const SegmentClosestPoints g = closest_points(p[j].a0, p[j].a1, p[j].b0, p[j].b1);
            const int bits[4] = {s_is_one_flag, t_is_one_flag, s_is_zero_flag, t_is_zero_flag};
            const bool exact[4] = {g.s == 1.0, g.t == 1.0, g.s == 0.0, g.t == 0.0};
            for (int q = 0; q < 4; ++q) {
                if ((flags & bits[q]) != 0) {
                    ++counts[q];
                    EXPECT_TRUE(exact[q]) << "pair " << pairs << ", flag " << bits[q];
                }
            }
            if (flags != 0) {
                EXPECT_NEAR(block_s[j], g.s, 1e-12) << "pair " << pairs;
                EXPECT_NEAR(block_t[j], g.t, 1e-12) << "pair " << pairs;
            }
        }
    }
    for (const int count : counts) {
        EXPECT_GT(count, pairs / 20);
    }
}
