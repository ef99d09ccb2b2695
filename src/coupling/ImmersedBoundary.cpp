#include "coupling/ImmersedBoundary.hpp"

#include "core/Error.hpp"
#include "coupling/DeltaKernel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace fibershear {

namespace {

/// floor(x) as an int, for |x| < 2^31 (the cell of a point, in grid spacings): two
/// conversions and a comparison, cheaper than std::floor without SSE4.1.
inline int floor_int(double x) {
    const int t = static_cast<int>(x); // toward zero
    return static_cast<double>(t) > x ? t - 1 : t;
}

/// A cell index wrapped into [0, n) without an integer division (the costliest operation of
/// the loops here): i - n floor(i / n), with the round-off of i / n at multiples of n
/// corrected.
inline int wrap_cell(int i, int n, double inv_n) {
    int w = i - n * floor_int(i * inv_n);
    if (w >= n) {
        w -= n;
    } else if (w < 0) {
        w += n;
    }
    return w;
}

/// A point's PointStencil; with Slope also the kernel's derivative ratios a / sqrt(1 - 3 a^2)
/// at offset 1/2 of each direction (roma_stencil_derivative; the only offset whose
/// derivatives the rotation and the rotlets take: d/dx of v and w, d/dy of u and w, d/dz of
/// u and v). coord: the point in grid spacings. Per direction one cell f = floor(coord) and
/// fraction t = coord - f serve both offsets: at offset 1/2 the nearest index is f and
/// a = t - 1/2; at offset 0 it is f (a = t) or f + 1 (a = t - 1). The weights are
/// roma_stencil's (DeltaKernel.hpp); in x and z the first index is wrapped into [-1, n - 2],
/// and the transfers wrap the rest of the triple (wrapped()).
template <bool Slope>
inline void point_stencil(const double coord[3], const int n[3], const double inv_n[3],
                          PointStencil& s, double* ratio) {
    constexpr double third = 1.0 / 3.0;
    for (int d = 0; d < 3; ++d) {
        const int f = floor_int(coord[d]);
        const double t = coord[d] - f;
        const bool upper = t >= 0.5;
        s.fraction[d] = t;
        if (d == 1) {
            s.first[d][0] = f + (upper ? 1 : 0) - 1;
            s.first[d][1] = f - 1;
        } else {
            const int w = wrap_cell(f, n[d], inv_n[d]);
            s.first[d][0] = (upper ? (w + 1 == n[d] ? 0 : w + 1) : w) - 1;
            s.first[d][1] = w - 1;
        }
        const double a[2] = {upper ? t - 1.0 : t, t - 0.5};
        for (int o = 0; o < 2; ++o) {
            const double root = std::sqrt(1.0 - 3.0 * a[o] * a[o]);
            s.middle[d][o] = (1.0 + root) * third;
            if constexpr (Slope) {
                if (o == 1) {
                    ratio[d] = a[o] / root;
                }
            }
        }
    }
}

/// The derivatives d(weight)/dr of the three weights at a derivative ratio q (point_stencil),
/// as roma_stencil_derivative forms them: the gradient of the kernel with respect to the
/// point's position, in grid units.
inline std::array<double, 3> slope_weights(double q) {
    return {0.5 * (q - 1.0), -q, 0.5 * (q + 1.0)};
}

/// The three weights of direction d, offset o of a stencil: roma_stencil's, from its middle
/// weight phi(a) and a (see PointStencil), bitwise as point_stencil forms them.
inline std::array<double, 3> stencil_weights(const PointStencil& s, int d, int o) {
    const double t = s.fraction[d];
    const double a = o == 1 ? t - 0.5 : (t >= 0.5 ? t - 1.0 : t);
    const double m = s.middle[d][o];
    return {0.5 * (1.0 - a - m), m, 0.5 * (1.0 + a - m)};
}

/// The three periodic indices of a stencil whose first index is in [-1, n - 2].
struct Triple {
    int i0, i1, i2;
};
inline Triple wrapped(int first, int n) {
    return {first < 0 ? n - 1 : first, first + 1, first + 2 == n ? 0 : first + 2};
}

/// Offset selector of each direction for a location: 0 on its own face direction, 1 else.
/// (StaggeredGrid::offset(Loc, d) == 0 ? 0 : 1, as a constant expression.)
template <Location Loc> constexpr int offset_choice(int d) {
    const bool on_face = (Loc == Location::FaceX && d == 0) || (Loc == Location::FaceY && d == 1) ||
                         (Loc == Location::FaceZ && d == 2);
    return on_face ? 0 : 1;
}

/// The value of the interpolant of one component (sum w_x w_y w_z u, summed along x, then y,
/// then z: the same value whatever gradient parts are asked for) and the parts of its gradient with
/// respect to the point's position in grid units that Gx, Gy, Gz ask for: (sum dw_x w_y w_z u, sum
/// w_x dw_y w_z u, sum w_x w_y dw_z u), from the derivative ratios of point_stencil (the directions
/// where the component sits at offset 1/2). One pass over the 27 values; the stencil is read into
/// locals first.
template <bool Gx, bool Gy, bool Gz, class View>
inline double gather_with_gradient(const View& field, const PointStencil& s, const double* ratio,
                                   Vec3& g) {
    constexpr Location Loc = View::location;
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    static_assert((!Gx || ox == 1) && (!Gy || oy == 1) && (!Gz || oz == 1),
                  "derivatives are kept at offset 1/2 only");
    const Triple ix = wrapped(s.first[0][ox], field.ni());
    const Triple iz = wrapped(s.first[2][oz], field.nk());
    const int kk[3] = {iz.i0, iz.i1, iz.i2};
    const int j0 = s.first[1][oy];
    const std::array<double, 3> wx = stencil_weights(s, 0, ox);
    const std::array<double, 3> wy = stencil_weights(s, 1, oy);
    const std::array<double, 3> wz = stencil_weights(s, 2, oz);
    const std::array<double, 3> dx = Gx ? slope_weights(ratio[0]) : std::array<double, 3>{};
    const std::array<double, 3> dy = Gy ? slope_weights(ratio[1]) : std::array<double, 3>{};
    const std::array<double, 3> dz = Gz ? slope_weights(ratio[2]) : std::array<double, 3>{};
    const double* data = field.data();
    const long sj = field.stride_j();
    double sum = 0.0;
    double gx = 0.0, gy = 0.0, gz = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double* plane = data + field.index(0, j0, kk[c]);
        double sum_y = 0.0, ax = 0.0, ay = 0.0;
        for (int b = 0; b < 3; ++b) {
            const double* row = plane + b * sj;
            const double u0 = row[ix.i0], u1 = row[ix.i1], u2 = row[ix.i2];
            const double along = wx[0] * u0 + wx[1] * u1 + wx[2] * u2;
            sum_y += wy[b] * along;
            if constexpr (Gx) {
                ax += wy[b] * (dx[0] * u0 + dx[1] * u1 + dx[2] * u2);
            }
            if constexpr (Gy) {
                ay += dy[b] * along;
            }
        }
        sum += wz[c] * sum_y;
        if constexpr (Gx) {
            gx += wz[c] * ax;
        }
        if constexpr (Gy) {
            gy += wz[c] * ay;
        }
        if constexpr (Gz) {
            gz += dz[c] * sum_y;
        }
    }
    g = Vec3{gx, gy, gz};
    return sum;
}

