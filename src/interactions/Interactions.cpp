#include "interactions/Interactions.hpp"

#include "fibers/SegmentGeometry.hpp"
#include "interactions/PairDistance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

namespace fibershear {

namespace {

/// Same-fiber segment pairs closer than this many segments are skipped: their axes are within
/// the interaction range along a straight fiber (|i - j| - 1 segments of length ds between
/// them must exceed d + d/4), and neighbours share a node.
int same_fiber_separation(const FiberParams& fibers) {
    const double range = interaction_range(fibers);
    const int gap_segments = static_cast<int>(std::ceil(range / fibers.segment_length()));
    return std::max(2, gap_segments + 1);
}

/// Length share of point p of a fiber of np points (ds, ds/2 at the ends): its mass, since
/// the mass per unit length is 1 in the fiber unit.
double length_share(int p, int np, double ds) {
    return (p == 0 || p == np - 1) ? 0.5 * ds : ds;
}

/// std::round(x), halves away from zero, without the libm call that the generic x86-64 build
/// (no rounding instruction) makes for it: the minimum image of each pair's branch vector.
double round_half_away(double x) {
    if (!(std::abs(x) < 0x1p52)) {
        return x; // an integer already, or not finite
    }
    const double toward_zero = static_cast<double>(static_cast<long long>(x));
    const double rest = x - toward_zero; // exact
    const double rounded =
        rest >= 0.5 ? toward_zero + 1.0 : (rest <= -0.5 ? toward_zero - 1.0 : toward_zero);
    return std::copysign(rounded, x);
}

/// A unit vector normal to u (for coincident axes, where the separation has no direction).
Vec3 any_normal(const Vec3& u) {
    const Vec3 trial = std::abs(u.x) < 0.9 * norm(u) ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    const Vec3 n = cross(u, trial);
    return n / norm(n);
}

} // namespace

Interactions::Interactions(const Parameters& params, std::array<double, 3> box, double skin)
    : m_box(box), m_diameter(params.fibers.diameter()),
      m_roughness(params.contact.roughness * params.fibers.diameter()),
      m_range(fibershear::interaction_range(params.fibers)),
      m_normal(HertzNormalLaw::from(params.contact, params.fibers, params.flow.reynolds)),
      m_tangential(TangentialSpringLaw::from(params.contact)),
      m_friction(FrictionLaw::from(params.contact, params.fibers, params.flow.reynolds)),
      m_lubrication(LubricationLaw::from(params.lubrication, params.contact, params.fibers,
                                         params.flow.reynolds)),
      m_wall(WallLaw::from(params.walls, params.fibers, params.flow.reynolds)),
      m_cells(box, m_range, same_fiber_separation(params.fibers), skin), m_skin(skin) {}

void Interactions::set_contact_history(std::vector<ContactRecord> history) {
    // Stable: springs of one fiber pair keep their stored order, so a restart matches them
    // exactly as the uninterrupted run does.
    std::stable_sort(
        history.begin(), history.end(), [](const ContactRecord& p, const ContactRecord& q) {
            return p.fiber_a != q.fiber_a ? p.fiber_a < q.fiber_a : p.fiber_b < q.fiber_b;
        });
    m_history = std::move(history);
}

void Interactions::compute(FiberSet& fibers, double dt, const PointArrays* predicted_velocity) {
    m_fiber_count = fibers.count();
    m_rebuilt = update_neighbours(fibers);
    m_since_rebuild += dt; // the points move by this step before the next call
    evaluate_candidates(fibers, m_rebuilt);
    select_contacts();
    match_history(fibers.segment_length());
    evaluate_contacts(fibers, predicted_velocity ? *predicted_velocity : fibers.velocity, dt);
    add_to_points(fibers);
    add_wall_forces(fibers);
}

bool Interactions::update_neighbours(const FiberSet& fibers) {
    if (m_skin <= 0.0) {
        m_cells.build(fibers);
        m_verlet_active = false;
        return true;
    }
    // The list holds every pair within range + skin at the rebuild; a pair's distance falls by
    // at most the relative displacement of its two closest points, each a convex combination of
    // its segment's end points: the list stays complete while 2 max |X - X_rebuild| <= skin. This
    // also keeps the cell list complete (midpoints within range + skin + longest at the build).
    // In shear most of a point's displacement is the walls' Couette flow u = (y - Ly/2) x, the
    // same for both points of a close pair but for their difference in y. With d' = X - X_rebuild
    // - t (y_rebuild - Ly/2) x (t: the time since the rebuild), a pair's relative displacement
    // is d'_a - d'_b + t (y_a - y_b)_rebuild x, and a pair now within range + margin was at most
    // range + margin + 2 max |d'| apart in y at the rebuild. So the list is also complete while
    // 2 max |d'| + t (range + margin + 2 max |d'|) <= skin: in a uniform shear it is never
    // rebuilt. Either bound holds for any t, so the check stays exact whatever the flow does.
    const auto& X = fibers.position;
    const std::size_t total = fibers.total_points();
    if (m_built_x.size() == total && total > 0) {
        const int count = static_cast<int>(total);
        const double t = m_since_rebuild;
        const double half_ly = 0.5 * m_box[1];
        double moved2 = 0.0;
        double drift2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : moved2, drift2)
        for (int p = 0; p < count; ++p) {
            const double dx = X.x[p] - m_built_x[p];
            const double dy = X.y[p] - m_built_y[p];
            const double dz = X.z[p] - m_built_z[p];
            const double ax = dx - t * (m_built_y[p] - half_ly);
            moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
            drift2 = std::max(drift2, ax * ax + dy * dy + dz * dz);
        }
        const double drift = std::sqrt(drift2);
        const double reach_y = m_range + pair_margin() + 2.0 * drift;
        if (2.0 * std::sqrt(moved2) <= m_skin || 2.0 * drift + t * reach_y <= m_skin) {
            return false;
        }
    }
    m_cells.build(fibers);
    m_built_x = X.x;
    m_built_y = X.y;
    m_built_z = X.z;
    m_since_rebuild = 0.0;
    // The minimum image of a listed pair cannot change before the next rebuild if its midpoint
    // separation (at most the cell list's reach, plus the skin by then) stays under half the
    // box; in smaller boxes every cell-list pair is evaluated every step.
    const double reach = m_cells.reach() + m_skin;
    m_verlet_active = 2.0 * reach < std::min(m_box[0], m_box[2]);
    ++m_rebuilds;
    return true;
}

