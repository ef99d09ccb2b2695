#pragma once
/// \file Plot.hpp
/// PNG figures through gnuplot (Debian package gnuplot-nox, installed by `make deps`), for
/// `fibershear plot` (docs/design.md section 6): the time series of a run directory and eta_r
/// against the swept parameter of a sweep.csv, with error bars and optional fitted curves.
/// Each figure's gnuplot script is kept next to it (NAME.gp, data inline), so that users can
/// restyle it: `gnuplot -e "set output 'NAME.png'" NAME.gp`. PNGs are written atomically (a
/// temporary name, checked for the PNG signature, then renamed).
/// Errors: a missing column or an empty table is an InputError (exit status 2); gnuplot
/// missing or failing, or a file that cannot be written, is an IoError (exit status 4).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fibershear {

/// How figures are drawn.
struct PlotOptions {
    std::string gnuplot = "gnuplot"; ///< the gnuplot executable (searched in PATH)
    int width = 1000;                ///< pixels
    int height = 700;                ///< pixels
};

/// The PNG terminal this gnuplot offers: "pngcairo", else "png". IoError when gnuplot cannot
/// be run or has neither.
std::string png_terminal(const PlotOptions& options = {});

/// Time-series figures of a run: reads RUN_DIR/timeseries.csv and writes into `out_dir`
/// (RUN_DIR when empty) viscosity.png (eta_r, eta_hydro, eta_contact; wall_shear_stress too
/// when present), normal_stress.png (N1, N2; their contact parts when present), friction.png
/// (mu_avg; friction_ratio when present) and contacts.png (contacts_per_fiber), all against
/// strain, and where RUN_DIR/profile.csv is, profile.png (the mean velocity across the gap at
/// the end, beside Couette flow). A column with no number in it (a flow-only run's N1) is left
/// out, and so is a figure left with no column. Returns the paths of the PNGs written.
std::vector<std::filesystem::path> plot_run(const std::filesystem::path& run_dir,
                                            const std::filesystem::path& out_dir = {},
                                            const PlotOptions& options = {});

/// A curve drawn through given points (e.g. a fitted law sampled by the caller).
struct PlotCurve {
    std::string label;
    std::vector<double> x;
    std::vector<double> y;
};

/// What a sweep figure shows.
struct SweepPlotSpec {
    std::string x_column; ///< empty: the first column of sweep.csv (the first swept key)
    std::string y_column = "eta_r";
    std::string group_column;      ///< optional: one series per distinct value (e.g. aspect ratio)
    std::optional<bool> log_x;     ///< default: log when all x > 0 and max/min >= 20
    std::optional<bool> log_y;     ///< default: linear
    std::vector<PlotCurve> curves; ///< fitted curves to overlay
};

/// eta_r (or spec.y_column) against the swept parameter from a sweep.csv, with error bars from
/// the `<y>_stderr` column when present; rows with an empty y are skipped. Writes `png`
/// (default: `<y>_vs_<x>.png` next to the csv) and returns its path.
std::filesystem::path plot_sweep(const std::filesystem::path& csv, const SweepPlotSpec& spec = {},
                                 const std::filesystem::path& png = {},
                                 const PlotOptions& options = {});

/// The stress budget of each row of a sweep.csv as stacked bars: the solvent's 1, the fibers'
/// hydrodynamic part eta_hydro - 1 and the contact part eta_contact (their sum is eta_r), with
/// eta_r's error bar on top; one bar per finished row, labelled by `category_column` (default:
/// the `label` column when there is one, else the first column). Writes `png` (default:
/// budget_eta_r.png next to the csv) and returns its path. InputError for a missing column.
std::filesystem::path plot_budget(const std::filesystem::path& csv,
                                  const std::string& category_column = {},
                                  const std::filesystem::path& png = {},
                                  const PlotOptions& options = {});

} // namespace fibershear