/// One velocity component's faces as scatter writes them: value (i, j, k) at
/// values[origin + i + j stride_j + k stride_k] (a Field's or a PredictionTarget's storage),
/// rows j_begin <= j < j_end only.
struct ScatterTarget {
    double* values;
    long origin, stride_j, stride_k;
    int ni, nk, j_begin, j_end;
    /// A slab's target (scatter's Windowed): the whole grid's z planes z_first ..
    /// z_first + z_count - 1 are the storage's planes 0 .. z_count - 1, nk the whole grid's.
    int z_first = 0;
    int z_count = 0;
};

/// The faces off the walls of a component: every row, v's without its first and last (the
/// walls, where the kernel of a point at least 1.5 h away has no weight anyway).
template <Location Loc> std::array<int, 2> rows_off_the_walls(int nj) {
    return Loc == Location::FaceY ? std::array<int, 2>{1, nj - 1} : std::array<int, 2>{0, nj};
}

template <class Layout> ScatterTarget scatter_target(double* values, const Layout& layout) {
    const std::array<int, 2> rows = rows_off_the_walls<Layout::location>(layout.nj());
    const long origin = layout.index(0, 0, 0);
    return {values,      origin,      layout.stride_j(), layout.index(0, 0, 1) - origin,
            layout.ni(), layout.nk(), rows[0],           rows[1]};
}

/// The three components of a force field as scatter writes them (ghosts neither read nor
/// written).
std::array<ScatterTarget, 3> field_targets(VectorField& f) {
    return {scatter_target(f.x.data(), f.x), scatter_target(f.y.data(), f.y),
            scatter_target(f.z.data(), f.z)};
}

/// The three components of a PredictionTarget as scatter writes them.
std::array<ScatterTarget, 3> prediction_targets(const PredictionTarget& target) {
    const PredictionView& view = target.layout();
    return {scatter_target(target.values(0), view.x), scatter_target(target.values(1), view.y),
            scatter_target(target.values(2), view.z)};
}

