#pragma once
/// \file ImmersedBoundary.hpp
/// Interpolation of the staggered velocity at Lagrangian points and spreading of point forces
/// onto the staggered body-force field with the Roma et al. (1999) kernel (DeltaKernel.hpp),
/// periodic in x and z. Each component uses its own location's offsets (StaggeredGrid::offset):
/// u on FaceX, v on FaceY, w on FaceZ. Both are exact
/// adjoints: with the grid inner product h^3 sum_faces and the point one sum_p weight_p,
/// <S F, u> = <F, J u>.
///
/// Neither reads nor writes ghost cells: the periodic wrap is in the indices (spreading zeroes
/// the ghosts of the field it overwrites).
/// The kernels never reach through the walls: callers check first that every point is at least
/// 1.5 h from both walls (check_wall_clearance).
///
/// The free functions compute each point's kernel stencil as they go. A Spreader computes the
/// stencils of a set of points once (Spreader::locate) and then spreads to and interpolates
/// from the grid at those points any number of times: the implicit coupling spreads twice and
/// interpolates once per step, all at X^n.

#include "fibers/FiberSet.hpp"
#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "grid/StaggeredGrid.hpp"

#include <array>
#include <cstddef>
#include <span>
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

/// A velocity on the staggered faces, writable: the layout of a PredictionView and the storage
/// it views, e.g. the flow solver's predicted velocity u* (NavierStokes::prediction() and
/// prediction_storage()), into which the implicit coupling spreads its force increment. Only
/// the faces off the walls are ever written: u and w at every j of the view, v at
/// 0 < j < nj - 1 (the prediction does not store v on the walls).
class PredictionTarget {
  public:
    /// values[c]: the storage that layout's component c (u, v, w) views, writable; throws
    /// std::invalid_argument if they are not the view's.
    PredictionTarget(const PredictionView& layout, const std::array<double*, 3>& values);
    /// The faces of a VectorField (ghosts neither read nor written).
    explicit PredictionTarget(VectorField& u);

    const PredictionView& layout() const { return m_layout; }
    double* values(int component) const { return m_values[static_cast<std::size_t>(component)]; }

  private:
    PredictionView m_layout;
    std::array<double*, 3> m_values;
};

/// The kernel stencils of one point for both offsets in each direction, [d][0] for the faces
/// normal to d (offset 0), [d][1] for the others (offset 1/2): the first of the three indices
/// (in x and z wrapped into [-1, n - 2], so that the stencil covers [-1, n]) and the middle
/// weight phi(a) of roma_stencil, with the fraction t = x/h - floor(x/h) of each direction,
/// from which a (t - 1/2 at offset 1/2; t or t - 1 at offset 0) and the outer weights follow
/// at the cost of a few additions: 96 bytes a point, the less to move between the transfers.
struct PointStencil {
    double fraction[3];
    double middle[3][2];
    int first[3][2];
};

/// A run of z cells of the whole grid, [begin, end), 0 <= begin <= end <= nz: a rank's z-slab
/// (docs/scaling.md, "Fibers across ranks").
struct ZCells {
    int begin = 0;
    int end = 0;
};

/// Spreads point forces onto the grid and interpolates the velocity at the points, through
/// kernel stencils computed once per set of positions (locate()).
///
/// Spreading is threaded without races by two-colouring slabs of z-cells (each slab at least
/// 3 cells thick, so slabs of one colour never touch the same faces): every face receives its
/// contributions in an order fixed by the point positions and indices alone, so the result is
/// bitwise independent of the thread count. Inside a slab the points are visited by z-cell,
/// then y-cell. spread() overwrites a body-force field, each z-plane cleared just before its
/// first use (no separate pass over the field); add() adds into a PredictionTarget (nothing
/// cleared). Both write the faces off the walls only, the periodic wrap in the indices.
class Spreader {
  public:
    explicit Spreader(const StaggeredGrid& grid);

    /// Computes and keeps the kernel stencils of `positions` ([3 x n], in L, any x and z),
    /// sorted by (z-cell, y-cell) for spreading, and with `derivatives` their derivatives
    /// (for rotlets and the interpolated rotation). The calls below act at these points until
    /// the next locate(). Resizes its buffers only when the point count changes.
    void locate(const PointArrays& positions, bool derivatives = false);
    /// Number of points of the last locate().
    std::size_t located() const { return m_order.size(); }
    /// Whether the last locate() kept the derivatives.
    bool has_derivatives() const { return m_has_derivatives; }

