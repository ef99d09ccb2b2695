#pragma once
/// \file PairDistance.hpp
/// The early rejection of the pair loop (docs/interactions.md, "One step"): the branch-free
/// segment distance of fibers/SegmentGeometry.hpp (segment_distance_squared) over a block of
/// segment pairs, several pairs per instruction.
///
/// Written with the compilers' vector extension rather than left to the auto-vectoriser: the
/// scalar kernel's selections and its divisions under a condition are not if-converted (they
/// could raise floating-point exceptions), so its loop stays scalar, with branches the data
/// make unpredictable, in a build for generic x86-64. Here every lane computes every
/// operation and the selections are masks.

#include <cstring>

namespace fibershear {

/// Segment pairs per block of the pair loop.
inline constexpr int pair_block = 256;

/// Doubles per vector register of the build: 2 (SSE2), 4 (AVX), 8 (AVX-512).
#if defined(__AVX512F__)
inline constexpr int distance_lanes = 8;
#elif defined(__AVX__)
inline constexpr int distance_lanes = 4;
#else
inline constexpr int distance_lanes = 2;
#endif

/// The end points of a block of segment pairs (b's shifted to its minimum image), L, in
/// contiguous arrays: a0 = start and a1 = end of segment a, b0 and b1 those of segment b.
struct PairBlockEnds {
    alignas(64) double a0x[pair_block], a0y[pair_block], a0z[pair_block];
    alignas(64) double a1x[pair_block], a1y[pair_block], a1z[pair_block];
    alignas(64) double b0x[pair_block], b0y[pair_block], b0z[pair_block];
    alignas(64) double b1x[pair_block], b1y[pair_block], b1z[pair_block];

