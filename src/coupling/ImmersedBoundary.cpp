#include "coupling/ImmersedBoundary.hpp"

#include "core/Error.hpp"
#include "coupling/DeltaKernel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace fibershear {

namespace {

/// Nearest cell index c = floor(r + 1/2) of a kernel stencil wrapped into [0, n) without an
/// integer division (the costliest operation of the loops here): c - n floor(c / n), with
/// the round-off of c / n at multiples of n corrected.
inline int wrap_center(double c, int n, double inv_n) {
    int w = static_cast<int>(c - n * std::floor(c * inv_n));
    if (w >= n) {
        w -= n;
    } else if (w < 0) {
        w += n;
    }
    return w;
}

/// The kernel stencils of one point for both offsets in each direction: [d][0] for the faces
/// normal to d (offset 0), [d][1] for the others (offset 1/2). In x and z the first index is
/// wrapped into [-1, n - 2], so the stencil covers [-1, n]: one ghost on each side at most.
/// Spreading writes those ghosts and folds them back (fold_ghosts); interpolation reads the
/// wrapped triple (wrapped()) instead, since it cannot assume the velocity's ghosts are filled.
struct PointStencil {
    int first[3][2];
    double weight[3][2][3];
};

/// Both offsets are computed in full: the half-cell shift moves the nearest index and changes
/// every weight. coord: the point in grid spacings.
inline PointStencil point_stencil(const double coord[3], const int n[3], const double inv_n[3]) {
    PointStencil s; // NOLINT(cppcoreguidelines-pro-type-member-init): filled for d = 0..2 below
    for (int d = 0; d < 3; ++d) {
        for (int o = 0; o < 2; ++o) {
            const double r = coord[d] - 0.5 * o;
            // roma_stencil (DeltaKernel.hpp), written out to wrap the centre before indexing.
            const double c = std::floor(r + 0.5);
            const double a = r - c;
            const double root = std::sqrt(1.0 - 3.0 * a * a);
            s.weight[d][o][1] = (1.0 + root) / 3.0;
            s.weight[d][o][0] = (2.0 - 3.0 * a - root) / 6.0;
            s.weight[d][o][2] = (2.0 + 3.0 * a - root) / 6.0;
            s.first[d][o] = (d == 1 ? static_cast<int>(c) : wrap_center(c, n[d], inv_n[d])) - 1;
        }
    }
    return s;
}

/// The derivatives d(weight)/dr of a PointStencil's weights (roma_stencil_derivative), same
/// layout: the gradient of the kernel with respect to the point's position, in grid units.
struct StencilDerivative {
    double weight[3][2][3];
};

inline StencilDerivative stencil_derivative(const double coord[3]) {
    StencilDerivative s; // NOLINT(cppcoreguidelines-pro-type-member-init): filled below
    for (int d = 0; d < 3; ++d) {
        for (int o = 0; o < 2; ++o) {
            const KernelDerivative k = roma_stencil_derivative(coord[d] - 0.5 * o);
            s.weight[d][o][0] = k.weight[0];
            s.weight[d][o][1] = k.weight[1];
            s.weight[d][o][2] = k.weight[2];
        }
    }
    return s;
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

template <class View> inline double gather(const View& field, const PointStencil& s) {
    constexpr Location Loc = View::location;
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    const Triple ix = wrapped(s.first[0][ox], field.ni());
    const Triple iz = wrapped(s.first[2][oz], field.nk());
    const int kk[3] = {iz.i0, iz.i1, iz.i2};
    const int j0 = s.first[1][oy];
    const double* wx = s.weight[0][ox];
    const double* wy = s.weight[1][oy];
    const double* wz = s.weight[2][oz];
    const double* data = field.data();
    const long sj = field.stride_j();
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double* plane = data + field.index(0, j0, kk[c]);
        double sum_y = 0.0;
        for (int b = 0; b < 3; ++b) {
            const double* row = plane + b * sj;
            sum_y += wy[b] * (wx[0] * row[ix.i0] + wx[1] * row[ix.i1] + wx[2] * row[ix.i2]);
        }
        sum += wz[c] * sum_y;
    }
    return sum;
}

/// The value of the interpolant of one component (the same sums as gather, so bitwise the same)
/// and, in g, its gradient with respect to the point's position in grid units:
/// (sum dw_x w_y w_z u, sum w_x dw_y w_z u, sum w_x w_y dw_z u). One pass over the 27 values.
template <class View>
inline double gather_with_gradient(const View& field, const PointStencil& s,
                                   const StencilDerivative& ds, Vec3& g) {
    constexpr Location Loc = View::location;
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    const Triple ix = wrapped(s.first[0][ox], field.ni());
    const Triple iz = wrapped(s.first[2][oz], field.nk());
    const int kk[3] = {iz.i0, iz.i1, iz.i2};
    const int j0 = s.first[1][oy];
    const double* wx = s.weight[0][ox];
    const double* wy = s.weight[1][oy];
    const double* wz = s.weight[2][oz];
    const double* dx = ds.weight[0][ox];
    const double* dy = ds.weight[1][oy];
    const double* dz = ds.weight[2][oz];
    const double* data = field.data();
    const long sj = field.stride_j();
    double sum = 0.0;
    g = Vec3{};
    for (int c = 0; c < 3; ++c) {
        const double* plane = data + field.index(0, j0, kk[c]);
        double sum_y = 0.0, ax = 0.0, ay = 0.0;
        for (int b = 0; b < 3; ++b) {
            const double* row = plane + b * sj;
            const double u0 = row[ix.i0], u1 = row[ix.i1], u2 = row[ix.i2];
            const double along = wx[0] * u0 + wx[1] * u1 + wx[2] * u2;
            sum_y += wy[b] * along;
            ax += wy[b] * (dx[0] * u0 + dx[1] * u1 + dx[2] * u2);
            ay += dy[b] * along;
        }
        sum += wz[c] * sum_y;
        g.x += wz[c] * ax;
        g.y += wz[c] * ay;
        g.z += dz[c] * sum_y;
    }
    return sum;
}

/// Adds value w_x w_y w_z + gx dw_x w_y w_z + gy w_x dw_y w_z + gz w_x w_y dw_z into the
/// 3 x 3 x 3 faces of a point (the force and rotlet of one point on one component), ghosts
/// included as in scatter.
template <Location Loc>
inline void scatter_with_gradient(Field<Loc>& field, const PointStencil& s,
                                  const StencilDerivative& ds, double value, double gx, double gy,
                                  double gz) {
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    double wx[3], wy[3], dx[3], dy[3];
    for (int a = 0; a < 3; ++a) {
        wx[a] = s.weight[0][ox][a];
        wy[a] = s.weight[1][oy][a];
        dx[a] = ds.weight[0][ox][a];
        dy[a] = ds.weight[1][oy][a];
    }
    const long sj = field.stride_j();
    const long sk = field.stride_k();
    double* __restrict base =
        field.data() + field.index(s.first[0][ox], s.first[1][oy], s.first[2][oz]);
    for (int c = 0; c < 3; ++c) {
        const double wz = s.weight[2][oz][c];
        const double dz = ds.weight[2][oz][c];
        // value w_z + gz dw_z multiplies w_x w_y; gx w_z multiplies dw_x w_y; gy w_z, w_x dw_y.
        const double plain = value * wz + gz * dz;
        const double cx = gx * wz;
        const double cy = gy * wz;
        for (int b = 0; b < 3; ++b) {
            double* __restrict row = base + c * sk + b * sj;
            const double p = plain * wy[b];
            const double qx = cx * wy[b];
            const double qy = cy * dy[b];
            for (int a = 0; a < 3; ++a) {
                row[a] += (p + qy) * wx[a] + qx * dx[a];
            }
        }
    }
}

/// Adds value * weights into the 3 x 3 x 3 faces of a point, ghosts included (x and z
/// indices in [-1, n]): three contiguous doubles per row, no wrapping.
template <Location Loc>
inline void scatter(Field<Loc>& field, const PointStencil& s, double value) {
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    // Locals, so that the stores into the field (doubles) cannot be taken to alias the
    // stencil's weights and force their reloads.
    const double w0 = s.weight[0][ox][0], w1 = s.weight[0][ox][1], w2 = s.weight[0][ox][2];
    const double v0 = s.weight[1][oy][0], v1 = s.weight[1][oy][1], v2 = s.weight[1][oy][2];
    const long sj = field.stride_j();
    const long sk = field.stride_k();
    double* __restrict base =
        field.data() + field.index(s.first[0][ox], s.first[1][oy], s.first[2][oz]);
    for (int c = 0; c < 3; ++c) {
        const double vz = value * s.weight[2][oz][c];
        double* __restrict r0 = base + c * sk;
        double* __restrict r1 = r0 + sj;
        double* __restrict r2 = r1 + sj;
        const double a0 = vz * v0, a1 = vz * v1, a2 = vz * v2;
        r0[0] += a0 * w0;
        r0[1] += a0 * w1;
        r0[2] += a0 * w2;
        r1[0] += a1 * w0;
        r1[1] += a1 * w1;
        r1[2] += a1 * w2;
        r2[0] += a2 * w0;
        r2[1] += a2 * w1;
        r2[2] += a2 * w2;
    }
}

/// Adds the x and z ghost layers written by scatter onto their periodic images and zeroes
/// them: x first over every z-plane (ghost planes included, so the corners travel on), then z.
/// Each stored face receives its ghost's sum once, in a fixed order. Serial: it is O(n^2)
/// work (50 us at 80 x 128 x 80), less than what a parallel region costs on a loaded machine.
template <Location Loc> void fold_ghosts(Field<Loc>& field) {
    const int ni = field.ni();
    const int nj = field.nj();
    const int nk = field.nk();
    const long count = static_cast<long>(nk + 2) * nj;
    for (long q = 0; q < count; ++q) {
        const int k = static_cast<int>(q / nj) - 1;
        const int j = static_cast<int>(q % nj);
        double* row = field.data() + field.index(0, j, k);
        row[ni - 1] += row[-1];
        row[0] += row[ni];
        row[-1] = 0.0;
        row[ni] = 0.0;
    }
    const long plane = static_cast<long>(nj) * ni;
    for (long q = 0; q < plane; ++q) {
        const int j = static_cast<int>(q / ni);
        const int i = static_cast<int>(q % ni);
        double& low = field(i, j, -1);
        double& high = field(i, j, nk);
        field(i, j, nk - 1) += low;
        field(i, j, 0) += high;
        low = 0.0;
        high = 0.0;
    }
}

/// Zeroes x-indices [begin, end) of every row (ghost rows included) of z-plane k.
template <Location Loc> inline void clear_columns(Field<Loc>& field, int begin, int end, int k) {
    const long sj = field.stride_j();
    double* row = field.data() + field.index(begin, -1, k);
    for (int j = -1; j <= field.nj(); ++j, row += sj) {
        std::fill(row, row + (end - begin), 0.0);
    }
}

template <class Velocity>
void interpolate_any(const StaggeredGrid& grid, const Velocity& u, const PointArrays& positions,
                     PointArrays& out) {
    const std::size_t n = positions.x.size();
    if (out.x.size() != n) {
        out.resize(n);
    }
    const double inv_h = 1.0 / grid.dx();
    const int cells[3] = {grid.nx(), grid.ny(), grid.nz()};
    const double inv_cells[3] = {1.0 / grid.nx(), 1.0 / grid.ny(), 1.0 / grid.nz()};
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const double coord[3] = {positions.x[p] * inv_h, positions.y[p] * inv_h,
                                 positions.z[p] * inv_h};
        const PointStencil s = point_stencil(coord, cells, inv_cells);
        out.x[p] = gather(u.x, s);
        out.y[p] = gather(u.y, s);
        out.z[p] = gather(u.z, s);
    }
}

