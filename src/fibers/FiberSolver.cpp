#include "fibers/FiberSolver.hpp"

#include "fibers/FiberKernels.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fibershear {

FiberSolver::Scratch::Scratch(int n)
    : star(3 * static_cast<std::size_t>(n)), rhs(3 * static_cast<std::size_t>(n)),
      pred(3 * static_cast<std::size_t>(n)), g(3 * static_cast<std::size_t>(n)), d(n), e(n),
      f(n), pivots(n), l1(n), l2(n), sub(n), diag(n), super(n), tension(n), work(n),
      seg(3 * static_cast<std::size_t>(n)) {}

FiberSolver::FiberSolver(int points_per_fiber, double bending, double dt)
    : m_points(points_per_fiber), m_bending(bending), m_dt(dt),
      m_ds(1.0 / (points_per_fiber - 1)) {
    if (points_per_fiber < 3 || !(bending >= 0.0) || !(dt > 0.0)) {
        throw std::invalid_argument("FiberSolver: need points >= 3, bending >= 0 and dt > 0");
    }
    const int n = m_points;
    std::vector<double> d(n), e(n, 0.0), f(n, 0.0);
    for (int i = 0; i < n; ++i) {
        d[i] = point_weight(i, n) / (dt * dt);
    }
    add_bending_matrix(n, bending / std::pow(m_ds, 4), d.data(), e.data(), f.data());
    m_pred_pivots.resize(n);
    m_pred_l1.resize(n);
    m_pred_l2.resize(n);
    factor_pentadiagonal(n, d.data(), e.data(), f.data(), m_pred_pivots.data(), m_pred_l1.data(),
                         m_pred_l2.data());
    m_scratch.assign(static_cast<std::size_t>(omp_get_max_threads()), Scratch(n));
}

void FiberSolver::step(FiberSet& fibers) {
    if (fibers.points_per_fiber() != m_points) {
        throw std::invalid_argument("FiberSolver::step: the FiberSet has another N_p");
    }
    if (static_cast<int>(m_scratch.size()) < omp_get_max_threads()) {
        // Only when the thread count grew since construction; never in a steady run.
        m_scratch.resize(static_cast<std::size_t>(omp_get_max_threads()), Scratch(m_points));
    }
    double max_error = 0.0;
    const int count = fibers.count();
#pragma omp parallel for schedule(static) reduction(max : max_error)
    for (int fiber = 0; fiber < count; ++fiber) {
        step_fiber(fibers, fiber, m_scratch[static_cast<std::size_t>(omp_get_thread_num())],
                   max_error);
    }
    m_inextensibility_error = max_error;
}