/// Adds the force `value` and, with Rotlet, the rotlet with components (gx, gy, gz) of the
/// derivative weights (value w_x w_y w_z + gx dw_x w_y w_z + gy w_x dw_y w_z +
/// gz w_x w_y dw_z; the component's own direction has no rotlet part, and its derivatives,
/// at offset 0, are not kept) into the 3 x 3 x 3 faces of a point, x and z indices wrapped,
/// only the target's rows. Everything is read into locals before the first store (the
/// stores, doubles, could otherwise alias the weights and force their reloads); one scalar
/// update per face, so that the next point's updates of the same faces read them straight
/// from the store queue (overlapping vector accesses of neighbouring points' rows would not).
template <Location Loc, bool Rotlet, bool Windowed = false>
inline void scatter(const ScatterTarget& t, const PointStencil& s, const double* ratio,
                    double value, double gx, double gy, double gz) {
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    const Triple ix = wrapped(s.first[0][ox], t.ni);
    const Triple iz = wrapped(s.first[2][oz], t.nk);
    const int j0 = s.first[1][oy];
    const std::array<double, 3> wx = stencil_weights(s, 0, ox);
    const std::array<double, 3> wy = stencil_weights(s, 1, oy);
    const std::array<double, 3> wz = stencil_weights(s, 2, oz);
    const long sj = t.stride_j;
    long plane[3] = {iz.i0 * t.stride_k, iz.i1 * t.stride_k, iz.i2 * t.stride_k};
    bool held[3] = {true, true, true}; // Windowed: whether the slab holds the plane
    if constexpr (Windowed) {
        const int whole[3] = {iz.i0, iz.i1, iz.i2};
        for (int c = 0; c < 3; ++c) {
            int local = whole[c] - t.z_first;
            if (local < 0) {
                local += t.nk;
            }
            held[c] = local < t.z_count;
            plane[c] = local * t.stride_k;
        }
    }
    double* __restrict base = t.values + t.origin + static_cast<long>(j0) * sj;
    constexpr bool rx = ox == 1, ry = oy == 1, rz = oz == 1; // the rotlet's directions
    const std::array<double, 3> dx =
        Rotlet && rx ? slope_weights(ratio[0]) : std::array<double, 3>{};
    const std::array<double, 3> dy =
        Rotlet && ry ? slope_weights(ratio[1]) : std::array<double, 3>{};
    const std::array<double, 3> dz =
        Rotlet && rz ? slope_weights(ratio[2]) : std::array<double, 3>{};
    auto scatter_rows = [&](int first_row, int end_row) {
        for (int c = 0; c < 3; ++c) {
            if constexpr (Windowed) {
                if (!held[c]) {
                    continue;
                }
            }
            // value w_z + gz dw_z multiplies w_x w_y; gx w_z multiplies dw_x w_y; gy w_z,
            // w_x dw_y.
            const double plain = Rotlet && rz ? value * wz[c] + gz * dz[c] : value * wz[c];
            const double cx = gx * wz[c];
            const double cy = gy * wz[c];
            for (int b = first_row; b < end_row; ++b) {
                double* __restrict row = base + plane[c] + b * sj;
                const double p = plain * wy[b];
                const double along = Rotlet && ry ? p + cy * dy[b] : p;
                if constexpr (Rotlet && rx) {
                    const double qx = cx * wy[b];
                    row[ix.i0] += along * wx[0] + qx * dx[0];
                    row[ix.i1] += along * wx[1] + qx * dx[1];
                    row[ix.i2] += along * wx[2] + qx * dx[2];
                } else {
                    row[ix.i0] += along * wx[0];
                    row[ix.i1] += along * wx[1];
                    row[ix.i2] += along * wx[2];
                }
            }
        }
    };
    // Rows b0 <= b < b1 of the stencil: all three (the constant bounds unroll) but for v next
    // to a wall (a weight of 0 there for a point 1.5 h from it).
    const int b0 = std::max(0, t.j_begin - j0);
    const int b1 = std::min(3, t.j_end - j0);
    if (b0 == 0 && b1 == 3) {
        scatter_rows(0, 3);
    } else {
        scatter_rows(b0, b1);
    }
}

/// The force (fx, fy, fz) of one point, and with Rotlet its rotlet of torque n (per unit
/// volume and grid spacing), into the three components: (N x D)_x = N_y D_z - N_z D_y, and
/// cyclically.
template <bool Rotlet, bool Windowed = false>
inline void scatter_point(const std::array<ScatterTarget, 3>& t, const PointStencil& s,
                          const double* d, double fx, double fy, double fz, const Vec3& n) {
    scatter<Location::FaceX, Rotlet, Windowed>(t[0], s, d, fx, 0.0, -n.z, n.y);
    scatter<Location::FaceY, Rotlet, Windowed>(t[1], s, d, fy, n.z, 0.0, -n.x);
    scatter<Location::FaceZ, Rotlet, Windowed>(t[2], s, d, fz, -n.y, n.x, 0.0);
}

