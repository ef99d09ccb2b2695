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

/// Random sequential addition (fibers.placement = "random"): n = center.size() straight fibers of
/// `length` one after the other, each at a uniform random centre (y within the band that keeps
/// both ends off the walls' margin) and a direction uniform on the cap of half-angle
/// `orientation_spread` about x, kept if its axis is at least d + h_r from every fiber placed
/// before (exact segment distance, minimum image), else redrawn. The neighbours are found on a
/// grid of cells at least one fiber length plus d + h_r wide: two fibers whose centres are
/// farther apart cannot touch. Fills `center` and `axis` and returns the number of fibers
/// placed: n, or the index of the first fiber that found no room in 5000 draws (it jammed). With
/// length 1 this is the placement of fibers.placement = "random" itself, draw for draw and bit
/// for bit as before the growth fallback existed.
long add_sequentially(const FiberParams& fibers, const Box& box, double length,
                      std::mt19937_64& rng, std::vector<Vec3>& center, std::vector<Vec3>& axis) {
    const auto n = static_cast<long>(center.size());
    const double half_length = 0.5 * length;
    const double reach = length + box.contact;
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
            const double half = half_length * std::abs(t.y);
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
                                        c - half_length * t, c + half_length * t,
                                        c + r - half_length * a, c + r + half_length * a);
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
                placed = true;
            }
        }
        if (!placed) {
            return f;
        }
    }
    return n;
}

/// Straight fibers of length 1 with these centres and directions as the fibers of `result`.
void set_rods(Placement& result, const std::vector<Vec3>& center, const std::vector<Vec3>& axis) {
    for (int f = 0; f < result.fibers.count(); ++f) {
        set_straight(result.fibers, f, center[static_cast<std::size_t>(f)],
                     axis[static_cast<std::size_t>(f)]);
    }
    result.fibers.previous_position = result.fibers.position;
}

/// The first part of the message of a random placement that failed.
std::string random_failure_text(const FiberParams& fibers, const DomainParams& domain, long n,
                                long placed) {
    std::ostringstream msg;
    msg << "fibers.volume_fraction = " << fibers.volume_fraction << " (" << n
        << " fibers of aspect ratio " << fibers.aspect_ratio
        << ") cannot be placed by fibers.placement = \"random\" with "
           "fibers.orientation_spread = "
        << fibers.orientation_spread << " rad in the " << box_text(domain)
        << " box: random sequential addition jammed after " << placed
        << " fibers, a volume fraction of " << volume_fraction_of(placed, fibers, domain);
    return msg.str();
}

/// The end of that message: what else to try.
std::string random_advice_text(const FiberParams& fibers, const DomainParams& domain,
                               const Box& box) {
    std::ostringstream msg;
    msg << "a smaller orientation_spread packs more, and fibers.placement = \"lattice\" reaches "
        << volume_fraction_of(max_capacity(box), fibers, domain);
    return msg.str();
}

/// Random sequential addition of all n fibers of `result` at length 1 (its fibers set when all
/// fit); returns the number placed.
long place_sequential(const FiberParams& fibers, const Box& box, Placement& result) {
    const long n = result.fibers.count();
    std::vector<Vec3> center(static_cast<std::size_t>(n));
    std::vector<Vec3> axis(static_cast<std::size_t>(n));
    std::mt19937_64 rng(fibers.seed);
    const long placed = add_sequentially(fibers, box, 1.0, rng, center, axis);
    if (placed == n) {
        set_rods(result, center, axis);
    }
    return placed;
}

/// x brought into [0, period).
double wrap(double x, double period) {
    const double w = x - period * std::floor(x / period);
    return w < period ? w : 0.0;
}

