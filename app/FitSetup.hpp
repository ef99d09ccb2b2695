#pragma once
/// \file FitSetup.hpp
/// What `fibershear fit` and `fibershear plot --fit` share: reading the x, y and standard-error
/// columns of a CSV table and fitting one of the seed paper's laws to them, per group.

#include "io/CsvTable.hpp"
#include "rheology/Fit.hpp"

#include <optional>
#include <string>
#include <vector>

namespace fibershear {

/// The columns of one fit, read from the table.
struct FitSetup {
    FitData data;
    std::vector<std::string> groups; ///< one key per row when grouped
    std::string x_column;
    std::string y_column;
    std::string stderr_column; ///< empty when unweighted
};

/// Throws InputError unless `model` is "power-law" or "maron-pierce".
void check_model(const std::string& model);

/// The columns of a fit of `model`: x defaults to contact.shear_rate (power law) or
/// fibers.volume_fraction (Maron-Pierce), y to eta_r; weighted by <y>_stderr when the table has
/// it and `unweighted` is false; grouped by `group_by` unless it is empty.
FitSetup fit_setup(const CsvTable& table, const std::string& model, const std::string& x_column,
                   const std::string& y_column, const std::string& group_by, bool unweighted);

/// One fit per group (a single one, group "", when the setup is not grouped). `beta`: the
/// fixed Maron-Pierce exponent (InputError with the power law).
std::vector<GroupFit> run_fits(const FitSetup& setup, const std::string& model,
                               std::optional<double> beta);

/// `value` to 3 significant digits, for labels.
std::string short_number(double value);

} // namespace fibershear
