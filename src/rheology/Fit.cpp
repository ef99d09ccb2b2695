#include "rheology/Fit.hpp"

#include "core/Error.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

namespace fibershear {

namespace {

/// A model in its search parameters q: value and gradient d f / d q at x.
using ModelFn = std::function<double(double x, const std::vector<double>& q, double* gradient)>;

struct Problem {
    const FitData* data;
    const ModelFn* model;
    std::size_t parameters;
};

double weight_of(const FitData& data, std::size_t i) {
    return data.y_stderr.empty() ? 1.0 : 1.0 / data.y_stderr[i];
}

std::vector<double> to_vector(const gsl_vector* v) {
    std::vector<double> out(v->size);
    for (std::size_t i = 0; i < v->size; ++i) {
        out[i] = gsl_vector_get(v, i);
    }
    return out;
}

int residual_callback(const gsl_vector* q, void* params, gsl_vector* f) {
    const auto& problem = *static_cast<const Problem*>(params);
    const FitData& data = *problem.data;
    const std::vector<double> qv = to_vector(q);
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        const double value = (*problem.model)(data.x[i], qv, nullptr);
        if (!std::isfinite(value)) {
            return GSL_EDOM;
        }
        gsl_vector_set(f, i, (value - data.y[i]) * weight_of(data, i));
    }
    return GSL_SUCCESS;
}

int jacobian_callback(const gsl_vector* q, void* params, gsl_matrix* jacobian) {
    const auto& problem = *static_cast<const Problem*>(params);
    const FitData& data = *problem.data;
    const std::vector<double> qv = to_vector(q);
    std::vector<double> gradient(problem.parameters);
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        (*problem.model)(data.x[i], qv, gradient.data());
        for (std::size_t j = 0; j < problem.parameters; ++j) {
            gsl_matrix_set(jacobian, i, j, gradient[j] * weight_of(data, i));
        }
    }
    return GSL_SUCCESS;
}

/// Restores GSL's error handler on scope exit: GSL's default handler aborts the process.
class GslErrorHandlerOff {
  public:
    GslErrorHandlerOff() : m_previous(gsl_set_error_handler_off()) {}
    ~GslErrorHandlerOff() { gsl_set_error_handler(m_previous); }
    GslErrorHandlerOff(const GslErrorHandlerOff&) = delete;
    GslErrorHandlerOff& operator=(const GslErrorHandlerOff&) = delete;

  private:
    gsl_error_handler_t* m_previous;
};

struct LeastSquares {
    std::vector<double> q;          ///< optimum in search parameters
    std::vector<double> covariance; ///< row-major p x p, (J^T W J)^-1, unscaled
    double chi2 = 0.0;
    int iterations = 0;
};

LeastSquares least_squares(const FitData& data, const ModelFn& model, std::vector<double> start,
                           const std::string& what) {
    const std::size_t n = data.x.size();
    const std::size_t p = start.size();
    GslErrorHandlerOff guard;
    Problem problem{&data, &model, p};

    gsl_multifit_nlinear_fdf fdf;
    fdf.f = residual_callback;
    fdf.df = jacobian_callback;
    fdf.fvv = nullptr;
    fdf.n = n;
    fdf.p = p;
    fdf.params = &problem;
    gsl_multifit_nlinear_parameters settings = gsl_multifit_nlinear_default_parameters();
    auto workspace =
        std::unique_ptr<gsl_multifit_nlinear_workspace, decltype(&gsl_multifit_nlinear_free)>(
            gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &settings, n, p),
            &gsl_multifit_nlinear_free);
    auto q0 = std::unique_ptr<gsl_vector, decltype(&gsl_vector_free)>(gsl_vector_alloc(p),
                                                                      &gsl_vector_free);
    for (std::size_t j = 0; j < p; ++j) {
        gsl_vector_set(q0.get(), j, start[j]);
    }
    if (gsl_multifit_nlinear_init(q0.get(), &fdf, workspace.get()) != GSL_SUCCESS) {
        throw InputError(what + ": the model cannot be evaluated at the starting guess");
    }
    int info = 0;
    // Tolerances: relative step 1e-10, gradient 1e-10 (GSL's recommended range is 1e-8..1e-12).
    const int status = gsl_multifit_nlinear_driver(500, 1e-10, 1e-10, 0.0, nullptr, nullptr, &info,
                                                   workspace.get());
    LeastSquares out;
    const gsl_vector* f = gsl_multifit_nlinear_residual(workspace.get());
    gsl_blas_ddot(f, f, &out.chi2);
    if (status != GSL_SUCCESS) {
        // Data that lie on the law (residuals at round-off) stall the step tests: no step
        // can lower chi2 any more. Such an optimum is exact, not a failure.
        double scale = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double wy = data.y[i] * weight_of(data, i);
            scale += wy * wy;
        }
        if (!(out.chi2 <= 1e-20 * std::max(1.0, scale))) {
            throw InputError(what + ": the least-squares fit did not converge (" +
                             gsl_strerror(status) + ")");
        }
    }
    out.q = to_vector(gsl_multifit_nlinear_position(workspace.get()));
    out.iterations = static_cast<int>(gsl_multifit_nlinear_niter(workspace.get()));
    auto covariance = std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)>(
        gsl_matrix_alloc(p, p), &gsl_matrix_free);
    gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(workspace.get()), 0.0, covariance.get());
    out.covariance.resize(p * p);
    for (std::size_t i = 0; i < p; ++i) {
        for (std::size_t j = 0; j < p; ++j) {
            out.covariance[i * p + j] = gsl_matrix_get(covariance.get(), i, j);
        }
    }
    return out;
}

