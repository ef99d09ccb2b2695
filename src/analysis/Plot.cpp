#include "analysis/Plot.hpp"

#include "core/Error.hpp"
#include "io/CsvTable.hpp"
#include "io/Output.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <system_error>

namespace fibershear {

namespace {

namespace fs = std::filesystem;

/// A path for a shell command, in single quotes.
std::string shell_quote(const std::string& text) {
    std::string out = "'";
    for (char c : text) {
        if (c == '\'') {
            out += "'\\''";
        } else {
            out += c;
        }
    }
    return out + "'";
}

/// A gnuplot single-quoted string ('' stands for a quote).
std::string gnuplot_quote(const std::string& text) {
    std::string out = "'";
    for (char c : text) {
        out += c;
        if (c == '\'') {
            out += '\'';
        }
    }
    return out + "'";
}

std::string number_text(double v) {
    if (!std::isfinite(v)) {
        return "NaN"; // gnuplot treats NaN as an undefined point and skips it
    }
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.10g", v);
    return buffer;
}

/// A temporary name beside `path`, unique per process and call.
fs::path temporary_beside(const fs::path& path, const std::string& suffix) {
    static int counter = 0;
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    return path.parent_path() / ("." + path.filename().string() + "." + std::to_string(::getpid()) +
                                 "." + std::to_string(++counter) + suffix);
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
        throw IoError("cannot write " + path.string());
    }
}

/// Writes `text` to `path` atomically (temporary file in the same directory, then rename).
void write_text_atomic(const fs::path& path, const std::string& text) {
    const fs::path tmp = temporary_beside(path, ".tmp");
    write_text(tmp, text);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw IoError("cannot write " + path.string() + ": " + ec.message());
    }
}

/// The file's text, or "" when it cannot be read.
std::string read_text(const fs::path& path) {
    return read_whole_file(path).value_or(std::string());
}

bool has_png_signature(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<char, 8> head{};
    in.read(head.data(), head.size());
    const std::array<unsigned char, 8> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() != 8) {
        return false;
    }
    for (std::size_t i = 0; i < 8; ++i) {
        if (static_cast<unsigned char>(head[i]) != png[i]) {
            return false;
        }
    }
    return true;
}

/// Runs gnuplot on `script` with stderr captured; returns its exit status and stderr text.
int run_gnuplot(const PlotOptions& options, const fs::path& script, std::string& errors) {
    const fs::path log = temporary_beside(script, ".err");
    const std::string command = shell_quote(options.gnuplot) + " " + shell_quote(script.string()) +
                                " > /dev/null 2> " + shell_quote(log.string());
    const int raw = std::system(command.c_str());
    errors = read_text(log);
    std::error_code ec;
    fs::remove(log, ec);
    if (raw == -1) {
        return -1;
    }
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
}

/// One series of a figure: columns of the inline data block and how to draw them.
struct Series {
    std::string title;
    std::vector<double> x;
    std::vector<double> y;
    std::vector<double> y_error; ///< empty: none
    std::string style;           ///< gnuplot "with ..." clause
};

struct Figure {
    std::string xlabel;
    std::string ylabel;
    bool log_x = false;
    bool log_y = false;
    std::vector<Series> series;
    std::vector<std::string> categories; ///< x tick labels at x = 0, 1, ... (bar charts)
};

std::string figure_script(const Figure& figure) {
    std::ostringstream s;
    for (std::size_t i = 0; i < figure.series.size(); ++i) {
        const Series& series = figure.series[i];
        s << "$d" << i << " << EOD\n";
        for (std::size_t k = 0; k < series.x.size(); ++k) {
            s << number_text(series.x[k]) << ' ' << number_text(series.y[k]);
            if (!series.y_error.empty()) {
                s << ' ' << number_text(series.y_error[k]);
            }
            s << '\n';
        }
        s << "EOD\n";
    }
    s << "set encoding utf8\nset termoption noenhanced\nset grid\nset key outside right top\n"
      << "set xlabel " << gnuplot_quote(figure.xlabel) << "\n"
      << "set ylabel " << gnuplot_quote(figure.ylabel) << "\n";
    if (figure.log_x) {
        s << "set logscale x\n";
    }
    if (figure.log_y) {
        s << "set logscale y\n";
    }
    if (!figure.categories.empty()) {
        s << "set boxwidth 0.6\nset style fill solid 0.8 border -1\nset yrange [0:*]\n"
          << "set xrange [-0.6:" << number_text(static_cast<double>(figure.categories.size()) - 0.4)
          << "]\nset xtics rotate by -35 (";
        for (std::size_t i = 0; i < figure.categories.size(); ++i) {
            s << (i ? ", " : "") << gnuplot_quote(figure.categories[i]) << " " << i;
        }
        s << ")\n";
    }
    s << "plot ";
    for (std::size_t i = 0; i < figure.series.size(); ++i) {
        const Series& series = figure.series[i];
        s << (i ? ", \\\n     " : "") << "$d" << i << " using 1:2"
          << (series.y_error.empty() ? "" : ":3") << " with " << series.style << " title "
          << gnuplot_quote(series.title);
    }
    s << "\n";
    return s.str();
}

