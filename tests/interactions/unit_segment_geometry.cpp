// Closest points of two segments against brute force, and every degenerate case.
#include "fibers/SegmentGeometry.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace fibershear;

namespace {

double distance_at(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1, double s,
                   double t) {
    return norm(a0 + s * (a1 - a0) - b0 - t * (b1 - b0));
}

/// Brute force: |P(s) - Q(t)| is jointly convex, so min_t is convex in s; nested ternary
/// searches find the minimum to ~1e-13 without the algorithm's algebra.
double brute_force_distance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1) {
    auto inner = [&](double s) {
        double lo = 0.0;
        double hi = 1.0;
        for (int it = 0; it < 100; ++it) {
            const double m1 = lo + (hi - lo) / 3.0;
            const double m2 = hi - (hi - lo) / 3.0;
            if (distance_at(a0, a1, b0, b1, s, m1) < distance_at(a0, a1, b0, b1, s, m2)) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        return distance_at(a0, a1, b0, b1, s, 0.5 * (lo + hi));
    };
    double lo = 0.0;
    double hi = 1.0;
    for (int it = 0; it < 100; ++it) {
        const double m1 = lo + (hi - lo) / 3.0;
        const double m2 = hi - (hi - lo) / 3.0;
        if (inner(m1) < inner(m2)) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    return inner(0.5 * (lo + hi));
}

} // namespace

TEST(SegmentGeometry, MatchesBruteForceOnRandomPairs) {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 400; ++trial) {
        const Vec3 a0{u(rng), u(rng), u(rng)};
        const Vec3 a1{u(rng), u(rng), u(rng)};
        const Vec3 b0{u(rng), u(rng), u(rng)};
        const Vec3 b1{u(rng), u(rng), u(rng)};
        const auto g = closest_points(a0, a1, b0, b1);
        const double ref = brute_force_distance(a0, a1, b0, b1);
        // 100 ternary steps shrink the bracket to (2/3)^100 ~ 2e-18; distances agree to 1e-9.
        EXPECT_NEAR(g.distance, ref, 1e-9) << "trial " << trial;
        EXPECT_GE(g.s, 0.0);
        EXPECT_LE(g.s, 1.0);
        EXPECT_GE(g.t, 0.0);
        EXPECT_LE(g.t, 1.0);
        // The reported points lie on the segments and realise the distance.
        EXPECT_NEAR(norm(g.separation), distance_at(a0, a1, b0, b1, g.s, g.t), 1e-14);
        // No grid sample beats it.
        for (int i = 0; i <= 20; ++i) {
            for (int j = 0; j <= 20; ++j) {
                ASSERT_GE(distance_at(a0, a1, b0, b1, i / 20.0, j / 20.0), g.distance - 1e-13);
            }
        }
    }
}

TEST(SegmentGeometry, SkewPerpendicular) {
    const auto g = closest_points({-1, 0, 0}, {1, 0, 0}, {0.3, 0.5, -1}, {0.3, 0.5, 1});
    EXPECT_DOUBLE_EQ(g.distance, 0.5);
    EXPECT_DOUBLE_EQ(g.s, 0.65);
    EXPECT_DOUBLE_EQ(g.t, 0.5);
    EXPECT_NEAR(g.sin_angle, 1.0, 1e-15);
    EXPECT_FALSE(g.parallel);
}

TEST(SegmentGeometry, IntersectingAxes) {
    const auto g = closest_points({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0});
    EXPECT_NEAR(g.distance, 0.0, 1e-15);
    EXPECT_DOUBLE_EQ(g.s, 0.5);
    EXPECT_DOUBLE_EQ(g.t, 0.5);
}

TEST(SegmentGeometry, ParallelOverlappingTakesMiddleOfCommonPart) {
    // b spans x in [0.5, 3] at distance 0.2; common part x in [0.5, 2]: middle x = 1.25.
    const auto g = closest_points({0, 0, 0}, {2, 0, 0}, {0.5, 0.2, 0}, {3, 0.2, 0});
    EXPECT_TRUE(g.parallel);
    EXPECT_NEAR(g.distance, 0.2, 1e-15);
    EXPECT_NEAR(g.point_a.x, 1.25, 1e-15);
    EXPECT_NEAR(g.point_b.x, 1.25, 1e-15);
    EXPECT_NEAR(g.overlap, 1.5, 1e-15);
    // Antiparallel gives the same point.
    const auto h = closest_points({0, 0, 0}, {2, 0, 0}, {3, 0.2, 0}, {0.5, 0.2, 0});
    EXPECT_NEAR(h.point_a.x, 1.25, 1e-15);
    EXPECT_NEAR(h.point_b.x, 1.25, 1e-15);
    EXPECT_NEAR(h.overlap, 1.5, 1e-15);
}

TEST(SegmentGeometry, ParallelDisjointUsesNearestEnds) {
    const auto g = closest_points({0, 0, 0}, {1, 0, 0}, {1.5, 0.1, 0}, {2.5, 0.1, 0});
    EXPECT_TRUE(g.parallel);
    EXPECT_DOUBLE_EQ(g.s, 1.0);
    EXPECT_DOUBLE_EQ(g.t, 0.0);
    EXPECT_NEAR(g.distance, std::sqrt(0.25 + 0.01), 1e-15);
    EXPECT_DOUBLE_EQ(g.overlap, 0.0);
    const auto h = closest_points({0, 0, 0}, {1, 0, 0}, {-0.5, 0.1, 0}, {-2.5, 0.1, 0});
    EXPECT_DOUBLE_EQ(h.s, 0.0);
    EXPECT_DOUBLE_EQ(h.t, 0.0);
    EXPECT_NEAR(h.distance, std::sqrt(0.25 + 0.01), 1e-15);
}