void Interactions::NeighbourList::clear() {
    point_a.clear();
    point_b.clear();
    shift_x.clear();
    shift_z.clear();
}

void Interactions::NeighbourList::push(int a, int b, double sx, double sz) {
    point_a.push_back(a);
    point_b.push_back(b);
    shift_x.push_back(sx);
    shift_z.push_back(sz);
}

void Interactions::NeighbourList::append(const NeighbourList& other) {
    point_a.insert(point_a.end(), other.point_a.begin(), other.point_a.end());
    point_b.insert(point_b.end(), other.point_b.begin(), other.point_b.end());
    shift_x.insert(shift_x.end(), other.shift_x.begin(), other.shift_x.end());
    shift_z.insert(shift_z.end(), other.shift_z.begin(), other.shift_z.end());
}

namespace {

/// The relative tolerance of the exact kernel's test of a closest point at a start node
/// (evaluate_pair), and the absolute margin (L, times the step's length) beyond it from which
/// drop_start_nodes() decides that test from the block kernel's closest points: far above
/// the round-off of the two (about 1e-15 L in a box of a few L).
constexpr double start_node_tolerance = 1e-9;
constexpr double start_node_margin = 1e-9;

} // namespace

// Out of line on purpose: the one instance of the exact kernel for the steps that rebuild and
// those that do not, so that both give the same bits whatever the compiler contracts.
[[gnu::noinline]] bool Interactions::evaluate_pair(const FiberSet& fibers, int point_a, int point_b,
                                                   const Vec3& shift, Candidate& c) const {
    const int np = fibers.points_per_fiber();
    const int last = np - 2;
    const auto& X = fibers.position;
    const auto ia = static_cast<std::size_t>(point_a);
    const auto ib = static_cast<std::size_t>(point_b);
    c.fiber_a = point_a / np;
    c.segment_a = point_a - c.fiber_a * np;
    c.fiber_b = point_b / np;
    c.segment_b = point_b - c.fiber_b * np;
    c.shift = shift;
    const Vec3 a0 = X.get(ia);
    const Vec3 a1 = X.get(ia + 1);
    const Vec3 b0 = X.get(ib) + shift;
    const Vec3 b1 = X.get(ib + 1) + shift;
    const SegmentClosestPoints g = closest_points(a0, a1, b0, b1);
    if (!(g.distance < m_range)) {
        return false;
    }
    // One contact per local minimum of the fiber-fiber distance. A closest point at a
    // segment's far node belongs to the next segment (which sees it at its start).
    if ((g.s == 1.0 && c.segment_a < last) || (g.t == 1.0 && c.segment_b < last)) {
        return false;
    }
    // A closest point at a start node is a local minimum only if the distance does not fall
    // into the previous segment: d|r|^2 = 2 r . dP_a = -2 r . dP_b (KKT of the convex distance
    // on the neighbouring segment pair). The tolerance admits minima rounded onto the node;
    // the duplicate they may create is merged in select_contacts().
    const double tol = start_node_tolerance;
    if (g.s == 0.0 && c.segment_a > 0) {
        const Vec3 step = X.get(ia - 1) - a0;
        if (!(dot(g.separation, step) >= -tol * g.distance * norm(step))) {
            return false;
        }
    }
    if (g.t == 0.0 && c.segment_b > 0) {
        const Vec3 step = X.get(ib - 1) + shift - b0;
        if (!(dot(g.separation, step) <= tol * g.distance * norm(step))) {
            return false;
        }
    }
    // Parallel segments touching only end to end: the flat minimum there is covered by the
    // overlapping segment pairs, unless both points are free fiber ends.
    if (g.parallel && g.overlap <= 0.0) {
        const bool end_a = (g.s == 0.0 && c.segment_a == 0) || (g.s == 1.0 && c.segment_a == last);
        const bool end_b = (g.t == 0.0 && c.segment_b == 0) || (g.t == 1.0 && c.segment_b == last);
        if (!(end_a && end_b)) {
            return false;
        }
    }
    c.s = g.s;
    c.t = g.t;
    c.distance = g.distance;
    c.sin_angle = g.sin_angle;
    c.overlap = g.overlap;
    c.parallel = g.parallel;
    c.separation = g.separation;
    return true;
}

