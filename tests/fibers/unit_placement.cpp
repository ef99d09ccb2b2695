#include "fibers/Placement.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <utility>

using namespace fibershear;
using placement_geometry::segment_distance;

namespace {

DomainParams box(double lx, double ly, double lz, int cells_per_length) {
    DomainParams d;
    d.size = {lx, ly, lz};
    d.cells = {static_cast<int>(std::lround(lx * cells_per_length)),
               static_cast<int>(std::lround(ly * cells_per_length)),
               static_cast<int>(std::lround(lz * cells_per_length))};
    return d;
}

FiberParams random_fibers(double phi, double aspect_ratio, std::uint64_t seed = 7) {
    FiberParams f;
    f.volume_fraction = phi;
    f.aspect_ratio = aspect_ratio;
    f.seed = seed;
    return f;
}

/// Distance from point x to segment [a, b], exact (projection clamped to the segment).
double point_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
    const Vec3 d = b - a;
    const double t = std::clamp(dot(x - a, d) / dot(d, d), 0.0, 1.0);
    return norm(x - (a + t * d));
}

struct GapReport {
    double min_gap = std::numeric_limits<double>::infinity();  ///< smallest surface gap
    double min_wall = std::numeric_limits<double>::infinity(); ///< smallest point-wall distance
    double max_length_error = 0.0;                             ///< largest | |X_N - X_0| - 1 |
};

/// Brute force over all pairs of (straight) fibers: surface gap from the exact distance of
/// the end-to-end segments, minimum image in x and z. Pairs whose centres are further apart
/// than 1 + d + h_r are skipped: every point of a unit-length fiber lies within 1/2 of its
/// centre, so they cannot be closer than d + h_r.
GapReport inspect(const FiberSet& set, const DomainParams& domain, double diameter, double cutoff) {
    GapReport r;
    const int n = set.count();
    const int last = set.points_per_fiber() - 1;
    std::vector<Vec3> c(static_cast<std::size_t>(n)), a(c), b(c);
    for (int f = 0; f < n; ++f) {
        c[f] = set.center(f);
        a[f] = set.position.get(set.index(f, 0));
        b[f] = set.position.get(set.index(f, last));
        r.max_length_error = std::max(r.max_length_error, std::abs(norm(b[f] - a[f]) - 1.0));
        for (int p = 0; p <= last; ++p) {
            const double y = set.position.y[set.index(f, p)];
            r.min_wall = std::min({r.min_wall, y, domain.size[1] - y});
        }
    }
    const double lx = domain.size[0];
    const double lz = domain.size[2];
    // All pairs in order of the centres' y (not periodic), so that the loop over j can stop
    // once y_j - y_i exceeds the cutoff.
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int l, int m) { return c[l].y < c[m].y; });
    for (int oi = 0; oi < n; ++oi) {
        const int i = order[oi];
        for (int oj = oi + 1; oj < n && c[order[oj]].y - c[i].y <= cutoff; ++oj) {
            const int j = order[oj];
            const Vec3 sep = minimum_image(c[j] - c[i], lx, lz);
            if (norm2(sep) > cutoff * cutoff) {
                continue;
            }
            const Vec3 shift = c[i] + sep - c[j];
            const double gap = segment_distance(a[i], b[i], a[j] + shift, b[j] + shift) - diameter;
            r.min_gap = std::min(r.min_gap, gap);
        }
    }
    return r;
}

void expect_valid(const Placement& pl, const FiberParams& fibers, const DomainParams& domain,
                  double roughness) {
    const double d = fibers.diameter();
    const double h_r = roughness * d;
    const GapReport r = inspect(pl.fibers, domain, d, 1.0 + d + h_r);
    EXPECT_GE(r.min_gap, h_r);
    EXPECT_GE(r.min_wall, 1.5 * domain.spacing() + 0.5 * d);
    // Straight fibers of length exactly 1, to round-off of the coordinates (|x| <= 8).
    EXPECT_LT(r.max_length_error, 1e-13);
    for (std::size_t i = 0; i < pl.fibers.total_points(); ++i) {
        ASSERT_EQ(pl.fibers.position.get(i).x, pl.fibers.previous_position.get(i).x);
    }
}

} // namespace

TEST(SegmentDistance, KnownConfigurations) {
    // Perpendicular skew segments crossing at a height 0.3 above each other.
    EXPECT_NEAR(segment_distance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0.3}, {0, 1, 0.3}), 0.3, 1e-15);
    // Parallel and overlapping: the lateral offset.
    EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0.5, 0.2, 0}, {1.5, 0.2, 0}), 0.2, 1e-15);
    // Collinear and disjoint: the gap between the ends, in either order of the ends.
    EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {1.5, 0, 0}, {2.5, 0, 0}), 0.5, 1e-15);
    EXPECT_NEAR(segment_distance({1, 0, 0}, {0, 0, 0}, {2.5, 0, 0}, {1.5, 0, 0}), 0.5, 1e-15);
    // Parallel, not overlapping along the axis: end to end.
    EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {3, 1, 0}), std::sqrt(2.0),
                1e-15);
    // T: an end near the interior of the other.
    EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0.5, 0.2, 0}, {0.5, 1, 0}), 0.2, 1e-15);
    // Intersecting segments.
    EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}), 0.0, 1e-15);
    // Degenerate segments (points).
    EXPECT_NEAR(segment_distance({0, 0, 0}, {0, 0, 0}, {3, 4, 0}, {3, 4, 0}), 5.0, 1e-15);
    EXPECT_NEAR(segment_distance({0, 2, 0}, {0, 2, 0}, {-1, 0, 0}, {1, 0, 0}), 2.0, 1e-15);
}