template <class Velocity>
void interpolate_with_rotation_any(const StaggeredGrid& grid, const Velocity& u,
                                   const PointArrays& positions, PointArrays& velocity,
                                   PointArrays& rotation) {
    const std::size_t n = positions.x.size();
    if (velocity.x.size() != n) {
        velocity.resize(n);
    }
    if (rotation.x.size() != n) {
        rotation.resize(n);
    }
    const double inv_h = 1.0 / grid.dx();
    const int cells[3] = {grid.nx(), grid.ny(), grid.nz()};
    const double inv_cells[3] = {1.0 / grid.nx(), 1.0 / grid.ny(), 1.0 / grid.nz()};
    const double half_inv_h = 0.5 * inv_h;
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const double coord[3] = {positions.x[p] * inv_h, positions.y[p] * inv_h,
                                 positions.z[p] * inv_h};
        const PointStencil s = point_stencil(coord, cells, inv_cells);
        const StencilDerivative d = stencil_derivative(coord);
        Vec3 gu, gv, gw;
        velocity.x[p] = gather_with_gradient(u.x, s, d, gu);
        velocity.y[p] = gather_with_gradient(u.y, s, d, gv);
        velocity.z[p] = gather_with_gradient(u.z, s, d, gw);
        rotation.x[p] = half_inv_h * (gw.y - gv.z);
        rotation.y[p] = half_inv_h * (gu.z - gw.x);
        rotation.z[p] = half_inv_h * (gv.x - gu.y);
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
    interpolate_any(grid, u, positions, out);
}

