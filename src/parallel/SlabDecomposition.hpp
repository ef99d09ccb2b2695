#pragma once
/// \file SlabDecomposition.hpp
/// How the FFT-tridiagonal solve splits across P ranks (docs/scaling.md): the field in
/// physical space by slabs of z cells, the field in mode space by slabs of x wavenumbers.
///
/// Why slabs in z: the solve needs an FFT in x, an FFT in z and a tridiagonal solve in y. On a
/// z-slab (all x, all y, a range of z) the x r2c transforms are local. One transpose (an
/// all-to-all) turns the z-slabs of the nx/2 + 1 complex x modes into kx-slabs (a range of kx,
/// all y, all z), on which the z transform and the y tridiagonal systems are local; one
/// transpose back after the inverse z transform, then the x c2r transforms are local again. y
/// is never split because the walls make it the direction of the tridiagonal solve. So a solve
/// costs two all-to-alls and no halo exchange.
///
/// The limit: every rank needs at least one z cell and one kx mode, so P <= min(nz, nx/2 + 1)
/// (41 on the paper's 80 x 128 x 80 grid, set by its 41 kx modes). Beyond that two directions
/// must be split (pencils: x-pencils for the x transform, z-pencils for the z transform,
/// y-pencils for the tridiagonal solve, two transposes each way); not done.

#include <cstddef>
#include <vector>

namespace fibershear {

/// A contiguous index range [begin, begin + count).
struct IndexRange {
    int begin = 0;
    int count = 0;
    int end() const { return begin + count; }
    bool contains(int index) const { return index >= begin && index < end(); }
};

/// Part `part` of `n` items split into `parts` contiguous ranges as evenly as possible: the
/// first n % parts ranges get one item more. n >= 0, parts >= 1, 0 <= part < parts.
IndexRange split_evenly(int n, int parts, int part);

/// The z-slabs and kx-slabs of an nx x (any ny) x nz grid on `ranks` ranks.
class SlabDecomposition {
  public:
    /// nx >= 1, nz >= 1 cells; ranks >= 1; 0 <= rank < ranks. Throws std::invalid_argument if
    /// ranks > max_ranks(nx, nz) (some rank would hold no z cell or no kx mode).
    SlabDecomposition(int nx, int nz, int ranks, int rank);

    /// The most ranks a slab decomposition of these cells can use: min(nz, nx/2 + 1).
    static int max_ranks(int nx, int nz);

    int ranks() const { return m_ranks; }
    int rank() const { return m_rank; }
    int nx() const { return m_nx; }
    int nz() const { return m_nz; }
    /// Number of complex x modes of the real transform: nx/2 + 1.
    int modes_x() const { return m_nx / 2 + 1; }

    /// The z cells of rank r (physical space).
    IndexRange z_slab(int r) const { return m_z[static_cast<std::size_t>(r)]; }
    /// The kx modes (DFT indices 0..nx/2) of rank r (mode space).
    IndexRange kx_slab(int r) const { return m_kx[static_cast<std::size_t>(r)]; }
    IndexRange z_slab() const { return z_slab(m_rank); }
    IndexRange kx_slab() const { return kx_slab(m_rank); }

  private:
    int m_nx;
    int m_nz;
    int m_ranks;
    int m_rank;
    std::vector<IndexRange> m_z;
    std::vector<IndexRange> m_kx;
};

} // namespace fibershear
