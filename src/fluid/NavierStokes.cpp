#include "fluid/NavierStokes.hpp"

#include "fluid/Boundary.hpp"
#include "fluid/FluidKernels.hpp"
#include "fluid/Operators.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fibershear {

namespace {

std::size_t cells(const StaggeredGrid& g, Location loc) {
    return static_cast<std::size_t>(g.points(loc, 0)) * g.points(loc, 1) * g.points(loc, 2);
}

/// Accumulates the wall time of a scope into a timer.
class ScopedTimer {
  public:
    explicit ScopedTimer(double& total) : m_total(total), m_start(omp_get_wtime()) {}
    ~ScopedTimer() { m_total += omp_get_wtime() - m_start; }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

  private:
    double& m_total;
    double m_start;
};

} // namespace

NavierStokes::NavierStokes(const StaggeredGrid& grid, double reynolds, double dt,
                           unsigned fftw_flags)
    : m_grid(grid), m_reynolds(reynolds), m_dt(dt), m_b(dt / (2.0 * reynolds)),
      m_solver(grid, fftw_flags), m_velocity(grid), m_force(grid), m_pressure(grid) {
    if (!(reynolds > 0.0) || !(dt > 0.0)) {
        throw std::invalid_argument("NavierStokes: reynolds and dt must be > 0");
    }
    m_convection[0].assign(cells(grid, Location::FaceX), 0.0);
    // v has ny - 1 unknown planes (the walls are fixed).
    m_convection[1].assign(static_cast<std::size_t>(grid.nx()) * (grid.ny() - 1) * grid.nz(), 0.0);
    m_convection[2].assign(cells(grid, Location::FaceZ), 0.0);
    m_rhs[0] = m_solver.make_buffer(BoundaryKind::DirichletGhost);
    // One plane more than the v unknowns need, left zero: the wall v = 0 of the top wall, read
    // (with weight 0) by an interpolation of the prediction at exactly 1.5 dx from it.
    m_rhs[1] = m_solver.make_buffer(BoundaryKind::DirichletGhost);
    m_rhs[2] = m_solver.make_buffer(BoundaryKind::DirichletGhost);
    m_phi = m_solver.make_buffer(BoundaryKind::NeumannCenter);
    set_couette();
}

void NavierStokes::set_couette() {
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

void NavierStokes::set_rest() {
    m_velocity.fill(0.0);
    m_pressure.fill(0.0);
    reset_history();
}

void NavierStokes::reset_history() {
    m_time = 0.0;
    m_steps = 0;
    m_first = true;
    fill_velocity_ghosts(m_velocity, wall_velocity());
    fill_ghosts(m_pressure, BoundaryKind::NeumannCenter);
}

void NavierStokes::restore_clock(double time, long steps, bool has_history) {
    m_time = time;
    m_steps = steps;
    m_first = !has_history;
    fill_velocity_ghosts(m_velocity, wall_velocity());
    fill_ghosts(m_pressure, BoundaryKind::NeumannCenter);
}

void NavierStokes::step() {
    predict();
    finish_step();
}

void NavierStokes::predict() {
    {
        ScopedTimer t(m_timers.convection);
        explicit_terms();
    }
    {
        ScopedTimer t(m_timers.helmholtz);
        solve_helmholtz();
    }
}

PredictionView NavierStokes::prediction() const {
    const long row = m_solver.row_length();
    const long plane = static_cast<long>(m_grid.nz()) * row;
    PredictionView view;
    view.x = FaceView<Location::FaceX>{m_rhs[0].get(), 0,           plane,      row,
                                       m_grid.nx(),    m_grid.ny(), m_grid.nz()};
    // v's plane p holds face j = p + 1 (the walls j = 0 and ny are not stored; the spare plane
    // after the last one is zero, for a kernel weight of exactly 0 on the top wall).
    view.y = FaceView<Location::FaceY>{m_rhs[1].get(), -plane,          plane,      row,
                                       m_grid.nx(),    m_grid.ny() + 1, m_grid.nz()};
    view.z = FaceView<Location::FaceZ>{m_rhs[2].get(), 0,           plane,      row,
                                       m_grid.nx(),    m_grid.ny(), m_grid.nz()};
    return view;
}

std::array<double*, 3> NavierStokes::prediction_storage() {
    return {m_rhs[0].get(), m_rhs[1].get(), m_rhs[2].get()};
}

void NavierStokes::add_to_prediction(const VectorField& f, double scale) {
    ScopedTimer t(m_timers.convection);
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    double* us = m_rhs[0].get();
    double* vs = m_rhs[1].get();
    double* ws = m_rhs[2].get();
    const SpectralSolver& sol = m_solver;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            double* u = us + sol.plane_index(0, j, k);
            double* w = ws + sol.plane_index(0, j, k);
            const double* fu = f.x.data() + f.x.index(0, j, k);
            const double* fw = f.z.data() + f.z.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                u[i] += scale * fu[i];
                w[i] += scale * fw[i];
            }
            if (j == 0) {
                continue;
            }
            double* v = vs + sol.plane_index(0, j - 1, k);
            const double* fv = f.y.data() + f.y.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                v[i] += scale * fv[i];
            }
        }
    }
}