void FiberSolver::step_fiber(FiberSet& fibers, int fiber, Scratch& s, double& max_error) const {
    const int n = m_points;
    const double dt2 = m_dt * m_dt;
    const double ds = m_ds;
    const std::size_t base = fibers.index(fiber, 0);
    const std::size_t un = static_cast<std::size_t>(n);
    const std::vector<double>* pos[3] = {&fibers.position.x, &fibers.position.y,
                                         &fibers.position.z};
    const std::vector<double>* prev[3] = {&fibers.previous_position.x,
                                          &fibers.previous_position.y,
                                          &fibers.previous_position.z};
    const std::vector<double>* coupling[3] = {&fibers.coupling_force.x, &fibers.coupling_force.y,
                                              &fibers.coupling_force.z};
    const std::vector<double>* interaction[3] = {&fibers.interaction_force.x,
                                                 &fibers.interaction_force.y,
                                                 &fibers.interaction_force.z};
    const std::vector<double>* ub[3] = {&fibers.fluid_velocity.x, &fibers.fluid_velocity.y,
                                        &fibers.fluid_velocity.z};
    const std::vector<double>* ub_prev[3] = {&fibers.previous_fluid_velocity.x,
                                             &fibers.previous_fluid_velocity.y,
                                             &fibers.previous_fluid_velocity.z};

    // 1-2. X*, G = F^a - F + F^f, and the tension-free predictor: pred = X^p - X*.
    for (int c = 0; c < 3; ++c) {
        double* star = s.star.data() + c * un;
        double* g = s.g.data() + c * un;
        double* pred = s.pred.data() + c * un;
        for (int i = 0; i < n; ++i) {
            const std::size_t q = base + static_cast<std::size_t>(i);
            star[i] = 2.0 * (*pos[c])[q] - (*prev[c])[q];
            g[i] = ((*ub[c])[q] - (*ub_prev[c])[q]) / m_dt - (*coupling[c])[q] +
                   (*interaction[c])[q];
        }
        // Solved for the increment X^p - X* (not X^p itself): its round-off is relative to the
        // small increment, not to the coordinates (a fiber at rest stays at rest to 1e-16).
        bending_times(n, m_bending / (ds * ds * ds * ds), star, pred);
        for (int i = 0; i < n; ++i) {
            pred[i] = point_weight(i, n) * g[i] - pred[i];
        }
        solve_pentadiagonal(n, m_pred_pivots.data(), m_pred_l1.data(), m_pred_l2.data(), pred);
    }

    // 3. Tension on the half-points k = 0..n-2: row k is D*_k . (f_{k+1} - f_k) = ds (1 -
    // |D*_k|^2) / (2 dt^2) with f = f^T(T, D*) + (X^p - X*)/dt^2, times ds.
    const int m = n - 1;
    for (int k = 0; k < m; ++k) {
        for (int c = 0; c < 3; ++c) {
            const double* star = s.star.data() + c * un;
            s.seg[static_cast<std::size_t>(c * m + k)] = (star[k + 1] - star[k]) / ds;
        }
    }
    auto seg_dot = [&](int a, int b) {
        double sum = 0.0;
        for (int c = 0; c < 3; ++c) {
            sum += s.seg[static_cast<std::size_t>(c * m + a)] *
                   s.seg[static_cast<std::size_t>(c * m + b)];
        }
        return sum;
    };
    for (int k = 0; k < m; ++k) {
        const double wk = point_weight(k, n);
        const double wk1 = point_weight(k + 1, n);
        const double len2 = seg_dot(k, k);
        s.sub[k] = k > 0 ? seg_dot(k, k - 1) / wk : 0.0;
        s.super[k] = k < m - 1 ? seg_dot(k, k + 1) / wk1 : 0.0;
        s.diag[k] = -len2 * (1.0 / wk + 1.0 / wk1);
        double dg = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double* pred = s.pred.data() + c * un;
            const double gk = pred[k] / dt2;
            const double gk1 = pred[k + 1] / dt2;
            dg += s.seg[static_cast<std::size_t>(c * m + k)] * (gk1 - gk);
        }
        s.tension[k] = ds * ds * (1.0 - len2) / (2.0 * dt2) - ds * dg;
    }
    solve_tridiagonal(m, s.sub.data(), s.diag.data(), s.super.data(), s.tension.data(),
                      s.work.data());

    // 4. Position with tension and bending implicit.
    for (int i = 0; i < n; ++i) {
        s.d[i] = point_weight(i, n) / dt2;
        s.e[i] = 0.0;
        s.f[i] = 0.0;
    }
    add_bending_matrix(n, m_bending / (ds * ds * ds * ds), s.d.data(), s.e.data(), s.f.data());
    add_tension_matrix(n, s.tension.data(), 1.0 / (ds * ds), s.d.data(), s.e.data());
    factor_pentadiagonal(n, s.d.data(), s.e.data(), s.f.data(), s.pivots.data(), s.l1.data(),
                         s.l2.data());
    for (int c = 0; c < 3; ++c) {
        double* rhs = s.rhs.data() + c * un;
        const double* star = s.star.data() + c * un;
        const double* g = s.g.data() + c * un;
        // Increment form again: M (X^(n+1) - X*) = W G - (B K + L_T) X*.
        bending_times(n, m_bending / (ds * ds * ds * ds), star, rhs);
        tension_times(n, s.tension.data(), 1.0 / (ds * ds), star, rhs);
        for (int i = 0; i < n; ++i) {
            rhs[i] = point_weight(i, n) * g[i] - rhs[i];
        }
        solve_pentadiagonal(n, s.pivots.data(), s.l1.data(), s.l2.data(), rhs);
        for (int i = 0; i < n; ++i) {
            rhs[i] += star[i];
        }
    }

    // 5. Update the state; rhs now holds X^(n+1).
    PointArrays& position = fibers.position;
    PointArrays& previous = fibers.previous_position;
    PointArrays& velocity = fibers.velocity;
    std::vector<double>* out_pos[3] = {&position.x, &position.y, &position.z};
    std::vector<double>* out_prev[3] = {&previous.x, &previous.y, &previous.z};
    std::vector<double>* out_vel[3] = {&velocity.x, &velocity.y, &velocity.z};
    for (int c = 0; c < 3; ++c) {
        const double* next = s.rhs.data() + c * un;
        for (int i = 0; i < n; ++i) {
            const std::size_t q = base + static_cast<std::size_t>(i);
            const double now = (*out_pos[c])[q];
            (*out_prev[c])[q] = now;
            (*out_pos[c])[q] = next[i];
            (*out_vel[c])[q] = (next[i] - now) / m_dt;
        }
    }
    const std::size_t tbase = static_cast<std::size_t>(fiber) * static_cast<std::size_t>(m);
    for (int k = 0; k < m; ++k) {
        fibers.tension[tbase + static_cast<std::size_t>(k)] = s.tension[k];
        double len2 = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double* next = s.rhs.data() + c * un;
            const double dk = next[k + 1] - next[k];
            len2 += dk * dk;
        }
        max_error = std::max(max_error, std::abs(std::sqrt(len2) / ds - 1.0));
    }
}

double inextensibility_error(const FiberSet& fibers) {
    const int n = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    double max_error = 0.0;
    const int count = fibers.count();
#pragma omp parallel for schedule(static) reduction(max : max_error)
    for (int fiber = 0; fiber < count; ++fiber) {
        for (int k = 0; k + 1 < n; ++k) {
            const Vec3 seg = fibers.position.get(fibers.index(fiber, k + 1)) -
                             fibers.position.get(fibers.index(fiber, k));
            max_error = std::max(max_error, std::abs(norm(seg) / ds - 1.0));
        }
    }
    return max_error;
}

} // namespace fibershear