namespace {

/// The branch-free squared distances of `size` segment pairs (first points pa, pb; shifts sx,
/// sz added to b in x and z) into distance2, and the node flags and closest points of
/// block_distances_squared into node_flags, block_s and block_t (pair_block values each).
/// The end points are gathered by scalar loads: the vectoriser's gather instructions made the
/// interactions about 3 % slower on the development machine's AVX-512 (bench_interactions).
[[gnu::optimize("no-tree-vectorize")]] void
block_distances(const PointArrays& X, const int* pa, const int* pb, const double* sx,
                const double* sz, int size, PairBlockEnds& e, double* distance2, double* node_flags,
                double* block_s, double* block_t) {
    const double* xs = X.x.data();
    const double* ys = X.y.data();
    const double* zs = X.z.data();
    for (int j = 0; j < size; ++j) {
        const int a = pa[j];
        const int b = pb[j];
        e.a0x[j] = xs[a];
        e.a0y[j] = ys[a];
        e.a0z[j] = zs[a];
        e.a1x[j] = xs[a + 1];
        e.a1y[j] = ys[a + 1];
        e.a1z[j] = zs[a + 1];
        e.b0x[j] = xs[b] + sx[j];
        e.b0y[j] = ys[b];
        e.b0z[j] = zs[b] + sz[j];
        e.b1x[j] = xs[b + 1] + sx[j];
        e.b1y[j] = ys[b + 1];
        e.b1z[j] = zs[b + 1] + sz[j];
    }
    e.pad(size);
    block_distances_squared(e, size, distance2, node_flags, block_s, block_t);
}

/// The positions j in [0, size) with distance2[j] below `below2` (or NaN), in order, into
/// `index`; returns their number. Branch free: most pairs of a block are beyond the range,
/// in no predictable pattern.
int select_below(const double* distance2, int size, double below2, int* index) {
    int count = 0;
    for (int j = 0; j < size; ++j) {
        index[count] = j;
        count += !(distance2[j] >= below2) ? 1 : 0;
    }
    return count;
}

/// As select_below, without the pairs that the exact kernel would reject because their closest
/// point is the far node of a segment that is not its fiber's last (that node belongs to the
/// next segment): node_flags from block_distances_squared, inner[p] = 1 if point p starts a
/// segment with a successor on its fiber.
int select_for_exact(const double* distance2, const double* node_flags, const int* pa,
                     const int* pb, const unsigned char* inner, int size, double below2,
                     int* index) {
    int count = 0;
    for (int j = 0; j < size; ++j) {
        const int flags = static_cast<int>(node_flags[j]);
        const int far_inner = (((flags & s_is_one_flag) != 0 ? 1 : 0) & inner[pa[j]]) |
                              (((flags & t_is_one_flag) != 0 ? 1 : 0) & inner[pb[j]]);
        index[count] = j;
        count += (!(distance2[j] >= below2) ? 1 : 0) & (far_inner ^ 1);
    }
    return count;
}

/// Of the pairs close[0, count) of a block, drops those whose closest point the block kernel
/// makes certain to be a segment's start node (node_flags) where the distance falls into the
/// previous segment of the fiber beyond start_node_margin: the exact kernel rejects them (a
/// closest point at a start node is a local minimum only if the distance does not fall into
/// the previous segment, evaluate_pair), and they are most of its calls in a dense
/// suspension. The test is the exact kernel's on the block kernel's closest points, which
/// equal its own up to round-off where the flag is certain, with the distance replaced by
/// `reach` (at least every close pair's distance: a stricter test) and squared, without a
/// root. first[p] = 1 if point p is its fiber's first. Returns the count kept, in order.
int drop_start_nodes(const PointArrays& X, const PairBlockEnds& e, const double* node_flags,
                     const double* block_s, const double* block_t, const int* pa, const int* pb,
                     const double* sx, const double* sz, const unsigned char* first, double reach,
                     int* close, int count) {
    const double bound = start_node_tolerance * reach + start_node_margin;
    const double bound2 = bound * bound;
    int kept = 0;
    for (int k = 0; k < count; ++k) {
        const int j = close[k];
        const int flags = static_cast<int>(node_flags[j]);
        bool drop = false;
        if ((flags & (s_is_zero_flag | t_is_zero_flag)) != 0) {
            const Vec3 a0{e.a0x[j], e.a0y[j], e.a0z[j]};
            const Vec3 a1{e.a1x[j], e.a1y[j], e.a1z[j]};
            const Vec3 b0{e.b0x[j], e.b0y[j], e.b0z[j]};
            const Vec3 b1{e.b1x[j], e.b1y[j], e.b1z[j]};
            const Vec3 separation = (a0 + block_s[j] * (a1 - a0)) - (b0 + block_t[j] * (b1 - b0));
            const auto a = static_cast<std::size_t>(pa[j]);
            const auto b = static_cast<std::size_t>(pb[j]);
            if ((flags & s_is_zero_flag) != 0 && first[a] == 0) {
                // The exact kernel keeps the pair only if dot >= -tol |P_a - P_b| |step|.
                const Vec3 step = X.get(a - 1) - a0;
                const double along = dot(separation, step);
                drop = along < 0.0 && along * along > bound2 * dot(step, step);
            }
            if (!drop && (flags & t_is_zero_flag) != 0 && first[b] == 0) {
                // ... and, at b's start node, only if dot <= tol |P_a - P_b| |step|.
                const Vec3 step = X.get(b - 1) + Vec3{sx[j], 0.0, sz[j]} - b0;
                const double along = dot(separation, step);
                drop = along > 0.0 && along * along > bound2 * dot(step, step);
            }
        }
        close[kept] = j;
        kept += drop ? 0 : 1;
    }
    return kept;
}

} // namespace

