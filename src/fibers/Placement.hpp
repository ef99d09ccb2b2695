#pragma once
/// \file Placement.hpp
/// Initial fibers of a run (docs/design.md section 4 point 10): straight fibers at a
/// prescribed volume fraction, either nearly aligned with the flow on a jittered lattice or
/// added one by one in random directions within a cone (grown from shorter fibers where that
/// jams), or an explicit list of fibers ([[fibers.list]]).
///
/// Guarantees of every placement (checked against the exact segment-segment distance of the
/// fiber axes, minimum image in x and z):
/// - the surface gap between any two fibers is at least the roughness height h_r = eps_r d
///   (for an explicit list: or an InputError naming the two fibers);
/// - every point is at least 1.5 dx + d/2 from both walls (y = 0 and y = Ly), so that the
///   three-point kernel never reaches through a wall.
/// Fibers are continuous (their points are not wrapped into the box); random fibers have
/// their centre in [0, Lx) x (0, Ly) x [0, Lz). Lengths in L.

#include "core/Parameters.hpp"
#include "core/Periodic.hpp"
#include "core/Vec3.hpp"
#include "fibers/FiberSet.hpp"

#include <array>

namespace fibershear {

/// The result of a placement: the fibers (positions, previous positions equal to them, every
/// other per-point array zero), and the realised volume fraction n (pi/4) r_p^2 / V.
struct Placement {
    FiberSet fibers;
    double volume_fraction = 0.0; ///< realised phi
};

/// Places the initial fibers of a run in the box of `domain` (size Lx x Ly x Lz, spacing
/// dx = domain.spacing()) with gaps of at least h_r = roughness * d, roughness = eps_r
/// (contact.roughness).
///
/// Lattice placement (`fibers.list` empty, fibers.placement = lattice): n = round(phi V /
/// ((pi/4) r_p^2)) fibers, straight, nearly aligned with x on a lattice: rows of m fibers
/// along x (random phase per row), rows on a staggered (hexagon-like) lattice in the y-z
/// cross-section spread over the whole channel, n of the lattice slots chosen at random, and each
/// fiber given a random tilt and a random offset (x and y-z) within the clearance the lattice
/// leaves, so that no jitter can close a gap below h_r. Of all lattices that hold n fibers the one
/// with the largest clearance is used. Deterministic for a given `fibers.seed` (std::mt19937_64).
/// Throws InputError if n fibers cannot be placed, naming the largest phi that can.
///
/// Random placement (fibers.placement = random): random sequential addition (RSA) of n straight
/// fibers, directions uniform within fibers.orientation_spread of x, each redrawn (up to 5000
/// times) until it keeps the gaps to the fibers before it. Where RSA places all n, that is the
/// placement, exactly as it always was for the same seed. RSA jams early because the fibers
/// already placed are never moved: a long fiber in a random direction finds no room long before
/// the space is full (isotropic, phi of about 0.10 at AR 16 and 0.13 at AR 10 in a 2 x 2.5 x
/// 2 box). Then a growth takes over (docs/fibers.md, "Initial placement"): RSA of the n fibers
/// at a quarter of their length, then grown to length 1 in steps, after each step the overlaps
/// removed by minimising a soft repulsion between the axes (closest points, so fibers move and
/// turn) and from the walls with FIRE, directions kept within the cone; deterministic for a
/// given fibers.seed. It keeps both guarantees of every placement exactly and the orientations
/// close to uniform within the cone (near isotropic for pi/2; the walls tilt them a little towards
/// the x-z plane). Isotropic in a 2 x 2.5 x 2 box it reaches about phi 0.30 at AR 10, 0.27 at AR 12
/// and 0.23 at AR 16. InputError naming the largest phi reached (that of RSA and that of the
/// stalled growth, fibers shorter than 1) when the growth stalls as well.
///
/// Explicit list: one fiber per FiberSpec, ids in list order from 0: centre of mass (the
/// FiberSet::center trapezoidal mean of the points) at `center`, end-to-end direction along
/// `direction` (normalised). shape "straight": points evenly spaced on the segment of length
/// 1; "arc": a circular arc of curvature kappa = `curvature` (1/L, |kappa| < 2 pi) in the
/// plane of `direction` and the unit vector n perpendicular to it nearest to +y (+x if
/// `direction` is along y), bulging towards -n (centre of curvature on the +n side for
/// kappa > 0), drawn as a polygon whose N_p - 1 chords all have length ds exactly (turning
/// angle kappa ds per point), so that it satisfies the discrete inextensibility constraint.
/// InputError naming the fiber for a zero direction, an unknown shape, a curvature out of
/// range, a point closer to a wall than 1.5 dx + d/2, or two fibers closer than h_r; and for
/// a list given together with fibers.volume_fraction > 0.
Placement place_fibers(const FiberParams& fibers, const DomainParams& domain, double roughness);

/// Largest volume fraction the lattice placement of place_fibers can reach in this box
/// (same lattice search; 0 when not a single fiber fits).
double max_placeable_volume_fraction(const FiberParams& fibers, const DomainParams& domain,
                                     double roughness);

namespace placement_geometry {

/// Exact distance between the segments [p0, p1] and [q0, q1] (any lengths, including zero;
/// parallel segments handled), from the clamped closest-point parameters (Ericson,
/// Real-Time Collision Detection, 2005, section 5.1.9).
double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

/// Smallest distance between the axes (polylines) of fibers a and b of `fibers`, with b
/// shifted by the minimum image of the separation of their centres (x and z periodic).
double fiber_axis_distance(const FiberSet& fibers, int a, int b, double lx, double lz);

} // namespace placement_geometry

namespace placement_detail {

/// Random sequential addition alone, as fibers.placement = "random" does it before any
/// fallback (the same draws, the same fibers): InputError naming the volume fraction it
/// reached where it jams. For tests.
Placement random_sequential_addition(const FiberParams& fibers, const DomainParams& domain,
                                     double roughness);

} // namespace placement_detail

} // namespace fibershear