/// A slab's scatter targets: `t` (a slab's storage, its planes 0 .. count - 1) as the whole
/// grid's z planes slab.begin .. slab.end - 1 of nz.
std::array<ScatterTarget, 3> slab_targets(std::array<ScatterTarget, 3> t, int nz, ZCells slab) {
    for (ScatterTarget& c : t) {
        c.nk = nz;
        c.z_first = slab.begin;
        c.z_count = slab.end - slab.begin;
    }
    return t;
}

/// Zeroes z-plane k of a field, ghosts included.
template <Location Loc> inline void clear_plane(Field<Loc>& field, int k) {
    double* plane = field.data() + field.index(-1, -1, k);
    std::fill(plane, plane + field.stride_k(), 0.0);
}

/// The stencils of points computed as the loop reaches them, in the points' order.
class ComputedStencils {
  public:
    ComputedStencils(const StaggeredGrid& grid, const PointArrays& positions)
        : m_positions(positions),
          m_inv_h(1.0 / grid.dx()), m_cells{grid.nx(), grid.ny(), grid.nz()},
          m_inv_cells{1.0 / grid.nx(), 1.0 / grid.ny(), 1.0 / grid.nz()} {}
    std::size_t size() const { return m_positions.x.size(); }
    std::size_t total() const { return size(); } ///< the points the outputs hold
    /// f(p, stencil, ratio) for the q-th point (ratio: point_stencil's derivative ratios,
    /// nullptr unless Slope).
    template <bool Slope, class F> void with(std::size_t q, F&& f) const {
        const double coord[3] = {m_positions.x[q] * m_inv_h, m_positions.y[q] * m_inv_h,
                                 m_positions.z[q] * m_inv_h};
        double ratio[3];
        PointStencil s; // NOLINT(cppcoreguidelines-pro-type-member-init): point_stencil fills it
        point_stencil<Slope>(coord, m_cells, m_inv_cells, s, ratio);
        f(q, s, Slope ? ratio : nullptr);
    }

  private:
    const PointArrays& m_positions;
    double m_inv_h;
    int m_cells[3];
    double m_inv_cells[3];
};

/// A Spreader's stored stencils, in its bucket order.
template <class Slope> class StoredStencils {
  public:
    StoredStencils(const std::vector<PointStencil>& stencil, const std::vector<Slope>& slope,
                   const std::vector<std::size_t>& order)
        : m_stencil(stencil), m_slope(slope), m_order(order) {}
    std::size_t size() const { return m_order.size(); }
    std::size_t total() const { return size(); }
    template <bool WithSlope, class F> void with(std::size_t e, F&& f) const {
        f(m_order[e], m_stencil[e], WithSlope ? m_slope[e].ratio : nullptr);
    }

  private:
    const std::vector<PointStencil>& m_stencil;
    const std::vector<Slope>& m_slope;
    const std::vector<std::size_t>& m_order;
};

/// A run [first, last) of a Spreader's stored stencils in its bucket order (the points of a
/// slab's z cells); the outputs hold every located point.
template <class Slope> class StoredStencilRun {
  public:
    StoredStencilRun(const std::vector<PointStencil>& stencil, const std::vector<Slope>& slope,
                     const std::vector<std::size_t>& order, std::size_t first, std::size_t last)
        : m_stencil(stencil), m_slope(slope), m_order(order), m_first(first), m_last(last) {}
    std::size_t size() const { return m_last - m_first; }
    std::size_t total() const { return m_order.size(); }
    template <bool WithSlope, class F> void with(std::size_t q, F&& f) const {
        const std::size_t e = m_first + q;
        f(m_order[e], m_stencil[e], WithSlope ? m_slope[e].ratio : nullptr);
    }

  private:
    const std::vector<PointStencil>& m_stencil;
    const std::vector<Slope>& m_slope;
    const std::vector<std::size_t>& m_order;
    std::size_t m_first, m_last;
};