void Interactions::evaluate_candidates(const FiberSet& fibers, bool rebuilt) {
    const bool from_cells = rebuilt || !m_verlet_active;
    const bool build_list = rebuilt && m_verlet_active;
    // Early rejection by the branch-free distance (block_distances_squared, PairDistance.hpp,
    // vectorised over a block of pairs); the exact kernel decides the pairs below its
    // threshold, except those whose closest point it would put on a far node that belongs to
    // the next segment. Its margin (far above the round-off of the two kernels) keeps the
    // exact result unchanged.
    const double margin = pair_margin();
    const double exact_reach = m_range + margin;
    const double exact_below2 = exact_reach * exact_reach;
    const double list_range = m_range + m_skin + margin;
    const double list_below2 = list_range * list_range;
    const int np = fibers.points_per_fiber();
    const int per_fiber = np - 1;
    const auto& cell_pairs = m_cells.pairs();
    const int count = static_cast<int>(from_cells ? cell_pairs.size() : m_verlet.size());
    const auto& X = fibers.position;
    const int nthreads = omp_get_max_threads();
    if (static_cast<int>(m_thread_candidates.size()) < nthreads) {
        m_thread_candidates.resize(nthreads);
        m_thread_verlet.resize(nthreads);
    }
    for (int t = 0; t < nthreads; ++t) {
        m_thread_candidates[t].clear();
        m_thread_verlet[t].clear();
    }
    const int blocks = (count + pair_block - 1) / pair_block;
    // Shared over ranks: this rank's contiguous run of the blocks (share_pairs).
    const bool shared = m_pair_ranks != nullptr && m_pair_ranks->size() > 1;
    const int ranks = shared ? m_pair_ranks->size() : 1;
    const int me = shared ? m_pair_ranks->rank() : 0;
    const int block_begin = static_cast<int>(static_cast<long>(blocks) * me / ranks);
    const int block_end = static_cast<int>(static_cast<long>(blocks) * (me + 1) / ranks);
    if (m_inner_segment.size() != fibers.total_points() || m_inner_points_per_fiber != np) {
        m_inner_points_per_fiber = np;
        m_inner_segment.assign(fibers.total_points(), 0);
        m_first_point.assign(fibers.total_points(), 0);
        for (std::size_t p = 0; p < m_inner_segment.size(); ++p) {
            m_inner_segment[p] = static_cast<int>(p % static_cast<std::size_t>(np)) < np - 2;
            m_first_point[p] = p % static_cast<std::size_t>(np) == 0 ? 1 : 0;
        }
    }
    const unsigned char* inner = m_inner_segment.data();
    const unsigned char* first = m_first_point.data();
#pragma omp parallel
    {
        auto& kept = m_thread_candidates[omp_get_thread_num()];
        auto& near = m_thread_verlet[omp_get_thread_num()];
        PairBlockEnds ends{}; // value-initialised: every lane defined before a partial block
        alignas(64) int block_a[pair_block];
        alignas(64) int block_b[pair_block];
        alignas(64) double block_sx[pair_block];
        alignas(64) double block_sz[pair_block];
        alignas(64) double distance2[pair_block];
        alignas(64) double node_flags[pair_block];
        alignas(64) double block_s[pair_block];
        alignas(64) double block_t[pair_block];
        alignas(64) int listed[pair_block];
        alignas(64) int close[pair_block];
#pragma omp for schedule(static)
        for (int q = block_begin; q < block_end; ++q) {
            const int begin = q * pair_block;
            const int size = std::min(pair_block, count - begin);
            const int* pa = block_a;
            const int* pb = block_b;
            const double* sx = block_sx;
            const double* sz = block_sz;
            if (!from_cells) {
                pa = m_verlet.point_a.data() + begin;
                pb = m_verlet.point_b.data() + begin;
                sx = m_verlet.shift_x.data() + begin;
                sz = m_verlet.shift_z.data() + begin;
            } else {
                for (int j = 0; j < size; ++j) {
                    const SegmentPair& pair =
                        cell_pairs[static_cast<std::size_t>(begin) + static_cast<std::size_t>(j)];
                    // Segment k of fiber f starts at point f N_p + k = id + f.
                    const int a = pair.first + pair.first / per_fiber;
                    const int b = pair.second + pair.second / per_fiber;
                    const auto ua = static_cast<std::size_t>(a);
                    const auto ub = static_cast<std::size_t>(b);
                    const Vec3 shift = m_cells.image_shift(0.5 * (X.get(ua) + X.get(ua + 1)),
                                                           0.5 * (X.get(ub) + X.get(ub + 1)));
                    block_a[j] = a;
                    block_b[j] = b;
                    block_sx[j] = shift.x;
                    block_sz[j] = shift.z;
                }
            }
            block_distances(X, pa, pb, sx, sz, size, ends, distance2, node_flags, block_s, block_t);
            if (build_list) {
                const int n_listed = select_below(distance2, size, list_below2, listed);
                for (int k = 0; k < n_listed; ++k) {
                    const int j = listed[k];
                    near.push(pa[j], pb[j], sx[j], sz[j]);
                }
            }
            const int n_close = drop_start_nodes(
                X, ends, node_flags, block_s, block_t, pa, pb, sx, sz, first, exact_reach, close,
                select_for_exact(distance2, node_flags, pa, pb, inner, size, exact_below2, close));
            for (int k = 0; k < n_close; ++k) {
                const int j = close[k];
                Candidate c;
                if (evaluate_pair(fibers, pa[j], pb[j], Vec3{sx[j], 0.0, sz[j]}, c)) {
                    kept.push_back(c);
                }
            }
        }
    }
    // Static schedule: the thread buffers in thread order give the order of the pairs, which
    // between rebuilds is the Verlet list's, sorted by the key of select_contacts(); after a
    // rebuild it is the cell list's, and select_contacts() sorts.
    m_candidates.clear();
    for (int t = 0; t < nthreads; ++t) {
        m_candidates.insert(m_candidates.end(), m_thread_candidates[t].begin(),
                            m_thread_candidates[t].end());
    }
    if (shared) {
        // Every rank's candidates in rank order: the blocks' order, the serial one.
        gather_shared_pairs(build_list);
    }
    if (build_list) {
        sort_verlet_list(fibers);
    }
}