TEST(SegmentDistance, MatchesDenseSamplingOnRandomAndNearlyParallelPairs) {
    // Reference: minimum over 20001 points s of one segment of the exact point-segment
    // distance to the other. The distance is smooth in s, so the sampling overestimates the
    // minimum by at most O(h^2) = O(2.5e-9) (times the curvature, O(1) here), or by O(h) = 5e-5
    // at a kink where the closest point jumps to an end; the exact value can only be smaller.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
        Vec3 p0{u(rng), u(rng), u(rng)}, p1{u(rng), u(rng), u(rng)};
        Vec3 q0{u(rng), u(rng), u(rng)}, q1{u(rng), u(rng), u(rng)};
        if (trial % 2 == 1) {
            // Nearly parallel: q is p tilted by ~1e-9 and shifted.
            const Vec3 shift{0.3 * u(rng), 0.1 * u(rng), 0.1 * u(rng)};
            q0 = p0 + shift;
            q1 = p1 + shift + Vec3{1e-9, -1e-9, 0};
        }
        double sampled = std::numeric_limits<double>::infinity();
        for (int k = 0; k <= 20000; ++k) {
            const double s = k / 20000.0;
            sampled = std::min(sampled, point_segment(p0 + s * (p1 - p0), q0, q1));
        }
        const double exact = segment_distance(p0, p1, q0, q1);
        EXPECT_LE(exact, sampled + 1e-14) << "trial " << trial;
        EXPECT_GE(exact, sampled - 5e-5) << "trial " << trial;
        EXPECT_NEAR(exact, segment_distance(q1, q0, p0, p1), 1e-14) << "trial " << trial;
    }
}

TEST(Placement, CountAndRealisedVolumeFraction) {
    const DomainParams domain = box(2, 3, 2, 16);
    const FiberParams fibers = random_fibers(0.1, 16.0);
    const Placement pl = place_fibers(fibers, domain, 0.05);
    // n = round(phi V / ((pi/4) r_p^2)) = round(0.1 * 12 * 256 * 4 / pi) = round(391.1) = 391.
    EXPECT_EQ(pl.fibers.count(), 391);
    EXPECT_EQ(pl.fibers.points_per_fiber(), 17);
    const double section = 0.25 * std::numbers::pi / 256.0;
    EXPECT_DOUBLE_EQ(pl.volume_fraction, 391 * section / 12.0);
    EXPECT_LE(std::abs(pl.volume_fraction - 0.1), 0.5 * section / 12.0);
    expect_valid(pl, fibers, domain, 0.05);
}

TEST(Placement, ZeroVolumeFractionGivesNoFibers) {
    const Placement pl = place_fibers(random_fibers(0.0, 16.0), box(2, 2, 2, 16), 0.05);
    EXPECT_EQ(pl.fibers.count(), 0);
    EXPECT_EQ(pl.volume_fraction, 0.0);
}

TEST(Placement, DeterministicBySeed) {
    const DomainParams domain = box(2, 3, 2, 16);
    const Placement a = place_fibers(random_fibers(0.05, 16.0, 11), domain, 0.05);
    const Placement b = place_fibers(random_fibers(0.05, 16.0, 11), domain, 0.05);
    const Placement c = place_fibers(random_fibers(0.05, 16.0, 12), domain, 0.05);
    ASSERT_EQ(a.fibers.count(), b.fibers.count());
    ASSERT_EQ(a.fibers.count(), c.fibers.count());
    double diff_ab = 0.0;
    double diff_ac = 0.0;
    for (std::size_t i = 0; i < a.fibers.total_points(); ++i) {
        diff_ab = std::max(diff_ab, norm(a.fibers.position.get(i) - b.fibers.position.get(i)));
        diff_ac = std::max(diff_ac, norm(a.fibers.position.get(i) - c.fibers.position.get(i)));
    }
    EXPECT_EQ(diff_ab, 0.0);
    EXPECT_GT(diff_ac, 0.01);
}