/// The one interpolation loop: J u (with Velocity) and (1/2) curl u (with Rotation) at every
/// point of a stencil source, threaded over points; each point's values are its own sums, in
/// a fixed order, whatever the source, the storage of u and the thread count.
template <bool Velocity, bool Rotation, class Source, class Velocities>
void interpolate_points(const Source& source, const Velocities& u, double inv_h,
                        PointArrays* velocity, PointArrays* rotation) {
    const std::size_t n = source.size();
    const std::size_t total = source.total();
    if constexpr (Velocity) {
        if (velocity->x.size() != total) {
            velocity->resize(total);
        }
    }
    if constexpr (Rotation) {
        if (rotation->x.size() != total) {
            rotation->resize(total);
        }
    }
    const double half_inv_h = 0.5 * inv_h;
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        source.template with<Rotation>(static_cast<std::size_t>(q), [&](std::size_t p,
                                                                        const PointStencil& s,
                                                                        const double* ratio) {
            if constexpr (Rotation) {
                // (1/2) curl u needs d/dy and d/dz of u, d/dx and d/dz of v, d/dx and
                // d/dy of w.
                Vec3 gu, gv, gw;
                const double ux = gather_with_gradient<false, true, true>(u.x, s, ratio, gu);
                const double uy = gather_with_gradient<true, false, true>(u.y, s, ratio, gv);
                const double uz = gather_with_gradient<true, true, false>(u.z, s, ratio, gw);
                if constexpr (Velocity) {
                    velocity->x[p] = ux;
                    velocity->y[p] = uy;
                    velocity->z[p] = uz;
                }
                rotation->x[p] = half_inv_h * (gw.y - gv.z);
                rotation->y[p] = half_inv_h * (gu.z - gw.x);
                rotation->z[p] = half_inv_h * (gv.x - gu.y);
            } else {
                Vec3 unused;
                velocity->x[p] = gather_with_gradient<false, false, false>(u.x, s, ratio, unused);
                velocity->y[p] = gather_with_gradient<false, false, false>(u.y, s, ratio, unused);
                velocity->z[p] = gather_with_gradient<false, false, false>(u.z, s, ratio, unused);
            }
        });
    }
}

} // namespace

void check_wall_clearance(const StaggeredGrid& grid, const FiberSet& fibers) {
    const double margin = 1.5 * grid.dx();
    const double top = grid.ly() - margin;
    const std::vector<double>& y = fibers.position.y;
    const long n = static_cast<long>(y.size());
    long first_bad = std::numeric_limits<long>::max();
#pragma omp parallel for schedule(static) reduction(min : first_bad)
    for (long q = 0; q < n; ++q) {
        // The negated test also catches NaN.
        if (!(y[static_cast<std::size_t>(q)] >= margin && y[static_cast<std::size_t>(q)] <= top)) {
            first_bad = std::min(first_bad, q);
        }
    }
    if (first_bad != std::numeric_limits<long>::max()) {
        const int np = fibers.points_per_fiber();
        std::ostringstream msg;
        msg << "fiber " << first_bad / np << " point " << first_bad % np
            << " at y = " << y[static_cast<std::size_t>(first_bad)]
            << " is closer than 1.5 dx = " << margin << " to a wall (y in [0, " << grid.ly()
            << "]): the immersed-boundary kernel would reach through the wall";
        throw InstabilityError(msg.str());
    }
}

void interpolate(const StaggeredGrid& grid, const VectorField& u, const PointArrays& positions,
                 PointArrays& out) {
    interpolate_points<true, false>(ComputedStencils(grid, positions), u, 1.0 / grid.dx(), &out,
                                    nullptr);
}

void interpolate(const StaggeredGrid& grid, const PredictionView& u, const PointArrays& positions,
                 PointArrays& out) {
    interpolate_points<true, false>(ComputedStencils(grid, positions), u, 1.0 / grid.dx(), &out,
                                    nullptr);
}

void interpolate_rotation(const StaggeredGrid& grid, const VectorField& u,
                          const PointArrays& positions, PointArrays& out) {
    interpolate_points<false, true>(ComputedStencils(grid, positions), u, 1.0 / grid.dx(), nullptr,
                                    &out);
}

void interpolate_with_rotation(const StaggeredGrid& grid, const VectorField& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation) {
    interpolate_points<true, true>(ComputedStencils(grid, positions), u, 1.0 / grid.dx(), &velocity,
                                   &rotation);
}

void interpolate_with_rotation(const StaggeredGrid& grid, const PredictionView& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation) {
    interpolate_points<true, true>(ComputedStencils(grid, positions), u, 1.0 / grid.dx(), &velocity,
                                   &rotation);
}

PredictionTarget::PredictionTarget(const PredictionView& layout,
                                   const std::array<double*, 3>& values)
    : m_layout(layout), m_values(values) {
    if (layout.x.data() != values[0] || layout.y.data() != values[1] ||
        layout.z.data() != values[2]) {
        throw std::invalid_argument("PredictionTarget: the storage is not the view's");
    }
}

PredictionTarget::PredictionTarget(VectorField& u)
    : m_layout(u), m_values{u.x.data(), u.y.data(), u.z.data()} {}