void NavierStokes::finish_step() {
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
// the solver's plane buffers. The moving walls enter both Crank-Nicolson levels: through the
// ghosts in the explicit half and as 2 (dt/(2Re dx^2)) U_wall in the first and last planes.
void NavierStokes::explicit_terms() {
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    const double dt = m_dt;
    const double inv_dx = 1.0 / m_grid.dx();
    const double q = 0.25 * inv_dx;
    const double c = m_b * inv_dx * inv_dx;
    const double alpha = m_first ? 1.0 : 1.5;
    const double beta = m_first ? 0.0 : -0.5;
    const double lift_u =
        m_solver.wall_rhs_coefficient(BoundaryKind::DirichletGhost, m_b) * wall_velocity();
    const FaceXField& u = m_velocity.x;
    const FaceYField& v = m_velocity.y;
    const FaceZField& w = m_velocity.z;
    const FieldStrides s{u.stride_j(), u.stride_k(), v.stride_j(),
                         v.stride_k(), w.stride_j(), w.stride_k()};
    const long p_j = m_pressure.stride_j();
    const long p_k = m_pressure.stride_k();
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
            double* ru = rhs_u + m_solver.plane_index(0, j, k);
            double* rw = rhs_w + m_solver.plane_index(0, j, k);
            const double lift = (j == 0 ? -lift_u : 0.0) + (j == ny - 1 ? lift_u : 0.0);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                const double nn = convection_x(pu + i, pv + i, pw + i, s, q);
                const double grad_p = (pp[i] - pp[i - 1]) * inv_dx;
                ru[i] = momentum_rhs(pu[i], nn, hu[i], alpha, beta, grad_p, fu[i], dt, c,
                                     laplacian_dx2(pu + i, s.u_j, s.u_k)) +
                        lift;
                hu[i] = nn;
            }
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                const double nn = convection_z(pu + i, pv + i, pw + i, s, q);
                const double grad_p = (pp[i] - pp[i - p_k]) * inv_dx;
                rw[i] = momentum_rhs(pw[i], nn, hw[i], alpha, beta, grad_p, fw[i], dt, c,
                                     laplacian_dx2(pw + i, s.w_j, s.w_k));
                hw[i] = nn;
            }
            if (j == 0) {
                continue;
            }
            double* hv = n_v + (static_cast<std::size_t>(k) * (ny - 1) + (j - 1)) * nx;
            double* rv = rhs_v + m_solver.plane_index(0, j - 1, k);
            // v-face (i, j, k) sits below cell (i, j, k): u and w at the same (i, j, k) index
            // are the cell's, as convection_y expects.
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                const double nn = convection_y(pu + i, pv + i, pw + i, s, q);
                const double grad_p = (pp[i] - pp[i - p_j]) * inv_dx;
                rv[i] = momentum_rhs(pv[i], nn, hv[i], alpha, beta, grad_p, fv[i], dt, c,
                                     laplacian_dx2(pv + i, s.v_j, s.v_k));
                hv[i] = nn;
            }
        }
    }
}