    /// Zero-length segments in [size, next multiple of the lane count): the lanes past the
    /// last pair compute a defined "I do not know" (-1) that nobody reads.
    void pad(int size) {
        for (int j = size; j < pair_block && j % distance_lanes != 0; ++j) {
            for (double* column : {a0x, a0y, a0z, a1x, a1y, a1z, b0x, b0y, b0z, b1x, b1y, b1z}) {
                column[j] = 0.0;
            }
        }
    }
};

/// Below |sin alpha|^2 = far_node_min_sin2 and within far_node_margin of a branch or a clamp
/// of closest_points(), block_distances_squared() sets no node flag: far above the round-off
/// of either kernel (about 1e-16 / sin^2 alpha), so that its answer is the exact kernel's in
/// any build (also where the compiler contracts the two differently into FMAs).
inline constexpr double far_node_min_sin2 = 1e-6;
inline constexpr double far_node_margin = 1e-6;

/// segment_distance_squared() of pairs [0, size) of `ends` into distance2[0, size) (rounded up
/// to the lane count; the arrays hold pair_block values): the same operations in the same
/// order, lane by lane, so the same values up to the compiler's contraction into FMAs.
/// Squared distance in L^2; negative if a segment has (nearly) zero length.
///
/// Bits of node_flags: closest_points() certainly returns s = 1 (P_a at a's far node), t = 1,
/// s = 0 (P_a at a's start node), t = 0.
inline constexpr int s_is_one_flag = 1;
inline constexpr int t_is_one_flag = 2;
inline constexpr int s_is_zero_flag = 4;
inline constexpr int t_is_zero_flag = 8;

/// node_flags[j]: the sum of the flags above that closest_points() of pair j certainly
/// satisfies; 0 when none is certain. With t0 the projection of P_a(clamp(s_u)) on b (s_u the
/// unconstrained minimum) and s1 that of P_b(clamp(t0)) on a, both unclamped,
/// closest_points() (Ericson 5.1.9) for skew segments returns
///   t = 1 exactly when t0 > 1 (its branch tnom > e), and then s = clamp(s1);
///   t = 0 when t0 < 0, s = clamp(s1); and otherwise s = clamp(s_u), where
///   s1 = cos^2 alpha clamp(s_u) + sin^2 alpha s_u, so s1 > 1 + m implies s_u > 1 + m / sin^2
///   and s1 < -m implies s_u < -m / sin^2.
/// The flags are set only when t0 and s1 are beyond the margin of those decisions. block_s and
/// block_t: the pair's s and t here (equal to closest_points()'s up to round-off where a flag
/// is certain).
inline void block_distances_squared(const PairBlockEnds& ends, int size, double* distance2,
                                    double* node_flags, double* block_s, double* block_t) {
    using Lanes = double __attribute__((vector_size(distance_lanes * sizeof(double))));
    const Lanes zero{};
    const Lanes one = zero + 1.0;
    for (int j = 0; j < size; j += distance_lanes) {
        Lanes v[12];
        const double* columns[12] = {ends.a0x, ends.a0y, ends.a0z, ends.a1x, ends.a1y, ends.a1z,
                                     ends.b0x, ends.b0y, ends.b0z, ends.b1x, ends.b1y, ends.b1z};
        for (int k = 0; k < 12; ++k) {
            std::memcpy(&v[k], columns[k] + j, sizeof(Lanes));
        }
        const Lanes d1x = v[3] - v[0];
        const Lanes d1y = v[4] - v[1];
        const Lanes d1z = v[5] - v[2];
        const Lanes d2x = v[9] - v[6];
        const Lanes d2y = v[10] - v[7];
        const Lanes d2z = v[11] - v[8];
        const Lanes rx = v[0] - v[6];
        const Lanes ry = v[1] - v[7];
        const Lanes rz = v[2] - v[8];
        const Lanes a = d1x * d1x + d1y * d1y + d1z * d1z;
        const Lanes e = d2x * d2x + d2y * d2y + d2z * d2z;
        const Lanes b = d1x * d2x + d1y * d2y + d1z * d2z;
        const Lanes c = d1x * rx + d1y * ry + d1z * rz;
        const Lanes f = d2x * rx + d2y * ry + d2z * rz;
        const Lanes denom = a * e - b * b;
        const auto proper = (a > 1e-24 * e) & (e > 1e-24 * a) & (a > zero);
        const Lanes safe_a = proper ? a : one;
        const Lanes safe_e = proper ? e : one;
        // s from the unconstrained minimum (0 for parallel segments), t the clamped projection
        // of P_a(s) on b, s the clamped projection of P_b(t) on a; clamps as std::min/max.
        const auto skew = denom > 1e-12 * a * e;
        Lanes s = (b * f - c * e) / (skew ? denom : one);
        s = skew ? s : zero;
        s = s < zero ? zero : s;
        s = one < s ? one : s;
        const Lanes t0 = (b * s + f) / safe_e;
        Lanes t = t0 < zero ? zero : t0;
        t = one < t ? one : t;
        const Lanes s1 = (b * t - c) / safe_a;
        s = s1 < zero ? zero : s1;
        s = one < s ? one : s;
        const Lanes px = rx + s * d1x - t * d2x;
        const Lanes py = ry + s * d1y - t * d2y;
        const Lanes pz = rz + s * d1z - t * d2z;
        const Lanes squared = px * px + py * py + pz * pz;
        const Lanes result = proper ? squared : zero - 1.0;
        std::memcpy(distance2 + j, &result, sizeof(Lanes));
        std::memcpy(block_s + j, &s, sizeof(Lanes));
        std::memcpy(block_t + j, &t, sizeof(Lanes));

        const auto certain =
            proper & (a > 1e-30) & (e > 1e-30) & (denom > far_node_min_sin2 * a * e);
        const auto t_is_one = certain & (t0 > 1.0 + far_node_margin);
        const auto t_branch_clear = (t0 < -far_node_margin) | (t0 > 1.0 + far_node_margin) |
                                    ((t0 > far_node_margin) & (t0 < 1.0 - far_node_margin));
        const auto s_is_one = certain & t_branch_clear & (s1 > 1.0 + far_node_margin);
        const auto t_is_zero = certain & (t0 < -far_node_margin);
        const auto s_is_zero = certain & t_branch_clear & (s1 < -far_node_margin);
        const Lanes flags =
            (s_is_one ? one * s_is_one_flag : zero) + (t_is_one ? one * t_is_one_flag : zero) +
            (s_is_zero ? one * s_is_zero_flag : zero) + (t_is_zero ? one * t_is_zero_flag : zero);
        std::memcpy(node_flags + j, &flags, sizeof(Lanes));
    }
}

} // namespace fibershear