Spreader::Spreader(const StaggeredGrid& grid) : m_grid(grid) {
    const int nz = grid.nz();
    // A point in z-cell k touches z-indices k-1 .. k+2 (both offsets), so a slab touches one
    // cell before it and two after it: slabs of width >= 3 two cells apart never meet. An even
    // count keeps the first and the last slab (neighbours through the wrap) apart too.
    int slabs = nz / 3;
    if (slabs % 2 == 1 && slabs > 1) {
        --slabs;
    }
    slabs = std::max(slabs, 1);
    m_slab_first.resize(static_cast<std::size_t>(slabs) + 1);
    for (int s = 0; s <= slabs; ++s) {
        m_slab_first[static_cast<std::size_t>(s)] = s * nz / slabs;
    }
    // The z-planes (storage, ghosts -1 and nz included) each slab clears just ahead of its
    // scatter, as up to two ranges [begin, end): an even slab [a, b) its whole footprint
    // [a - 1, b + 2), slab 0 also the plane nz - 1 it writes through the wrap and the ghost
    // plane nz; an odd slab only what its even neighbours did not, [a + 2, b - 1) (the last
    // slab's neighbour through the wrap is slab 0). One slab clears all. Every plane in
    // [-1, nz] is cleared once, before any slab writes it.
    m_clear.resize(static_cast<std::size_t>(slabs));
    for (int s = 0; s < slabs; ++s) {
        const int a = m_slab_first[static_cast<std::size_t>(s)];
        const int b = m_slab_first[static_cast<std::size_t>(s) + 1];
        std::array<int, 4> ranges{};
        if (slabs == 1) {
            ranges = {-1, nz + 1, 0, 0};
        } else if (s == 0) {
            ranges = {-1, b + 2, nz - 1, nz + 1};
        } else if (s % 2 == 0) {
            ranges = {a - 1, b + 2, 0, 0};
        } else {
            ranges = {a + 2, std::max(a + 2, b - 1), 0, 0};
        }
        m_clear[static_cast<std::size_t>(s)] = ranges;
    }
    const std::size_t buckets = static_cast<std::size_t>(nz) * static_cast<std::size_t>(grid.ny());
    m_start.resize(buckets + 1);
    m_fill.resize(buckets);
}

void Spreader::locate(const PointArrays& positions, bool derivatives) {
    const std::size_t n = positions.x.size();
    const int nx = m_grid.nx();
    const int nz = m_grid.nz();
    if (m_order.size() != n) {
        m_order.resize(n);
        m_key.resize(n);
        m_stencil.resize(n);
    }
    if (derivatives && m_slope.size() != n) {
        m_slope.resize(n);
    }
    // Stable counting sort of the points by (z-cell, y-cell): z for the colouring of z-slabs,
    // and y inside, so that the faces one bucket touches (4 x 4 rows of each component) stay
    // in the first-level cache. The bucket table is nz x ny entries (80 kB at 80 x 128 x 80).
    const int ny = m_grid.ny();
    const double inv_h = 1.0 / m_grid.dx();
    const double inv_nx = 1.0 / nx;
    const double inv_nz = 1.0 / nz;
    std::fill(m_start.begin(), m_start.end(), 0);
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const int k = wrap_cell(floor_int(positions.z[p] * inv_h), nz, inv_nz);
        // Clamped only against points on or beyond a wall, whose spreading is the caller's
        // error (check_wall_clearance).
        const int j = std::clamp(floor_int(positions.y[p] * inv_h), 0, ny - 1);
        m_key[p] = static_cast<std::size_t>(k) * static_cast<std::size_t>(ny) +
                   static_cast<std::size_t>(j);
    }
    for (std::size_t p = 0; p < n; ++p) {
        ++m_start[m_key[p] + 1];
    }
    for (std::size_t b = 1; b < m_start.size(); ++b) {
        m_start[b] += m_start[b - 1];
    }
    std::copy(m_start.begin(), m_start.end() - 1, m_fill.begin());
    for (std::size_t p = 0; p < n; ++p) {
        m_order[m_fill[m_key[p]]++] = p;
    }

    // The stencils in bucket order, so that the spreads and interpolations read them
    // sequentially.
    const int cells[3] = {nx, m_grid.ny(), nz};
    const double inv_cells[3] = {inv_nx, 1.0 / m_grid.ny(), inv_nz};
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t e = static_cast<std::size_t>(q);
        const std::size_t p = m_order[e];
        const double coord[3] = {positions.x[p] * inv_h, positions.y[p] * inv_h,
                                 positions.z[p] * inv_h};
        if (derivatives) {
            point_stencil<true>(coord, cells, inv_cells, m_stencil[e], m_slope[e].ratio);
        } else {
            point_stencil<false>(coord, cells, inv_cells, m_stencil[e], nullptr);
        }
    }
    m_has_derivatives = derivatives;
}

