#pragma once
/// \file Field.hpp
/// Storage of one scalar field on the staggered grid, with one ghost layer on every side,
/// x fastest: index (i, j, k) for i in [-1, ni], j in [-1, nj], k in [-1, nk], where
/// (ni, nj, nk) are the location's stored points (StaggeredGrid::points). The ghost layers hold
/// periodic copies in x and z and the wall ghosts in y; who fills them is the owner's business
/// (the fluid solver for u, v, w, p). Allocated once; never resized in the time loop.

#include "grid/StaggeredGrid.hpp"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace fibershear {

template <Location Loc> class Field {
  public:
    static constexpr Location location = Loc;
    static constexpr int ghost = 1;

    Field() = default;
    explicit Field(const StaggeredGrid& grid)
        : m_n{grid.points(Loc, 0), grid.points(Loc, 1), grid.points(Loc, 2)},
          m_stride_j(m_n[0] + 2 * ghost), m_stride_k(m_stride_j * (m_n[1] + 2 * ghost)),
          m_data(static_cast<std::size_t>(m_stride_k) * (m_n[2] + 2 * ghost), 0.0) {}

    int ni() const { return m_n[0]; }
    int nj() const { return m_n[1]; }
    int nk() const { return m_n[2]; }
    /// Distance in the storage between (i, j, k) and (i, j+1, k), and (i, j, k+1).
    long stride_j() const { return m_stride_j; }
    long stride_k() const { return m_stride_k; }

    long index(int i, int j, int k) const {
        return (k + ghost) * m_stride_k + (j + ghost) * m_stride_j + (i + ghost);
    }
    double& operator()(int i, int j, int k) {
        return m_data[static_cast<std::size_t>(index(i, j, k))];
    }
    double operator()(int i, int j, int k) const {
        return m_data[static_cast<std::size_t>(index(i, j, k))];
    }

    double* data() { return m_data.data(); }
    const double* data() const { return m_data.data(); }
    std::size_t size() const { return m_data.size(); }
    void fill(double value) { std::fill(m_data.begin(), m_data.end(), value); }

  private:
    std::array<int, 3> m_n{0, 0, 0};
    long m_stride_j = 0;
    long m_stride_k = 0;
    std::vector<double> m_data;
};

using CenterField = Field<Location::Center>; ///< pressure, divergence
using FaceXField = Field<Location::FaceX>;   ///< u and the x body force
using FaceYField = Field<Location::FaceY>;   ///< v and the y body force
using FaceZField = Field<Location::FaceZ>;   ///< w and the z body force

/// The three components of a staggered vector field (velocity or body force).
struct VectorField {
    FaceXField x;
    FaceYField y;
    FaceZField z;

    VectorField() = default;
    explicit VectorField(const StaggeredGrid& grid) : x(grid), y(grid), z(grid) {}
    void fill(double value) {
        x.fill(value);
        y.fill(value);
        z.fill(value);
    }
};

} // namespace fibershear