/// Straight fibers of a common length, pushed apart by a soft repulsion until they keep the
/// gaps: the relaxation of the growth fallback of fibers.placement = "random" (place_grown).
///
/// Energy: (1/2) (D - r)^2 for every pair whose axes are closer than D = d + h_r + margin
/// (r their exact closest-point distance, the force along the line of the closest points at
/// those points, so that it also turns the fibers), and (1/2) (w - y)^2 for every end closer
/// to a wall than w = the wall margin + margin. Minimised by FIRE (Bitzek et al., Phys. Rev.
/// Lett. 97, 170201, 2006; semi-implicit Euler as in Guenole et al., Comput. Mater. Sci. 175,
/// 109584, 2020) on the centres (mass 1) and the directions (moment of inertia length^2 / 12),
/// until no pair is closer than d + h_r and no point nearer a wall than the wall margin: the
/// margin lets that happen after finitely many steps. Directions are kept within the cone and
/// points off the walls by projection after every step.
///
/// Pairs come from a Verlet list (axes within D + skin), itself rebuilt from a coarser list
/// (within D + a larger skin) that a cell list rebuilds only once a fiber may have moved by half
/// the difference of the skins: O(n) per step.
class Relaxation {
  public:
    Relaxation(const FiberParams& fibers, const Box& box, std::vector<Vec3> center,
               std::vector<Vec3> axis, double length)
        : m_box(box), m_center(std::move(center)), m_axis(std::move(axis)), m_length(length) {
        m_cone = fibers.orientation_spread < 0.5 * std::numbers::pi;
        m_cos_spread = std::cos(fibers.orientation_spread);
        m_sin_spread = std::sin(fibers.orientation_spread);
        m_margin = margin_share * box.diameter;
        m_skin = skin_share * box.diameter;
        m_wide_skin = wide_skin_share * box.diameter;
        m_target = box.contact + m_margin;
        // A hair (1e-9 L) beyond the wall margin, so that round-off cannot bring a point inside.
        m_wall = box.wall_margin + 1e-9;
    }

    long steps() const { return m_steps; }

    struct State {
        std::vector<Vec3> center, axis;
        double length;
    };
    State state() const { return {m_center, m_axis, m_length}; }
    void restore(const State& s) {
        m_center = s.center;
        m_axis = s.axis;
        m_length = s.length;
        m_wide_valid = false;
    }

    /// Sets the length (L) and relaxes: true once no pair is closer than d + h_r and no point
    /// nearer a wall than the wall margin; false when `max_steps` steps have not got there, or
    /// the number of such pairs has not fallen to a new low in `patience` steps.
    bool relax_at(double length, long max_steps, long patience) {
        // Growth moves every end by half the change in length.
        m_pairs_grown += 0.5 * std::abs(length - m_length);
        m_wide_grown += 0.5 * std::abs(length - m_length);
        m_length = length;
        const std::size_t n = m_center.size();
        for (std::size_t f = 0; f < n; ++f) {
            confine(f);
        }
        std::vector<Vec3> velocity(n), spin(n), force(n), torque(n);
        const double inertia = m_length * m_length / 12.0;
        double dt = 0.1 * fire_dt_max;
        double alpha = fire_alpha;
        long downhill = 0;
        long fewest = std::numeric_limits<long>::max();
        long fewest_at = 0;
        for (long step = 0; step < max_steps; ++step) {
            update_pairs();
            ++m_steps;
            const long close = forces(force, torque);
            if (close == 0) {
                return true;
            }
            if (close < fewest) {
                fewest = close;
                fewest_at = step;
            } else if (step - fewest_at > patience) {
                return false;
            }
            // FIRE: uphill (power <= 0) stops the motion half a step back and shortens the
            // time step; a run of downhill steps lengthens it and lowers the mixing alpha.
            double power = 0.0;
            for (std::size_t f = 0; f < n; ++f) {
                power += dot(force[f], velocity[f]) + dot(torque[f], spin[f]);
            }
            if (power > 0.0) {
                if (++downhill > fire_delay) {
                    dt = std::min(fire_grow * dt, fire_dt_max);
                    alpha *= fire_alpha_decay;
                }
            } else {
                downhill = 0;
                dt *= fire_shrink;
                alpha = fire_alpha;
                for (std::size_t f = 0; f < n; ++f) {
                    m_center[f] -= (0.5 * dt) * velocity[f];
                    velocity[f] = Vec3{};
                    spin[f] = Vec3{};
                }
            }
            double speed2 = 0.0;
            double force2 = 0.0;
            for (std::size_t f = 0; f < n; ++f) {
                torque[f] -= dot(torque[f], m_axis[f]) * m_axis[f];
                velocity[f] += dt * force[f];
                spin[f] += (dt / inertia) * torque[f];
                speed2 += norm2(velocity[f]) + inertia * norm2(spin[f]);
                force2 += norm2(force[f]) + norm2(torque[f]) / inertia;
            }
            const double mix = force2 > 0.0 ? alpha * std::sqrt(speed2 / force2) : 0.0;
            for (std::size_t f = 0; f < n; ++f) {
                velocity[f] = (1.0 - alpha) * velocity[f] + mix * force[f];
                spin[f] = (1.0 - alpha) * spin[f] + (mix / inertia) * torque[f];
                m_center[f] += dt * velocity[f];
                const Vec3 t = m_axis[f] + dt * cross(spin[f], m_axis[f]);
                m_axis[f] = t / norm(t);
                spin[f] -= dot(spin[f], m_axis[f]) * m_axis[f];
                confine(f);
            }
        }
        return false;
    }

