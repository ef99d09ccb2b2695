#pragma once
/// \file FluidKernels.hpp
/// Point kernels of the flow step on the staggered grid (docs/design.md section 3). Each takes
/// pointers to the point (i, j, k) in each field and the fields' strides (x stride 1), so the
/// driver's loops in FractionalStep.cpp stay vectorisable. Spacing dx in every direction.
///
/// Convection is the divergence form div(u u) of the paper's eq. NS, second order on the MAC
/// grid: each flux is the product of two-point averages at the cell centre (normal flux) or
/// at the cell edge (cross flux), e.g. for u, (uu) at centres and (uv) at the x-y edges.

namespace fibershear {

/// Strides in y and z of the four staggered fields (the x stride is 1).
struct FieldStrides {
    long u_j, u_k, v_j, v_k, w_j, w_k;
};

/// x-component of div(u u) at the u-face (i, j, k), 1/(4 dx) times the flux differences.
inline double convection_x(const double* u, const double* v, const double* w, const FieldStrides& s,
                           double quarter_inv_dx) {
    const double uu_e = (u[0] + u[1]) * (u[0] + u[1]);
    const double uu_w = (u[-1] + u[0]) * (u[-1] + u[0]);
    const double uv_n = (u[0] + u[s.u_j]) * (v[s.v_j - 1] + v[s.v_j]);
    const double uv_s = (u[-s.u_j] + u[0]) * (v[-1] + v[0]);
    const double uw_t = (u[0] + u[s.u_k]) * (w[s.w_k - 1] + w[s.w_k]);
    const double uw_b = (u[-s.u_k] + u[0]) * (w[-1] + w[0]);
    return quarter_inv_dx * (uu_e - uu_w + uv_n - uv_s + uw_t - uw_b);
}

/// y-component of div(u u) at the v-face (i, j, k), 1 <= j <= ny - 1.
inline double convection_y(const double* u, const double* v, const double* w, const FieldStrides& s,
                           double quarter_inv_dx) {
    const double uv_e = (u[1 - s.u_j] + u[1]) * (v[0] + v[1]);
    const double uv_w = (u[-s.u_j] + u[0]) * (v[-1] + v[0]);
    const double vv_n = (v[0] + v[s.v_j]) * (v[0] + v[s.v_j]);
    const double vv_s = (v[-s.v_j] + v[0]) * (v[-s.v_j] + v[0]);
    const double vw_t = (w[s.w_k - s.w_j] + w[s.w_k]) * (v[0] + v[s.v_k]);
    const double vw_b = (w[-s.w_j] + w[0]) * (v[-s.v_k] + v[0]);
    return quarter_inv_dx * (uv_e - uv_w + vv_n - vv_s + vw_t - vw_b);
}

/// z-component of div(u u) at the w-face (i, j, k).
inline double convection_z(const double* u, const double* v, const double* w, const FieldStrides& s,
                           double quarter_inv_dx) {
    const double uw_e = (u[1 - s.u_k] + u[1]) * (w[0] + w[1]);
    const double uw_w = (u[-s.u_k] + u[0]) * (w[-1] + w[0]);
    const double vw_n = (v[s.v_j - s.v_k] + v[s.v_j]) * (w[0] + w[s.w_j]);
    const double vw_s = (v[-s.v_k] + v[0]) * (w[-s.w_j] + w[0]);
    const double ww_t = (w[0] + w[s.w_k]) * (w[0] + w[s.w_k]);
    const double ww_b = (w[-s.w_k] + w[0]) * (w[-s.w_k] + w[0]);
    return quarter_inv_dx * (uw_e - uw_w + vw_n - vw_s + ww_t - ww_b);
}

/// dx^2 times the 7-point Laplacian at f[0].
inline double laplacian_dx2(const double* f, long stride_j, long stride_k) {
    return f[-1] + f[1] + f[-stride_j] + f[stride_j] + f[-stride_k] + f[stride_k] - 6.0 * f[0];
}

/// The explicit part of the Crank-Nicolson AB2 momentum equation (docs/design.md section 3):
/// u + dt (-(alpha N^n + beta N^(n-1)) - grad p + f) + (dt / (2 Re)) Lap u, with
/// diffusion_dx2 = dt / (2 Re dx^2) and lap_dx2 = dx^2 Lap u.
inline double momentum_rhs(double u, double n_new, double n_old, double alpha, double beta,
                           double grad_p, double force, double dt, double diffusion_dx2,
                           double lap_dx2) {
    return u + dt * (force - grad_p - alpha * n_new - beta * n_old) + diffusion_dx2 * lap_dx2;
}

/// The largest time step of the AB2 + Crank-Nicolson scheme in the Couette cell, in
/// 1/gamma_dot: the advective limit (|u| / dx) dt <= cfl_limit at the wall speed Ly/2, for
/// spacing dx and channel height Ly (in L). The one formula that `NavierStokes` and the input
/// check both use.
inline double advective_dt_limit(double spacing, double channel_height, double cfl_limit) {
    return cfl_limit * spacing / (0.5 * channel_height);
}

} // namespace fibershear
