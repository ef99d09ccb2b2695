#include "coupling/ImmersedBoundary.hpp"

#include "core/Error.hpp"
#include "coupling/DeltaKernel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace fibershear {

namespace {

/// The kernel stencils of one point for both offsets in each direction: [d][0] for the faces
/// normal to d (offset 0), [d][1] for the others (offset 1/2); x and z indices wrapped.
struct PointStencil {
    int index[3][2][3];
    double weight[3][2][3];
};

inline PointStencil point_stencil(const StaggeredGrid& grid, double x, double y, double z) {
    const double inv_h = 1.0 / grid.dx();
    const double coord[3] = {x * inv_h, y * inv_h, z * inv_h};
    const int n[3] = {grid.nx(), grid.ny(), grid.nz()};
    PointStencil s;
    for (int d = 0; d < 3; ++d) {
        for (int o = 0; o < 2; ++o) {
            const KernelStencil k = roma_stencil(coord[d] - 0.5 * o);
            // One modulo per stencil (integer division is the costliest operation here).
            int i = (d == 1) ? k.first : wrap_index(k.first, n[d]);
            for (int a = 0; a < 3; ++a) {
                s.index[d][o][a] = i;
                s.weight[d][o][a] = k.weight[a];
                ++i;
                if (d != 1 && i == n[d]) {
                    i = 0;
                }
            }
        }
    }
    return s;
}

/// Offset selector of each direction for a location: 0 on its own face direction, 1 else.
/// (StaggeredGrid::offset(Loc, d) == 0 ? 0 : 1, as a constant expression.)
template <Location Loc>
constexpr int offset_choice(int d) {
    const bool on_face = (Loc == Location::FaceX && d == 0) ||
                         (Loc == Location::FaceY && d == 1) ||
                         (Loc == Location::FaceZ && d == 2);
    return on_face ? 0 : 1;
}

template <Location Loc>
inline double gather(const Field<Loc>& field, const PointStencil& s) {
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    const double* data = field.data();
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) {
        double sum_y = 0.0;
        for (int b = 0; b < 3; ++b) {
            const long row = field.index(0, s.index[1][oy][b], s.index[2][oz][c]);
            double sum_x = 0.0;
            for (int a = 0; a < 3; ++a) {
                sum_x += s.weight[0][ox][a] * data[row + s.index[0][ox][a]];
            }
            sum_y += s.weight[1][oy][b] * sum_x;
        }
        sum += s.weight[2][oz][c] * sum_y;
    }
    return sum;
}

template <Location Loc>
inline void scatter(Field<Loc>& field, const PointStencil& s, double value) {
    constexpr int ox = offset_choice<Loc>(0);
    constexpr int oy = offset_choice<Loc>(1);
    constexpr int oz = offset_choice<Loc>(2);
    // Locals, so that the stores into the field (doubles) cannot be taken to alias the
    // stencil's weights and force their reloads.
    const int i0 = s.index[0][ox][0], i1 = s.index[0][ox][1], i2 = s.index[0][ox][2];
    const double w0 = s.weight[0][ox][0], w1 = s.weight[0][ox][1], w2 = s.weight[0][ox][2];
    double* __restrict data = field.data();
    for (int c = 0; c < 3; ++c) {
        const double vz = value * s.weight[2][oz][c];
        const int k = s.index[2][oz][c];
        for (int b = 0; b < 3; ++b) {
            const double vy = vz * s.weight[1][oy][b];
            double* __restrict row = data + field.index(0, s.index[1][oy][b], k);
            row[i0] += vy * w0;
            row[i1] += vy * w1;
            row[i2] += vy * w2;
        }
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
        msg << "fiber " << first_bad / np << " point " << first_bad % np << " at y = "
            << y[static_cast<std::size_t>(first_bad)] << " is closer than 1.5 dx = " << margin
            << " to a wall (y in [0, " << grid.ly()
            << "]): the immersed-boundary kernel would reach through the wall";
        throw InstabilityError(msg.str());
    }
}

