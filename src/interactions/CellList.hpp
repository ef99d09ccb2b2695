#pragma once
/// \file CellList.hpp
/// Neighbour search over fiber segments: a cell list on the segment midpoints, periodic
/// (minimum image) in x and z, bounded in y (walls). Cost linear in the number of segments.
/// Segment k of fiber f joins points f*N_p + k and f*N_p + k + 1; its global id is
/// f*(N_p - 1) + k.

#include "fibers/FiberSet.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace fibershear {

/// A candidate pair of segments (global ids, first < second).
struct SegmentPair {
    int first;
    int second;
};

/// Cell list over segments. `build` finds every pair of segments whose midpoints lie within
/// `cutoff + longest segment` of each other (so every pair whose closest distance is below
/// `cutoff`), each once, in a deterministic order (the cell order of the first segment, then
/// the neighbour stencil) that does not depend on the thread count. Interactions sorts the
/// few pairs that interact by (fiber a, fiber b, segment a, segment b).
class CellList {
  public:
    /// box: Lx, Ly, Lz in L (periodic in x and z); cutoff: interaction distance between segment
    /// axes in L; min_separation: pairs of segments of one fiber with |i - j| < min_separation
    /// are skipped (>= 2: neighbours share a node); skin (L, >= 0): extra reach so that
    /// update() may keep the list while no midpoint has moved more than half of it.
    CellList(std::array<double, 3> box, double cutoff, int min_separation, double skin = 0.0);

    /// Bin the segments of `fibers` and collect the candidate pairs (reuses its buffers).
    void build(const FiberSet& fibers);
    /// Rebuild only if needed: the list stays a superset of the pairs within `cutoff` while
    /// 2 max |midpoint displacement| + (longest segment growth) <= skin since the last build.
    /// Returns true if it rebuilt. With skin = 0 it always rebuilds.
    bool update(const FiberSet& fibers);
    double skin() const { return m_skin; }
    const std::vector<SegmentPair>& pairs() const { return m_pairs; }

    /// Minimum-image shift to add to b so that it is nearest to a (x and z only).
    Vec3 image_shift(const Vec3& a, const Vec3& b) const {
        return {-m_box[0] * std::round((b.x - a.x) / m_box[0]), 0.0,
                -m_box[2] * std::round((b.z - a.z) / m_box[2])};
    }

    /// Cells per direction of the last build.
    std::array<int, 3> cells() const { return m_cells; }
    double cutoff() const { return m_cutoff; }
    /// Midpoint distance within which the last build listed a pair: cutoff + longest segment at
    /// that build + skin, L.
    double reach() const { return m_cutoff + m_built_longest + m_skin; }
    int min_separation() const { return m_min_separation; }

  private:
    std::array<double, 3> m_box;
    double m_cutoff;
    int m_min_separation;
    double m_skin;
    double m_built_longest = 0.0;
    int m_built_segments = -1;
    std::vector<double> m_built_x, m_built_y, m_built_z; ///< midpoints at the last build
    std::array<int, 3> m_cells{1, 1, 1};
    std::array<double, 3> m_origin{}; ///< lower corner of the binned region (y can extend)
    std::array<double, 3> m_cell_size{};
    std::vector<double> m_mid_x, m_mid_y, m_mid_z; ///< segment midpoints (unwrapped)
    std::vector<double> m_wrap_x, m_wrap_z;        ///< midpoints wrapped into the box
    /// A wrapped midpoint and its segment id, stored in cell order for the pair sweep.
    struct BinnedMidpoint {
        double x, y, z;
        int id;
    };
    std::vector<BinnedMidpoint> m_sorted;
    std::vector<int> m_cell_of;    ///< cell of each segment
    std::vector<int> m_cell_start; ///< CSR offsets, cells + 1
    std::vector<int> m_cell_next;  ///< fill cursor of the counting sorts
    std::vector<std::vector<SegmentPair>> m_thread_pairs;
    std::vector<SegmentPair> m_pairs;
};

} // namespace fibershear