void interpolate(const StaggeredGrid& grid, const PredictionView& u, const PointArrays& positions,
                 PointArrays& out) {
    interpolate_any(grid, u, positions, out);
}

void interpolate_with_rotation(const StaggeredGrid& grid, const VectorField& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation) {
    interpolate_with_rotation_any(grid, u, positions, velocity, rotation);
}

void interpolate_with_rotation(const StaggeredGrid& grid, const PredictionView& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation) {
    interpolate_with_rotation_any(grid, u, positions, velocity, rotation);
}

void interpolate_rotation(const StaggeredGrid& grid, const VectorField& u,
                          const PointArrays& positions, PointArrays& out) {
    const std::size_t n = positions.x.size();
    if (out.x.size() != n) {
        out.resize(n);
    }
    const double inv_h = 1.0 / grid.dx();
    const int cells[3] = {grid.nx(), grid.ny(), grid.nz()};
    const double inv_cells[3] = {1.0 / grid.nx(), 1.0 / grid.ny(), 1.0 / grid.nz()};
    const double half_inv_h = 0.5 * inv_h;
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const double coord[3] = {positions.x[p] * inv_h, positions.y[p] * inv_h,
                                 positions.z[p] * inv_h};
        const PointStencil s = point_stencil(coord, cells, inv_cells);
        const StencilDerivative d = stencil_derivative(coord);
        Vec3 gu, gv, gw;
        (void)gather_with_gradient(u.x, s, d, gu);
        (void)gather_with_gradient(u.y, s, d, gv);
        (void)gather_with_gradient(u.z, s, d, gw);
        out.x[p] = half_inv_h * (gw.y - gv.z);
        out.y[p] = half_inv_h * (gu.z - gw.x);
        out.z[p] = half_inv_h * (gv.x - gu.y);
    }
}