/// Draws `figure` into `png` (atomically) and keeps its script beside it as NAME.gp.
void draw(const Figure& figure, const fs::path& png, const PlotOptions& options) {
    const std::string body = figure_script(figure);
    const std::string terminal = png_terminal(options);
    const fs::path tmp_png = temporary_beside(png, ".png");
    const fs::path tmp_script = temporary_beside(png, ".gp");
    const std::string header =
        "set terminal " + terminal + " size " + std::to_string(options.width) + "," +
        std::to_string(options.height) + "\nset output " + gnuplot_quote(tmp_png.string()) + "\n";
    write_text(tmp_script, header + body);
    std::string errors;
    const int status = run_gnuplot(options, tmp_script, errors);
    std::error_code ec;
    fs::remove(tmp_script, ec);
    if (status != 0 || !has_png_signature(tmp_png)) {
        fs::remove(tmp_png, ec);
        throw IoError("gnuplot failed drawing " + png.string() + " (status " +
                      std::to_string(status) + "): " + errors);
    }
    fs::rename(tmp_png, png, ec);
    if (ec) {
        fs::remove(tmp_png, ec);
        throw IoError("cannot write " + png.string() + ": " + ec.message());
    }
    fs::path script = png;
    script.replace_extension(".gp");
    write_text_atomic(script, "set terminal " + terminal + " size " +
                                  std::to_string(options.width) + "," +
                                  std::to_string(options.height) + "\n" + body);
}

Series line_series(const CsvTable& table, const std::vector<double>& strain,
                   const std::string& column, const std::string& style) {
    return {column, strain, table.numbers(column), {}, style};
}

} // namespace

std::string png_terminal(const PlotOptions& options) {
    static std::mutex mutex;
    static std::string cached_gnuplot;
    static std::string cached_terminal;
    std::lock_guard<std::mutex> lock(mutex);
    if (!cached_terminal.empty() && cached_gnuplot == options.gnuplot) {
        return cached_terminal;
    }
    for (const char* terminal : {"pngcairo", "png"}) {
        const std::string command = shell_quote(options.gnuplot) + " -e " +
                                    shell_quote(std::string("set terminal ") + terminal) +
                                    " > /dev/null 2>&1";
        const int raw = std::system(command.c_str());
        const int status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
        if (status == 0) {
            cached_gnuplot = options.gnuplot;
            cached_terminal = terminal;
            return cached_terminal;
        }
        if (status == 127 || status == 126) {
            throw IoError("cannot run gnuplot ('" + options.gnuplot +
                          "'): install the Debian package gnuplot-nox (make deps)");
        }
    }
    throw IoError("gnuplot ('" + options.gnuplot + "') has no PNG terminal (pngcairo or png)");
}