namespace {

/// Doubles per candidate and per list entry as gather_shared_pairs packs them (the ints and
/// the flag are exact in doubles).
constexpr int candidate_doubles = 16;
constexpr int entry_doubles = 4;

} // namespace

void Interactions::gather_shared_pairs(bool list) {
    const PairRanks& ranks = *m_pair_ranks;
    const int size = ranks.size();
    const auto usize = static_cast<std::size_t>(size);
    std::size_t entries = 0;
    for (const NeighbourList& part : m_thread_verlet) {
        entries += part.size();
    }
    // Every rank's two counts first, so that the gathers below know them.
    m_share_counts.assign(usize, 2);
    const double mine[2] = {static_cast<double>(m_candidates.size()),
                            list ? static_cast<double>(entries) : 0.0};
    ranks.all_gather(mine, m_share_counts, m_share_sizes);

    m_share_send.clear();
    for (const Candidate& c : m_candidates) {
        const double packed[candidate_doubles] = {static_cast<double>(c.fiber_a),
                                                  static_cast<double>(c.fiber_b),
                                                  static_cast<double>(c.segment_a),
                                                  static_cast<double>(c.segment_b),
                                                  c.s,
                                                  c.t,
                                                  c.distance,
                                                  c.sin_angle,
                                                  c.overlap,
                                                  c.parallel ? 1.0 : 0.0,
                                                  c.separation.x,
                                                  c.separation.y,
                                                  c.separation.z,
                                                  c.shift.x,
                                                  c.shift.y,
                                                  c.shift.z};
        m_share_send.insert(m_share_send.end(), packed, packed + candidate_doubles);
    }
    for (std::size_t r = 0; r < usize; ++r) {
        m_share_counts[r] = candidate_doubles * static_cast<int>(m_share_sizes[2 * r]);
    }
    ranks.all_gather(m_share_send, m_share_counts, m_share_all);
    const std::size_t total = m_share_all.size() / candidate_doubles;
    m_candidates.resize(total);
    for (std::size_t k = 0; k < total; ++k) {
        const double* v = m_share_all.data() + k * candidate_doubles;
        Candidate& c = m_candidates[k];
        c.fiber_a = static_cast<int>(v[0]);
        c.fiber_b = static_cast<int>(v[1]);
        c.segment_a = static_cast<int>(v[2]);
        c.segment_b = static_cast<int>(v[3]);
        c.s = v[4];
        c.t = v[5];
        c.distance = v[6];
        c.sin_angle = v[7];
        c.overlap = v[8];
        c.parallel = v[9] != 0.0;
        c.separation = Vec3{v[10], v[11], v[12]};
        c.shift = Vec3{v[13], v[14], v[15]};
    }
    if (!list) {
        return;
    }
    // The new list's entries of every rank, into the first thread's part (sort_verlet_list
    // sorts them by their unique key, so their order does not matter).
    m_share_send.clear();
    for (const NeighbourList& part : m_thread_verlet) {
        for (std::size_t k = 0; k < part.size(); ++k) {
            const double packed[entry_doubles] = {static_cast<double>(part.point_a[k]),
                                                  static_cast<double>(part.point_b[k]),
                                                  part.shift_x[k], part.shift_z[k]};
            m_share_send.insert(m_share_send.end(), packed, packed + entry_doubles);
        }
    }
    for (std::size_t r = 0; r < usize; ++r) {
        m_share_counts[r] = entry_doubles * static_cast<int>(m_share_sizes[2 * r + 1]);
    }
    ranks.all_gather(m_share_send, m_share_counts, m_share_all);
    for (NeighbourList& part : m_thread_verlet) {
        part.clear();
    }
    NeighbourList& first = m_thread_verlet.front();
    for (std::size_t k = 0; k < m_share_all.size(); k += entry_doubles) {
        first.push(static_cast<int>(m_share_all[k]), static_cast<int>(m_share_all[k + 1]),
                   m_share_all[k + 2], m_share_all[k + 3]);
    }
}