Spreader::Spreader(const StaggeredGrid& grid) : m_grid(grid) {
    const int nx = grid.nx();
    // A point in x-cell i touches x-indices i-1 .. i+2 (both offsets), so a slab touches one
    // cell to its left and two to its right: slabs of width >= 3 two cells apart never meet.
    // An even count keeps the first and the last slab (neighbours through the wrap) apart too.
    int slabs = nx / 3;
    if (slabs % 2 == 1 && slabs > 1) {
        --slabs;
    }
    slabs = std::max(slabs, 1);
    m_slab_first.resize(static_cast<std::size_t>(slabs) + 1);
    for (int s = 0; s <= slabs; ++s) {
        m_slab_first[static_cast<std::size_t>(s)] = s * nx / slabs;
    }
    m_cell_slab.resize(static_cast<std::size_t>(nx));
    for (int s = 0; s < slabs; ++s) {
        for (int i = m_slab_first[static_cast<std::size_t>(s)];
             i < m_slab_first[static_cast<std::size_t>(s) + 1]; ++i) {
            m_cell_slab[static_cast<std::size_t>(i)] = s;
        }
    }
    // The x-indices (storage, ghosts -1 and nx included) each slab clears just ahead of its
    // scatter. An even slab [a, b) clears its whole footprint [a - 1, b + 2); an odd one only
    // what its even neighbours did not: from a + 2 to b - 1, or to nx + 1 for the last slab,
    // whose right neighbour through the wrap writes ghost -1, not nx - 1 and the ghost nx.
    // Every index in [-1, nx] is cleared once, before any slab writes it.
    m_clear_begin.resize(static_cast<std::size_t>(slabs));
    m_clear_end.resize(static_cast<std::size_t>(slabs));
    for (int s = 0; s < slabs; ++s) {
        const int a = m_slab_first[static_cast<std::size_t>(s)];
        const int b = m_slab_first[static_cast<std::size_t>(s) + 1];
        const bool last = s + 1 == slabs;
        int begin = 0, end = 0;
        if (s % 2 == 0) {
            begin = a - 1;
            end = last ? nx + 1 : b + 2;
        } else {
            begin = a + 2;
            end = last ? nx + 1 : b - 1;
        }
        m_clear_begin[static_cast<std::size_t>(s)] = begin;
        m_clear_end[static_cast<std::size_t>(s)] = std::max(begin, end);
    }
    const std::size_t buckets =
        static_cast<std::size_t>(slabs) * static_cast<std::size_t>(grid.nz());
    m_start.resize(buckets + 1);
    m_fill.resize(buckets);
}

