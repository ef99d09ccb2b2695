// `fibershear plot` (docs/design.md section 6, docs/rheology.md "Commands"): a run's time
// series, or a sweep table with an optional fitted curve.
#include "AnalysisCommands.hpp"
#include "FitSetup.hpp"

#include "analysis/Plot.hpp"
#include "core/Error.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>

namespace fibershear {

namespace {

namespace fs = std::filesystem;

} // namespace

int command_plot(const PlotCommand& command, std::ostream& out) {
    const fs::path target(command.target);
    std::error_code ec;
    if (fs::is_directory(target, ec) || target.filename() == "timeseries.csv") {
        if (!command.fit.empty()) {
            throw InputError("plot: --fit applies to a sweep.csv, not to a run's time series");
        }
        const fs::path dir = fs::is_directory(target, ec) ? target : target.parent_path();
        for (const fs::path& png : plot_run(dir.empty() ? fs::path(".") : dir, command.out)) {
            out << png.string() << "\n";
        }
        return 0;
    }
    if (!fs::exists(target, ec)) {
        throw InputError("plot: " + command.target + ": no such run directory or CSV file");
    }

    if (command.budget) {
        if (!command.fit.empty() || !command.group_by.empty()) {
            throw InputError("plot: --budget takes no --fit or --group-by");
        }
        out << plot_budget(target, command.x_column, command.out).string() << "\n";
        return 0;
    }
    SweepPlotSpec spec;
    spec.x_column = command.x_column;
    spec.y_column = command.y_column.empty() ? std::string("eta_r") : command.y_column;
    spec.group_column = command.group_by;
    if (!command.fit.empty()) {
        check_model(command.fit);
        const CsvTable table = CsvTable::read(target);
        if (spec.x_column.empty()) {
            spec.x_column = table.columns().front();
        }
        const FitSetup setup =
            fit_setup(table, command.fit, spec.x_column, spec.y_column, command.group_by, false);
        const std::vector<GroupFit> fits = run_fits(setup, command.fit, command.beta);
        for (const GroupFit& g : fits) {
            const auto [lo, hi] = std::minmax_element(g.fit.x.begin(), g.fit.x.end());
            const bool log = *lo > 0.0 && *hi >= 20.0 * *lo;
            PlotCurve curve;
            curve.label = command.fit + " fit";
            for (const FitParameter& p : g.fit.parameters) {
                curve.label += (&p == &g.fit.parameters.front() ? ": " : ", ") + p.name + " = " +
                               short_number(p.value);
            }
            if (!command.group_by.empty()) {
                curve.label += " (" + command.group_by + " = " + g.group + ")";
            }
            constexpr int samples = 200;
            for (int s = 0; s < samples; ++s) {
                const double t = static_cast<double>(s) / (samples - 1);
                const double x = log ? *lo * std::pow(*hi / *lo, t) : *lo + (*hi - *lo) * t;
                curve.x.push_back(x);
                curve.y.push_back(g.fit.evaluate(x));
            }
            spec.curves.push_back(std::move(curve));
        }
    }
    out << plot_sweep(target, spec, command.out).string() << "\n";
    return 0;
}

} // namespace fibershear
