#include "interactions/CellList.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/Error.hpp"

#include <omp.h>

namespace fibershear {

CellList::CellList(std::array<double, 3> box, double cutoff, int min_separation, double skin)
    : m_box(box), m_cutoff(cutoff), m_min_separation(std::max(min_separation, 2)), m_skin(skin) {
    if (box[0] <= 0.0 || box[1] <= 0.0 || box[2] <= 0.0 || cutoff <= 0.0 || skin < 0.0) {
        throw std::invalid_argument(
            "CellList: box lengths and cutoff must be positive, skin non-negative");
    }
}

bool CellList::update(const FiberSet& fibers) {
    const int np = fibers.points_per_fiber();
    const int per_fiber = np - 1;
    const int n = fibers.count() * per_fiber;
    if (m_skin <= 0.0 || n != m_built_segments) {
        build(fibers);
        return true;
    }
    const auto& X = fibers.position;
    double moved2 = 0.0;
    double longest2 = 0.0;
#pragma omp parallel for reduction(max : moved2, longest2)
    for (int k = 0; k < n; ++k) {
        const int f = k / per_fiber;
        const std::size_t p = static_cast<std::size_t>(f) * np + (k - f * per_fiber);
        const double dx = X.x[p + 1] - X.x[p];
        const double dy = X.y[p + 1] - X.y[p];
        const double dz = X.z[p + 1] - X.z[p];
        longest2 = std::max(longest2, dx * dx + dy * dy + dz * dz);
        const double mx = X.x[p] + 0.5 * dx - m_built_x[k];
        const double my = X.y[p] + 0.5 * dy - m_built_y[k];
        const double mz = X.z[p] + 0.5 * dz - m_built_z[k];
        moved2 = std::max(moved2, mx * mx + my * my + mz * mz);
    }
    // Unwrapped positions: a midpoint that moved is compared with its own build position.
    if (!(2.0 * std::sqrt(moved2) + std::sqrt(longest2) - m_built_longest <= m_skin)) {
        build(fibers);
        return true;
    }
    return false;
}

void CellList::build(const FiberSet& fibers) {
    const int np = fibers.points_per_fiber();
    const int per_fiber = np - 1;
    const int n = fibers.count() * per_fiber;
    m_mid_x.resize(n);
    m_mid_y.resize(n);
    m_mid_z.resize(n);
    m_cell_of.resize(n);
    m_pairs.clear();
    if (n == 0) {
        return;
    }
    const auto& X = fibers.position;
    double longest2 = 0.0;
    double ymin = 0.0;
    double ymax = m_box[1];
#pragma omp parallel for reduction(max : longest2, ymax) reduction(min : ymin)
    for (int k = 0; k < n; ++k) {
        const int f = k / per_fiber;
        const std::size_t p = static_cast<std::size_t>(f) * np + (k - f * per_fiber);
        const double dx = X.x[p + 1] - X.x[p];
        const double dy = X.y[p + 1] - X.y[p];
        const double dz = X.z[p + 1] - X.z[p];
        longest2 = std::max(longest2, dx * dx + dy * dy + dz * dz);
        m_mid_x[k] = X.x[p] + 0.5 * dx;
        m_mid_y[k] = X.y[p] + 0.5 * dy;
        m_mid_z[k] = X.z[p] + 0.5 * dz;
        ymin = std::min(ymin, m_mid_y[k]);
        ymax = std::max(ymax, m_mid_y[k]);
    }
    if (!std::isfinite(longest2) || !std::isfinite(ymin) || !std::isfinite(ymax)) {
        throw InstabilityError("interactions: a fiber point position is not finite");
    }
    // Two segments are within `cutoff` only if their midpoints are within cutoff + longest.
    m_built_longest = std::sqrt(longest2);
    m_built_segments = n;
    m_built_x = m_mid_x;
    m_built_y = m_mid_y;
    m_built_z = m_mid_z;
    const double reach = m_cutoff + m_built_longest + m_skin;
    m_origin = {0.0, ymin, 0.0};
    const std::array<double, 3> extent{m_box[0], ymax - ymin, m_box[2]};
    for (int d = 0; d < 3; ++d) {
        int c = static_cast<int>(std::floor(extent[d] / reach));
        // Fewer than three cells in a periodic direction would visit a cell twice: use one.
        if (c < 3) {
            c = 1;
        }
        // Bound the cell count by the segment count (escaped points can stretch the y extent).
        c = std::min(c, std::max(3, 2 * n));
        m_cells[d] = c;
        m_cell_size[d] = extent[d] / c;
    }
    const int ncell = m_cells[0] * m_cells[1] * m_cells[2];
    m_cell_start.assign(ncell + 1, 0);
    m_wrap_x.resize(n);
    m_wrap_z.resize(n);
    for (int k = 0; k < n; ++k) {
        const double xw = m_mid_x[k] - m_box[0] * std::floor(m_mid_x[k] / m_box[0]);
        const double zw = m_mid_z[k] - m_box[2] * std::floor(m_mid_z[k] / m_box[2]);
        m_wrap_x[k] = xw;
        m_wrap_z[k] = zw;
        const int ix = std::min(static_cast<int>(xw / m_cell_size[0]), m_cells[0] - 1);
        const int iy = std::clamp(static_cast<int>((m_mid_y[k] - m_origin[1]) / m_cell_size[1]), 0,
                                  m_cells[1] - 1);
        const int iz = std::min(static_cast<int>(zw / m_cell_size[2]), m_cells[2] - 1);
        const int c = (iz * m_cells[1] + iy) * m_cells[0] + ix;
        m_cell_of[k] = c;
        ++m_cell_start[c + 1];
    }
    for (int c = 0; c < ncell; ++c) {
        m_cell_start[c + 1] += m_cell_start[c];
    }
    // Counting sort, stable: ids ascend within a cell.
    m_cell_next.assign(m_cell_start.begin(), m_cell_start.end() - 1);
    m_sorted.resize(n);
    for (int k = 0; k < n; ++k) {
        const int e = m_cell_next[m_cell_of[k]]++;
        m_sorted[e] = {m_wrap_x[k], m_mid_y[k], m_wrap_z[k], k};
    }

    const double reach2 = reach * reach;
    const int nthreads = omp_get_max_threads();
    if (static_cast<int>(m_thread_pairs.size()) < nthreads) {
        m_thread_pairs.resize(nthreads);
    }
#pragma omp parallel
    {
        auto& local = m_thread_pairs[omp_get_thread_num()];
        local.clear();
        // Sweep the segments in cell order, so that neighbouring cells stay in cache.
#pragma omp for schedule(static)
        for (int e0 = 0; e0 < n; ++e0) {
            const BinnedMidpoint& self = m_sorted[e0];
            const int k = self.id;
            const int c = m_cell_of[k];
            const int cx = c % m_cells[0];
            const int cy = (c / m_cells[0]) % m_cells[1];
            const int cz = c / (m_cells[0] * m_cells[1]);
            const int fk = k / per_fiber;
            const int ik = k - fk * per_fiber;
            const double xk = self.x;
            const double yk = self.y;
            const double zk = self.z;
            // With three or more cells a neighbour across the box edge is one box length away
            // (shift known from the cell offset); with one cell use the minimum image.
            const bool one_x = m_cells[0] == 1;
            const bool one_z = m_cells[2] == 1;
            const int sx = one_x ? 0 : 1;
            const int sz = one_z ? 0 : 1;
            for (int dz = -sz; dz <= sz; ++dz) {
                const int rz = cz + dz;
                const int nz = rz < 0 ? rz + m_cells[2] : (rz >= m_cells[2] ? rz - m_cells[2] : rz);
                const double shift_z = rz < 0 ? -m_box[2] : (rz >= m_cells[2] ? m_box[2] : 0.0);
                for (int dy = -1; dy <= 1; ++dy) {
                    const int ny = cy + dy;
                    if (ny < 0 || ny >= m_cells[1]) {
                        continue;
                    }
                    for (int dx = -sx; dx <= sx; ++dx) {
                        const int rx = cx + dx;
                        const int nx =
                            rx < 0 ? rx + m_cells[0] : (rx >= m_cells[0] ? rx - m_cells[0] : rx);
                        const double shift_x =
                            rx < 0 ? -m_box[0] : (rx >= m_cells[0] ? m_box[0] : 0.0);
                        const int nc = (nz * m_cells[1] + ny) * m_cells[0] + nx;
                        // Ids ascend within a cell: start after k (pairs are kept once, j > k).
                        const BinnedMidpoint* first = m_sorted.data() + m_cell_start[nc];
                        const BinnedMidpoint* last = m_sorted.data() + m_cell_start[nc + 1];
                        first =
                            std::upper_bound(first, last, k, [](int key, const BinnedMidpoint& m) {
                                return key < m.id;
                            });
                        for (const BinnedMidpoint* m = first; m != last; ++m) {
                            const int j = m->id;
                            double ex = m->x + shift_x - xk;
                            double ez = m->z + shift_z - zk;
                            if (one_x) {
                                ex -= m_box[0] * std::round(ex / m_box[0]);
                            }
                            if (one_z) {
                                ez -= m_box[2] * std::round(ez / m_box[2]);
                            }
                            const double ey = m->y - yk;
                            if (ex * ex + ey * ey + ez * ez >= reach2) {
                                continue;
                            }
                            const int fj = j / per_fiber;
                            if (fj == fk && j - fk * per_fiber - ik < m_min_separation) {
                                continue;
                            }
                            local.push_back({k, j});
                        }
                    }
                }
            }
        }
    }
    // Static schedule: each thread sweeps one contiguous range of the cell order, so the
    // thread buffers concatenated in thread order give the same list for any thread count.
    for (int t = 0; t < nthreads; ++t) {
        m_pairs.insert(m_pairs.end(), m_thread_pairs[t].begin(), m_thread_pairs[t].end());
    }
}

} // namespace fibershear