template <class Before, class Visit>
void Spreader::for_each_in_colour_order(Before before, Visit visit) const {
    const int slabs = slab_count();
    const std::size_t ny = static_cast<std::size_t>(m_grid.ny());
    // Colour 0 (even slabs) then colour 1 (odd slabs); with one slab, colour 0 does all.
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(dynamic, 1)
        for (int s = colour; s < slabs; s += 2) {
            const int a = m_slab_first[static_cast<std::size_t>(s)];
            const int b = m_slab_first[static_cast<std::size_t>(s) + 1];
            for (int k = a; k < b; ++k) {
                if constexpr (std::is_same_v<std::invoke_result_t<Before, int, int>, bool>) {
                    if (!before(s, k)) {
                        continue;
                    }
                } else {
                    before(s, k);
                }
                const std::size_t bucket0 = static_cast<std::size_t>(k) * ny;
                const std::size_t first = m_start[bucket0];
                const std::size_t last = m_start[bucket0 + ny];
                for (std::size_t e = first; e < last; ++e) {
                    visit(e);
                }
            }
        }
    }
}

void Spreader::spread(const PointArrays& positions, const PointArrays& force,
                      const std::vector<double>& weight, VectorField& body_force,
                      const PointArrays* torque) {
    locate(positions, torque != nullptr);
    spread(force, weight, body_force, torque);
}

void Spreader::spread(const PointArrays& force, const std::vector<double>& weight,
                      VectorField& body_force, const PointArrays* torque) {
    const std::size_t n = located();
    if (force.x.size() != n || weight.size() != n || (torque != nullptr && torque->x.size() != n)) {
        throw std::invalid_argument("Spreader::spread: not one value per located point");
    }
    if (torque != nullptr && !m_has_derivatives) {
        throw std::logic_error("Spreader::spread: rotlets need locate() with the derivatives");
    }
    const int nz = m_grid.nz();
    const double inv_h = 1.0 / m_grid.dx();
    const double inv_volume = inv_h * inv_h * inv_h;
    // Each slab walks its z-cells in order and clears a plane of its ranges just before the
    // first cell that writes it: at its first cell a the planes up to a + 2 (cell a reaches
    // a - 1 .. a + 2), plane nz - 1 (which cell 0 reaches through the wrap) and the ghost
    // plane nz; before cell k the plane k + 2. The clearing is the whole field once, each
    // plane in one piece, where the scatter reads it next, so that it is in cache then.
    auto clear_ahead = [&body_force, nz, this](int s, int k) {
        const std::array<int, 4>& ranges = m_clear[static_cast<std::size_t>(s)];
        const int a = m_slab_first[static_cast<std::size_t>(s)];
        auto clear = [&](int plane) {
            const bool mine = (plane >= ranges[0] && plane < ranges[1]) ||
                              (plane >= ranges[2] && plane < ranges[3]);
            if (mine) {
                clear_plane(body_force.x, plane);
                clear_plane(body_force.y, plane);
                clear_plane(body_force.z, plane);
            }
        };
        if (k == a) {
            for (int plane = -1; plane <= nz; ++plane) {
                if (plane <= a + 2 || plane >= nz - 1) {
                    clear(plane);
                }
            }
        } else if (k + 2 < nz - 1) {
            clear(k + 2);
        }
    };
    const std::array<ScatterTarget, 3> t = field_targets(body_force);
    if (torque == nullptr) {
        for_each_in_colour_order(clear_ahead, [&](std::size_t e) {
            const std::size_t p = m_order[e];
            const double scale = weight[p] * inv_volume;
            scatter_point<false>(t, m_stencil[e], nullptr, scale * force.x[p], scale * force.y[p],
                                 scale * force.z[p], Vec3{});
        });
    } else {
        // f = (1/2) curl(N delta) = (1/2) N x grad_X delta: per unit volume and per grid
        // spacing of the derivative weights, hence 1 / (2 h^4).
        const double rotlet = 0.5 * inv_volume * inv_h;
        for_each_in_colour_order(clear_ahead, [&](std::size_t e) {
            const std::size_t p = m_order[e];
            const double scale = weight[p] * inv_volume;
            const Vec3 np{rotlet * torque->x[p], rotlet * torque->y[p], rotlet * torque->z[p]};
            scatter_point<true>(t, m_stencil[e], m_slope[e].ratio, scale * force.x[p],
                                scale * force.y[p], scale * force.z[p], np);
        });
    }
}

void Spreader::add(const PointArrays& force, const std::vector<double>& weight, double scale,
                   const PredictionTarget& target) {
    const std::size_t n = located();
    if (force.x.size() != n || weight.size() != n) {
        throw std::invalid_argument("Spreader::add: not one value per located point");
    }
    const double inv_h = 1.0 / m_grid.dx();
    const double factor = scale * inv_h * inv_h * inv_h;
    const std::array<ScatterTarget, 3> t = prediction_targets(target);
    for_each_in_colour_order([](int, int) {},
                             [&](std::size_t e) {
                                 const std::size_t p = m_order[e];
                                 const double w = factor * weight[p];
                                 scatter_point<false>(t, m_stencil[e], nullptr, w * force.x[p],
                                                      w * force.y[p], w * force.z[p], Vec3{});
                             });
}