void Spreader::spread(const PointArrays& positions, const PointArrays& force,
                      const std::vector<double>& weight, VectorField& body_force,
                      const PointArrays* torque) {
    const std::size_t n = positions.x.size();
    const int slabs = slab_count();
    const int nx = m_grid.nx();
    const int nz = m_grid.nz();
    const std::size_t per_slab = static_cast<std::size_t>(nz);
    if (m_order.size() != n) {
        m_order.resize(n);
        m_key.resize(n);
        m_sorted_position.resize(n);
        m_sorted_force.resize(n);
    }
    if (torque != nullptr && m_sorted_torque.x.size() != n) {
        m_sorted_torque.resize(n);
    }
    // Stable counting sort of the points by (slab, z-cell): slabs for the colouring, and inside
    // a slab by z-plane, so that the faces one bucket touches (3 z-planes of the slab, ~0.15 MB
    // on 128 cells in y) stay in cache. The bucket table itself is small (slabs x nz entries):
    // a finer (slab, z, y) key made its random increments miss the cache on every point and
    // cost more than the scatter.
    const double inv_h = 1.0 / m_grid.dx();
    const double inv_nx = 1.0 / nx;
    const double inv_nz = 1.0 / nz;
    std::fill(m_start.begin(), m_start.end(), 0);
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const int i = wrap_center(std::floor(positions.x[p] * inv_h), nx, inv_nx);
        const int k = wrap_center(std::floor(positions.z[p] * inv_h), nz, inv_nz);
        m_key[p] = static_cast<std::size_t>(m_cell_slab[static_cast<std::size_t>(i)]) * per_slab +
                   static_cast<std::size_t>(k);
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

    // Copy the points' data into bucket order: independent loads the processor overlaps, so
    // that the scatter loop below reads its inputs sequentially.
    const double inv_volume = inv_h * inv_h * inv_h;
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t e = static_cast<std::size_t>(q);
        const std::size_t p = m_order[e];
        const double scale = weight[p] * inv_volume;
        m_sorted_position.x[e] = positions.x[p] * inv_h;
        m_sorted_position.y[e] = positions.y[p] * inv_h;
        m_sorted_position.z[e] = positions.z[p] * inv_h;
        m_sorted_force.x[e] = scale * force.x[p];
        m_sorted_force.y[e] = scale * force.y[p];
        m_sorted_force.z[e] = scale * force.z[p];
    }
    if (torque != nullptr) {
        // f = (1/2) curl(N delta) = (1/2) N x grad_X delta: per unit volume and per grid
        // spacing of the derivative weights, hence 1 / (2 h^4).
        const double rotlet = 0.5 * inv_volume * inv_h;
#pragma omp parallel for schedule(static)
        for (long q = 0; q < count; ++q) {
            const std::size_t e = static_cast<std::size_t>(q);
            const std::size_t p = m_order[e];
            m_sorted_torque.x[e] = rotlet * torque->x[p];
            m_sorted_torque.y[e] = rotlet * torque->y[p];
            m_sorted_torque.z[e] = rotlet * torque->z[p];
        }
    }
    const PointArrays& st = m_sorted_torque;
    const PointArrays& sp = m_sorted_position;
    const PointArrays& sf = m_sorted_force;
    const int cells[3] = {nx, m_grid.ny(), nz};
    const double inv_cells[3] = {inv_nx, 1.0 / m_grid.ny(), inv_nz};
    // Colour 0 (even slabs) then colour 1 (odd slabs); with one slab, colour 0 does all. Each
    // slab walks its z-buckets in order and clears its columns of plane k + 2 just before
    // bucket k (whose stencils reach planes k - 1 .. k + 2, or -1 .. 1 through the wrap): the
    // clearing is the whole field once, but done where the scatter reads the lines next, so
    // they are in cache then.
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(dynamic, 1)
        for (int s = colour; s < slabs; s += 2) {
            const int c0 = m_clear_begin[static_cast<std::size_t>(s)];
            const int c1 = m_clear_end[static_cast<std::size_t>(s)];
            auto clear_plane = [&](int k) {
                clear_columns(body_force.x, c0, c1, k);
                clear_columns(body_force.y, c0, c1, k);
                clear_columns(body_force.z, c0, c1, k);
            };
            for (int k = -1; k <= std::min(1, nz); ++k) {
                clear_plane(k);
            }
            const std::size_t bucket0 = static_cast<std::size_t>(s) * per_slab;
            for (int k = 0; k < nz; ++k) {
                if (k + 2 <= nz) {
                    clear_plane(k + 2);
                }
                const std::size_t first = m_start[bucket0 + static_cast<std::size_t>(k)];
                const std::size_t last = m_start[bucket0 + static_cast<std::size_t>(k) + 1];
                for (std::size_t e = first; e < last; ++e) {
                    const double coord[3] = {sp.x[e], sp.y[e], sp.z[e]};
                    const PointStencil ps = point_stencil(coord, cells, inv_cells);
                    if (torque == nullptr) {
                        scatter(body_force.x, ps, sf.x[e]);
                        scatter(body_force.y, ps, sf.y[e]);
                        scatter(body_force.z, ps, sf.z[e]);
                    } else {
                        // (N x D)_x = N_y D_z - N_z D_y, and cyclically.
                        const StencilDerivative d = stencil_derivative(coord);
                        const double nx_ = st.x[e], ny_ = st.y[e], nz_ = st.z[e];
                        scatter_with_gradient(body_force.x, ps, d, sf.x[e], 0.0, -nz_, ny_);
                        scatter_with_gradient(body_force.y, ps, d, sf.y[e], nz_, 0.0, -nx_);
                        scatter_with_gradient(body_force.z, ps, d, sf.z[e], -ny_, nx_, 0.0);
                    }
                }
            }
        }
    }
    fold_ghosts(body_force.x);
    fold_ghosts(body_force.y);
    fold_ghosts(body_force.z);
}

} // namespace fibershear
