#include "fluid/FractionalStep.hpp"

#include "fluid/FluidKernels.hpp"
#include "fluid/Operators.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fibershear {

namespace {

/// The coefficients of momentum_rhs in one step.
struct MomentumCoefficients {
    double alpha;         ///< AB2 weight of N^n (1 on an Euler step)
    double beta;          ///< AB2 weight of N^(n-1) (0 on an Euler step)
    double dt;            ///< time step
    double diffusion_dx2; ///< dt / (2 Re dx^2)
    double inv_dx;        ///< 1 / dx
    double quarter_inv_dx;
};

/// One x row of step 1 for one velocity component: rhs[i] = momentum_rhs(...) (+ lift when
/// Lifted) and history[i] = N^n. u, v, w: the row's start in each velocity field (the
/// component's own among them, `own`, with strides own_j, own_k); pressure: the row's start in
/// the pressure, the pressure behind each face at -pressure_back; force: the component's row.
template <double (*Convection)(const double*, const double*, const double*, const FieldStrides&,
                               double),
          bool Lifted>
void momentum_row(int nx, const MomentumCoefficients& m, const double* u, const double* v,
                  const double* w, const FieldStrides& s, const double* own, long own_j, long own_k,
                  const double* pressure, long pressure_back, const double* force, double lift,
                  double* history, double* rhs) {
    // The coefficients as locals: the stores to rhs and history (doubles) could otherwise
    // alias the struct's doubles and force their reloads on every face.
    const double alpha = m.alpha, beta = m.beta, dt = m.dt, c = m.diffusion_dx2;
    const double inv_dx = m.inv_dx, q = m.quarter_inv_dx;
#pragma omp simd
    for (int i = 0; i < nx; ++i) {
        const double nn = Convection(u + i, v + i, w + i, s, q);
        const double grad_p = (pressure[i] - pressure[i - pressure_back]) * inv_dx;
        double r = momentum_rhs(own[i], nn, history[i], alpha, beta, grad_p, force[i], dt, c,
                                laplacian_dx2(own + i, own_j, own_k));
        if constexpr (Lifted) {
            r += lift;
        }
        rhs[i] = r;
        history[i] = nn;
    }
}

} // namespace

FractionalStep::FractionalStep(const StaggeredGrid& grid, const StaggeredGrid& field_grid,
                               double reynolds, double dt, const char* solver)
    : m_grid(grid), m_field_grid(field_grid), m_layout{2 * (grid.nx() / 2 + 1), field_grid.nz()},
      m_reynolds(reynolds), m_dt(dt), m_b(dt / (2.0 * reynolds)), m_velocity(field_grid),
      m_force(field_grid), m_pressure(field_grid) {
    if (!(reynolds > 0.0) || !(dt > 0.0)) {
        throw std::invalid_argument(std::string(solver) + ": reynolds and dt must be > 0");
    }
    const auto nx = static_cast<std::size_t>(field_grid.nx());
    const auto ny = static_cast<std::size_t>(field_grid.ny());
    const auto nz = static_cast<std::size_t>(field_grid.nz());
    m_convection[0].assign(nx * ny * nz, 0.0);
    m_convection[1].assign(nx * (ny - 1) * nz, 0.0); // v has ny - 1 unknown planes
    m_convection[2].assign(nx * ny * nz, 0.0);
    // Every buffer has ny planes. v's has one more than its ny - 1 unknowns, left zero: the
    // wall v = 0 of the top wall, read (with weight 0) by an interpolation of the prediction
    // at exactly 1.5 dx from it.
    const std::size_t doubles = ny * nz * static_cast<std::size_t>(m_layout.row_length);
    for (FftwBuffer& rhs : m_rhs) {
        rhs = make_fftw_buffer(doubles);
    }
    m_phi = make_fftw_buffer(doubles);
}

void FractionalStep::set_couette() {
    m_velocity.fill(0.0);
    m_pressure.fill(0.0);
    const double half = wall_velocity();
    FaceXField& u = m_velocity.x;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < u.nk(); ++k) {
        for (int j = 0; j < u.nj(); ++j) {
            const double y = m_grid.coordinate(Location::FaceX, 1, j);
            for (int i = 0; i < u.ni(); ++i) {
                u(i, j, k) = y - half;
            }
        }
    }
    reset_history();
}