std::vector<fs::path> plot_run(const fs::path& run_dir, const fs::path& out_dir_arg,
                               const PlotOptions& options) {
    const CsvTable table = CsvTable::read(run_dir / "timeseries.csv");
    if (table.rows() == 0) {
        throw InputError(table.source() + ": no rows to plot");
    }
    // Every figure's required columns first, so that a missing one fails before any drawing.
    for (const char* column : {"strain", "eta_r", "eta_hydro", "eta_contact", "N1", "N2", "mu_avg",
                               "contacts_per_fiber"}) {
        table.column_index(column);
    }
    const fs::path out_dir = out_dir_arg.empty() ? run_dir : out_dir_arg;
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) {
        throw IoError("cannot create " + out_dir.string() + ": " + ec.message());
    }
    const std::vector<double> strain = table.numbers("strain");
    const std::string lines = "lines lw 2";
    const std::string dashed = "lines lw 1 dt 2";

    std::vector<std::pair<Figure, std::string>> figures;
    Figure viscosity{"strain", "stress / (eta gamma_dot)", false, false, {}, {}};
    for (const char* column : {"eta_r", "eta_hydro", "eta_contact"}) {
        viscosity.series.push_back(line_series(table, strain, column, lines));
    }
    if (table.has_column("wall_shear_stress")) {
        viscosity.series.push_back(line_series(table, strain, "wall_shear_stress", dashed));
    }
    figures.emplace_back(viscosity, "viscosity.png");

    Figure normal{"strain", "normal stress difference / (eta gamma_dot)", false, false, {}, {}};
    for (const char* column : {"N1", "N2"}) {
        normal.series.push_back(line_series(table, strain, column, lines));
    }
    for (const char* column : {"N1_contact", "N2_contact"}) {
        if (table.has_column(column)) {
            normal.series.push_back(line_series(table, strain, column, dashed));
        }
    }
    figures.emplace_back(normal, "normal_stress.png");

    Figure friction{"strain", "friction coefficient", false, false, {}, {}};
    friction.series.push_back(line_series(table, strain, "mu_avg", lines));
    if (table.has_column("friction_ratio")) {
        friction.series.push_back(line_series(table, strain, "friction_ratio", dashed));
    }
    figures.emplace_back(friction, "friction.png");

    Figure contacts{"strain", "contacts per fiber", false, false, {}, {}};
    contacts.series.push_back(line_series(table, strain, "contacts_per_fiber", lines));
    figures.emplace_back(contacts, "contacts.png");

    // The mean velocity across the gap at the end (profile.csv), beside the Couette line
    // u = y - Ly/2 through the same cell centres: a plug is a vertical stretch.
    if (fs::exists(run_dir / "profile.csv")) {
        const CsvTable profile = CsvTable::read(run_dir / "profile.csv");
        const std::vector<double> y = profile.numbers("y");
        const std::vector<double> u = profile.numbers("u");
        if (y.size() >= 2) {
            const double ly = static_cast<double>(y.size()) * (y[1] - y[0]);
            std::vector<double> couette(y.size());
            std::transform(y.begin(), y.end(), couette.begin(),
                           [ly](double yj) { return yj - 0.5 * ly; });
            Figure flow{"u / (gamma_dot L)", "y / L", false, false, {}, {}};
            flow.series.push_back({"mean velocity at the end", u, y, {}, "linespoints lw 2"});
            flow.series.push_back({"Couette", couette, y, {}, dashed});
            figures.emplace_back(flow, "profile.png");
        }
    }

    // Columns without a single number (a flow-only run has no N1 or mu_avg) would make
    // gnuplot fail on "all points undefined": leave such series out, and such figures.
    std::vector<fs::path> written;
    for (auto& [figure, name] : figures) {
        std::erase_if(figure.series, [](const Series& series) {
            return std::none_of(series.y.begin(), series.y.end(),
                                [](double v) { return std::isfinite(v); });
        });
        if (figure.series.empty()) {
            continue;
        }
        draw(figure, out_dir / name, options);
        written.push_back(out_dir / name);
    }
    return written;
}

fs::path plot_sweep(const fs::path& csv, const SweepPlotSpec& spec, const fs::path& png_arg,
                    const PlotOptions& options) {
    const CsvTable table = CsvTable::read(csv);
    if (table.columns().empty() || table.rows() == 0) {
        throw InputError(table.source() + ": no rows to plot");
    }
    const std::string x_column = spec.x_column.empty() ? table.columns().front() : spec.x_column;
    const std::vector<double> x = table.numbers(x_column);
    const std::vector<double> y = table.numbers(spec.y_column);
    const std::string error_column = spec.y_column + "_stderr";
    const bool has_error = table.has_column(error_column);
    const std::vector<double> error =
        has_error ? table.numbers(error_column) : std::vector<double>{};
    std::vector<std::string> groups(table.rows());
    if (!spec.group_column.empty()) {
        groups = table.texts(spec.group_column);
    }

    Figure figure{x_column, spec.y_column, false, spec.log_y.value_or(false), {}, {}};
    double x_min = INFINITY;
    double x_max = -INFINITY;
    for (std::size_t r = 0; r < table.rows(); ++r) {
        if (!std::isfinite(x[r]) || !std::isfinite(y[r])) {
            continue; // an unfinished sweep point
        }
        x_min = std::min(x_min, x[r]);
        x_max = std::max(x_max, x[r]);
        std::size_t s = 0;
        const std::string title =
            spec.group_column.empty() ? spec.y_column : spec.group_column + " = " + groups[r];
        while (s < figure.series.size() && figure.series[s].title != title) {
            ++s;
        }
        if (s == figure.series.size()) {
            figure.series.push_back(
                {title, {}, {}, {}, has_error ? "yerrorlines pt 7 lw 2" : "linespoints pt 7 lw 2"});
        }
        figure.series[s].x.push_back(x[r]);
        figure.series[s].y.push_back(y[r]);
        if (has_error) {
            figure.series[s].y_error.push_back(std::isfinite(error[r]) ? error[r] : 0.0);
        }
    }
    if (figure.series.empty()) {
        throw InputError(table.source() + ": no row has both '" + x_column + "' and '" +
                         spec.y_column + "' (no finished sweep point?)");
    }
    // Points of each series in increasing x, so that the connecting line reads left to right.
    for (Series& series : figure.series) {
        std::vector<std::size_t> order(series.x.size());
        for (std::size_t i = 0; i < order.size(); ++i) {
            order[i] = i;
        }
        std::sort(order.begin(), order.end(),
                  [&](std::size_t a, std::size_t b) { return series.x[a] < series.x[b]; });
        Series sorted = series;
        for (std::size_t i = 0; i < order.size(); ++i) {
            sorted.x[i] = series.x[order[i]];
            sorted.y[i] = series.y[order[i]];
            if (!series.y_error.empty()) {
                sorted.y_error[i] = series.y_error[order[i]];
            }
        }
        series = std::move(sorted);
    }
    for (const PlotCurve& curve : spec.curves) {
        if (curve.x.size() != curve.y.size()) {
            throw InputError("plot: curve '" + curve.label + "' has x and y of different lengths");
        }
        figure.series.push_back({curve.label, curve.x, curve.y, {}, "lines lw 2 dt 2"});
    }
    figure.log_x = spec.log_x.value_or(x_min > 0.0 && x_max >= 20.0 * x_min);
    if (figure.log_x && !(x_min > 0.0)) {
        throw InputError("plot: a logarithmic x axis needs '" + x_column + "' > 0");
    }
    fs::path png = png_arg;
    if (png.empty()) {
        png = csv.parent_path() / (spec.y_column + "_vs_" + x_column + ".png");
    }
    draw(figure, png, options);
    return png;
}