TEST(Placement, RandomFibersAreNearlyAlignedButNotIdentical) {
    const DomainParams domain = box(3, 4, 3, 16);
    const FiberParams fibers = random_fibers(0.02, 16.0);
    const Placement pl = place_fibers(fibers, domain, 0.05);
    expect_valid(pl, fibers, domain, 0.05);
    double min_px = 1.0;
    double max_py = 0.0;
    double y_min = 1e9;
    double y_max = -1e9;
    for (int f = 0; f < pl.fibers.count(); ++f) {
        const Vec3 p = pl.fibers.end_to_end(f);
        min_px = std::min(min_px, p.x);
        max_py = std::max(max_py, std::abs(p.y));
        y_min = std::min(y_min, pl.fibers.center(f).y);
        y_max = std::max(y_max, pl.fibers.center(f).y);
    }
    // Tilts of at most 0.2 rad, and some tilt at this dilute phi.
    EXPECT_GE(min_px, std::cos(0.2) - 1e-12);
    EXPECT_GT(max_py, 0.01);
    // Spread over the channel: the lattice spans the whole band of allowed centres.
    EXPECT_LT(y_min, 1.0);
    EXPECT_GT(y_max, 3.0);
}

TEST(Placement, PaperConcentrationsInThePaperBoxAreFast) {
    // The paper's box 5 x 8 x 5 L on 80 x 128 x 80 cells, at its densest cases.
    const DomainParams domain = box(5, 8, 5, 16);
    for (const auto& [phi, ar] : {std::pair{0.46, 10.0}, std::pair{0.25, 16.0}}) {
        const FiberParams fibers = random_fibers(phi, ar);
        const auto start = std::chrono::steady_clock::now();
        const Placement pl = place_fibers(fibers, domain, 0.05);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf("placement phi = %.2f AR = %.0f: %d fibers in %.3f s\n", phi, ar,
                    pl.fibers.count(), seconds);
        EXPECT_EQ(pl.fibers.count(), fibers.count_for(200.0));
        EXPECT_NEAR(pl.volume_fraction, phi, 1e-4);
        expect_valid(pl, fibers, domain, 0.05);
    }
}

TEST(Placement, ImpossibleVolumeFractionNamesTheLargestPossible) {
    // Lx = 5 holds 4 fibers of AR 10 per row (4 (1 + d + h_r) = 4.42 <= 5).
    const DomainParams domain = box(5, 3, 2, 16);
    const FiberParams too_many = random_fibers(0.8, 10.0);
    const double phi_max = max_placeable_volume_fraction(too_many, domain, 0.05);
    // Aligned cylinders cannot exceed hexagonal packing pi/(2 sqrt 3) = 0.907 times the axial
    // fill L / (L + d + h_r) = 1/1.105; with whole fibers per row, walls and gaps, less.
    EXPECT_GT(phi_max, 0.46);
    EXPECT_LT(phi_max, 0.907 / 1.105);
    try {
        place_fibers(too_many, domain, 0.05);
        FAIL() << "no InputError for phi = 0.8";
    } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("fibers.volume_fraction = 0.8"), std::string::npos) << msg;
        EXPECT_NE(msg.find("largest volume fraction that can be placed is"), std::string::npos)
            << msg;
        char expected[64];
        std::snprintf(expected, sizeof expected, "%g", phi_max);
        EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    }
    // The reported maximum itself can be placed, with all the gaps.
    FiberParams at_max = random_fibers(phi_max, 10.0);
    const Placement pl = place_fibers(at_max, domain, 0.05);
    EXPECT_NEAR(pl.volume_fraction, phi_max, 1e-12);
    expect_valid(pl, at_max, domain, 0.05);
}

TEST(PlacementList, StraightFibersExactlyWhereAsked) {
    FiberParams fibers;
    fibers.points = 5;
    fibers.list = {FiberSpec{{1.0, 1.5, 1.0}, {2.0, 0.0, 0.0}, "straight", 0.0},
                   FiberSpec{{1.0, 1.5, 1.5}, {0.0, 1.0, 1.0}, "straight", 0.0}};
    const Placement pl = place_fibers(fibers, box(2, 3, 2, 16), 0.05);
    ASSERT_EQ(pl.fibers.count(), 2);
    for (int p = 0; p < 5; ++p) {
        const Vec3 x0 = pl.fibers.position.get(pl.fibers.index(0, p));
        EXPECT_DOUBLE_EQ(x0.x, 0.5 + 0.25 * p);
        EXPECT_DOUBLE_EQ(x0.y, 1.5);
        EXPECT_DOUBLE_EQ(x0.z, 1.0);
        const Vec3 x1 = pl.fibers.position.get(pl.fibers.index(1, p));
        const double s = 0.25 * p - 0.5;
        EXPECT_NEAR(x1.x, 1.0, 1e-15);
        EXPECT_NEAR(x1.y, 1.5 + s / std::sqrt(2.0), 1e-15);
        EXPECT_NEAR(x1.z, 1.5 + s / std::sqrt(2.0), 1e-15);
    }
    EXPECT_NEAR(pl.volume_fraction, 2 * fibers.section() / 12.0, 1e-15);
}