    /// The forces and torques of the soft repulsion on every fiber (pairs and walls); returns
    /// the number of pairs closer than d + h_r (exact distance) and of ends nearer a wall than
    /// the wall margin.
    long forces(std::vector<Vec3>& force, std::vector<Vec3>& torque) const {
        const std::size_t n = m_center.size();
        const double half = 0.5 * m_length;
        std::fill(force.begin(), force.end(), Vec3{});
        std::fill(torque.begin(), torque.end(), Vec3{});
        long close = 0;
        for (const Pair& p : m_pairs) {
            const auto a = static_cast<std::size_t>(p.a);
            const auto b = static_cast<std::size_t>(p.b);
            const Vec3 ta = half * m_axis[a];
            const Vec3 tb = half * m_axis[b];
            const Vec3 cb = m_center[b] + p.shift;
            const SegmentClosestPoints cp =
                closest_points(m_center[a] - ta, m_center[a] + ta, cb - tb, cb + tb);
            if (cp.distance >= m_target) {
                continue;
            }
            // closest_points() can overstate the distance of nearly parallel axes by up to
            // 1e-6 of their length: near the limit the exact distance decides.
            if (cp.distance < m_box.contact + 1e-6 &&
                placement_geometry::segment_distance(m_center[a] - ta, m_center[a] + ta, cb - tb,
                                                     cb + tb) < m_box.contact) {
                ++close;
            }
            Vec3 normal = cp.separation;
            if (cp.distance < 1e-12) {
                // Axes crossing: apart along their common normal (or any normal to a).
                normal = cross(ta, tb);
                if (norm(normal) < 1e-12 * norm2(ta)) {
                    normal = std::abs(ta.y) < 0.9 * half ? cross(ta, Vec3{0.0, 1.0, 0.0})
                                                         : cross(ta, Vec3{1.0, 0.0, 0.0});
                }
            }
            const Vec3 f = ((m_target - cp.distance) / norm(normal)) * normal;
            force[a] += f;
            force[b] -= f;
            torque[a] += cross((2.0 * cp.s - 1.0) * ta, f);
            torque[b] -= cross((2.0 * cp.t - 1.0) * tb, f);
        }
        const double soft = m_wall + m_margin;
        for (std::size_t f = 0; f < n; ++f) {
            for (const double side : {-1.0, 1.0}) {
                const Vec3 arm = side * half * m_axis[f];
                const double y = m_center[f].y + arm.y;
                double push = 0.0;
                if (y < soft) {
                    push = soft - y;
                    close += y < m_box.wall_margin ? 1 : 0;
                } else if (y > m_box.ly - soft) {
                    push = (m_box.ly - soft) - y;
                    close += y > m_box.ly - m_box.wall_margin ? 1 : 0;
                }
                if (push != 0.0) {
                    const Vec3 fw{0.0, push, 0.0};
                    force[f] += fw;
                    torque[f] += cross(arm, fw);
                }
            }
        }
        return close;
    }

    /// Every pair at least d + h_r apart (exact segment distance, every image) and every point
    /// at least the wall margin from the walls.
    bool valid() const {
        const double half = 0.5 * m_length;
        bool ok = true;
        for (std::size_t f = 0; f < m_center.size() && ok; ++f) {
            const double h = half * std::abs(m_axis[f].y);
            ok = m_center[f].y - h >= m_box.wall_margin &&
                 m_center[f].y + h <= m_box.ly - m_box.wall_margin;
        }
        for_each_near_pair(m_length + m_box.contact, [&](int a, int b, const Vec3& shift) {
            const Vec3 ca = m_center[static_cast<std::size_t>(a)];
            const Vec3 ta = half * m_axis[static_cast<std::size_t>(a)];
            const Vec3 cb = m_center[static_cast<std::size_t>(b)] + shift;
            const Vec3 tb = half * m_axis[static_cast<std::size_t>(b)];
            ok = ok && placement_geometry::segment_distance(ca - ta, ca + ta, cb - tb, cb + tb) >=
                           m_box.contact;
        });
        return ok;
    }

