#pragma once
/// \file FieldView.hpp
/// A read-only view of one velocity component's values on its staggered faces in any affine
/// storage: value (i, j, k) at data[origin + i + j stride_j + k stride_k]. It views a Field
/// (ghosts included in the storage, not used) and the flow solver's plane buffers (the
/// predicted velocity u* of a step, before its projection) alike, so that the interpolation
/// reads either without a copy. Only in-range indices are valid: i < ni, j < nj, k < nk.

#include "grid/Field.hpp"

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

} // namespace fibershear