void require_points(const FitData& data, std::size_t needed, const std::string& what) {
    if (data.x.size() < needed) {
        throw InputError(what + ": needs at least " + std::to_string(needed) +
                         " points with finite x and y, got " + std::to_string(data.x.size()));
    }
}

/// Ordinary least-squares line y = a + b x.
void straight_line(const std::vector<double>& x, const std::vector<double>& y, double& a,
                   double& b) {
    const double n = static_cast<double>(x.size());
    double sx = 0.0;
    double sy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sx += x[i];
        sy += y[i];
    }
    const double mx = sx / n;
    const double my = sy / n;
    double sxx = 0.0;
    double sxy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    b = sxx > 0.0 ? sxy / sxx : 0.0;
    a = my - b * mx;
}

/// Fills chi2, dof, residuals and the scaled errors common to both laws.
void finish(FitResult& result, const FitData& data, const LeastSquares& ls,
            const std::vector<double>& variances) {
    result.weighted = !data.y_stderr.empty();
    result.chi2 = ls.chi2;
    std::size_t free_parameters = 0;
    for (const auto& parameter : result.parameters) {
        free_parameters += parameter.fixed ? 0 : 1;
    }
    result.dof = static_cast<int>(data.x.size() - free_parameters);
    const double scale = result.weighted ? 1.0 : (result.dof > 0 ? result.chi2 / result.dof : 0.0);
    std::size_t k = 0;
    for (auto& parameter : result.parameters) {
        if (!parameter.fixed) {
            parameter.stderr_value = std::sqrt(std::max(0.0, variances[k++] * scale));
        }
    }
    result.iterations = ls.iterations;
    result.x = data.x;
    result.residuals.resize(data.x.size());
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        result.residuals[i] = data.y[i] - result.evaluate(data.x[i]);
    }
}

} // namespace

double power_law(double gamma, double k, double m) {
    return k * std::pow(gamma, -m);
}

double maron_pierce(double phi, double alpha, double phi_m, double beta) {
    return alpha * std::pow(1.0 - phi / phi_m, -beta);
}

std::string FitResult::model_name() const {
    return model == FitModel::power_law ? "power-law" : "maron-pierce";
}

const FitParameter& FitResult::parameter(const std::string& name) const {
    for (const auto& p : parameters) {
        if (p.name == name) {
            return p;
        }
    }
    throw std::out_of_range("fit result has no parameter " + name);
}

double FitResult::evaluate(double x_value) const {
    if (model == FitModel::power_law) {
        return power_law(x_value, parameter("k").value, parameter("m").value);
    }
    return maron_pierce(x_value, parameter("alpha").value, parameter("phi_m").value,
                        parameter("beta").value);
}

