#pragma once
/// \file Fit.hpp
/// Weighted nonlinear least-squares fits of the seed paper's rheological laws (docs/design.md
/// section 6, `fibershear fit`; docs/rheology.md), through GSL's gsl_multifit_nlinear (trust
/// region, Levenberg-Marquardt steps, analytic Jacobians):
///   power law            eta = k Gamma^-m
///   modified Maron-Pierce eta = alpha (1 - phi/phi_m)^-beta   (beta free or fixed)
/// With standard errors sigma_i of y the fit minimises chi2 = sum ((y_i - f_i)/sigma_i)^2 and
/// the parameter errors are sqrt(diag((J^T W J)^-1)); without them every point weighs the same
/// and the errors are scaled by sqrt(chi2 / dof) (the scatter estimates sigma).

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace fibershear {

/// The points of one fit. Rows with a non-finite x or y are dropped by clean_fit_data.
struct FitData {
    std::vector<double> x;
    std::vector<double> y;
    std::vector<double> y_stderr; ///< empty: unweighted; else one finite positive value per row
};

/// Which law a FitResult holds.
enum class FitModel { power_law, maron_pierce };

/// One fitted parameter.
struct FitParameter {
    std::string name;
    double value = 0.0;
    double stderr_value = 0.0; ///< 0 for a fixed parameter
    bool fixed = false;
};

/// The outcome of one fit.
struct FitResult {
    FitModel model = FitModel::power_law;
    std::vector<FitParameter> parameters; ///< power law: k, m; Maron-Pierce: alpha, phi_m, beta
    double chi2 = 0.0;                    ///< sum of squared (weighted) residuals at the optimum
    int dof = 0;                          ///< points - free parameters
    bool weighted = false;                ///< y_stderr was used
    int iterations = 0;
    std::vector<double> x;         ///< the points fitted, in input order
    std::vector<double> residuals; ///< y_i - f(x_i)

    /// "power-law" or "maron-pierce".
    std::string model_name() const;
    /// The parameter called `name`; throws std::out_of_range if there is none.
    const FitParameter& parameter(const std::string& name) const;
    /// The fitted law at x (for residuals and plotted curves).
    double evaluate(double x) const;
};

/// Settings of the Maron-Pierce fit.
struct MaronPierceOptions {
    std::optional<double> beta;        ///< fixed exponent (e.g. 1, the seed paper's); free if empty
    std::optional<double> phi_m_start; ///< starting guess; must exceed every phi of the data
    std::optional<double> alpha_start; ///< starting guess, > 0
};

/// k Gamma^-m.
double power_law(double gamma, double k, double m);
/// alpha (1 - phi/phi_m)^-beta, for phi < phi_m.
double maron_pierce(double phi, double alpha, double phi_m, double beta);

/// Drops rows whose x or y is not finite (empty CSV cells read as NaN). Throws InputError when
/// the stderr column is given but a kept row's stderr is not finite and positive.
FitData clean_fit_data(const FitData& data);

/// eta = k Gamma^-m. Needs >= 3 points with Gamma > 0 and eta > 0; starts from the log-log
/// straight line. Throws InputError for bad input or when the fit does not converge.
FitResult fit_power_law(const FitData& data);

/// eta = alpha (1 - phi/phi_m)^-beta with phi_m kept above the largest phi of the data during
/// the search. Needs >= 3 points (beta fixed) or >= 4 (beta free), phi >= 0, eta > 0. The
/// default start fits eta^(-1/beta0) linearly in phi (beta0 = the fixed beta or 1).
FitResult fit_maron_pierce(const FitData& data, const MaronPierceOptions& options = {});

/// The fit as text for `fibershear fit`: one `name = value +- error` line per parameter
/// ("(fixed)" for a fixed one), then `chi2 = ... (dof N, weighted|unweighted)`, then one
/// `residual x = ...: ...` line per point.
std::string describe_fit(const FitResult& fit);

/// One fit per distinct value of a group column (e.g. one per aspect ratio).
struct GroupFit {
    std::string group; ///< the group column's text
    FitResult fit;
};

/// Splits `data` by `group_keys` (one key per row, same length as data.x) in order of first
/// appearance and fits each group with `fit`. A group whose fit throws InputError propagates
/// the error with the group named.
std::vector<GroupFit> fit_groups(const FitData& data, const std::vector<std::string>& group_keys,
                                 const std::function<FitResult(const FitData&)>& fit);

} // namespace fibershear