void Interactions::sort_verlet_list(const FiberSet& fibers) {
    // In the key order of the contacts, (fiber a, fiber b, segment a, segment b): the steps
    // between rebuilds then read the positions of a fiber by fiber and those of b from a few
    // nearby fibers, and their candidates come out already sorted. A counting sort by fiber a,
    // then a sort of each fiber's few pairs.
    const int np = fibers.points_per_fiber();
    const int nfib = fibers.count();
    const int nthreads = static_cast<int>(m_thread_verlet.size());
    m_fiber_offset.assign(static_cast<std::size_t>(nfib) + 1, 0);
    for (int t = 0; t < nthreads; ++t) {
        for (const int a : m_thread_verlet[t].point_a) {
            ++m_fiber_offset[static_cast<std::size_t>(a / np) + 1];
        }
    }
    for (int f = 0; f < nfib; ++f) {
        m_fiber_offset[f + 1] += m_fiber_offset[f];
    }
    const std::size_t total = m_fiber_offset[static_cast<std::size_t>(nfib)];
    m_list_entries.resize(total);
    for (int t = 0; t < nthreads; ++t) {
        const NeighbourList& part = m_thread_verlet[t];
        for (std::size_t k = 0; k < part.size(); ++k) {
            const std::size_t e = m_fiber_offset[static_cast<std::size_t>(part.point_a[k] / np)]++;
            m_list_entries[e] = {part.point_b[k] / np, part.point_a[k], part.point_b[k],
                                 part.shift_x[k], part.shift_z[k]};
        }
    }
    // m_fiber_offset[f] is now the end of fiber f's pairs, the start of fiber f + 1's.
    std::size_t begin = 0;
    for (int f = 0; f < nfib; ++f) {
        const std::size_t end = m_fiber_offset[static_cast<std::size_t>(f)];
        std::sort(m_list_entries.begin() + static_cast<std::ptrdiff_t>(begin),
                  m_list_entries.begin() + static_cast<std::ptrdiff_t>(end),
                  [](const ListEntry& p, const ListEntry& q) {
                      if (p.fiber_b != q.fiber_b) {
                          return p.fiber_b < q.fiber_b;
                      }
                      return p.point_a != q.point_a ? p.point_a < q.point_a : p.point_b < q.point_b;
                  });
        begin = end;
    }
    m_verlet.clear();
    for (const ListEntry& entry : m_list_entries) {
        m_verlet.push(entry.point_a, entry.point_b, entry.shift_x, entry.shift_z);
    }
}

void Interactions::select_contacts() {
    m_selected.resize(m_candidates.size());
    for (std::size_t k = 0; k < m_candidates.size(); ++k) {
        m_selected[k] = static_cast<int>(k);
    }
    // Group by fiber pair; the key is unique, so the order does not depend on the threads.
    // Between rebuilds the candidates come in this order already (the Verlet list's).
    const auto before = [this](int p, int q) {
        const Candidate& a = m_candidates[p];
        const Candidate& b = m_candidates[q];
        if (a.fiber_a != b.fiber_a) {
            return a.fiber_a < b.fiber_a;
        }
        if (a.fiber_b != b.fiber_b) {
            return a.fiber_b < b.fiber_b;
        }
        if (a.segment_a != b.segment_a) {
            return a.segment_a < b.segment_a;
        }
        return a.segment_b < b.segment_b;
    };
    if (!std::is_sorted(m_selected.begin(), m_selected.end(), before)) {
        std::sort(m_selected.begin(), m_selected.end(), before);
    }
    // Merge minima that are one contact: a minimum at a node seen from both of its segments,
    // and the two minima a slight kink at a node splits one contact into (a point off a kinked
    // node has a minimum on each segment, about half the kink angle in segments from the node;
    // found in the crossing-fiber test). Two distinct contacts between the same two fibers are
    // at least about d (one segment at AR 16) apart on both, so minima closer than half a
    // segment on both fibers are one contact: keep the deeper.
    constexpr double same_place = 0.5; // in segments
    std::size_t out = 0;
    std::size_t group = 0;
    for (std::size_t k = 0; k < m_selected.size(); ++k) {
        const Candidate& c = m_candidates[m_selected[k]];
        if (out > 0) {
            const Candidate& g = m_candidates[m_selected[group]];
            if (g.fiber_a != c.fiber_a || g.fiber_b != c.fiber_b) {
                group = out;
            }
        }
        bool duplicate = false;
        for (std::size_t q = group; q < out && !duplicate; ++q) {
            const Candidate& o = m_candidates[m_selected[q]];
            duplicate = std::abs(o.segment_a + o.s - c.segment_a - c.s) < same_place &&
                        std::abs(o.segment_b + o.t - c.segment_b - c.t) < same_place;
            if (duplicate && c.distance < o.distance) {
                m_selected[q] = m_selected[k];
            }
        }
        if (!duplicate) {
            m_selected[out++] = m_selected[k];
        }
    }
    m_selected.resize(out);
}

void Interactions::match_history(double ds) {
    // A contact keeps its spring while it lasts, also when its closest point moves to a
    // neighbouring segment pair: match it to the nearest record of the same fiber pair
    // within one segment on both fibers (a contact moves far less than ds per step).
    // The contacts and the records are both sorted by fiber pair: one cursor walks the records.
    m_matched.assign(m_selected.size(), -1);
    m_history_used.assign(m_history.size(), 0);
    const auto pair_before = [](const ContactRecord& r, const Candidate& key) {
        return r.fiber_a != key.fiber_a ? r.fiber_a < key.fiber_a : r.fiber_b < key.fiber_b;
    };
    std::size_t lower = 0;
    for (std::size_t k = 0; k < m_selected.size(); ++k) {
        const Candidate& c = m_candidates[m_selected[k]];
        const double delta = c.distance - m_diameter - m_roughness;
        if (delta >= 0.0) {
            continue;
        }
        while (lower < m_history.size() && pair_before(m_history[lower], c)) {
            ++lower;
        }
        const double la = (c.segment_a + c.s) * ds;
        const double lb = (c.segment_b + c.t) * ds;
        double best = std::numeric_limits<double>::infinity();
        int best_index = -1;
        for (std::size_t index = lower;
             index < m_history.size() && m_history[index].fiber_a == c.fiber_a &&
             m_history[index].fiber_b == c.fiber_b;
             ++index) {
            const ContactRecord& record = m_history[index];
            const double da = std::abs(record.location_a - la);
            const double db = std::abs(record.location_b - lb);
            if (!m_history_used[index] && da <= ds && db <= ds && da + db < best) {
                best = da + db;
                best_index = static_cast<int>(index);
            }
        }
        if (best_index >= 0) {
            m_history_used[static_cast<std::size_t>(best_index)] = 1;
            m_matched[k] = best_index;
        }
    }
}