// Step 2: Crank-Nicolson, one direct Helmholtz solve per component.
void NavierStokes::solve_helmholtz() {
    m_solver.solve_in_place(BoundaryKind::DirichletGhost, 1.0, m_b, m_rhs[0].get());
    m_solver.solve_in_place(BoundaryKind::DirichletFace, 1.0, m_b, m_rhs[1].get());
    m_solver.solve_in_place(BoundaryKind::DirichletGhost, 1.0, m_b, m_rhs[2].get());
}

// Step 3: Lap phi = div u* / dt with zero normal derivative at the walls (v* = 0 there), and
// the first half of the incremental pressure update, p -= dt/(2Re) Lap phi = (1/(2Re)) div u*
// (exact, since the solve is). u* is read from the plane buffers, periodic in x and z.
void NavierStokes::solve_poisson() {
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    const double scale = 1.0 / (m_grid.dx() * m_dt);
    const double b = m_b;
    const double* us = m_rhs[0].get();
    const double* vs = m_rhs[1].get();
    const double* ws = m_rhs[2].get();
    double* phi = m_phi.get();
    const SpectralSolver& sol = m_solver;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        const int kp = (k + 1 == nz) ? 0 : k + 1;
        for (int j = 0; j < ny; ++j) {
            const double* u = us + sol.plane_index(0, j, k);
            const double* w = ws + sol.plane_index(0, j, k);
            const double* wp = ws + sol.plane_index(0, j, kp);
            // v* at the walls j = 0 and ny is zero.
            const double* vb = j > 0 ? vs + sol.plane_index(0, j - 1, k) : nullptr;
            const double* vt = j < ny - 1 ? vs + sol.plane_index(0, j, k) : nullptr;
            double* r = phi + sol.plane_index(0, j, k);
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
    m_solver.solve_in_place(BoundaryKind::NeumannCenter, 0.0, -1.0, phi);
}

// Step 4: u = u* - dt grad phi on the unknown faces, p += phi, then the ghosts.
void NavierStokes::project() {
    const int nx = m_grid.nx();
    const int ny = m_grid.ny();
    const int nz = m_grid.nz();
    const double g = m_dt / m_grid.dx();
    const double* us = m_rhs[0].get();
    const double* vs = m_rhs[1].get();
    const double* ws = m_rhs[2].get();
    const double* phi = m_phi.get();
    const SpectralSolver& sol = m_solver;
    FaceXField& ux = m_velocity.x;
    FaceYField& uy = m_velocity.y;
    FaceZField& uz = m_velocity.z;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
        const int km = (k == 0) ? nz - 1 : k - 1;
        for (int j = 0; j < ny; ++j) {
            const double* f = phi + sol.plane_index(0, j, k);
            const double* fkm = phi + sol.plane_index(0, j, km);
            const double* u_star = us + sol.plane_index(0, j, k);
            const double* w_star = ws + sol.plane_index(0, j, k);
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
            const double* fjm = phi + sol.plane_index(0, j - 1, k);
            const double* v_star = vs + sol.plane_index(0, j - 1, k);
            double* v = uy.data() + uy.index(0, j, k);
#pragma omp simd
            for (int i = 0; i < nx; ++i) {
                v[i] = v_star[i] - g * (f[i] - fjm[i]);
            }
        }
    }
    fill_velocity_ghosts(m_velocity, wall_velocity());
    fill_ghosts(m_pressure, BoundaryKind::NeumannCenter);
}