TEST(PlacementList, ArcHasExactChordsCurvatureAndCentre) {
    FiberParams fibers;
    const double kappa = 2.0;
    fibers.list = {FiberSpec{{1.0, 1.5, 1.0}, {1.0, 0.0, 0.0}, "arc", kappa}};
    const Placement pl = place_fibers(fibers, box(2, 3, 2, 16), 0.05);
    const FiberSet& f = pl.fibers;
    const int np = f.points_per_fiber();
    const double ds = f.segment_length();
    for (int p = 0; p + 1 < np; ++p) {
        const Vec3 chord = f.position.get(f.index(0, p + 1)) - f.position.get(f.index(0, p));
        EXPECT_NEAR(norm(chord), ds, 1e-15);
        EXPECT_NEAR(chord.z, 0.0, 1e-15); // in the plane of direction (x) and n (y)
        if (p + 2 < np) {
            const Vec3 next = f.position.get(f.index(0, p + 2)) - f.position.get(f.index(0, p + 1));
            // Turning angle kappa ds towards +y at every point: the discrete curvature.
            EXPECT_NEAR(std::atan2(cross(chord, next).z, dot(chord, next)), kappa * ds, 1e-14);
        }
    }
    const Vec3 c = f.center(0);
    EXPECT_NEAR(c.x, 1.0, 1e-14);
    EXPECT_NEAR(c.y, 1.5, 1e-14);
    const Vec3 e = f.end_to_end(0);
    EXPECT_NEAR(e.y, 0.0, 1e-14);
    EXPECT_GT(e.x, 0.0);
    // Polygon inscribed in a circle of radius R = ds / (2 sin(kappa ds / 2)) spanning the
    // angle kappa (N_p - 1) ds = kappa: chord 2 R sin(kappa / 2); sagitta R (1 - cos(kappa/2)),
    // the ends on the +y side of the middle point.
    const double radius = ds / (2.0 * std::sin(0.5 * kappa * ds));
    EXPECT_NEAR(e.x, 2.0 * radius * std::sin(0.5 * kappa), 1e-14);
    const double middle_y = f.position.y[f.index(0, np / 2)];
    const double end_y = f.position.y[f.index(0, 0)];
    EXPECT_NEAR(end_y - middle_y, radius * (1.0 - std::cos(0.5 * kappa)), 1e-14);
}

TEST(PlacementList, ErrorsNameTheFiber) {
    const DomainParams domain = box(2, 3, 2, 16);
    const double d = 1.0 / 16.0;
    const double h_r = 0.05 * d;
    auto message = [&](const FiberParams& fibers) -> std::string {
        try {
            place_fibers(fibers, domain, 0.05);
        } catch (const InputError& e) {
            return e.what();
        }
        return "";
    };
    FiberParams fibers;
    // Parallel fibers with a surface gap of h_r / 2: too close; 2 h_r: fine.
    fibers.list = {FiberSpec{{1.0, 1.5, 1.0}, {1, 0, 0}, "straight", 0.0},
                   FiberSpec{{1.2, 1.5, 1.0 + d + 0.5 * h_r}, {1, 0, 0}, "straight", 0.0}};
    EXPECT_NE(message(fibers).find("fibers.list[0] and fibers.list[1]"), std::string::npos);
    fibers.list[1].center[2] = 1.0 + d + 2.0 * h_r;
    EXPECT_EQ(message(fibers), "");
    // Too close through the periodic boundary in z (minimum image).
    fibers.list[0].center[2] = 0.01;
    fibers.list[1].center[2] = 2.0 - 0.02;
    EXPECT_NE(message(fibers).find("fibers.list[0] and fibers.list[1]"), std::string::npos);
    // A fiber along y in the middle reaches y = 1 and 2; with its centre at y = 0.55 its end
    // is at 0.05 < 1.5 dx + d/2 = 0.125.
    fibers.list = {FiberSpec{{1.0, 1.5, 1.0}, {1, 0, 0}, "straight", 0.0},
                   FiberSpec{{0.3, 0.55, 0.3}, {0, 1, 0}, "straight", 0.0}};
    EXPECT_NE(message(fibers).find("fibers.list[1]: point 0"), std::string::npos);
    fibers.list[1].center[1] = 0.5 + 0.125 + 1e-9;
    EXPECT_EQ(message(fibers), "");
    fibers.list[1].direction = {0, 0, 0};
    EXPECT_NE(message(fibers).find("fibers.list[1].direction"), std::string::npos);
    fibers.list[1].direction = {0, 1, 0};
    fibers.list[1].shape = "helix";
    EXPECT_NE(message(fibers).find("fibers.list[1].shape"), std::string::npos);
    fibers.list[1].shape = "arc";
    fibers.list[1].curvature = 7.0;
    EXPECT_NE(message(fibers).find("fibers.list[1].curvature"), std::string::npos);
    fibers.list[1].curvature = 0.0;
    fibers.volume_fraction = 0.1;
    EXPECT_NE(message(fibers).find("fibers.list and fibers.volume_fraction"), std::string::npos);
}