FitData clean_fit_data(const FitData& data) {
    if (data.y.size() != data.x.size() ||
        (!data.y_stderr.empty() && data.y_stderr.size() != data.x.size())) {
        throw InputError("fit: the x, y and y-stderr columns differ in length");
    }
    FitData out;
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        if (!std::isfinite(data.x[i]) || !std::isfinite(data.y[i])) {
            continue;
        }
        out.x.push_back(data.x[i]);
        out.y.push_back(data.y[i]);
        if (!data.y_stderr.empty()) {
            const double s = data.y_stderr[i];
            if (!std::isfinite(s) || !(s > 0.0)) {
                throw InputError("fit: row " + std::to_string(i + 1) +
                                 " has no positive finite standard error of y (" +
                                 std::to_string(s) + "); a weighted fit needs one for every point");
            }
            out.y_stderr.push_back(s);
        }
    }
    return out;
}

FitResult fit_power_law(const FitData& raw) {
    const std::string what = "power-law fit";
    const FitData data = clean_fit_data(raw);
    require_points(data, 3, what);
    std::vector<double> log_x(data.x.size());
    std::vector<double> log_y(data.x.size());
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        if (!(data.x[i] > 0.0) || !(data.y[i] > 0.0)) {
            throw InputError(what + ": needs x > 0 and y > 0, row " + std::to_string(i + 1) +
                             " has x = " + std::to_string(data.x[i]) +
                             ", y = " + std::to_string(data.y[i]));
        }
        log_x[i] = std::log(data.x[i]);
        log_y[i] = std::log(data.y[i]);
    }
    double a = 0.0;
    double b = 0.0;
    straight_line(log_x, log_y, a, b);
    const ModelFn model = [](double x, const std::vector<double>& q, double* gradient) {
        const double power = std::pow(x, -q[1]);
        if (gradient != nullptr) {
            gradient[0] = power;
            gradient[1] = -q[0] * power * std::log(x);
        }
        return q[0] * power;
    };
    const LeastSquares ls = least_squares(data, model, {std::exp(a), -b}, what);
    FitResult result;
    result.model = FitModel::power_law;
    result.parameters = {{"k", ls.q[0], 0.0, false}, {"m", ls.q[1], 0.0, false}};
    finish(result, data, ls, {ls.covariance[0], ls.covariance[3]});
    return result;
}

