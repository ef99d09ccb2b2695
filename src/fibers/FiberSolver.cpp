#include "fibers/FiberSolver.hpp"

#include "fibers/FiberKernels.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fibershear {

template <int W> FiberSolver::LaneScratch<W>::LaneScratch(int n) {
    const std::size_t un = static_cast<std::size_t>(n);
    const std::size_t um = static_cast<std::size_t>(n - 1);
    for (std::vector<V>* a : {&star, &pred, &g, &t, &bend}) {
        a->resize(3 * un);
    }
    seg.resize(3 * um);
    schur.resize(um * um);
    for (std::vector<V>* a : {&tension, &correction, &residual, &inverse_diagonal}) {
        a->resize(um);
    }
}

namespace {

std::vector<double> trapezoidal_weights(int n) {
    std::vector<double> w(static_cast<std::size_t>(std::max(n, 0)));
    for (int i = 0; i < n; ++i) {
        w[static_cast<std::size_t>(i)] = point_weight(i, n);
    }
    return w;
}

/// The per-point arrays a step reads and writes, by component.
struct StepArrays {
    std::vector<double>* pos[3];
    std::vector<double>* prev[3];
    std::vector<double>* vel[3];
    const std::vector<double>* coupling[3];
    const std::vector<double>* interaction[3];
    const std::vector<double>* rotation[3];
    const std::vector<double>* ub[3];
    const std::vector<double>* ub_prev[3];
    explicit StepArrays(FiberSet& f)
        : pos{&f.position.x, &f.position.y, &f.position.z}, prev{&f.previous_position.x,
                                                                 &f.previous_position.y,
                                                                 &f.previous_position.z},
          vel{&f.velocity.x, &f.velocity.y, &f.velocity.z}, coupling{&f.coupling_force.x,
                                                                     &f.coupling_force.y,
                                                                     &f.coupling_force.z},
          interaction{&f.interaction_force.x, &f.interaction_force.y, &f.interaction_force.z},
          rotation{&f.rotation_force.x, &f.rotation_force.y, &f.rotation_force.z},
          ub{&f.fluid_velocity.x, &f.fluid_velocity.y, &f.fluid_velocity.z},
          ub_prev{&f.previous_fluid_velocity.x, &f.previous_fluid_velocity.y,
                  &f.previous_fluid_velocity.z} {}
};

} // namespace

FiberSolver::FiberSolver(int points_per_fiber, double bending, double dt)
    : FiberSolver(points_per_fiber, bending, dt, trapezoidal_weights(points_per_fiber)) {
    m_massless = false;
}

FiberSolver::FiberSolver(int points_per_fiber, double bending, double dt, std::vector<double> mass)
    : m_points(points_per_fiber), m_bending(bending), m_dt(dt), m_ds(1.0 / (points_per_fiber - 1)),
      m_mass(std::move(mass)), m_massless(true) {
    if (points_per_fiber < 3 || !(bending >= 0.0) || !(dt > 0.0)) {
        throw std::invalid_argument("FiberSolver: need points >= 3, bending >= 0 and dt > 0");
    }
    if (static_cast<int>(m_mass.size()) != points_per_fiber ||
        !std::all_of(m_mass.begin(), m_mass.end(), [](double x) { return x > 0.0; })) {
        throw std::invalid_argument("FiberSolver: need one positive mass per point");
    }
    const int n = m_points;
    const int m = n - 1;
    const std::size_t un = static_cast<std::size_t>(n);
    std::vector<double> d(un), e(un, 0.0), f(un, 0.0);
    for (int i = 0; i < n; ++i) {
        d[i] = m_mass[static_cast<std::size_t>(i)] / (dt * dt);
    }
    add_bending_matrix(n, bending / std::pow(m_ds, 4), d.data(), e.data(), f.data());
    m_pivots.resize(un);
    m_l1.resize(un);
    m_l2.resize(un);
    factor_pentadiagonal(n, d.data(), e.data(), f.data(), m_pivots.data(), m_l1.data(),
                         m_l2.data());
    // Q = E M0^-1 E^T / ds from the columns of M0^-1.
    std::vector<double> inverse(un * un);
    std::vector<double> column(un);
    for (int j = 0; j < n; ++j) {
        std::fill(column.begin(), column.end(), 0.0);
        column[static_cast<std::size_t>(j)] = 1.0;
        solve_pentadiagonal(n, m_pivots.data(), m_l1.data(), m_l2.data(), column.data());
        for (int i = 0; i < n; ++i) {
            inverse[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                    static_cast<std::size_t>(j)] = column[static_cast<std::size_t>(i)];
        }
    }
    auto inv = [&](int i, int j) {
        return inverse[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                       static_cast<std::size_t>(j)];
    };
    m_q.resize(static_cast<std::size_t>(m) * static_cast<std::size_t>(m));
    for (int k = 0; k < m; ++k) {
        for (int l = 0; l < m; ++l) {
            m_q[(static_cast<std::size_t>(k) * static_cast<std::size_t>(m) +
                 static_cast<std::size_t>(l))] =
                (inv(k + 1, l + 1) - inv(k + 1, l) - inv(k, l + 1) + inv(k, l)) / m_ds;
        }
    }
    m_scratch.assign(static_cast<std::size_t>(omp_get_max_threads()), LaneScratch<1>(n));
}