// fibers.placement = "random": random sequential addition within a cone about x.
namespace {

FiberParams sequential_fibers(double phi, double spread, std::uint64_t seed = 7) {
    FiberParams f = random_fibers(phi, 16.0, seed);
    f.placement = FiberPlacement::random;
    f.orientation_spread = spread;
    return f;
}

/// Smallest surface gap over all pairs and all their periodic images next to the nearest one
/// (what a box under two fiber lengths needs), brute force.
double min_gap_all_images(const FiberSet& set, const DomainParams& domain, double diameter) {
    const int n = set.count();
    const int last = set.points_per_fiber() - 1;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
        const Vec3 a0 = set.position.get(set.index(i, 0));
        const Vec3 a1 = set.position.get(set.index(i, last));
        for (int j = i + 1; j < n; ++j) {
            const Vec3 b0 = set.position.get(set.index(j, 0));
            const Vec3 b1 = set.position.get(set.index(j, last));
            for (int sx = -2; sx <= 2; ++sx) {
                for (int sz = -2; sz <= 2; ++sz) {
                    const Vec3 s{sx * domain.size[0], 0.0, sz * domain.size[2]};
                    best = std::min(best, segment_distance(a0, a1, b0 + s, b1 + s) - diameter);
                }
            }
        }
    }
    return best;
}

} // namespace

TEST(PlacementRandom, KeepsTheGapsTheWallMarginAndTheCone) {
    const DomainParams domain = box(3, 2, 3, 16);
    const FiberParams fibers = sequential_fibers(0.12, 0.5);
    const Placement pl = place_fibers(fibers, domain, 0.05);
    EXPECT_EQ(pl.fibers.count(), fibers.count_for(18.0));
    expect_valid(pl, fibers, domain, 0.05);
    // Every direction within the cone, and the cone filled: uniform on the cap of half-angle
    // 0.5 gives <sin^2 theta> = (2 - cos(a) (sin^2 a + 2))/(3 (1 - cos a)) = 0.119 (the
    // lattice keeps tilts below 0.2 rad, <sin^2> < 0.04).
    double mean_sin2 = 0.0;
    for (int f = 0; f < pl.fibers.count(); ++f) {
        const Vec3 p = pl.fibers.end_to_end(f);
        const double cos_theta = p.x / norm(p);
        EXPECT_GE(cos_theta, std::cos(0.5) - 1e-12) << "fiber " << f;
        mean_sin2 += 1.0 - cos_theta * cos_theta;
    }
    mean_sin2 /= pl.fibers.count();
    const double a = 0.5;
    const double expected =
        (2.0 - std::cos(a) * (std::sin(a) * std::sin(a) + 2.0)) / (3.0 * (1.0 - std::cos(a)));
    // Sequential addition favours the directions that fit, so only roughly uniform: 25 %.
    EXPECT_NEAR(mean_sin2, expected, 0.25 * expected);
}

TEST(PlacementRandom, ChecksEveryPeriodicImageInABoxOfTwoFiberLengths) {
    // Lx = Lz = 2 L: a fiber can come close to the image of another next to the nearest one.
    const DomainParams domain = box(2, 2, 2, 16);
    const FiberParams fibers = sequential_fibers(0.1, 0.3);
    const Placement pl = place_fibers(fibers, domain, 0.05);
    const double d = fibers.diameter();
    EXPECT_GE(min_gap_all_images(pl.fibers, domain, d), 0.05 * d);
}

TEST(PlacementRandom, DeterministicBySeed) {
    const DomainParams domain = box(3, 2, 3, 16);
    const Placement a = place_fibers(sequential_fibers(0.05, 0.5, 3), domain, 0.05);
    const Placement b = place_fibers(sequential_fibers(0.05, 0.5, 3), domain, 0.05);
    const Placement c = place_fibers(sequential_fibers(0.05, 0.5, 4), domain, 0.05);
    ASSERT_EQ(a.fibers.total_points(), c.fibers.total_points());
    bool differs = false;
    for (std::size_t i = 0; i < a.fibers.total_points(); ++i) {
        ASSERT_EQ(a.fibers.position.get(i).x, b.fibers.position.get(i).x);
        ASSERT_EQ(a.fibers.position.get(i).z, b.fibers.position.get(i).z);
        differs = differs || a.fibers.position.get(i).y != c.fibers.position.get(i).y;
    }
    EXPECT_TRUE(differs);
}

TEST(PlacementRandom, JammingNamesTheVolumeFractionReached) {
    // Isotropic rods of AR 16 jam far below 0.2 (Onsager: phi ~ d/L for random directions):
    // random sequential addition alone says so (place_fibers then grows them instead).
    const DomainParams domain = box(3, 2, 3, 16);
    try {
        placement_detail::random_sequential_addition(sequential_fibers(0.2, 0.5 * std::numbers::pi),
                                                     domain, 0.05);
        FAIL() << "no InputError for isotropic rods at phi = 0.2";
    } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("fibers.placement = \"random\""), std::string::npos) << msg;
        EXPECT_NE(msg.find("jammed after"), std::string::npos) << msg;
        EXPECT_NE(msg.find("fibers.placement = \"lattice\" reaches"), std::string::npos) << msg;
    }
}

