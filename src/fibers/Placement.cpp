#include "fibers/Placement.hpp"

#include "core/Error.hpp"
#include "fibers/SegmentGeometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {

namespace placement_geometry {

double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
    return distance_between_segments(p0, p1, q0, q1);
}

double fiber_axis_distance(const FiberSet& fibers, int a, int b, double lx, double lz) {
    const Vec3 ca = fibers.center(a);
    const Vec3 cb = fibers.center(b);
    // Shift that brings fiber b to the image nearest to fiber a.
    const Vec3 shift = (ca + minimum_image(cb - ca, lx, lz)) - cb;
    const int np = fibers.points_per_fiber();
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i + 1 < np; ++i) {
        const Vec3 p0 = fibers.position.get(fibers.index(a, i));
        const Vec3 p1 = fibers.position.get(fibers.index(a, i + 1));
        for (int j = 0; j + 1 < np; ++j) {
            const Vec3 q0 = fibers.position.get(fibers.index(b, j)) + shift;
            const Vec3 q1 = fibers.position.get(fibers.index(b, j + 1)) + shift;
            best = std::min(best, segment_distance(p0, p1, q0, q1));
        }
    }
    return best;
}

} // namespace placement_geometry

namespace {

using placement_geometry::fiber_axis_distance;

/// Uniform double in [0, 1) from the raw 64-bit output, so that placements are the same with
/// every standard library (the std distributions are implementation-defined).
double uniform01(std::mt19937_64& rng) {
    return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Uniform integer in [0, n), n > 0.
std::uint64_t uniform_index(std::mt19937_64& rng, std::uint64_t n) {
    return std::min(n - 1, static_cast<std::uint64_t>(uniform01(rng) * static_cast<double>(n)));
}

/// The geometry every placement shares.
struct Box {
    double lx, ly, lz;
    double diameter;    ///< d in L
    double roughness;   ///< h_r in L
    double wall_margin; ///< smallest allowed distance of a point from a wall, 1.5 dx + d/2
    double contact;     ///< smallest allowed axis-to-axis distance d + h_r, a hair above
};

Box make_box(const FiberParams& fibers, const DomainParams& domain, double roughness) {
    if (!(fibers.aspect_ratio > 0.0) || fibers.points < 3) {
        throw InputError("fibers.aspect_ratio must be > 0 and fibers.points >= 3");
    }
    if (!(roughness >= 0.0)) {
        throw InputError("contact.roughness must be >= 0");
    }
    Box box{};
    box.lx = domain.size[0];
    box.ly = domain.size[1];
    box.lz = domain.size[2];
    box.diameter = fibers.diameter();
    box.roughness = roughness * box.diameter;
    box.wall_margin = 1.5 * domain.spacing() + 0.5 * box.diameter;
    // The lattice is built with a relative 1e-9 to spare so that round-off in the jittered
    // coordinates can never bring a gap below h_r.
    box.contact = (box.diameter + box.roughness) * (1.0 + 1e-9);
    return box;
}

/// A lattice for random placement: rows along x of `per_row` fibers, the rows on `rows_y` x
/// `rows_z` sites of the y-z cross-section, odd y-rows shifted by half a z-spacing.
struct Lattice {
    int per_row = 0;
    int rows_y = 0;
    int rows_z = 0;
    double y_first = 0.0;   ///< y of the first row of sites
    double spacing_y = 0.0; ///< 0 when rows_y = 1
    double spacing_z = 0.0;
    double lateral = 0.0; ///< largest lateral deviation of any point from its site's line
    double axial = 0.0;   ///< largest x deviation of a fiber centre from its slot

    long capacity() const { return static_cast<long>(per_row) * rows_y * rows_z; }
};

/// Smallest distance between two site lines of the staggered cross-section lattice.
double site_distance(double spacing_y, int rows_y, double spacing_z) {
    double d = spacing_z; // the next site in the same row (or its own periodic image)
    if (rows_y >= 2) {
        d = std::min(d, std::hypot(spacing_y, 0.5 * spacing_z));
    }
    if (rows_y >= 3) {
        d = std::min(d, 2.0 * spacing_y);
    }
    return d;
}

/// The lattice of (per_row, rows_y, rows_z) with its jitter amplitudes, or per_row = 0 if it
/// does not keep the gaps. Sites span the band of allowed centres [w, Ly - w]; the outermost
/// rows are pulled in by the lateral jitter so that no point reaches the wall margin.
Lattice make_lattice(const Box& box, int per_row, int rows_y, int rows_z) {
    Lattice lat;
    const double band = box.ly - 2.0 * box.wall_margin;
    const double axial_clearance = box.lx / per_row - 1.0 - box.contact;
    if (band < 0.0 || axial_clearance < 0.0) {
        return lat;
    }
    lat.per_row = per_row;
    lat.rows_y = rows_y;
    lat.rows_z = rows_z;
    lat.spacing_z = box.lz / rows_z;
    lat.axial = 0.5 * axial_clearance;
    if (rows_y == 1) {
        lat.y_first = 0.5 * box.ly;
        const double clearance = site_distance(0.0, 1, lat.spacing_z) - box.contact;
        lat.lateral = std::min(0.5 * band, 0.5 * clearance);
    } else {
        const double full = site_distance(band / (rows_y - 1), rows_y, lat.spacing_z);
        // Pull the rows in by a quarter of the clearance of the full-band lattice: the
        // spacing then loses at most half of that clearance, which leaves a quarter on
        // each side for the jitter (distances shrink by at most twice the pull).
        // The pull never exceeds half the band; the jitter is then re-derived from the
        // pulled lattice itself, so it is safe whatever the pull.
        const double pull = std::clamp(0.25 * (full - box.contact), 0.0, 0.5 * band);
        lat.y_first = box.wall_margin + pull;
        lat.spacing_y = (band - 2.0 * pull) / (rows_y - 1);
        const double clearance = site_distance(lat.spacing_y, rows_y, lat.spacing_z) - box.contact;
        lat.lateral = std::min(pull, 0.5 * clearance);
    }
    if (lat.lateral < 0.0) {
        lat.per_row = 0;
    }
    return lat;
}

/// Largest number of rows in y that keeps the gaps, for `per_row` and `rows_z` (0 if none).
int max_rows_y(const Box& box, int per_row, int rows_z) {
    int best = 0;
    for (int rows_y = 1;; ++rows_y) {
        if (make_lattice(box, per_row, rows_y, rows_z).per_row == 0) {
            break;
        }
        best = rows_y;
    }
    return best;
}

int max_per_row(const Box& box) {
    return static_cast<int>(std::floor(box.lx / (1.0 + box.contact)));
}

int max_rows_z(const Box& box) {
    return static_cast<int>(std::floor(box.lz / box.contact));
}

long max_capacity(const Box& box) {
    long best = 0;
    for (int m = 1; m <= max_per_row(box); ++m) {
        for (int rz = 1; rz <= max_rows_z(box); ++rz) {
            best = std::max(best, static_cast<long>(m) * rz * max_rows_y(box, m, rz));
        }
    }
    return best;
}

/// Of all lattices that hold n fibers, the one with the largest clearance (the smaller of
/// its lateral and axial jitter amplitudes); per_row = 0 if none holds n.
Lattice choose_lattice(const Box& box, long n) {
    Lattice best;
    double best_score = -1.0;
    for (int m = 1; m <= max_per_row(box); ++m) {
        const long rows = (n + m - 1) / m;
        for (int rz = 1; rz <= max_rows_z(box); ++rz) {
            const long ry = std::max(1L, (rows + rz - 1) / rz);
            if (ry > max_rows_y(box, m, rz)) {
                continue;
            }
            const Lattice lat = make_lattice(box, m, static_cast<int>(ry), rz);
            const double score = std::min(lat.lateral, lat.axial);
            if (lat.per_row > 0 && score > best_score) {
                best = lat;
                best_score = score;
            }
        }
    }
    return best;
}

double volume_fraction_of(long n, const FiberParams& fibers, const DomainParams& domain) {
    return static_cast<double>(n) * fibers.section() / domain.volume();
}

std::string box_text(const DomainParams& domain) {
    std::ostringstream out;
    out << domain.size[0] << " x " << domain.size[1] << " x " << domain.size[2];
    return out.str();
}

/// Sets all points of fiber f on the straight segment of length 1 with centre c along unit t.
void set_straight(FiberSet& set, int f, const Vec3& c, const Vec3& t) {
    const int np = set.points_per_fiber();
    for (int p = 0; p < np; ++p) {
        const double s = static_cast<double>(p) / (np - 1) - 0.5;
        set.position.set(set.index(f, p), c + s * t);
    }
}

/// The fibers of a random placement, all at the origin: n = round(phi V / ((pi/4) r_p^2)) and
/// the realised volume fraction.
Placement unplaced(const FiberParams& fibers, const DomainParams& domain) {
    const long n = fibers.count_for(domain.volume());
    Placement result;
    result.fibers = FiberSet(static_cast<int>(n), fibers.points);
    result.volume_fraction = volume_fraction_of(n, fibers, domain);
    return result;
}

Placement place_lattice(const FiberParams& fibers, const DomainParams& domain, const Box& box) {
    Placement result = unplaced(fibers, domain);
    const long n = result.fibers.count();
    if (n == 0) {
        return result;
    }
    const Lattice lat = choose_lattice(box, n);
    if (lat.per_row == 0) {
        const long cap = max_capacity(box);
        std::ostringstream msg;
        msg << "fibers.volume_fraction = " << fibers.volume_fraction << " (" << n
            << " fibers of aspect ratio " << fibers.aspect_ratio << ") cannot be placed in the "
            << box_text(domain) << " box with surface gaps >= h_r = " << box.roughness
            << " and wall margin 1.5 dx + d/2 = " << box.wall_margin
            << ": the largest volume fraction that can be placed is "
            << volume_fraction_of(cap, fibers, domain) << " (" << cap << " fibers)";
        throw InputError(msg.str());
    }

    std::mt19937_64 rng(fibers.seed);
    // n of the slots at random (partial Fisher-Yates), then in slot order so that
    // neighbouring fibers are close in memory.
    const long slots = lat.capacity();
    std::vector<long> slot(static_cast<std::size_t>(slots));
    for (long i = 0; i < slots; ++i) {
        slot[static_cast<std::size_t>(i)] = i;
    }
    for (long i = 0; i < n; ++i) {
        const auto j = static_cast<long>(static_cast<std::uint64_t>(i) +
                                         uniform_index(rng, static_cast<std::uint64_t>(slots - i)));
        std::swap(slot[static_cast<std::size_t>(i)], slot[static_cast<std::size_t>(j)]);
    }
    slot.resize(static_cast<std::size_t>(n));
    std::sort(slot.begin(), slot.end());

    std::vector<double> row_phase(static_cast<std::size_t>(lat.rows_y) * lat.rows_z);
    for (double& phase : row_phase) {
        phase = uniform01(rng) * box.lx / lat.per_row;
    }
    // Lateral budget: a tilt theta moves the ends by sin(theta)/2 from the centre line, an
    // offset o of the centre moves every point by |o|; |o| + sin(theta)/2 <= lateral keeps
    // every point within `lateral` of its site line. Tilts stay small ("nearly aligned").
    constexpr double max_tilt = 0.2;
    const double sin_tilt = std::min(lat.lateral, std::sin(max_tilt));
    const double max_offset = lat.lateral - 0.5 * sin_tilt;
    const double pi = std::numbers::pi;

    for (long f = 0; f < n; ++f) {
        const long s = slot[static_cast<std::size_t>(f)];
        const long row = s / lat.per_row;
        const long ix = s % lat.per_row;
        const long iy = row / lat.rows_z;
        const long iz = row % lat.rows_z;
        const double stagger = (iy % 2 == 1) ? 0.5 : 0.0;
        const double y = lat.y_first + static_cast<double>(iy) * lat.spacing_y;
        const double z = (static_cast<double>(iz) + 0.25 + stagger) * lat.spacing_z;
        const double x = row_phase[static_cast<std::size_t>(row)] +
                         static_cast<double>(ix) * box.lx / lat.per_row +
                         (2.0 * uniform01(rng) - 1.0) * lat.axial;

        const double sin_theta = sin_tilt * uniform01(rng);
        const double cos_theta = std::sqrt(1.0 - sin_theta * sin_theta);
        const double psi = 2.0 * pi * uniform01(rng);
        const Vec3 t{cos_theta, sin_theta * std::cos(psi), sin_theta * std::sin(psi)};
        const double r = max_offset * std::sqrt(uniform01(rng));
        const double chi = 2.0 * pi * uniform01(rng);

        Vec3 c{x, y + r * std::cos(chi), z + r * std::sin(chi)};
        c.x -= box.lx * std::floor(c.x / box.lx);
        c.z -= box.lz * std::floor(c.z / box.lz);
        set_straight(result.fibers, static_cast<int>(f), c, t);
    }
    result.fibers.previous_position = result.fibers.position;
    return result;
}

/// Random sequential addition (fibers.placement = "random"): straight fibers one after the
/// other at a uniform random centre (y within the band that keeps both ends off the walls'
/// margin) and a direction uniform on the cap of half-angle `orientation_spread` about x, kept
/// if its axis is at least d + h_r from every fiber placed before (exact segment distance,
/// minimum image), else redrawn. The neighbours are found on a grid of cells at least one
/// fiber length plus d + h_r wide: two fibers whose centres are farther apart cannot touch.
Placement place_sequential(const FiberParams& fibers, const DomainParams& domain, const Box& box) {
    Placement result = unplaced(fibers, domain);
    const long n = result.fibers.count();
    if (n == 0) {
        return result;
    }
    const double reach = 1.0 + box.contact;
    const int cx = std::max(1, static_cast<int>(std::floor(box.lx / reach)));
    const int cy = std::max(1, static_cast<int>(std::floor(box.ly / reach)));
    const int cz = std::max(1, static_cast<int>(std::floor(box.lz / reach)));
    std::vector<std::vector<int>> cell(static_cast<std::size_t>(cx) * cy * cz);
    auto cell_of = [&](const Vec3& c, int& i, int& j, int& k) {
        i = std::min(cx - 1, static_cast<int>(c.x / box.lx * cx));
        j = std::clamp(static_cast<int>(c.y / box.ly * cy), 0, cy - 1);
        k = std::min(cz - 1, static_cast<int>(c.z / box.lz * cz));
    };
    // Images beside the nearest one are within reach only in a box under two reaches.
    const int image_x = box.lx < 2.0 * reach ? 1 : 0;
    const int image_z = box.lz < 2.0 * reach ? 1 : 0;
    std::vector<Vec3> center(static_cast<std::size_t>(n));
    std::vector<Vec3> axis(static_cast<std::size_t>(n));
    std::mt19937_64 rng(fibers.seed);
    const double cos_spread = std::cos(fibers.orientation_spread);
    const double pi = std::numbers::pi;
    // Attempts per fiber before giving up: the acceptance rate falls steeply near jamming, so
    // running out of attempts is the jamming criterion.
    constexpr long attempts = 5000;
    for (long f = 0; f < n; ++f) {
        bool placed = false;
        for (long attempt = 0; attempt < attempts && !placed; ++attempt) {
            const double cos_theta = 1.0 - uniform01(rng) * (1.0 - cos_spread);
            const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
            const double psi = 2.0 * pi * uniform01(rng);
            const Vec3 t{cos_theta, sin_theta * std::cos(psi), sin_theta * std::sin(psi)};
            const double half = 0.5 * std::abs(t.y);
            const double y_low = box.wall_margin + half;
            const double y_high = box.ly - box.wall_margin - half;
            const double ux = uniform01(rng);
            const double uy = uniform01(rng);
            const double uz = uniform01(rng);
            if (!(y_high > y_low)) {
                continue;
            }
            const Vec3 c{ux * box.lx, y_low + uy * (y_high - y_low), uz * box.lz};
            int i = 0, j = 0, k = 0;
            cell_of(c, i, j, k);
            bool clear = true;
            for (int di = -1; di <= 1 && clear; ++di) {
                for (int dj = -1; dj <= 1 && clear; ++dj) {
                    const int jj = j + dj;
                    if (jj < 0 || jj >= cy) {
                        continue;
                    }
                    for (int dk = -1; dk <= 1 && clear; ++dk) {
                        // With fewer than 3 cells in a direction the wrapped neighbours repeat;
                        // visiting a cell twice only repeats a check.
                        const int ii = (i + di + cx) % cx;
                        const int kk = (k + dk + cz) % cz;
                        const auto& members =
                            cell[(static_cast<std::size_t>(ii) * cy + jj) * cz + kk];
                        for (const int other : members) {
                            const Vec3 r0 = minimum_image(
                                center[static_cast<std::size_t>(other)] - c, box.lx, box.lz);
                            const Vec3 a = axis[static_cast<std::size_t>(other)];
                            // In a box under two fiber lengths an image next to the nearest
                            // one can come close too: every image within reach is checked.
                            for (int sx = -image_x; sx <= image_x && clear; ++sx) {
                                for (int sz = -image_z; sz <= image_z && clear; ++sz) {
                                    const Vec3 r = r0 + Vec3{sx * box.lx, 0.0, sz * box.lz};
                                    if (norm(r) >= reach) {
                                        continue;
                                    }
                                    const double dist = placement_geometry::segment_distance(
                                        c - 0.5 * t, c + 0.5 * t, c + r - 0.5 * a, c + r + 0.5 * a);
                                    clear = dist >= box.contact;
                                }
                            }
                            if (!clear) {
                                break;
                            }
                        }
                    }
                }
            }
            if (clear) {
                center[static_cast<std::size_t>(f)] = c;
                axis[static_cast<std::size_t>(f)] = t;
                cell[(static_cast<std::size_t>(i) * cy + j) * cz + k].push_back(
                    static_cast<int>(f));
                set_straight(result.fibers, static_cast<int>(f), c, t);
                placed = true;
            }
        }
        if (!placed) {
            std::ostringstream msg;
            msg << "fibers.volume_fraction = " << fibers.volume_fraction << " (" << n
                << " fibers of aspect ratio " << fibers.aspect_ratio
                << ") cannot be placed by fibers.placement = \"random\" with "
                   "fibers.orientation_spread = "
                << fibers.orientation_spread << " rad in the " << box_text(domain)
                << " box: random sequential addition jammed after " << f
                << " fibers, a volume fraction of " << volume_fraction_of(f, fibers, domain)
                << " (the largest it reached; a smaller orientation_spread packs more, and "
                   "fibers.placement = \"lattice\" reaches "
                << volume_fraction_of(max_capacity(box), fibers, domain) << ")";
            throw InputError(msg.str());
        }
    }
    result.fibers.previous_position = result.fibers.position;
    return result;
}

/// Sets fiber f to the shape of `spec` (see place_fibers).
void set_from_spec(FiberSet& set, int f, const FiberSpec& spec) {
    const std::string name = "fibers.list[" + std::to_string(f) + "]";
    Vec3 t{spec.direction[0], spec.direction[1], spec.direction[2]};
    const double length = norm(t);
    if (!(length > 0.0) || !std::isfinite(length)) {
        throw InputError(name + ".direction must be a nonzero finite vector");
    }
    t = t / length;
    const Vec3 c{spec.center[0], spec.center[1], spec.center[2]};
    if (spec.shape == "straight") {
        set_straight(set, f, c, t);
        return;
    }
    if (spec.shape != "arc") {
        throw InputError(name + ".shape = \"" + spec.shape + "\": must be \"straight\" or \"arc\"");
    }
    const double kappa = spec.curvature;
    if (!(std::abs(kappa) < 2.0 * std::numbers::pi)) {
        throw InputError(name + ".curvature = " + std::to_string(kappa) +
                         ": must satisfy |curvature| < 2 pi");
    }
    // n: +y made perpendicular to t (+x when t is along y).
    Vec3 n = Vec3{0.0, 1.0, 0.0} - t.y * t;
    if (norm(n) < 1e-6) {
        n = Vec3{1.0, 0.0, 0.0} - t.x * t;
    }
    n = n / norm(n);
    const int np = set.points_per_fiber();
    const double ds = set.segment_length();
    // Chord k (between points k and k+1, k = 0..np-2) points along t rotated by the angle
    // kappa ds (k - (np-2)/2) towards n: symmetric about the middle, every chord of length ds.
    Vec3 x{};
    for (int p = 0; p < np; ++p) {
        set.position.set(set.index(f, p), x);
        if (p + 1 < np) {
            const double angle = kappa * ds * (p - 0.5 * (np - 2));
            x += ds * (std::cos(angle) * t + std::sin(angle) * n);
        }
    }
    const Vec3 shift = c - set.center(f);
    for (int p = 0; p < np; ++p) {
        set.position.add(set.index(f, p), shift);
    }
}

Placement place_list(const FiberParams& fibers, const DomainParams& domain, const Box& box) {
    const int n = static_cast<int>(fibers.list.size());
    Placement result;
    result.fibers = FiberSet(n, fibers.points);
    result.volume_fraction = volume_fraction_of(n, fibers, domain);
    FiberSet& set = result.fibers;
    for (int f = 0; f < n; ++f) {
        set_from_spec(set, f, fibers.list[static_cast<std::size_t>(f)]);
        for (int p = 0; p < fibers.points; ++p) {
            const double y = set.position.y[set.index(f, p)];
            if (y < box.wall_margin || y > box.ly - box.wall_margin) {
                std::ostringstream msg;
                msg << "fibers.list[" << f << "]: point " << p << " at y = " << y
                    << " is closer to a wall than 1.5 dx + d/2 = " << box.wall_margin
                    << " (allowed y in [" << box.wall_margin << ", " << box.ly - box.wall_margin
                    << "])";
                throw InputError(msg.str());
            }
        }
    }
    const double gap_min = box.diameter + box.roughness;
    for (int a = 0; a < n; ++a) {
        for (int b = a + 1; b < n; ++b) {
            const double dist = fiber_axis_distance(set, a, b, box.lx, box.lz);
            if (dist < gap_min) {
                std::ostringstream msg;
                msg << "fibers.list[" << a << "] and fibers.list[" << b
                    << "] are too close: surface gap " << dist - box.diameter
                    << " < roughness height h_r = " << box.roughness;
                throw InputError(msg.str());
            }
        }
    }
    set.previous_position = set.position;
    return result;
}

} // namespace

double max_placeable_volume_fraction(const FiberParams& fibers, const DomainParams& domain,
                                     double roughness) {
    return volume_fraction_of(max_capacity(make_box(fibers, domain, roughness)), fibers, domain);
}

Placement place_fibers(const FiberParams& fibers, const DomainParams& domain, double roughness) {
    const Box box = make_box(fibers, domain, roughness);
    if (!fibers.list.empty()) {
        if (fibers.volume_fraction > 0.0) {
            throw InputError("fibers.list and fibers.volume_fraction > 0 are both given: "
                             "an explicit list replaces random placement, give one of them");
        }
        return place_list(fibers, domain, box);
    }
    if (!(fibers.volume_fraction >= 0.0)) {
        throw InputError("fibers.volume_fraction must be >= 0");
    }
    switch (fibers.placement) {
    case FiberPlacement::random:
        return place_sequential(fibers, domain, box);
    case FiberPlacement::lattice:
        break;
    }
    return place_lattice(fibers, domain, box);
}

} // namespace fibershear
