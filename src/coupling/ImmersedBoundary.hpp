#pragma once
/// \file ImmersedBoundary.hpp
/// Interpolation of the staggered velocity at Lagrangian points and spreading of point forces
/// onto the staggered body-force field with the Roma et al. (1999) kernel (DeltaKernel.hpp),
/// periodic in x and z. Each component uses its own location's offsets (StaggeredGrid::offset):
/// u on FaceX, v on FaceY, w on FaceZ. Both are exact
/// adjoints: with the grid inner product h^3 sum_faces and the point one sum_p weight_p,
/// <S F, u> = <F, J u>.
///
/// Interpolation never reads ghost cells; spreading uses the x and z ghosts as scratch.
/// The kernels never reach through the walls: callers check first that every point is at least
/// 1.5 h from both walls (check_wall_clearance).

#include "fibers/FiberSet.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <cstddef>
#include <vector>

namespace fibershear {

/// Throws InstabilityError naming the first fiber and point (ids from 0) closer than 1.5 h to a
/// wall (y < 1.5 h or y > Ly - 1.5 h), where the kernel would reach through the wall.
void check_wall_clearance(const StaggeredGrid& grid, const FiberSet& fibers);

/// U_ib = J u: out[p] = sum_faces u delta_h(x - X_p) h^3 for each point of `positions`
/// ([3 x n], in L, any x and z: wrapped periodically). out is resized to n if needed.
void interpolate(const StaggeredGrid& grid, const VectorField& u, const PointArrays& positions,
                 PointArrays& out);

/// The same from a view (e.g. the flow solver's predicted velocity u* before its projection):
/// bitwise the value interpolate gives for a VectorField holding the same face values.
void interpolate(const StaggeredGrid& grid, const PredictionView& u, const PointArrays& positions,
                 PointArrays& out);

/// Omega = (1/2) curl u at each point, interpolated with the kernel's gradient:
/// out[p] = (1/2) sum_faces grad_X delta_h(x - X_p) x ... (exact for linear fields; the adjoint
/// of the rotlet spreading of Spreader::spread's torques). out is resized to n if needed.
void interpolate_rotation(const StaggeredGrid& grid, const VectorField& u,
                          const PointArrays& positions, PointArrays& out);

/// interpolate and interpolate_rotation in one pass (one stencil per point, each velocity
/// value read once): the same velocity and rotation as the two calls give.
void interpolate_with_rotation(const StaggeredGrid& grid, const VectorField& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation);
/// The same from a view of the velocity (the flow solver's prediction).
void interpolate_with_rotation(const StaggeredGrid& grid, const PredictionView& u,
                               const PointArrays& positions, PointArrays& velocity,
                               PointArrays& rotation);

/// Sets a body-force field (per unit volume) to sum_p weight[p] force[p] delta_h(x - X_p).
/// Threaded without races by two-colouring slabs of x-cells (each slab at least 3 cells wide,
/// so slabs of one colour never touch the same faces): every face receives its contributions
/// in an order fixed by the point positions and indices alone, so the result is bitwise
/// independent of the thread count. Inside a slab the points are visited by z-cell, and each
/// z-plane is cleared just before its first use (no separate pass over the field). The
/// periodic wrap goes through the x and z ghost layers, which are folded onto their images
/// and left at zero.
class Spreader {
  public:
    explicit Spreader(const StaggeredGrid& grid);

    /// body_force = S(weight * force) at `positions` ([3 x n]); weight[n] (e.g. the
    /// (pi/4) r_p^2 w_p ds of the coupling). Overwrites every value, ghosts (left zero) included.
    /// With `torque` (a torque per point, not weighted), each point also spreads the rotlet
    /// (1/2) curl(N delta_h(x - X_p)), whose total torque is N and whose net force is zero:
    /// the adjoint of interpolate_rotation (<S_r N, u> = sum_p N_p . Omega_p).
    void spread(const PointArrays& positions, const PointArrays& force,
                const std::vector<double>& weight, VectorField& body_force,
                const PointArrays* torque = nullptr);

    int slab_count() const { return static_cast<int>(m_slab_first.size()) - 1; }

  private:
    StaggeredGrid m_grid;
    std::vector<int> m_slab_first;  ///< first x-cell of each slab, plus nx at the end
    std::vector<int> m_cell_slab;   ///< slab of each x-cell
    std::vector<int> m_clear_begin; ///< x-indices [begin, end) each slab clears
    std::vector<int> m_clear_end;
    std::vector<std::size_t> m_start; ///< first entry of each (slab, z) bucket in m_order
    std::vector<std::size_t> m_fill;
    std::vector<std::size_t> m_key;   ///< bucket of each point
    std::vector<std::size_t> m_order; ///< point indices sorted by bucket (stable)
    PointArrays m_sorted_position;    ///< positions / h in bucket order
    PointArrays m_sorted_force;       ///< weight * force / h^3 in bucket order
    PointArrays m_sorted_torque;      ///< torque / (2 h^4) in bucket order (rotlets only)
};

} // namespace fibershear