// fibers.placement = "random" where random sequential addition jams: the growth fallback, in the
// reduced box of the studies (2 x 2.5 x 2 L on 32 x 40 x 32 cells, dx = L/16), eps_r = 0.05,
// N_p = 17.
namespace {

DomainParams reduced_box() {
    return box(2, 2.5, 2, 16);
}

FiberParams isotropic_fibers(double phi, double aspect_ratio, std::uint64_t seed = 7) {
    FiberParams f = random_fibers(phi, aspect_ratio, seed);
    f.placement = FiberPlacement::random;
    f.orientation_spread = 0.5 * std::numbers::pi;
    return f;
}

bool rsa_jams(const FiberParams& fibers, const DomainParams& domain) {
    try {
        placement_detail::random_sequential_addition(fibers, domain, 0.05);
    } catch (const InputError&) {
        return true;
    }
    return false;
}

Placement timed_placement(const FiberParams& fibers, const DomainParams& domain) {
    const auto start = std::chrono::steady_clock::now();
    Placement pl = place_fibers(fibers, domain, 0.05);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("grown placement phi = %.3f AR = %.0f spread = %.3f: %d fibers in %.3f s\n",
                fibers.volume_fraction, fibers.aspect_ratio, fibers.orientation_spread,
                pl.fibers.count(), seconds);
    return pl;
}

/// Everything the header promises, checked exactly: every pair's surface gap from
/// fiber_axis_distance (the polylines, minimum image of the centres; pairs whose centres are
/// farther apart than 1 + d + h_r are skipped, since every point of a unit fiber is within 1/2
/// of its centre), and the images next to the nearest one too (a 2 L box); every point at least
/// 1.5 dx + d/2 from both walls; straight fibers of N_p points with every segment of length
/// 1/(N_p - 1); centres in [0, Lx) x (0, Ly) x [0, Lz) to round-off of the centre's mean.
void expect_exactly_valid(const Placement& pl, const FiberParams& fibers,
                          const DomainParams& domain) {
    const FiberSet& set = pl.fibers;
    const double d = fibers.diameter();
    const double h_r = 0.05 * d;
    expect_valid(pl, fibers, domain, 0.05);
    ASSERT_EQ(set.count(), fibers.count_for(domain.volume()));
    ASSERT_EQ(set.points_per_fiber(), fibers.points);
    const double lx = domain.size[0];
    const double lz = domain.size[2];
    const double cutoff = 1.0 + d + h_r;
    double min_gap = std::numeric_limits<double>::infinity();
    for (int a = 0; a < set.count(); ++a) {
        const Vec3 ca = set.center(a);
        for (int b = a + 1; b < set.count(); ++b) {
            if (norm(minimum_image(set.center(b) - ca, lx, lz)) > cutoff) {
                continue;
            }
            min_gap =
                std::min(min_gap, placement_geometry::fiber_axis_distance(set, a, b, lx, lz) - d);
        }
    }
    EXPECT_GE(min_gap, h_r);
    EXPECT_GE(min_gap_all_images(set, domain, d), h_r);
    const double ds = 1.0 / (fibers.points - 1);
    double worst_segment = 0.0;
    double worst_straightness = 0.0;
    for (int f = 0; f < set.count(); ++f) {
        const Vec3 first = set.position.get(set.index(f, 1)) - set.position.get(set.index(f, 0));
        for (int p = 0; p + 1 < set.points_per_fiber(); ++p) {
            const Vec3 seg =
                set.position.get(set.index(f, p + 1)) - set.position.get(set.index(f, p));
            worst_segment = std::max(worst_segment, std::abs(norm(seg) - ds));
            worst_straightness = std::max(worst_straightness, norm(seg - first));
        }
        const Vec3 c = set.center(f);
        EXPECT_GE(c.x, -1e-14) << "fiber " << f;
        EXPECT_LT(c.x, lx + 1e-14) << "fiber " << f;
        EXPECT_GT(c.y, 0.0) << "fiber " << f;
        EXPECT_LT(c.y, domain.size[1]) << "fiber " << f;
        EXPECT_GE(c.z, -1e-14) << "fiber " << f;
        EXPECT_LT(c.z, lz + 1e-14) << "fiber " << f;
    }
    EXPECT_LT(worst_segment, 1e-14);
    EXPECT_LT(worst_straightness, 1e-14);
}

struct Orientation {
    std::array<double, 3> mean_abs{}; ///< <|d_x|>, <|d_y|>, <|d_z|>
    double p2_y = 0.0;                ///< <P2(d.y)> = <(3 d_y^2 - 1) / 2>
    double order = 0.0;               ///< S: largest eigenvalue of Q = <(3 d d - I) / 2>
};

Orientation orientation_of(const FiberSet& set) {
    Orientation o;
    std::array<std::array<double, 3>, 3> q{};
    const int n = set.count();
    for (int f = 0; f < n; ++f) {
        const Vec3 e = set.end_to_end(f) / norm(set.end_to_end(f));
        const std::array<double, 3> v{e.x, e.y, e.z};
        for (int i = 0; i < 3; ++i) {
            o.mean_abs[i] += std::abs(v[i]) / n;
            for (int j = 0; j < 3; ++j) {
                q[i][j] += (1.5 * v[i] * v[j] - (i == j ? 0.5 : 0.0)) / n;
            }
        }
    }
    o.p2_y = q[1][1];
    // Largest eigenvalue of the symmetric Q (eigenvalues in [-1/2, 1]) by power iteration on
    // Q + I, which makes them positive.
    std::array<double, 3> v{1.0, 0.3, 0.2};
    for (int it = 0; it < 500; ++it) {
        std::array<double, 3> w{};
        for (int i = 0; i < 3; ++i) {
            w[i] = v[i];
            for (int j = 0; j < 3; ++j) {
                w[i] += q[i][j] * v[j];
            }
        }
        const double len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        for (int i = 0; i < 3; ++i) {
            v[i] = w[i] / len;
        }
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            o.order += v[i] * q[i][j] * v[j];
        }
    }
    return o;
}