FitResult fit_maron_pierce(const FitData& raw, const MaronPierceOptions& options) {
    const std::string what = "Maron-Pierce fit";
    const FitData data = clean_fit_data(raw);
    const bool beta_free = !options.beta.has_value();
    require_points(data, beta_free ? 4 : 3, what);
    double phi_max = 0.0;
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        if (!(data.x[i] >= 0.0) || !(data.y[i] > 0.0)) {
            throw InputError(what + ": needs phi >= 0 and eta > 0, row " + std::to_string(i + 1) +
                             " has phi = " + std::to_string(data.x[i]) +
                             ", eta = " + std::to_string(data.y[i]));
        }
        phi_max = std::max(phi_max, data.x[i]);
    }
    if (options.beta && !(*options.beta > 0.0)) {
        throw InputError(what + ": a fixed beta must be > 0, got " + std::to_string(*options.beta));
    }
    if (options.phi_m_start && !(*options.phi_m_start > phi_max)) {
        throw InputError(what + ": the starting phi_m = " + std::to_string(*options.phi_m_start) +
                         " must exceed the largest volume fraction of the data, " +
                         std::to_string(phi_max));
    }
    if (options.alpha_start && !(*options.alpha_start > 0.0)) {
        throw InputError(what + ": the starting alpha must be > 0");
    }
    const double beta0 = options.beta.value_or(1.0);
    // eta^(-1/beta) = alpha^(-1/beta) (1 - phi/phi_m) is a straight line in phi.
    std::vector<double> z(data.x.size());
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        z[i] = std::pow(data.y[i], -1.0 / beta0);
    }
    double a = 0.0;
    double b = 0.0;
    straight_line(data.x, z, a, b);
    double phi_m0 = (b < 0.0 && a > 0.0) ? -a / b : 1.2 * phi_max + 1e-3;
    if (!(phi_m0 > phi_max)) {
        phi_m0 = 1.05 * phi_max + 1e-3;
    }
    if (options.phi_m_start) {
        phi_m0 = *options.phi_m_start;
    }
    double alpha0 = a > 0.0 ? std::pow(a, -beta0) : data.y.front();
    if (options.alpha_start) {
        alpha0 = *options.alpha_start;
    }

    // Search in q = ln(phi_m - phi_max) so that every trial phi_m stays above the data.
    const double fixed_beta = beta0;
    const ModelFn model = [phi_max, beta_free, fixed_beta](double x, const std::vector<double>& q,
                                                           double* gradient) {
        const double alpha = q[0];
        const double gap = std::exp(q[1]);
        const double phi_m = phi_max + gap;
        const double beta = beta_free ? q[2] : fixed_beta;
        const double u = 1.0 - x / phi_m;
        const double value = alpha * std::pow(u, -beta);
        if (gradient != nullptr) {
            gradient[0] = value / alpha;
            // d/dphi_m of (1 - x/phi_m)^-beta = -beta u^(-beta-1) x / phi_m^2; chain rule to q.
            gradient[1] = value * (-beta) / u * (x / (phi_m * phi_m)) * gap;
            if (beta_free) {
                gradient[2] = -std::log(u) * value;
            }
        }
        return value;
    };
    std::vector<double> start = {alpha0, std::log(phi_m0 - phi_max)};
    if (beta_free) {
        start.push_back(beta0);
    }
    const LeastSquares ls = least_squares(data, model, start, what);
    const std::size_t p = start.size();
    const double gap = std::exp(ls.q[1]);
    FitResult result;
    result.model = FitModel::maron_pierce;
    result.parameters = {{"alpha", ls.q[0], 0.0, false},
                         {"phi_m", phi_max + gap, 0.0, false},
                         {"beta", beta_free ? ls.q[2] : fixed_beta, 0.0, !beta_free}};
    // phi_m = phi_max + e^q: its variance is e^(2q) var(q), exact to first order (the same as
    // the covariance computed with the Jacobian in phi_m at the optimum).
    std::vector<double> variances = {ls.covariance[0], ls.covariance[p + 1] * gap * gap};
    if (beta_free) {
        variances.push_back(ls.covariance[2 * p + 2]);
    }
    finish(result, data, ls, variances);
    return result;
}

std::string describe_fit(const FitResult& fit) {
    std::string out;
    char line[160];
    for (const auto& p : fit.parameters) {
        if (p.fixed) {
            std::snprintf(line, sizeof line, "%s = %.6g (fixed)\n", p.name.c_str(), p.value);
        } else {
            std::snprintf(line, sizeof line, "%s = %.6g +- %.3g\n", p.name.c_str(), p.value,
                          p.stderr_value);
        }
        out += line;
    }
    std::snprintf(line, sizeof line, "chi2 = %.6g (dof %d, %s)\n", fit.chi2, fit.dof,
                  fit.weighted ? "weighted" : "unweighted");
    out += line;
    for (std::size_t i = 0; i < fit.x.size(); ++i) {
        std::snprintf(line, sizeof line, "residual x = %.6g: %.4g\n", fit.x[i], fit.residuals[i]);
        out += line;
    }
    return out;
}

std::vector<GroupFit> fit_groups(const FitData& data, const std::vector<std::string>& group_keys,
                                 const std::function<FitResult(const FitData&)>& fit) {
    if (group_keys.size() != data.x.size()) {
        throw InputError("fit: the group column and the data differ in length");
    }
    std::vector<GroupFit> out;
    std::vector<FitData> groups;
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        std::size_t g = 0;
        while (g < out.size() && out[g].group != group_keys[i]) {
            ++g;
        }
        if (g == out.size()) {
            out.push_back({group_keys[i], {}});
            groups.emplace_back();
        }
        groups[g].x.push_back(data.x[i]);
        groups[g].y.push_back(data.y[i]);
        if (!data.y_stderr.empty()) {
            groups[g].y_stderr.push_back(data.y_stderr[i]);
        }
    }
    for (std::size_t g = 0; g < out.size(); ++g) {
        try {
            out[g].fit = fit(groups[g]);
        } catch (const InputError& e) {
            throw InputError("group " + out[g].group + ": " + e.what());
        }
    }
    return out;
}

} // namespace fibershear