void Interactions::evaluate_contacts(const FiberSet& fibers, const PointArrays& lub_velocity,
                                     double dt) {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    const int nfib = fibers.count();
    m_centers.resize(static_cast<std::size_t>(nfib));
#pragma omp parallel for schedule(static)
    for (int f = 0; f < nfib; ++f) {
        m_centers[f] = fibers.center(f);
    }
    const std::size_t n = m_selected.size();
    m_pairs.resize(n);
    m_splits.resize(n);
    m_new_records.resize(n);
    m_record_valid.assign(n, 0);
    const auto& V = fibers.velocity;
    const auto& X = fibers.position;
    const int count = static_cast<int>(n);
    // Pass 1: geometry and lubrication coefficient of every contact.
#pragma omp parallel for schedule(static)
    for (int k = 0; k < count; ++k) {
        const Candidate& c = m_candidates[m_selected[k]];
        Split& split = m_splits[k];
        split.a0 = fibers.index(c.fiber_a, c.segment_a);
        split.a1 = split.a0 + 1;
        split.b0 = fibers.index(c.fiber_b, c.segment_b);
        split.b1 = split.b0 + 1;
        split.s = c.s;
        split.t = c.t;
        if (c.distance > 1e-12 * m_diameter) {
            split.normal = c.separation / c.distance;
        } else {
            const Vec3 u = X.get(split.a1) - X.get(split.a0);
            const Vec3 v = X.get(split.b1) - X.get(split.b0);
            const Vec3 w = cross(u, v);
            split.normal = norm(w) > 1e-12 * norm(u) * norm(v) ? w / norm(w) : any_normal(u);
        }
        const double length = c.parallel ? c.overlap : ds;
        split.damping = m_lubrication.correction(c.distance - m_diameter, c.sin_angle, length);
    }
    // Pass 2 (serial, fixed order): the lubrication load of each point,
    // Lambda_p = sum over its pairs of (split weight x damping coefficient).
    // Only the points of this step's pairs are non-zero: they are set to zero again after use.
    if (m_point_damping.size() != fibers.total_points()) {
        m_point_damping.assign(fibers.total_points(), 0.0);
    }
    for (const Split& sp : m_splits) {
        if (sp.damping > 0.0) {
            m_point_damping[sp.a0] += (1.0 - sp.s) * sp.damping;
            m_point_damping[sp.a1] += sp.s * sp.damping;
            m_point_damping[sp.b0] += (1.0 - sp.t) * sp.damping;
            m_point_damping[sp.b1] += sp.t * sp.damping;
        }
    }
    // Pass 3: forces.
#pragma omp parallel for schedule(static)
    for (int k = 0; k < count; ++k) {
        const Candidate& c = m_candidates[m_selected[k]];
        Split& split = m_splits[k];
        const double s = c.s;
        const double t = c.t;
        const Vec3 normal = split.normal;
        const double gap = c.distance - m_diameter;
        const double delta = gap - m_roughness;

        // Lubrication, implicit per pair. A point of mass m_p (its length share) shared by
        // several lubricated pairs gives each the part m_p w C / Lambda_p of its mass (w the
        // split weight, C the pair's coefficient): exact for one pair, for several dampers on
        // one point and for parallel fibers moving as a whole. With the pair's inverse
        // effective mass m^-1 = sum_p w_p^2 / (m_p w_p C / Lambda_p), the new relative normal
        // velocity is hdot = hdot_pred / (1 + C dt m^-1), and the force -C hdot never reverses
        // the approach however large C dt is (docs/interactions.md).
        Vec3 lubrication;
        const double coefficient = split.damping;
        if (coefficient > 0.0) {
            const auto part = [&](std::size_t p, int point, double w) {
                const double mass = m_point_mass.empty()
                                        ? length_share(point, np, ds)
                                        : m_point_mass[static_cast<std::size_t>(point)];
                return w * m_point_damping[p] / mass;
            };
            const double c_dt_inv_mass =
                dt * (part(split.a0, c.segment_a, 1.0 - s) + part(split.a1, c.segment_a + 1, s) +
                      part(split.b0, c.segment_b, 1.0 - t) + part(split.b1, c.segment_b + 1, t));
            const Vec3 va = (1.0 - s) * lub_velocity.get(split.a0) + s * lub_velocity.get(split.a1);
            const Vec3 vb = (1.0 - t) * lub_velocity.get(split.b0) + t * lub_velocity.get(split.b1);
            const double hdot = dot(va - vb, normal);
            lubrication = (-coefficient * hdot / (1.0 + c_dt_inv_mass)) * normal;
        }

        // Contact: Hertz normal force and a Cundall-Strack tangential spring capped by Coulomb.
        Vec3 contact;
        double fn = 0.0;
        double ft = 0.0;
        double mu = 0.0;
        double limit = 0.0;
        const bool in_contact = delta < 0.0;
        if (in_contact) {
            fn = m_normal.force(delta);
            const Vec3* old_spring = m_matched[k] >= 0
                                         ? &m_history[static_cast<std::size_t>(m_matched[k])].spring
                                         : nullptr;
            const Vec3 va = (1.0 - s) * V.get(split.a0) + s * V.get(split.a1);
            const Vec3 vb = (1.0 - t) * V.get(split.b0) + t * V.get(split.b1);
            const FrictionLaw::Coulomb coulomb = m_friction.coulomb(fn);
            const auto [tangential, spring] = m_tangential.evaluate(
                old_spring, normal, va - vb, dt, m_normal.stiffness(delta), coulomb.limit);
            ft = norm(tangential);
            mu = m_friction.kind == FrictionLaw::Kind::none ? 0.0 : coulomb.mu;
            limit = coulomb.limit;
            contact = fn * normal + tangential;
            m_new_records[k] = {c.fiber_a, c.fiber_b, (c.segment_a + s) * ds,
                                (c.segment_b + t) * ds, spring};
            m_record_valid[k] = 1;
        }
        split.force = contact + lubrication;

        Vec3 branch = m_centers[c.fiber_a] - m_centers[c.fiber_b];
        branch.x -= m_box[0] * round_half_away(branch.x / m_box[0]);
        branch.z -= m_box[2] * round_half_away(branch.z / m_box[2]);
        m_pairs[k] = PairForce{c.fiber_a,   c.fiber_b, contact,
                               lubrication, branch,    fn,
                               ft,          mu,        in_contact ? -delta / m_diameter : 0.0,
                               in_contact,  limit};
    }
    for (const Split& sp : m_splits) {
        m_point_damping[sp.a0] = 0.0;
        m_point_damping[sp.a1] = 0.0;
        m_point_damping[sp.b0] = 0.0;
        m_point_damping[sp.b1] = 0.0;
    }
    // Keep the springs of the contacts that are still active; the others are forgotten.
    std::size_t out = 0;
    for (std::size_t k = 0; k < n; ++k) {
        if (m_record_valid[k]) {
            m_new_records[out++] = m_new_records[k];
        }
    }
    m_new_records.resize(out);
    std::swap(m_history, m_new_records);
}