void FractionalStep::set_rest() {
    m_velocity.fill(0.0);
    m_pressure.fill(0.0);
    reset_history();
}

void FractionalStep::reset_history() {
    restore_clock(0.0, 0, false);
}

void FractionalStep::restore_clock(double time, long steps, bool has_history) {
    m_time = time;
    m_steps = steps;
    m_first = !has_history;
    fill_all_ghosts();
}

void FractionalStep::fill_all_ghosts() {
    fill_velocity_ghosts(m_velocity, wall_velocity());
    fill_ghosts(m_pressure, BoundaryKind::NeumannCenter);
    fill_z_ghosts();
}

void FractionalStep::step() {
    predict();
    finish_step();
}

PredictionView FractionalStep::prediction() const {
    const long row = m_layout.row_length;
    const long plane = static_cast<long>(m_layout.z_planes) * row;
    const int nx = m_field_grid.nx();
    const int ny = m_field_grid.ny();
    const int nz = m_field_grid.nz();
    PredictionView view;
    view.x = FaceView<Location::FaceX>{m_rhs[0].get(), 0, plane, row, nx, ny, nz};
    // v's plane p holds face j = p + 1 (the walls j = 0 and ny are not stored; the spare plane
    // after the last one is zero, for a kernel weight of exactly 0 on the top wall).
    view.y = FaceView<Location::FaceY>{m_rhs[1].get(), -plane, plane, row, nx, ny + 1, nz};
    view.z = FaceView<Location::FaceZ>{m_rhs[2].get(), 0, plane, row, nx, ny, nz};
    return view;
}

std::array<double*, 3> FractionalStep::prediction_storage() {
    return {m_rhs[0].get(), m_rhs[1].get(), m_rhs[2].get()};
}

void FractionalStep::predict() {
    {
        ScopedTimer t(m_timers.convection);
        explicit_terms();
    }
    {
        ScopedTimer t(m_timers.helmholtz);
        solve_helmholtz();
    }
}

void FractionalStep::finish_step() {
    {
        ScopedTimer t(m_timers.poisson);
        solve_poisson();
    }
    {
        ScopedTimer t(m_timers.projection);
        project();
    }
    m_first = false;
    m_time += m_dt;
    ++m_steps;
}