    /// body_force = S(weight * force) at the located points; weight[n] (e.g. the
    /// (pi/4) r_p^2 w_p ds of the coupling). Overwrites every value, ghosts (left zero) included.
    /// With `torque` (a torque per point, not weighted; needs the derivatives), each point also
    /// spreads the rotlet (1/2) curl(N delta_h(x - X_p)), whose total torque is N and whose net
    /// force is zero: the adjoint of interpolate_rotation (<S_r N, u> = sum_p N_p . Omega_p).
    void spread(const PointArrays& force, const std::vector<double>& weight,
                VectorField& body_force, const PointArrays* torque = nullptr);
    /// locate(positions, torque != nullptr), then spread(force, weight, body_force, torque).
    void spread(const PointArrays& positions, const PointArrays& force,
                const std::vector<double>& weight, VectorField& body_force,
                const PointArrays* torque = nullptr);
    /// target += scale * S(weight * force) at the located points, on the target's faces off
    /// the walls: what spread() into a field followed by u += scale f on those faces gives, to
    /// round-off, without the field.
    void add(const PointArrays& force, const std::vector<double>& weight, double scale,
             const PredictionTarget& target);

    /// J u at the located points, bitwise interpolate()'s. velocity is resized to n if needed.
    void interpolate(const PredictionView& u, PointArrays& velocity) const;
    /// J u and (1/2) curl u at the located points (needs the derivatives), bitwise
    /// interpolate_with_rotation()'s. The outputs are resized to n if needed.
    void interpolate_with_rotation(const PredictionView& u, PointArrays& velocity,
                                   PointArrays& rotation) const;

    /// The located points whose z cell (floor(z/h), wrapped) is in `cells`: indices into the
    /// positions of the last locate(), a contiguous run of the bucket order.
    std::span<const std::size_t> points_in(ZCells cells) const;
    /// J u, and with `rotation` (1/2) curl u (needs the derivatives), from a window of the
    /// velocity around a slab (VelocityWindow: the planes from one below the z cells `cells`
    /// to two above them) at the located points in `cells` only; the other points' values are
    /// left as they are. Bitwise interpolate()'s and interpolate_with_rotation()'s values at
    /// those points. The outputs are resized to the located count if needed.
    void interpolate_window(const VelocityWindow& u, ZCells cells, PointArrays& velocity,
                            PointArrays* rotation) const;
    /// spread() (no rotlets) onto the faces of a z-slab alone: `slab_force` holds the whole
    /// grid's z cells `slab` as its planes 0 .. slab.end - slab.begin - 1 (a DistributedFlow's
    /// body force). Every located point whose kernel reaches the slab adds to its faces in the
    /// order spread() takes on the whole grid, so that each face is bitwise the serial one.
    /// Overwrites the whole field (what the slab's points do not reach, ghosts included, zero).
    void spread_slab(const PointArrays& force, const std::vector<double>& weight,
                     VectorField& slab_force, ZCells slab);
    /// add() onto a target that holds the z cells `slab` (its planes 0 .. count - 1), in the
    /// same way: each face of the slab gets what add() gives it on the whole grid, bitwise.
    void add_slab(const PointArrays& force, const std::vector<double>& weight, double scale,
                  const PredictionTarget& target, ZCells slab);

    int slab_count() const { return static_cast<int>(m_slab_first.size()) - 1; }

  private:
    /// [first, last) in bucket order of the points in the z cells `cells`.
    std::array<std::size_t, 2> bucket_range(ZCells cells) const;
    /// The kernel's derivative in each direction at offset 1/2 (the only one the rotation and
    /// the rotlets take): a / sqrt(1 - 3 a^2) (roma_stencil_derivative), from which the three
    /// derivative weights follow.
    struct StencilSlope {
        double ratio[3];
    };
    /// Visits the located points slab by slab in the colouring's order (see the class
    /// comment), calling before(slab, k) ahead of each z-cell k and visit(e) for each point
    /// (e: its place in bucket order). A `before` that returns a bool skips the cell's points
    /// where it returns false.
    template <class Before, class Visit>
    void for_each_in_colour_order(Before before, Visit visit) const;
    /// The same order, restricted to the z cells whose kernels reach the z cells `slab`.
    template <class Visit> void for_each_reaching(ZCells slab, Visit visit) const;

    StaggeredGrid m_grid;
    std::vector<int> m_slab_first;           ///< first z-cell of each slab, plus nz at the end
    std::vector<std::array<int, 4>> m_clear; ///< z-plane ranges [0, 1), [2, 3) a slab clears
    std::vector<std::size_t> m_start;        ///< first entry of each (z, y) bucket in m_order
    std::vector<std::size_t> m_fill;
    std::vector<std::size_t> m_key;      ///< bucket of each point
    std::vector<std::size_t> m_order;    ///< point indices sorted by bucket (stable)
    std::vector<PointStencil> m_stencil; ///< stencils in bucket order
    std::vector<StencilSlope> m_slope;   ///< their derivatives, with `derivatives`
    bool m_has_derivatives = false;
};

} // namespace fibershear