fs::path plot_budget(const fs::path& csv, const std::string& category_column,
                     const fs::path& png_arg, const PlotOptions& options) {
    const CsvTable table = CsvTable::read(csv);
    if (table.columns().empty() || table.rows() == 0) {
        throw InputError(table.source() + ": no rows to plot");
    }
    const std::string column = !category_column.empty()    ? category_column
                               : table.has_column("label") ? std::string("label")
                                                           : table.columns().front();
    const std::vector<std::string> names = table.texts(column);
    const std::vector<double> eta = table.numbers("eta_r");
    const std::vector<double> hydro = table.numbers("eta_hydro");
    const std::vector<double> contact = table.numbers("eta_contact");
    const bool has_error = table.has_column("eta_r_stderr");
    const std::vector<double> error =
        has_error ? table.numbers("eta_r_stderr") : std::vector<double>{};
    Figure figure{column, "eta_r = solvent + hydrodynamic + contact", false, false, {}, {}};
    // Boxes drawn tallest first, each shorter one over it: the visible bands are the parts.
    Series total{"contact (eta_contact)", {}, {}, {}, "boxes lc rgb '#d62728'"};
    Series fluid{"hydrodynamic (eta_hydro - 1)", {}, {}, {}, "boxes lc rgb '#1f77b4'"};
    Series solvent{"solvent (1)", {}, {}, {}, "boxes lc rgb '#bbbbbb'"};
    Series bars{"eta_r +- stderr", {}, {}, {}, "yerrorbars pt 7 lc rgb 'black'"};
    for (std::size_t r = 0; r < table.rows(); ++r) {
        if (!std::isfinite(hydro[r]) || !std::isfinite(contact[r])) {
            continue; // an unfinished point
        }
        const double x = static_cast<double>(figure.categories.size());
        figure.categories.push_back(names[r]);
        total.x.push_back(x);
        total.y.push_back(hydro[r] + contact[r]);
        fluid.x.push_back(x);
        fluid.y.push_back(hydro[r]);
        solvent.x.push_back(x);
        solvent.y.push_back(1.0);
        if (has_error && std::isfinite(eta[r])) {
            bars.x.push_back(x);
            bars.y.push_back(eta[r]);
            bars.y_error.push_back(std::isfinite(error[r]) ? error[r] : 0.0);
        }
    }
    if (figure.categories.empty()) {
        throw InputError(table.source() +
                         ": no row has both 'eta_hydro' and 'eta_contact' (no finished point?)");
    }
    figure.series = {total, fluid, solvent};
    if (!bars.x.empty()) {
        figure.series.push_back(bars);
    }
    fs::path png = png_arg;
    if (png.empty()) {
        png = csv.parent_path() / "budget_eta_r.png";
    }
    draw(figure, png, options);
    return png;
}

} // namespace fibershear