// Step 1: the right-hand sides of the three Helmholtz problems (I - dt/(2Re) Lap) u* = rhs,
// with AB2 convection (Euler on the first step), the old pressure gradient (incremental
// projection), the body force and the explicit half of the diffusion, written straight into
// the plane buffers. The moving walls enter both Crank-Nicolson levels: through the ghosts in
// the explicit half and as 2 (dt/(2Re dx^2)) U_wall in the first and last planes. The
// stencils reach the z ghost planes (periodic copies, or the neighbouring ranks' planes).
void FractionalStep::explicit_terms() {
    const int nx = m_field_grid.nx();
    const int ny = m_field_grid.ny();
    const int nz = m_field_grid.nz();
    const double inv_dx = 1.0 / m_grid.dx();
    const MomentumCoefficients m{
        m_first ? 1.0 : 1.5, m_first ? 0.0 : -0.5, m_dt, m_b * inv_dx * inv_dx, inv_dx,
        0.25 * inv_dx};
    const double lift_u =
        wall_rhs_coefficient(BoundaryKind::DirichletGhost, m_b, m_grid.dx()) * wall_velocity();
    const FaceXField& u = m_velocity.x;
    const FaceYField& v = m_velocity.y;
    const FaceZField& w = m_velocity.z;
    const FieldStrides s{u.stride_j(), u.stride_k(), v.stride_j(),
                         v.stride_k(), w.stride_j(), w.stride_k()};
    const long p_j = m_pressure.stride_j();
    const long p_k = m_pressure.stride_k();
    const PlaneLayout layout = m_layout;
    double* rhs_u = m_rhs[0].get();
    double* rhs_v = m_rhs[1].get();
    double* rhs_w = m_rhs[2].get();
    double* n_u = m_convection[0].data();
    double* n_v = m_convection[1].data();
    double* n_w = m_convection[2].data();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            const long iu = u.index(0, j, k);
            const long iv = v.index(0, j, k);
            const long iw = w.index(0, j, k);
            const long ip = m_pressure.index(0, j, k);
            const double* pu = u.data() + iu;
            const double* pv = v.data() + iv;
            const double* pw = w.data() + iw;
            const double* pp = m_pressure.data() + ip;
            const double* fu = m_force.x.data() + iu;
            const double* fv = m_force.y.data() + iv;
            const double* fw = m_force.z.data() + iw;
            const std::size_t row = (static_cast<std::size_t>(k) * ny + j) * nx;
            double* hu = n_u + row;
            double* hw = n_w + row;
            double* ru = rhs_u + layout.index(0, j, k);
            double* rw = rhs_w + layout.index(0, j, k);
            const double lift = (j == 0 ? -lift_u : 0.0) + (j == ny - 1 ? lift_u : 0.0);
            momentum_row<convection_x, true>(nx, m, pu, pv, pw, s, pu, s.u_j, s.u_k, pp, 1, fu,
                                             lift, hu, ru);
            momentum_row<convection_z, false>(nx, m, pu, pv, pw, s, pw, s.w_j, s.w_k, pp, p_k, fw,
                                              0.0, hw, rw);
            if (j == 0) {
                continue;
            }
            double* hv = n_v + (static_cast<std::size_t>(k) * (ny - 1) + (j - 1)) * nx;
            double* rv = rhs_v + layout.index(0, j - 1, k);
            // v-face (i, j, k) sits below cell (i, j, k): u and w at the same (i, j, k) index
            // are the cell's, as convection_y expects.
            momentum_row<convection_y, false>(nx, m, pu, pv, pw, s, pv, s.v_j, s.v_k, pp, p_j, fv,
                                              0.0, hv, rv);
        }
    }
}

// Step 2: Crank-Nicolson, one direct Helmholtz solve per component.
void FractionalStep::solve_helmholtz() {
    solve(BoundaryKind::DirichletGhost, 1.0, m_b, m_rhs[0].get());
    solve(BoundaryKind::DirichletFace, 1.0, m_b, m_rhs[1].get());
    solve(BoundaryKind::DirichletGhost, 1.0, m_b, m_rhs[2].get());
}

// Step 3: Lap phi = div u* / dt with zero normal derivative at the walls (v* = 0 there), and
// the first half of the incremental pressure update, p -= dt/(2Re) Lap phi = (1/(2Re)) div u*
// (exact, since the solve is). u* is read from the plane buffers, periodic in x; w* of the
// plane above the last from w_star_after_last().
void FractionalStep::solve_poisson() {
    const PlaneRows w_after = w_star_after_last();
    const int nx = m_field_grid.nx();
    const int ny = m_field_grid.ny();
    const int nz = m_field_grid.nz();
    const double scale = 1.0 / (m_grid.dx() * m_dt);
    const double b = m_b;
    const PlaneLayout layout = m_layout;
    const double* us = m_rhs[0].get();
    const double* vs = m_rhs[1].get();
    const double* ws = m_rhs[2].get();
    double* phi = m_phi.get();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            const double* u = us + layout.index(0, j, k);
            const double* w = ws + layout.index(0, j, k);
            const double* wp = k + 1 < nz ? ws + layout.index(0, j, k + 1) : w_after.row(j);
            // v* at the walls j = 0 and ny is zero.
            const double* vb = j > 0 ? vs + layout.index(0, j - 1, k) : nullptr;
            const double* vt = j < ny - 1 ? vs + layout.index(0, j, k) : nullptr;
            double* r = phi + layout.index(0, j, k);
            double* p = m_pressure.data() + m_pressure.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                const double u_east = (i + 1 < nx) ? u[i + 1] : u[0];
                const double v_top = vt != nullptr ? vt[i] : 0.0;
                const double v_bottom = vb != nullptr ? vb[i] : 0.0;
                const double div = (u_east - u[i] + v_top - v_bottom + wp[i] - w[i]) * scale;
                r[i] = div;
                p[i] -= b * div;
            }
        }
    }
    solve(BoundaryKind::NeumannCenter, 0.0, -1.0, phi);
}

