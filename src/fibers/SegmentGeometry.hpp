#pragma once
/// \file SegmentGeometry.hpp
/// Closest points of two line segments (the fiber segments between Lagrangian points), with
/// every degenerate case: zero-length segments, parallel and collinear segments, touching end
/// points. Lengths in L. Algorithm: Ericson, Real-Time Collision Detection (2005), sec. 5.1.9,
/// with a canonical choice for parallel segments (the middle of their common projection) so
/// that the flat distance of parallel fibers gives one well-defined point per segment pair.
/// The one segment-distance kernel of the code: the placement (fibers) and the pair loop
/// (interactions) both use it.

#include "core/Vec3.hpp"

#include <algorithm>
#include <cmath>

namespace fibershear {

/// Closest points P_a = a0 + s (a1 - a0) and P_b = b0 + t (b1 - b0) of two segments.
struct SegmentClosestPoints {
    double s = 0.0;          ///< parameter on segment a, in [0, 1] (exactly 0 or 1 when clamped)
    double t = 0.0;          ///< parameter on segment b, in [0, 1] (exactly 0 or 1 when clamped)
    Vec3 point_a;            ///< P_a, L
    Vec3 point_b;            ///< P_b, L
    Vec3 separation;         ///< P_a - P_b, L
    double distance = 0.0;   ///< |P_a - P_b|, L
    bool parallel = false;   ///< both of nonzero length and parallel to |sin alpha| <= 1e-6
    bool degenerate = false; ///< at least one segment of (nearly) zero length: a point
    double overlap = 0.0;    ///< parallel only: length of the common projection on a's axis, L
    double sin_angle = 0.0;  ///< |sin alpha| of the angle between the two directions
};

namespace detail {
inline double clamp01(double x) {
    return std::clamp(x, 0.0, 1.0);
}
} // namespace detail

/// Closest points of segments [a0, a1] and [b0, b1] (positions in L).
inline SegmentClosestPoints closest_points(const Vec3& a0, const Vec3& a1, const Vec3& b0,
                                           const Vec3& b1) {
    using detail::clamp01;
    SegmentClosestPoints out;
    const Vec3 d1 = a1 - a0;
    const Vec3 d2 = b1 - b0;
    const Vec3 r = a0 - b0;
    const double a = dot(d1, d1);
    const double e = dot(d2, d2);
    const double f = dot(d2, r);
    // A segment shorter than 1e-12 (relative to the other, or absolutely below 1e-15 L) is a
    // point: its direction carries no information.
    const double scale = std::max({a, e, 1e-30});
    const double tiny = 1e-24 * scale;
    double s = 0.0;
    double t = 0.0;
    if (a <= tiny && e <= tiny) {
        out.degenerate = true;
    } else if (a <= tiny) {
        t = clamp01(f / e);
        out.degenerate = true;
    } else {
        const double c = dot(d1, r);
        if (e <= tiny) {
            s = clamp01(-c / a);
            out.degenerate = true;
        } else {
            const double b = dot(d1, d2);
            const double denom = a * e - b * b; // = a e sin^2(alpha) >= 0
            out.sin_angle = std::sqrt(std::max(denom, 0.0) / (a * e));
            if (denom > 1e-12 * a * e) {
                s = clamp01((b * f - c * e) / denom);
                const double tnom = b * s + f;
                if (tnom < 0.0) {
                    t = 0.0;
                    s = clamp01(-c / a);
                } else if (tnom > e) {
                    t = 1.0;
                    s = clamp01((b - c) / a);
                } else {
                    t = tnom / e;
                }
            } else {
                // Parallel: the distance is constant over the common projection; take its
                // middle, or the nearest end points when the projections do not overlap.
                out.parallel = true;
                const double sb0 = dot(b0 - a0, d1) / a;
                const double sb1 = dot(b1 - a0, d1) / a;
                const double lo = std::max(std::min(sb0, sb1), 0.0);
                const double hi = std::min(std::max(sb0, sb1), 1.0);
                if (lo <= hi) {
                    s = 0.5 * (lo + hi);
                    out.overlap = (hi - lo) * std::sqrt(a);
                    t = clamp01(dot(a0 + s * d1 - b0, d2) / e);
                } else if (std::max(sb0, sb1) < 0.0) {
                    s = 0.0;
                    t = sb0 >= sb1 ? 0.0 : 1.0;
                } else {
                    s = 1.0;
                    t = sb0 <= sb1 ? 0.0 : 1.0;
                }
            }
        }
    }
    out.s = s;
    out.t = t;
    out.point_a = a0 + s * d1;
    out.point_b = b0 + t * d2;
    out.separation = out.point_a - out.point_b;
    out.distance = norm(out.separation);
    return out;
}

/// Distance of segments [a0, a1] and [b0, b1] (L) to round-off also when they are nearly
/// parallel: closest_points() takes the middle of the common projection below |sin alpha| =
/// 1e-6, within |sin alpha| times the length of the minimum, which is attained at an end of one
/// segment to O(alpha^2); the four end-to-segment distances (true distances between points of
/// the segments) complete the answer.
inline double distance_between_segments(const Vec3& a0, const Vec3& a1, const Vec3& b0,
                                        const Vec3& b1) {
    const auto to_segment = [](const Vec3& x, const Vec3& origin, const Vec3& end) {
        const Vec3 d = end - origin;
        const double dd = dot(d, d);
        const double u = dd > 0.0 ? detail::clamp01(dot(x - origin, d) / dd) : 0.0;
        return norm(x - (origin + u * d));
    };
    return std::min({closest_points(a0, a1, b0, b1).distance, to_segment(a0, b0, b1),
                     to_segment(a1, b0, b1), to_segment(b0, a0, a1), to_segment(b1, a0, a1)});
}

/// Squared distance of segments [a0, a1] and [b0, b1] (coordinates in L), branch free so that
/// a loop over pairs vectorises: s from the unconstrained minimum (0 for parallel segments),
/// t the clamped projection of P_a(s) on b, s the clamped projection of P_b(t) on a. Points on
/// both segments, so never below the exact distance; equal to it up to round-off, and within
/// |sin alpha| of the segment length of it for nearly parallel segments. Negative (an "I do
/// not know") if a segment has (nearly) zero length.
inline double segment_distance_squared(double a0x, double a0y, double a0z, double a1x, double a1y,
                                       double a1z, double b0x, double b0y, double b0z, double b1x,
                                       double b1y, double b1z) {
    const double d1x = a1x - a0x;
    const double d1y = a1y - a0y;
    const double d1z = a1z - a0z;
    const double d2x = b1x - b0x;
    const double d2y = b1y - b0y;
    const double d2z = b1z - b0z;
    const double rx = a0x - b0x;
    const double ry = a0y - b0y;
    const double rz = a0z - b0z;
    const double a = d1x * d1x + d1y * d1y + d1z * d1z;
    const double e = d2x * d2x + d2y * d2y + d2z * d2z;
    const double b = d1x * d2x + d1y * d2y + d1z * d2z;
    const double c = d1x * rx + d1y * ry + d1z * rz;
    const double f = d2x * rx + d2y * ry + d2z * rz;
    const double denom = a * e - b * b;
    const bool proper = a > 1e-24 * e && e > 1e-24 * a && a > 0.0;
    const double safe_a = proper ? a : 1.0;
    const double safe_e = proper ? e : 1.0;
    double s = denom > 1e-12 * a * e ? (b * f - c * e) / denom : 0.0;
    s = std::min(std::max(s, 0.0), 1.0);
    double t = (b * s + f) / safe_e;
    t = std::min(std::max(t, 0.0), 1.0);
    s = (b * t - c) / safe_a;
    s = std::min(std::max(s, 0.0), 1.0);
    const double px = rx + s * d1x - t * d2x;
    const double py = ry + s * d1y - t * d2y;
    const double pz = rz + s * d1z - t * d2z;
    const double distance2 = px * px + py * py + pz * pz;
    return proper ? distance2 : -1.0;
}

} // namespace fibershear