void FiberSolver::step(FiberSet& fibers) {
    if (m_massless) {
        throw std::logic_error("FiberSolver::step: this solver was made for step_massless");
    }
    run(fibers, nullptr, nullptr);
}

void FiberSolver::step_massless(FiberSet& fibers, const PointArrays& fluid_prediction,
                                PointArrays& force_increment) {
    if (!m_massless) {
        throw std::logic_error("FiberSolver::step_massless: this solver was made for step");
    }
    if (force_increment.x.size() != fibers.total_points()) {
        force_increment.resize(fibers.total_points());
    }
    run(fibers, &fluid_prediction, &force_increment);
}

void FiberSolver::step_massless(FiberSet& fibers, const PointArrays& fluid_prediction,
                                PointArrays& force_increment, const std::vector<int>& subset) {
    if (!m_massless) {
        throw std::logic_error("FiberSolver::step_massless: this solver was made for step");
    }
    if (force_increment.x.size() != fibers.total_points()) {
        force_increment.resize(fibers.total_points());
    }
    run(fibers, &fluid_prediction, &force_increment, &subset);
}

void FiberSolver::run(FiberSet& fibers, const PointArrays* prediction, PointArrays* increment,
                      const std::vector<int>* subset) {
    if (fibers.points_per_fiber() != m_points) {
        throw std::invalid_argument("FiberSolver::step: the FiberSet has another N_p");
    }
    const auto threads = static_cast<std::size_t>(omp_get_max_threads());
    if (m_scratch.size() < threads) {
        // Only when the thread count grew since construction; never in a steady run.
        m_scratch.resize(threads, LaneScratch<1>(m_points));
    }
    if (m_batch_scratch.size() < threads) {
        // Once (the first step), and when the thread count grows.
        m_batch_scratch.resize(threads, LaneScratch<batch>(m_points));
    }
    double max_error = 0.0;
    const int count = subset != nullptr ? static_cast<int>(subset->size()) : fibers.count();
    const auto fiber_of = [&](int q) {
        return subset != nullptr ? (*subset)[static_cast<std::size_t>(q)] : q;
    };
    // The fibers in batches of `batch`, the remainder one by one: every fiber's result is
    // the same either way (step_lanes), so neither the batching nor the thread count changes
    // a bit.
    const int batches = count / batch;
    const int items = batches + (count - batches * batch);
#pragma omp parallel for schedule(static) reduction(max : max_error)
    for (int q = 0; q < items; ++q) {
        const auto thread = static_cast<std::size_t>(omp_get_thread_num());
        if (q < batches) {
            int ids[batch];
            for (int v = 0; v < batch; ++v) {
                ids[v] = fiber_of(q * batch + v);
            }
            step_lanes<batch>(fibers, ids, m_batch_scratch[thread], max_error, prediction,
                              increment);
        } else {
            const int id = fiber_of(batches * batch + (q - batches));
            step_lanes<1>(fibers, &id, m_scratch[thread], max_error, prediction, increment);
        }
    }
    m_inextensibility_error = max_error;
}