// Step 4: u = u* - dt grad phi on the unknown faces, p += phi, then the ghosts; phi of the
// plane below the first from phi_before_first().
void FractionalStep::project() {
    const PlaneRows phi_before = phi_before_first();
    const int nx = m_field_grid.nx();
    const int ny = m_field_grid.ny();
    const int nz = m_field_grid.nz();
    const double g = m_dt / m_grid.dx();
    const PlaneLayout layout = m_layout;
    const double* us = m_rhs[0].get();
    const double* vs = m_rhs[1].get();
    const double* ws = m_rhs[2].get();
    const double* phi = m_phi.get();
    FaceXField& ux = m_velocity.x;
    FaceYField& uy = m_velocity.y;
    FaceZField& uz = m_velocity.z;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            const double* f = phi + layout.index(0, j, k);
            const double* fkm = k > 0 ? phi + layout.index(0, j, k - 1) : phi_before.row(j);
            const double* u_star = us + layout.index(0, j, k);
            const double* w_star = ws + layout.index(0, j, k);
            double* u = ux.data() + ux.index(0, j, k);
            double* w = uz.data() + uz.index(0, j, k);
            double* p = m_pressure.data() + m_pressure.index(0, j, k);
            u[0] = u_star[0] - g * (f[0] - f[nx - 1]);
#pragma omp simd
            for (int i = 1; i < nx; ++i) {
                u[i] = u_star[i] - g * (f[i] - f[i - 1]);
            }
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                w[i] = w_star[i] - g * (f[i] - fkm[i]);
                p[i] += f[i];
            }
            if (j == 0) {
                continue;
            }
            const double* fjm = phi + layout.index(0, j - 1, k);
            const double* v_star = vs + layout.index(0, j - 1, k);
            double* v = uy.data() + uy.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                v[i] = v_star[i] - g * (f[i] - fjm[i]);
            }
        }
    }
    fill_all_ghosts();
}

double FractionalStep::max_divergence() const {
    const VectorField& u = m_velocity;
    const double inv_dx = 1.0 / m_grid.dx();
    double div_max = 0.0;
#pragma omp parallel for reduction(max : div_max) schedule(static)
    for (int k = 0; k < m_field_grid.nz(); ++k) {
        for (int j = 0; j < m_field_grid.ny(); ++j) {
            for (int i = 0; i < m_field_grid.nx(); ++i) {
                const double div = (u.x(i + 1, j, k) - u.x(i, j, k) + u.y(i, j + 1, k) -
                                    u.y(i, j, k) + u.z(i, j, k + 1) - u.z(i, j, k)) *
                                   inv_dx;
                div_max = std::max(div_max, std::abs(div));
            }
        }
    }
    double maxima[2] = {div_max, std::max({max_abs(u.x), max_abs(u.y), max_abs(u.z)})};
    reduce_max(maxima, 2);
    const double u_max = maxima[1];
    return u_max > 0.0 ? maxima[0] * m_grid.dx() / u_max : maxima[0];
}

double FractionalStep::cfl() const {
    const VectorField& u = m_velocity;
    double m = 0.0;
#pragma omp parallel for reduction(max : m) schedule(static)
    for (int k = 0; k < m_field_grid.nz(); ++k) {
        for (int j = 0; j < m_field_grid.ny(); ++j) {
            for (int i = 0; i < m_field_grid.nx(); ++i) {
                const double a = std::max(std::abs(u.x(i, j, k)), std::abs(u.x(i + 1, j, k))) +
                                 std::max(std::abs(u.y(i, j, k)), std::abs(u.y(i, j + 1, k))) +
                                 std::max(std::abs(u.z(i, j, k)), std::abs(u.z(i, j, k + 1)));
                m = std::max(m, a);
            }
        }
    }
    reduce_max(&m, 1);
    return m * m_dt / m_grid.dx();
}

} // namespace fibershear
