#pragma once
/// \file FieldView.hpp
/// A read-only view of one velocity component's values on its staggered faces in any affine
/// storage: value (i, j, k) at data[origin + i + j stride_j + k stride_k]. It views a Field
/// (ghosts included in the storage, not used) and the flow solver's plane buffers (the
/// predicted velocity u* of a step, before its projection) alike, so that the interpolation
/// reads either without a copy. Only in-range indices are valid: i < ni, j < nj, k < nk.

#include "grid/Field.hpp"

#include <vector>

namespace fibershear {

template <Location Loc> struct FaceView {
    static constexpr Location location = Loc;
    const double* values = nullptr;
    long origin = 0;
    long stride_j_ = 0;
    long stride_k_ = 0;
    int ni_ = 0, nj_ = 0, nk_ = 0;

    FaceView() = default;
    FaceView(const double* v, long o, long sj, long sk, int ni, int nj, int nk)
        : values(v), origin(o), stride_j_(sj), stride_k_(sk), ni_(ni), nj_(nj), nk_(nk) {}
    /// The stored points of a Field.
    explicit FaceView(const Field<Loc>& f)
        : values(f.data()), origin(f.index(0, 0, 0)), stride_j_(f.stride_j()),
          stride_k_(f.stride_k()), ni_(f.ni()), nj_(f.nj()), nk_(f.nk()) {}

    int ni() const { return ni_; }
    int nj() const { return nj_; }
    int nk() const { return nk_; }
    long stride_j() const { return stride_j_; }
    long index(int i, int j, int k) const { return origin + i + j * stride_j_ + k * stride_k_; }
    const double* data() const { return values; }
};

/// The three components of a velocity seen through FaceViews.
struct PredictionView {
    FaceView<Location::FaceX> x;
    FaceView<Location::FaceY> y;
    FaceView<Location::FaceZ> z;

    PredictionView() = default;
    explicit PredictionView(const VectorField& u) : x(u.x), y(u.y), z(u.z) {}
};

/// One velocity component on a run of z planes of the whole grid around a rank's z-slab,
/// stored compactly [plane][j][i] (docs/scaling.md, "Fibers across ranks"): what the kernels
/// of the points in the slab's z cells read. index() takes the whole grid's z index
/// (0 <= k < nk, as the kernel stencils wrap it) and finds its plane in the window, periodic
/// in z; only the window's planes are valid.
template <Location Loc> struct WindowView {
    static constexpr Location location = Loc;
    const double* values = nullptr;
    int ni_ = 0, nj_ = 0;
    int nk_ = 0;     ///< the whole grid's z planes
    int k_first = 0; ///< the whole grid's z index of the window's first plane (may be -1)

    int ni() const { return ni_; }
    int nj() const { return nj_; }
    int nk() const { return nk_; }
    long stride_j() const { return ni_; }
    long index(int i, int j, int k) const {
        int plane = k - k_first;
        if (plane < 0) {
            plane += nk_;
        } else if (plane >= nk_) {
            plane -= nk_;
        }
        return i + static_cast<long>(j) * ni_ + static_cast<long>(plane) * ni_ * nj_;
    }
    const double* data() const { return values; }
};

/// A velocity's three components on the planes around a slab (WindowView), with their storage:
/// values[c] holds component c's planes, [plane][j][i] over the view's ni x nj faces.
struct VelocityWindow {
    WindowView<Location::FaceX> x;
    WindowView<Location::FaceY> y;
    WindowView<Location::FaceZ> z;
    std::vector<double> values[3];
};

} // namespace fibershear