TEST(SegmentGeometry, CollinearOverlappingAndDisjoint) {
    const auto g = closest_points({0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}, {1.5, 0, 0});
    EXPECT_NEAR(g.distance, 0.0, 1e-15);
    EXPECT_NEAR(g.point_a.x, 0.75, 1e-15);
    const auto h = closest_points({0, 0, 0}, {1, 0, 0}, {1.25, 0, 0}, {2, 0, 0});
    EXPECT_NEAR(h.distance, 0.25, 1e-15);
    EXPECT_DOUBLE_EQ(h.s, 1.0);
    EXPECT_DOUBLE_EQ(h.t, 0.0);
}

TEST(SegmentGeometry, TouchingEndPoints) {
    // Shared end point at an angle: distance 0 exactly at s = 1, t = 0.
    const auto g = closest_points({0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 1, 0});
    EXPECT_DOUBLE_EQ(g.distance, 0.0);
    EXPECT_DOUBLE_EQ(g.s, 1.0);
    EXPECT_DOUBLE_EQ(g.t, 0.0);
    // End of b touching the interior of a.
    const auto h = closest_points({0, 0, 0}, {1, 0, 0}, {0.4, 0.3, 0}, {0.4, 1, 0});
    EXPECT_DOUBLE_EQ(h.t, 0.0);
    EXPECT_NEAR(h.s, 0.4, 1e-15);
    EXPECT_NEAR(h.distance, 0.3, 1e-15);
}

TEST(SegmentGeometry, ZeroLengthSegments) {
    const Vec3 p{0.3, 0.4, 0.0};
    const auto g = closest_points(p, p, {0, 0, 0}, {1, 0, 0});
    EXPECT_TRUE(g.degenerate);
    EXPECT_NEAR(g.distance, 0.4, 1e-15);
    EXPECT_NEAR(g.t, 0.3, 1e-15);
    const auto h = closest_points({0, 0, 0}, {1, 0, 0}, p, p);
    EXPECT_NEAR(h.distance, 0.4, 1e-15);
    EXPECT_NEAR(h.s, 0.3, 1e-15);
    const auto both = closest_points(p, p, {1, 1, 1}, {1, 1, 1});
    EXPECT_NEAR(both.distance, norm(Vec3{0.7, 0.6, 1.0}), 1e-15);
    // A point beyond the end clamps to it.
    const auto e = closest_points({2, 0, 0}, {2, 0, 0}, {0, 0, 0}, {1, 0, 0});
    EXPECT_DOUBLE_EQ(e.t, 1.0);
    EXPECT_DOUBLE_EQ(e.distance, 1.0);
}

TEST(SegmentGeometry, BranchFreeDistanceIsTheExactOneFromAbove) {
    // The early-rejection kernel against the exact one, also for nearly parallel and touching
    // pairs.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto fast = [](const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1) {
        return segment_distance_squared(a0.x, a0.y, a0.z, a1.x, a1.y, a1.z, b0.x, b0.y, b0.z, b1.x,
                                        b1.y, b1.z);
    };
    for (int trial = 0; trial < 2000; ++trial) {
        const Vec3 a0{u(rng), u(rng), u(rng)};
        Vec3 a1{u(rng), u(rng), u(rng)};
        const Vec3 b0{u(rng), u(rng), u(rng)};
        Vec3 b1{u(rng), u(rng), u(rng)};
        const int kind = trial % 4;
        if (kind == 1) {
            // Nearly parallel, angles from 1e-3 down to 1e-9 rad.
            const Vec3 dir = a1 - a0;
            const Vec3 tilt{u(rng), u(rng), u(rng)};
            b1 = b0 + (0.3 + 0.5 * (u(rng) + 1.0)) * dir + std::pow(10.0, -3 - trial % 7) * tilt;
        } else if (kind == 2) {
            b1 = b0 + (a1 - a0); // exactly parallel (to round-off)
        } else if (kind == 3) {
            a1 = b0; // touching end points
        }
        const auto g = closest_points(a0, a1, b0, b1);
        const double f2 = fast(a0, a1, b0, b1);
        ASSERT_GE(f2, 0.0) << "trial " << trial;
        // Skew pairs: the same distance to round-off. Nearly parallel ones (|sin alpha| below
        // about 1e-5): both kernels within |sin alpha| times the length of the true distance
        // (the exact kernel takes the middle of the common projection below 1e-6), so the
        // rejection margin of 1e-3 d covers them for any ds below 1000 d.
        const double length = norm(a1 - a0) + norm(b1 - b0);
        const double tolerance = kind == 1 || kind == 2 ? 1e-6 * length : 1e-12;
        EXPECT_NEAR(std::sqrt(f2), g.distance, tolerance) << "trial " << trial;
        // Never below the true distance: its points lie on the segments.
        EXPECT_GE(std::sqrt(f2), brute_force_distance(a0, a1, b0, b1) - 1e-9) << "trial " << trial;
    }
    // A zero-length segment is left to the exact kernel.
    EXPECT_LT(fast({0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}), 0.0);
    EXPECT_LT(fast({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 0}), 0.0);
}