    /// Centres into [0, Lx) x (0, Ly) x [0, Lz), directions with d_x >= 0 (the same fibers).
    void finish(std::vector<Vec3>& center, std::vector<Vec3>& axis) {
        for (std::size_t f = 0; f < m_center.size(); ++f) {
            m_center[f].x = wrap(m_center[f].x, m_box.lx);
            m_center[f].z = wrap(m_center[f].z, m_box.lz);
            if (m_axis[f].x < 0.0) {
                m_axis[f] = -1.0 * m_axis[f];
            }
        }
        m_wide_valid = false;
        center = m_center;
        axis = m_axis;
    }

  private:
    /// D - (d + h_r) in d: the soft repulsion reaches this far beyond the gap it must keep.
    static constexpr double margin_share = 0.05;
    /// Skins of the Verlet list and of the wide list, in d.
    static constexpr double skin_share = 0.5;
    static constexpr double wide_skin_share = 4.0;
    // FIRE's parameters, as Bitzek et al. recommend them; time in units of (mass /
    // stiffness)^(1/2).
    static constexpr double fire_dt_max = 0.2;
    static constexpr long fire_delay = 5;
    static constexpr double fire_grow = 1.1;
    static constexpr double fire_shrink = 0.5;
    static constexpr double fire_alpha = 0.1;
    static constexpr double fire_alpha_decay = 0.99;

    struct Pair {
        int a, b;
        Vec3 shift; ///< added to b's centre: the image of b near a
    };