void Interactions::add_to_points(FiberSet& fibers) const {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    auto& F = fibers.interaction_force;
    // Serial, in the contacts' fixed order: sums independent of the thread count.
    for (const Split& sp : m_splits) {
        const auto share = [&](std::size_t index) {
            return length_share(static_cast<int>(index % static_cast<std::size_t>(np)), np, ds);
        };
        F.add(sp.a0, ((1.0 - sp.s) / share(sp.a0)) * sp.force);
        F.add(sp.a1, (sp.s / share(sp.a1)) * sp.force);
        F.add(sp.b0, (-(1.0 - sp.t) / share(sp.b0)) * sp.force);
        F.add(sp.b1, (-sp.t / share(sp.b1)) * sp.force);
    }
}

void Interactions::add_wall_forces(FiberSet& fibers) {
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    const double ly = m_box[1];
    const auto& Y = fibers.position.y;
    auto& Fy = fibers.interaction_force.y;
    const int total = static_cast<int>(fibers.total_points());
    double closest = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(min : closest)
    for (int p = 0; p < total; ++p) {
        const double bottom = Y[p];
        const double top = ly - Y[p];
        closest = std::min(closest, std::min(bottom, top));
        // The Morse force is a total force on the point: divide by its length share.
        const double force = m_wall.force(bottom) - m_wall.force(top);
        if (force != 0.0) {
            Fy[p] += force / length_share(p % np, np, ds);
        }
    }
    m_min_wall_distance = closest;
}

InteractionDiagnostics Interactions::diagnostics() const {
    InteractionDiagnostics d;
    double mu_sum = 0.0;
    double fn_sum = 0.0;
    double ft_sum = 0.0;
    double limit_sum = 0.0;
    int sliding = 0;
    for (const PairForce& p : m_pairs) {
        if (p.in_contact) {
            ++d.contacts;
            mu_sum += p.mu;
            fn_sum += p.normal_force;
            ft_sum += p.tangential_force;
            limit_sum += p.traction_limit;
            // The spring law puts a slipping contact's force on the limit to round-off.
            if (p.traction_limit > 0.0 && p.tangential_force >= (1.0 - 1e-9) * p.traction_limit) {
                ++sliding;
            }
            d.max_overlap = std::max(d.max_overlap, p.overlap);
        }
    }
    d.pairs = static_cast<int>(m_pairs.size());
    d.mu_avg = d.contacts > 0 ? mu_sum / d.contacts : 0.0;
    d.friction_ratio = fn_sum > 0.0 ? ft_sum / fn_sum : 0.0;
    d.mu_load = fn_sum > 0.0 ? limit_sum / fn_sum : 0.0;
    d.sliding_fraction = d.contacts > 0 ? static_cast<double>(sliding) / d.contacts : 0.0;
    d.contacts_per_fiber = m_fiber_count > 0 ? 2.0 * d.contacts / m_fiber_count : 0.0;
    d.min_wall_distance = m_min_wall_distance;
    return d;
}

} // namespace fibershear