void interpolate(const StaggeredGrid& grid, const VectorField& u, const PointArrays& positions,
                 PointArrays& out) {
    const std::size_t n = positions.x.size();
    if (out.x.size() != n) {
        out.resize(n);
    }
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const PointStencil s = point_stencil(grid, positions.x[p], positions.y[p], positions.z[p]);
        out.x[p] = gather(u.x, s);
        out.y[p] = gather(u.y, s);
        out.z[p] = gather(u.z, s);
    }
}

Spreader::Spreader(const StaggeredGrid& grid) : m_grid(grid) {
    const int nx = grid.nx();
    // A point in x-cell i touches x-indices i-1 .. i+2 (both offsets), so a slab touches one
    // cell to its left and two to its right: slabs of width >= 3 two cells apart never meet.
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
    const std::size_t buckets = static_cast<std::size_t>(slabs) *
                                static_cast<std::size_t>(grid.ny()) *
                                static_cast<std::size_t>(grid.nz());
    m_start.resize(buckets + 1);
    m_fill.resize(buckets);
}

void Spreader::spread(const PointArrays& positions, const PointArrays& force,
                      const std::vector<double>& weight, VectorField& body_force) {
    const std::size_t n = positions.x.size();
    const int slabs = slab_count();
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    const std::size_t per_slab = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
    if (m_order.size() != n) {
        m_order.resize(n);
        m_key.resize(n);
        m_sorted_position.resize(n);
        m_sorted_force.resize(n);
    }
    // Stable counting sort of the points by (slab, z-cell, y-cell): slabs for the colouring,
    // and inside a slab an order that walks the field's memory (x fastest, then y, then z), so
    // that consecutive points scatter into cached lines.
    const double inv_h = 1.0 / m_grid.dx();
    std::fill(m_start.begin(), m_start.end(), 0);
    const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t p = static_cast<std::size_t>(q);
        const int i = wrap_index(static_cast<int>(std::floor(positions.x[p] * inv_h)), nx);
        const int j = std::clamp(static_cast<int>(std::floor(positions.y[p] * inv_h)), 0, ny - 1);
        const int k = wrap_index(static_cast<int>(std::floor(positions.z[p] * inv_h)), nz);
        m_key[p] = static_cast<std::size_t>(m_cell_slab[static_cast<std::size_t>(i)]) * per_slab +
                   static_cast<std::size_t>(k) * static_cast<std::size_t>(ny) +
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

    // Copy the points' data into bucket order: independent loads the processor overlaps, so
    // that the scatter loop below reads its inputs sequentially.
    const double inv_volume = inv_h * inv_h * inv_h;
#pragma omp parallel for schedule(static)
    for (long q = 0; q < count; ++q) {
        const std::size_t e = static_cast<std::size_t>(q);
        const std::size_t p = m_order[e];
        const double scale = weight[p] * inv_volume;
        m_sorted_position.x[e] = positions.x[p];
        m_sorted_position.y[e] = positions.y[p];
        m_sorted_position.z[e] = positions.z[p];
        m_sorted_force.x[e] = scale * force.x[p];
        m_sorted_force.y[e] = scale * force.y[p];
        m_sorted_force.z[e] = scale * force.z[p];
    }
    const PointArrays& sp = m_sorted_position;
    const PointArrays& sf = m_sorted_force;
    const StaggeredGrid& grid = m_grid;
    // Colour 0 (even slabs) then colour 1 (odd slabs); with one slab, colour 0 does all.
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(dynamic, 1)
        for (int s = colour; s < slabs; s += 2) {
            const std::size_t first = m_start[static_cast<std::size_t>(s) * per_slab];
            const std::size_t last = m_start[static_cast<std::size_t>(s + 1) * per_slab];
            for (std::size_t e = first; e < last; ++e) {
                const PointStencil st = point_stencil(grid, sp.x[e], sp.y[e], sp.z[e]);
                scatter(body_force.x, st, sf.x[e]);
                scatter(body_force.y, st, sf.y[e]);
                scatter(body_force.z, st, sf.z[e]);
            }
        }
    }
}

} // namespace fibershear