    /// Calls visit(a, b, shift) for every pair a < b and every image of b (centre shifted by
    /// `shift`, a multiple of the periods) whose centre is closer than `reach` to a's.
    template <class Visit> void for_each_near_pair(double reach, Visit visit) const {
        const int cx = std::max(1, static_cast<int>(std::floor(m_box.lx / reach)));
        const int cy = std::max(1, static_cast<int>(std::floor(m_box.ly / reach)));
        const int cz = std::max(1, static_cast<int>(std::floor(m_box.lz / reach)));
        const int n = static_cast<int>(m_center.size());
        auto cell_index = [&](int i, int j, int k) {
            return (static_cast<std::size_t>(i) * cy + j) * cz + k;
        };
        std::vector<std::vector<int>> members(static_cast<std::size_t>(cx) * cy * cz);
        std::vector<std::array<int, 3>> cell_of(static_cast<std::size_t>(n));
        for (int f = 0; f < n; ++f) {
            const Vec3& c = m_center[static_cast<std::size_t>(f)];
            const int i = std::min(cx - 1, static_cast<int>(wrap(c.x, m_box.lx) / m_box.lx * cx));
            const int j = std::clamp(static_cast<int>(c.y / m_box.ly * cy), 0, cy - 1);
            const int k = std::min(cz - 1, static_cast<int>(wrap(c.z, m_box.lz) / m_box.lz * cz));
            cell_of[static_cast<std::size_t>(f)] = {i, j, k};
            members[cell_index(i, j, k)].push_back(f);
        }
        // Images beyond the nearest one: those within reach of a nearest image in [-L/2, L/2].
        const int kx = std::max(0, static_cast<int>(std::ceil(reach / m_box.lx - 0.5)));
        const int kz = std::max(0, static_cast<int>(std::ceil(reach / m_box.lz - 0.5)));
        const double reach2 = reach * reach;
        std::vector<std::size_t> near;
        for (int a = 0; a < n; ++a) {
            const auto [i, j, k] = cell_of[static_cast<std::size_t>(a)];
            near.clear();
            for (int di = -1; di <= 1; ++di) {
                for (int dj = -1; dj <= 1; ++dj) {
                    const int jj = j + dj;
                    if (jj < 0 || jj >= cy) {
                        continue;
                    }
                    for (int dk = -1; dk <= 1; ++dk) {
                        near.push_back(cell_index((i + di + cx) % cx, jj, (k + dk + cz) % cz));
                    }
                }
            }
            // With fewer than 3 cells in a direction the wrapped neighbours repeat.
            std::sort(near.begin(), near.end());
            near.erase(std::unique(near.begin(), near.end()), near.end());
            const Vec3 ca = m_center[static_cast<std::size_t>(a)];
            for (const std::size_t cell : near) {
                for (const int b : members[cell]) {
                    if (b <= a) {
                        continue;
                    }
                    const Vec3 direct = m_center[static_cast<std::size_t>(b)] - ca;
                    const Vec3 r0 = minimum_image(direct, m_box.lx, m_box.lz);
                    for (int sx = -kx; sx <= kx; ++sx) {
                        const double rx = r0.x + sx * m_box.lx;
                        if (rx * rx >= reach2) {
                            continue;
                        }
                        for (int sz = -kz; sz <= kz; ++sz) {
                            const Vec3 r{rx, r0.y, r0.z + sz * m_box.lz};
                            if (norm2(r) < reach2) {
                                visit(a, b, r - direct);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Whether the axes of a and b (b shifted) may be closer than `cutoff`.
    bool within(const Pair& p, double cutoff) const {
        const double half = 0.5 * m_length;
        const Vec3 ta = m_axis[static_cast<std::size_t>(p.a)];
        const Vec3 tb = m_axis[static_cast<std::size_t>(p.b)];
        const Vec3 ca = m_center[static_cast<std::size_t>(p.a)];
        const Vec3 cb = m_center[static_cast<std::size_t>(p.b)] + p.shift;
        // A lower bound first: every point of a lies on a's axis line, every point of b within
        // half |tb across ta| of b's centre across it.
        const Vec3 r = cb - ca;
        const double across = norm(r - dot(r, ta) * ta);
        if (across - half * norm(tb - dot(tb, ta) * ta) >= cutoff) {
            return false;
        }
        return closest_points(ca - half * ta, ca + half * ta, cb - half * tb, cb + half * tb)
                   .distance < cutoff;
    }

    /// Largest distance a point of any fiber has moved since `center` and `axis` were taken
    /// (a direction and its opposite are the same fiber).
    double moved_since(const std::vector<Vec3>& center, const std::vector<Vec3>& axis) const {
        const double half = 0.5 * m_length;
        double most = 0.0;
        for (std::size_t f = 0; f < m_center.size(); ++f) {
            const double turned = std::min(norm(m_axis[f] - axis[f]), norm(m_axis[f] + axis[f]));
            most = std::max(most, norm(m_center[f] - center[f]) + half * turned);
        }
        return most;
    }

    /// Rebuilds the Verlet list where a fiber may have moved by half its skin, and the wide
    /// list beneath it where one may have moved by half the difference of the skins (so that
    /// every pair within D + skin is on the wide list whenever the Verlet list is rebuilt).
    void update_pairs() {
        if (!m_wide_valid ||
            moved_since(m_wide_center, m_wide_axis) + m_wide_grown > 0.5 * (m_wide_skin - m_skin)) {
            const double cutoff = m_target + m_wide_skin;
            m_wide.clear();
            for_each_near_pair(m_length + cutoff, [&](int a, int b, const Vec3& shift) {
                const Pair p{a, b, shift};
                if (within(p, cutoff)) {
                    m_wide.push_back(p);
                }
            });
            m_wide_center = m_center;
            m_wide_axis = m_axis;
            m_wide_grown = 0.0;
            m_wide_valid = true;
            m_pairs_valid = false;
        }
        if (!m_pairs_valid ||
            moved_since(m_pairs_center, m_pairs_axis) + m_pairs_grown > 0.5 * m_skin) {
            const double cutoff = m_target + m_skin;
            m_pairs.clear();
            for (const Pair& p : m_wide) {
                if (within(p, cutoff)) {
                    m_pairs.push_back(p);
                }
            }
            m_pairs_center = m_center;
            m_pairs_axis = m_axis;
            m_pairs_grown = 0.0;
            m_pairs_valid = true;
        }
    }

    /// Puts fiber f back into the cone of directions (nearest direction on its rim) and its
    /// points off the walls (a translation in y; a fiber too steep to fit between the walls at
    /// all is first tilted towards the x-z plane).
    void confine(std::size_t f) {
        Vec3& t = m_axis[f];
        Vec3& c = m_center[f];
        if (m_cone) {
            if (t.x < 0.0) {
                t = -1.0 * t; // the same fiber
            }
            const double lateral = std::hypot(t.y, t.z);
            if (t.x < m_cos_spread && lateral > 0.0) {
                t = Vec3{m_cos_spread, m_sin_spread * t.y / lateral, m_sin_spread * t.z / lateral};
            }
        }
        const double band = m_box.ly - 2.0 * m_wall;
        if (m_length * std::abs(t.y) > band) {
            const double ty = std::copysign(band / m_length * (1.0 - 1e-9), t.y);
            const double flat = std::hypot(t.x, t.z);
            const double scale = std::sqrt(1.0 - ty * ty);
            t = flat > 0.0 ? Vec3{t.x / flat * scale, ty, t.z / flat * scale}
                           : Vec3{scale, ty, 0.0};
        }
        const double half = 0.5 * m_length * std::abs(t.y);
        c.y = std::clamp(c.y, m_wall + half, m_box.ly - m_wall - half);
    }

    Box m_box;
    std::vector<Vec3> m_center;
    std::vector<Vec3> m_axis;
    double m_length = 1.0;
    bool m_cone = false;
    double m_cos_spread = 0.0;
    double m_sin_spread = 1.0;
    double m_margin = 0.0;    ///< D - (d + h_r), and the walls' soft margin
    double m_target = 0.0;    ///< D
    double m_skin = 0.0;      ///< of the Verlet list
    double m_wide_skin = 0.0; ///< of the wide list
    double m_wall = 0.0;      ///< smallest distance of a point from a wall (a hair beyond margin)
    long m_steps = 0;
    std::vector<Pair> m_pairs; ///< Verlet list
    std::vector<Vec3> m_pairs_center, m_pairs_axis;
    double m_pairs_grown = 0.0; ///< how far growth has moved an end since the Verlet list
    bool m_pairs_valid = false;
    std::vector<Pair> m_wide; ///< wide list
    std::vector<Vec3> m_wide_center, m_wide_axis;
    double m_wide_grown = 0.0;
    bool m_wide_valid = false;
};

/// The outcome of one growth: the fibers (when `done`), the length it started from, how many
/// fibers fitted there, and the length of its last relaxed packing.
struct Growth {
    std::vector<Vec3> center, axis;
    double initial_length = 0.0;
    long short_placed = 0;
    double reached = 0.0;
    bool done = false;
    long steps = 0; ///< FIRE steps taken
};

/// One growth (see place_grown) with the random numbers of `rng`, in at most `max_steps` FIRE
/// steps.
Growth grow(const FiberParams& fibers, const Box& box, long n, std::mt19937_64& rng,
            long max_steps) {
    // The schedule: start at a quarter of the length; steps of 0.05 L, 1.5 times longer after
    // each success up to min(0.1 L, d) (a step moves an end by half of it, so that no end can
    // pass through a fiber), halved after a failure until below 5e-3 L; at most 2000 FIRE
    // steps at a length (500 without a new low of the overlapping pairs).
    constexpr double initial_length = 0.25;
    constexpr double first_step = 0.05;
    const double max_step = std::min(0.1, box.diameter);
    constexpr double min_step = 5e-3;
    constexpr long steps_per_length = 2000;
    constexpr long patience = 500;
    Growth g;
    g.center.resize(static_cast<std::size_t>(n));
    g.axis.resize(static_cast<std::size_t>(n));
    g.initial_length = initial_length;
    g.short_placed = add_sequentially(fibers, box, g.initial_length, rng, g.center, g.axis);
    while (g.short_placed < n && g.initial_length > 2.0 * box.diameter) {
        g.initial_length *= 0.5;
        g.short_placed = add_sequentially(fibers, box, g.initial_length, rng, g.center, g.axis);
    }
    if (g.short_placed < n) {
        return g;
    }
    Relaxation relax(fibers, box, std::move(g.center), std::move(g.axis), g.initial_length);
    g.reached = g.initial_length;
    double step = first_step;
    while (g.reached < 1.0 && step >= min_step && relax.steps() < max_steps) {
        const Relaxation::State before = relax.state();
        const double next = std::min(1.0, g.reached + step);
        if (relax.relax_at(next, steps_per_length, patience)) {
            g.reached = next;
            step = std::min(max_step, 1.5 * step);
        } else {
            relax.restore(before);
            step *= 0.5;
        }
    }
    // The exact check over every pair (not only those on the lists) decides.
    for (int check = 0; g.reached == 1.0 && !g.done && check < 3; ++check) {
        relax.finish(g.center, g.axis);
        g.done = relax.valid();
        if (!g.done) {
            relax.relax_at(1.0, steps_per_length, patience);
        }
    }
    g.steps = relax.steps();
    return g;
}

/// Growth fallback of fibers.placement = "random" where random sequential addition jams (see
/// place_fibers): the n fibers placed by random sequential addition at a quarter of their length
/// (halved again while even that jams), then grown to length 1 in steps, each followed by a
/// Relaxation; a step that does not relax is taken back and halved. A growth that stalls within
/// 5 % of the full length starts again from new random fibers, up to three growths in all (near
/// jamming the outcome depends on the start). InputError when it stalls.
Placement place_grown(const FiberParams& fibers, const DomainParams& domain, const Box& box,
                      long rsa_placed) {
    Placement result = unplaced(fibers, domain);
    const long n = result.fibers.count();
    // A stream of its own, so that the fallback does not depend on how the addition jammed.
    std::mt19937_64 rng(fibers.seed ^ 0x9e3779b97f4a7c15ULL);
    // At most 20000 FIRE steps for one growth and 30000 for all, so that a request beyond
    // jamming fails in seconds.
    constexpr long max_steps = 20000;
    constexpr long all_steps = 30000;
    long steps = 0;
    Growth best;
    for (int attempt = 0; attempt < 3 && steps < all_steps; ++attempt) {
        Growth g = grow(fibers, box, n, rng, std::min(max_steps, all_steps - steps));
        steps += g.steps;
        const bool retry = !g.done && g.reached >= 0.95;
        if (attempt == 0 || g.done || g.reached > best.reached) {
            best = std::move(g);
        }
        if (!retry) {
            break;
        }
    }
    const bool done = best.done;
    const double length = best.initial_length;
    const long short_placed = best.short_placed;
    const double reached = best.reached;
    if (!done) {
        const double rsa_phi = volume_fraction_of(rsa_placed, fibers, domain);
        const double grown_phi = result.volume_fraction * reached;
        std::ostringstream msg;
        msg << random_failure_text(fibers, domain, n, rsa_placed);
        if (short_placed < n) {
            msg << " (the largest it reached), and even at length " << length << " L only "
                << short_placed << " fibers fit, so that they could not be grown ("
                << random_advice_text(fibers, domain, box) << ")";
        } else if (grown_phi > rsa_phi) {
            msg << ", and growing all " << n << " fibers from length " << length
                << " L stalled at length " << reached << " L, a volume fraction of " << grown_phi
                << " (the largest it reached, in fibers of that length: fibers of full length jam "
                   "below it; "
                << random_advice_text(fibers, domain, box) << ")";
        } else {
            msg << " (the largest it reached), and growing all " << n << " fibers from length "
                << length << " L stalled at length " << reached << " L, a volume fraction of "
                << grown_phi << " (" << random_advice_text(fibers, domain, box) << ")";
        }
        throw InputError(msg.str());
    }
    set_rods(result, best.center, best.axis);
    return result;
}

/// fibers.placement = "random": random sequential addition, or where it jams the growth fallback.
Placement place_random(const FiberParams& fibers, const DomainParams& domain, const Box& box) {
    Placement result = unplaced(fibers, domain);
    const long placed = place_sequential(fibers, box, result);
    return placed == result.fibers.count() ? result : place_grown(fibers, domain, box, placed);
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

namespace placement_detail {

Placement random_sequential_addition(const FiberParams& fibers, const DomainParams& domain,
                                     double roughness) {
    const Box box = make_box(fibers, domain, roughness);
    Placement result = unplaced(fibers, domain);
    const long n = result.fibers.count();
    const long placed = place_sequential(fibers, box, result);
    if (placed < n) {
        throw InputError(random_failure_text(fibers, domain, n, placed) +
                         " (the largest it reached; " + random_advice_text(fibers, domain, box) +
                         ")");
    }
    return result;
}

} // namespace placement_detail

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
        return place_random(fibers, domain, box);
    case FiberPlacement::lattice:
        break;
    }
    return place_lattice(fibers, domain, box);
}

} // namespace fibershear