void Spreader::interpolate(const PredictionView& u, PointArrays& velocity) const {
    interpolate_points<true, false>(StoredStencils(m_stencil, m_slope, m_order), u,
                                    1.0 / m_grid.dx(), &velocity, nullptr);
}

void Spreader::interpolate_with_rotation(const PredictionView& u, PointArrays& velocity,
                                         PointArrays& rotation) const {
    if (!m_has_derivatives) {
        throw std::logic_error(
            "Spreader::interpolate_with_rotation: needs locate() with the derivatives");
    }
    interpolate_points<true, true>(StoredStencils(m_stencil, m_slope, m_order), u,
                                   1.0 / m_grid.dx(), &velocity, &rotation);
}

template <class Visit> void Spreader::for_each_reaching(ZCells slab, Visit visit) const {
    const int nz = m_grid.nz();
    // A point in z-cell k touches the z planes k - 1 .. k + 2 (both offsets, wrapped).
    const auto reaches = [&](int k) {
        for (int d = -1; d <= 2; ++d) {
            int plane = k + d;
            plane += plane < 0 ? nz : (plane >= nz ? -nz : 0);
            if (plane >= slab.begin && plane < slab.end) {
                return true;
            }
        }
        return false;
    };
    // for_each_in_colour_order's order, the cells that do not reach the slab left out: each
    // face the slab holds gets its contributions in the same order.
    for_each_in_colour_order([&](int, int k) { return reaches(k); }, visit);
}

std::array<std::size_t, 2> Spreader::bucket_range(ZCells cells) const {
    const std::size_t ny = static_cast<std::size_t>(m_grid.ny());
    return {m_start[static_cast<std::size_t>(cells.begin) * ny],
            m_start[static_cast<std::size_t>(cells.end) * ny]};
}

std::span<const std::size_t> Spreader::points_in(ZCells cells) const {
    const auto [first, last] = bucket_range(cells);
    return {m_order.data() + first, last - first};
}

void Spreader::interpolate_window(const VelocityWindow& u, ZCells cells, PointArrays& velocity,
                                  PointArrays* rotation) const {
    const auto [first, last] = bucket_range(cells);
    const StoredStencilRun run(m_stencil, m_slope, m_order, first, last);
    if (rotation == nullptr) {
        interpolate_points<true, false>(run, u, 1.0 / m_grid.dx(), &velocity, nullptr);
        return;
    }
    if (!m_has_derivatives) {
        throw std::logic_error("Spreader::interpolate_window: the rotation needs locate() with "
                               "the derivatives");
    }
    interpolate_points<true, true>(run, u, 1.0 / m_grid.dx(), &velocity, rotation);
}

void Spreader::spread_slab(const PointArrays& force, const std::vector<double>& weight,
                           VectorField& slab_force, ZCells slab) {
    const std::size_t n = located();
    if (force.x.size() != n || weight.size() != n) {
        throw std::invalid_argument("Spreader::spread_slab: not one value per located point");
    }
    std::fill(slab_force.x.data(), slab_force.x.data() + slab_force.x.size(), 0.0);
    std::fill(slab_force.y.data(), slab_force.y.data() + slab_force.y.size(), 0.0);
    std::fill(slab_force.z.data(), slab_force.z.data() + slab_force.z.size(), 0.0);
    const double inv_h = 1.0 / m_grid.dx();
    const double inv_volume = inv_h * inv_h * inv_h;
    const std::array<ScatterTarget, 3> t =
        slab_targets(field_targets(slab_force), m_grid.nz(), slab);
    for_each_reaching(slab, [&](std::size_t e) {
        const std::size_t p = m_order[e];
        const double scale = weight[p] * inv_volume;
        scatter_point<false, true>(t, m_stencil[e], nullptr, scale * force.x[p], scale * force.y[p],
                                   scale * force.z[p], Vec3{});
    });
}

void Spreader::add_slab(const PointArrays& force, const std::vector<double>& weight, double scale,
                        const PredictionTarget& target, ZCells slab) {
    const std::size_t n = located();
    if (force.x.size() != n || weight.size() != n) {
        throw std::invalid_argument("Spreader::add_slab: not one value per located point");
    }
    const double inv_h = 1.0 / m_grid.dx();
    const double factor = scale * inv_h * inv_h * inv_h;
    const std::array<ScatterTarget, 3> t =
        slab_targets(prediction_targets(target), m_grid.nz(), slab);
    for_each_reaching(slab, [&](std::size_t e) {
        const std::size_t p = m_order[e];
        const double w = factor * weight[p];
        scatter_point<false, true>(t, m_stencil[e], nullptr, w * force.x[p], w * force.y[p],
                                   w * force.z[p], Vec3{});
    });
}

} // namespace fibershear