/// Near isotropic. For n independent uniform directions <|d_i|> = 1/2 with a standard error of
/// ((1/3 - 1/4) / n)^(1/2) = 0.289 / n^(1/2) (0.015 for n = 382, 0.011 for 652) and <P2(d.y)> =
/// 0 with 0.447 / n^(1/2) (0.023, 0.018); S is 0.04 on average and below 0.08 in 99 % of
/// samples of 382 such directions. The walls bias the grown packings a little towards the x-z
/// plane: over seeds 1 to 8 at AR 10 (phi 0.3), 12 (0.27) and 16 (0.22, 0.23) <|d_i|> lay
/// between 0.456 and 0.528, <P2(d.y)> between -0.07 and 0.015 and S between 0.017 and 0.078.
/// Tolerances of 0.07 on <|d_i|>, 0.1 on <P2(d.y)> and S < 0.12 allow about three standard
/// errors plus that bias, while the lattice start (tilts below 0.2 rad) has <|d_x|> >= cos 0.2
/// = 0.98 and S >= 1.5 cos^2 0.2 - 0.5 = 0.94.
void expect_near_isotropic(const FiberSet& set) {
    const Orientation o = orientation_of(set);
    std::printf("  <|d_x|> = %.3f, <|d_y|> = %.3f, <|d_z|> = %.3f, <P2(d.y)> = %.3f, S = %.3f\n",
                o.mean_abs[0], o.mean_abs[1], o.mean_abs[2], o.p2_y, o.order);
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(o.mean_abs[i], 0.5, 0.07) << "axis " << i;
    }
    EXPECT_NEAR(o.p2_y, 0.0, 0.1);
    EXPECT_LT(o.order, 0.12);
}

} // namespace

TEST(PlacementRandom, RandomSequentialAdditionIsUnchangedWhereItSucceeds) {
    // Isotropic AR 16 at phi 0.05 in the reduced box: random sequential addition places all 163
    // fibers, so place_fibers gives exactly its fibers (the fallback, with its own random stream
    // and relaxation, would not)...
    const DomainParams domain = reduced_box();
    const FiberParams fibers = isotropic_fibers(0.05, 16.0);
    const Placement pl = place_fibers(fibers, domain, 0.05);
    const Placement rsa = placement_detail::random_sequential_addition(fibers, domain, 0.05);
    ASSERT_EQ(pl.fibers.count(), 163);
    ASSERT_EQ(rsa.fibers.count(), 163);
    for (std::size_t i = 0; i < pl.fibers.total_points(); ++i) {
        ASSERT_EQ(pl.fibers.position.get(i).x, rsa.fibers.position.get(i).x) << i;
        ASSERT_EQ(pl.fibers.position.get(i).y, rsa.fibers.position.get(i).y) << i;
        ASSERT_EQ(pl.fibers.position.get(i).z, rsa.fibers.position.get(i).z) << i;
    }
    // ... and they are the fibers of the code before the fallback existed, bit for bit (points
    // 0 of fiber 0, 8 of fiber 81 and 16 of fiber 162, as it printed them).
    const std::array<std::pair<std::size_t, Vec3>, 3> before{
        std::pair{std::size_t{0},
                  Vec3{0x1.cad6c1b368628p-4, 0x1.4f8ab24df3ed6p+0, 0x1.bcc3ebbec42ebp-2}},
        std::pair{std::size_t{81 * 17 + 8},
                  Vec3{0x1.b2c86dc406b28p-3, 0x1.1810f930628dp+1, 0x1.c690b267e5d81p+0}},
        std::pair{std::size_t{162 * 17 + 16},
                  Vec3{0x1.08303db7ba83ap+0, 0x1.04b93bb4bef0fp+1, 0x1.6a498d450947ep+0}}};
    for (const auto& [i, x] : before) {
        EXPECT_EQ(pl.fibers.position.get(i).x, x.x) << i;
        EXPECT_EQ(pl.fibers.position.get(i).y, x.y) << i;
        EXPECT_EQ(pl.fibers.position.get(i).z, x.z) << i;
    }
    expect_valid(pl, fibers, domain, 0.05);
}

TEST(PlacementRandom, GrowsIsotropicFibersOfAR16ToPhi02) {
    const DomainParams domain = reduced_box();
    const FiberParams fibers = isotropic_fibers(0.2, 16.0);
    ASSERT_TRUE(rsa_jams(fibers, domain)); // at about phi = 0.10
    const Placement pl = timed_placement(fibers, domain);
    EXPECT_EQ(pl.fibers.count(), 652);
    EXPECT_NEAR(pl.volume_fraction, 0.2, 1e-4);
    expect_exactly_valid(pl, fibers, domain);
    expect_near_isotropic(pl.fibers);
}

