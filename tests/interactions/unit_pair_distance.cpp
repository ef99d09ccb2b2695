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
            ends.a0x[j] = p.a0.x;
            ends.a0y[j] = p.a0.y;
            ends.a0z[j] = p.a0.z;
            ends.a1x[j] = p.a1.x;
            ends.a1y[j] = p.a1.y;
            ends.a1z[j] = p.a1.z;
            ends.b0x[j] = p.b0.x;
            ends.b0y[j] = p.b0.y;
            ends.b0z[j] = p.b0.z;
            ends.b1x[j] = p.b1.x;
            ends.b1y[j] = p.b1.y;
            ends.b1z[j] = p.b1.z;
        }
        ends.pad(size);
        alignas(64) double far_nodes[pair_block];
        block_distances_squared(ends, size, distance2, far_nodes);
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