template <int W>
void FiberSolver::step_lanes(FiberSet& fibers, const int* fiber, LaneScratch<W>& s,
                             double& max_error, const PointArrays* prediction,
                             PointArrays* increment) const {
    // Each V holds the W fibers' values of one entry; each statement below is one fiber's
    // operation made one vector instruction over the fibers (each lane rounds as scalar code
    // would, so a fiber's result does not depend on W).
    using V = typename LaneTypes<W>::Value;
    using Mask = typename LaneTypes<W>::Mask;
    const int n = m_points;
    const int m = n - 1;
    const double ds = m_ds;
    const double inv_dt = 1.0 / m_dt;
    const double stiffness = m_bending / (ds * ds * ds * ds);
    const std::size_t un = static_cast<std::size_t>(n);
    const std::size_t um = static_cast<std::size_t>(m);
    std::size_t base[W];
    for (int v = 0; v < W; ++v) {
        base[v] = fibers.index(fiber[v], 0);
    }
    PointArrays& position = fibers.position;
    const StepArrays arrays(fibers);
    std::vector<double>* const* pos = arrays.pos;
    std::vector<double>* const* prev = arrays.prev;
    std::vector<double>* const* vel = arrays.vel;
    const std::vector<double>* const* coupling = arrays.coupling;
    const std::vector<double>* const* interaction = arrays.interaction;
    const std::vector<double>* const* rotation = arrays.rotation;
    const std::vector<double>* const* ub = arrays.ub;
    const std::vector<double>* const* ub_prev = arrays.ub_prev;
    // The values of the batch's fibers at point i of an array.
    const auto gather = [&](const double* a, int i) {
        V out;
        for (int v = 0; v < W; ++v) {
            out[v] = a[base[v] + static_cast<std::size_t>(i)];
        }
        return out;
    };
    const double* D = m_pivots.data();
    const double* l1 = m_l1.data();
    const double* l2 = m_l2.data();
    // solve_pentadiagonal on every lane of x[n].
    const auto solve_m0 = [&](V* x) { solve_pentadiagonal(n, D, l1, l2, x); };

    // 1-2. X*, G = F^a - F + F^f (eq. pinal), predictor increment pred = X^p - X*. Massless:
    //      X* = X^n + dt J u* (where the fluid would carry the points) and G = F^f - F^(n-1),
    //      the forces the coupling has not yet given the fluid (docs/fibers.md).
    for (int c = 0; c < 3; ++c) {
        V* star = s.star.data() + c * un;
        V* g = s.g.data() + c * un;
        V* pred = s.pred.data() + c * un;
        V* bend = s.bend.data() + c * un;
        const double* f_int = interaction[c]->data();
        const double* f_rot = rotation[c]->data();
        const double* f_cpl = coupling[c]->data();
        if (prediction == nullptr) {
            for (int i = 0; i < n; ++i) {
                star[i] = 2.0 * gather(pos[c]->data(), i) - gather(prev[c]->data(), i);
                g[i] = (gather(ub[c]->data(), i) - gather(ub_prev[c]->data(), i)) * inv_dt -
                       gather(f_cpl, i) + gather(f_int, i) + gather(f_rot, i);
            }
        } else {
            const double* jx = c == 0 ? prediction->x.data()
                                      : (c == 1 ? prediction->y.data() : prediction->z.data());
            for (int i = 0; i < n; ++i) {
                star[i] = gather(pos[c]->data(), i) + m_dt * gather(jx, i);
                g[i] = gather(f_int, i) + gather(f_rot, i) - gather(f_cpl, i);
            }
        }
        bending_times(n, stiffness, star, bend);
        for (int i = 0; i < n; ++i) {
            pred[i] = point_weight(i, n) * g[i] - bend[i];
        }
        solve_m0(pred);
    }

    // 3. Tension: P T = D*_k . (pred_{k+1} - pred_k) - ds (1 - |D*_k|^2) / 2, with
    //    P = Gram(D*) o Q, factored lane by lane.
    for (int c = 0; c < 3; ++c) {
        const V* star = s.star.data() + c * un;
        V* seg = s.seg.data() + c * um;
        for (int k = 0; k < m; ++k) {
            seg[k] = (star[k + 1] - star[k]) / ds;
        }
    }
    const V* sx = s.seg.data();
    const V* sy = sx + um;
    const V* sz = sy + um;
    V* schur = s.schur.data();
    const auto entry = [um](int k, int l) {
        return static_cast<std::size_t>(k) * um + static_cast<std::size_t>(l);
    };
    for (int k = 0; k < m; ++k) {
        for (int l = 0; l <= k; ++l) {
            const V gram = sx[k] * sx[l] + sy[k] * sy[l] + sz[k] * sz[l];
            schur[entry(k, l)] = gram * m_q[entry(k, l)];
        }
        V rhs = -0.5 * ds * (1.0 - (sx[k] * sx[k] + sy[k] * sy[k] + sz[k] * sz[k]));
        for (int c = 0; c < 3; ++c) {
            const V* pred = s.pred.data() + c * un;
            rhs += s.seg[c * um + static_cast<std::size_t>(k)] * (pred[k + 1] - pred[k]);
        }
        s.tension[static_cast<std::size_t>(k)] = rhs;
    }
    V* inverse_diagonal = s.inverse_diagonal.data();
    cholesky_factor(m, schur, inverse_diagonal);
    const auto solve_p = [&](V* x) { cholesky_solve(m, schur, x, inverse_diagonal); };
    solve_p(s.tension.data());

    // 4. X^(n+1) - X* = pred + M0^-1 t(T), then Newton corrections of the dropped quadratic
    //    term |D^(n+1) - D*|^2 (of order (motion per step / ds)^2: 2e-3 for a strongly bent
    //    fiber at B~ = 0.2) with the same factored P as approximate Jacobian; each correction
    //    gains a factor |D - D*| ~ 0.05, so well-resolved steps need none. Each lane corrects
    //    until its residual is below the tolerance (at most max_corrections); a lane that has
    //    stopped keeps its values.
    Mask active = Mask{} == 0; // every lane
    const auto add_tension = [&](const V* tension) {
        for (int c = 0; c < 3; ++c) {
            const V* seg = s.seg.data() + c * um;
            V* t = s.t.data() + c * un;
            for (int i = 0; i < n; ++i) {
                const V right = i < m ? tension[i] * seg[i] : V{} + 0.0;
                const V left = i > 0 ? tension[i - 1] * seg[i - 1] : V{} + 0.0;
                t[i] = (right - left) / ds;
            }
            solve_m0(t);
            V* pred = s.pred.data() + c * un;
            for (int i = 0; i < n; ++i) {
                pred[i] = active ? pred[i] + t[i] : pred[i];
            }
        }
    };
    const auto residual = [&]() {
        V worst = V{} + 0.0;
        for (int k = 0; k < m; ++k) {
            V len2 = V{} + 0.0;
            for (int c = 0; c < 3; ++c) {
                const V* star = s.star.data() + c * un;
                const V* pred = s.pred.data() + c * un;
                const V d = ((star[k + 1] - star[k]) + (pred[k + 1] - pred[k])) / ds;
                len2 += d * d;
            }
            const V r = 1.0 - len2;
            s.residual[static_cast<std::size_t>(k)] = r;
            // std::max(worst, std::abs(r)), lane by lane (a NaN keeps worst, as there).
            const V magnitude = r < 0.0 ? -r : r;
            worst = worst < magnitude ? magnitude : worst;
        }
        return worst;
    };
    add_tension(s.tension.data());
    V worst = residual();
    for (int iteration = 0; iteration < max_corrections; ++iteration) {
        active = active && (worst > tolerance);
        bool any = false;
        for (int v = 0; v < W; ++v) {
            any = any || active[v] != 0;
        }
        if (!any) {
            break;
        }
        for (int k = 0; k < m; ++k) {
            s.correction[static_cast<std::size_t>(k)] =
                -0.5 * ds * s.residual[static_cast<std::size_t>(k)];
        }
        solve_p(s.correction.data());
        for (int k = 0; k < m; ++k) {
            const auto q = static_cast<std::size_t>(k);
            s.tension[q] = active ? s.tension[q] + s.correction[q] : s.tension[q];
        }
        add_tension(s.correction.data());
        worst = residual();
    }

    // 5. Update the state, fiber by fiber. Massless: the force increment the local fluid mass
    //    took up, dF = (m_i / w_i) (X^(n+1) - X*) / dt^2 per unit fiber mass.
    const double inv_dt2 = inv_dt * inv_dt;
    for (int c = 0; c < 3; ++c) {
        const V* star = s.star.data() + c * un;
        const V* pred = s.pred.data() + c * un;
        double* p = pos[c]->data();
        double* pp = prev[c]->data();
        double* u = vel[c]->data();
        double* out = increment == nullptr
                          ? nullptr
                          : (c == 0 ? increment->x.data()
                                    : (c == 1 ? increment->y.data() : increment->z.data()));
        for (int i = 0; i < n; ++i) {
            const double share = m_mass[static_cast<std::size_t>(i)] / point_weight(i, n);
            const V dF = share * pred[i] * inv_dt2;
            const V next = star[i] + pred[i];
            for (int v = 0; v < W; ++v) {
                const std::size_t q = base[v] + static_cast<std::size_t>(i);
                if (out != nullptr) {
                    out[q] = dF[v];
                }
                const double now = p[q];
                pp[q] = now;
                p[q] = next[v];
                u[q] = (next[v] - now) * inv_dt;
            }
        }
    }
    for (int v = 0; v < W; ++v) {
        const std::size_t tbase = static_cast<std::size_t>(fiber[v]) * um;
        for (int k = 0; k < m; ++k) {
            fibers.tension[tbase + static_cast<std::size_t>(k)] =
                s.tension[static_cast<std::size_t>(k)][v];
            const Vec3 d = position.get(base[v] + static_cast<std::size_t>(k) + 1) -
                           position.get(base[v] + static_cast<std::size_t>(k));
            max_error = std::max(max_error, std::abs(norm(d) / ds - 1.0));
        }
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