TEST(PlacementRandom, GrowsIsotropicFibersOfAR10ToPhi03) {
    // phi = 0.3 is about the most this growth reaches at AR 10 in this box (0.31 stalls just
    // short of full length; docs/fibers.md, "Initial placement").
    const DomainParams domain = reduced_box();
    const FiberParams fibers = isotropic_fibers(0.3, 10.0);
    ASSERT_TRUE(rsa_jams(fibers, domain)); // at about phi = 0.13
    const Placement pl = timed_placement(fibers, domain);
    EXPECT_EQ(pl.fibers.count(), 382);
    expect_exactly_valid(pl, fibers, domain);
    expect_near_isotropic(pl.fibers);
}

TEST(PlacementRandom, GrowthKeepsTheCone) {
    // AR 10 at phi 0.35 with directions within 0.8 rad of x: beyond random sequential addition,
    // within reach of the growth, every direction still in the cone.
    const DomainParams domain = reduced_box();
    FiberParams fibers = isotropic_fibers(0.35, 10.0);
    fibers.orientation_spread = 0.8;
    ASSERT_TRUE(rsa_jams(fibers, domain));
    const Placement pl = timed_placement(fibers, domain);
    EXPECT_EQ(pl.fibers.count(), 446);
    expect_exactly_valid(pl, fibers, domain);
    double mean_cos = 0.0;
    for (int f = 0; f < pl.fibers.count(); ++f) {
        const Vec3 p = pl.fibers.end_to_end(f);
        const double cos_theta = p.x / norm(p);
        EXPECT_GE(cos_theta, std::cos(0.8) - 1e-12) << "fiber " << f;
        mean_cos += cos_theta / pl.fibers.count();
    }
    // Uniform on the cap: <cos theta> = (1 + cos 0.8) / 2 = 0.848; the relaxation turns some
    // fibers towards x (to 0.91 here), none out of the cone.
    EXPECT_GT(mean_cos, 0.8);
}

TEST(PlacementRandom, GrowthIsDeterministicBySeed) {
    const DomainParams domain = reduced_box();
    const FiberParams fibers = isotropic_fibers(0.13, 16.0, 3);
    ASSERT_TRUE(rsa_jams(fibers, domain));
    const Placement a = place_fibers(fibers, domain, 0.05);
    const Placement b = place_fibers(fibers, domain, 0.05);
    const Placement c = place_fibers(isotropic_fibers(0.13, 16.0, 4), domain, 0.05);
    ASSERT_EQ(a.fibers.total_points(), c.fibers.total_points());
    bool differs = false;
    for (std::size_t i = 0; i < a.fibers.total_points(); ++i) {
        ASSERT_EQ(a.fibers.position.get(i).x, b.fibers.position.get(i).x) << i;
        ASSERT_EQ(a.fibers.position.get(i).y, b.fibers.position.get(i).y) << i;
        ASSERT_EQ(a.fibers.position.get(i).z, b.fibers.position.get(i).z) << i;
        differs = differs || a.fibers.position.get(i).y != c.fibers.position.get(i).y;
    }
    EXPECT_TRUE(differs);
}

TEST(PlacementRandom, BeyondJammingNamesTheLargestVolumeFractionReached) {
    // Isotropic AR 10 at phi 0.45: random sequential addition jams near 0.13 and the growth
    // stalls well before full length; the error names the volume fraction of the stalled
    // packing, which lies between the two.
    const DomainParams domain = reduced_box();
    const FiberParams fibers = isotropic_fibers(0.45, 10.0);
    const auto start = std::chrono::steady_clock::now();
    try {
        place_fibers(fibers, domain, 0.05);
        FAIL() << "no InputError for isotropic rods of AR 10 at phi = 0.45";
    } catch (const InputError& e) {
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const std::string msg = e.what();
        std::printf("failed in %.3f s: %s\n", seconds, msg.c_str());
        EXPECT_NE(msg.find("fibers.volume_fraction = 0.45"), std::string::npos) << msg;
        EXPECT_NE(msg.find("fibers.placement = \"random\""), std::string::npos) << msg;
        EXPECT_NE(msg.find("jammed after"), std::string::npos) << msg;
        EXPECT_NE(msg.find("stalled at length"), std::string::npos) << msg;
        EXPECT_NE(msg.find("(the largest it reached"), std::string::npos) << msg;
        EXPECT_NE(msg.find("fibers.placement = \"lattice\" reaches"), std::string::npos) << msg;
        // The first "a volume fraction of" is the addition's, the second the growth's.
        const std::string key = "a volume fraction of ";
        const std::size_t first = msg.find(key);
        ASSERT_NE(first, std::string::npos) << msg;
        const std::size_t second = msg.find(key, first + key.size());
        ASSERT_NE(second, std::string::npos) << msg;
        const double rsa = std::stod(msg.substr(first + key.size()));
        const double grown = std::stod(msg.substr(second + key.size()));
        EXPECT_GT(grown, rsa);
        EXPECT_LT(grown, 0.45);
    }
}