double NavierStokes::wall_shear_stress() const {
    const FaceXField& u = m_velocity.x;
    const double U = wall_velocity();
    const int ny = m_grid.ny();
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int k = 0; k < u.nk(); ++k) {
        for (int i = 0; i < u.ni(); ++i) {
            // du/dy at the wall from the first value and the wall velocity, half a cell apart.
            sum += (u(i, 0, k) + U) + (U - u(i, ny - 1, k));
        }
    }
    return sum * 2.0 / m_grid.dx() / (2.0 * u.ni() * u.nk());
}

double NavierStokes::max_divergence() const {
    const VectorField& u = m_velocity;
    const double inv_dx = 1.0 / m_grid.dx();
    double div_max = 0.0;
#pragma omp parallel for reduction(max : div_max) schedule(static)
    for (int k = 0; k < m_grid.nz(); ++k) {
        for (int j = 0; j < m_grid.ny(); ++j) {
            for (int i = 0; i < m_grid.nx(); ++i) {
                const double div = (u.x(i + 1, j, k) - u.x(i, j, k) + u.y(i, j + 1, k) -
                                    u.y(i, j, k) + u.z(i, j, k + 1) - u.z(i, j, k)) *
                                   inv_dx;
                div_max = std::max(div_max, std::abs(div));
            }
        }
    }
    const double u_max = std::max({max_abs(u.x), max_abs(u.y), max_abs(u.z)});
    return u_max > 0.0 ? div_max * m_grid.dx() / u_max : div_max;
}

double NavierStokes::cfl() const {
    const VectorField& u = m_velocity;
    double m = 0.0;
#pragma omp parallel for reduction(max : m) schedule(static)
    for (int k = 0; k < m_grid.nz(); ++k) {
        for (int j = 0; j < m_grid.ny(); ++j) {
            for (int i = 0; i < m_grid.nx(); ++i) {
                const double a = std::max(std::abs(u.x(i, j, k)), std::abs(u.x(i + 1, j, k))) +
                                 std::max(std::abs(u.y(i, j, k)), std::abs(u.y(i, j + 1, k))) +
                                 std::max(std::abs(u.z(i, j, k)), std::abs(u.z(i, j, k + 1)));
                m = std::max(m, a);
            }
        }
    }
    return m * m_dt / m_grid.dx();
}

std::vector<double> NavierStokes::mean_profile() const {
    const FaceXField& u = m_velocity.x;
    std::vector<double> profile(static_cast<std::size_t>(m_grid.ny()), 0.0);
    for (int j = 0; j < m_grid.ny(); ++j) {
        double sum = 0.0;
        for (int k = 0; k < u.nk(); ++k) {
            for (int i = 0; i < u.ni(); ++i) {
                sum += u(i, j, k);
            }
        }
        profile[static_cast<std::size_t>(j)] = sum / (static_cast<double>(u.ni()) * u.nk());
    }
    return profile;
}

double NavierStokes::reynolds_stress() const {
    const std::vector<double> mean = mean_profile();
    const VectorField& u = m_velocity;
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int k = 0; k < m_grid.nz(); ++k) {
        for (int j = 0; j < m_grid.ny(); ++j) {
            for (int i = 0; i < m_grid.nx(); ++i) {
                const double uc =
                    0.5 * (u.x(i, j, k) + u.x(i + 1, j, k)) - mean[static_cast<std::size_t>(j)];
                const double vc = 0.5 * (u.y(i, j, k) + u.y(i, j + 1, k));
                sum += uc * vc;
            }
        }
    }
    return m_reynolds * sum / static_cast<double>(m_grid.cell_count());
}

double NavierStokes::max_stable_dt(const StaggeredGrid& grid, double cfl_limit) {
    return advective_dt_limit(grid.dx(), grid.ly(), cfl_limit);
}

} // namespace fibershear
