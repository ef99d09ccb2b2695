#include "simulation/Run.hpp"

#include "core/Error.hpp"
#include "io/Config.hpp"
#include "io/Output.hpp"
#include "simulation/Averages.hpp"
#include "simulation/Model.hpp"
#include "simulation/Observables.hpp"
#include "simulation/Simulation.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

namespace fibershear {

namespace {

constexpr const char* k_version = "0.1.0";

/// The time-series observer: computes the observables, appends a flushed CSV row, and keeps
/// the rows for the averages.
class TimeSeries {
  public:
    TimeSeries(const Model& model, const std::filesystem::path& path)
        : m_model(model),
          m_csv(path, std::vector<std::string>(column_names.begin(), column_names.end())) {}

    void write(const Clock& clock) {
        if (!m_rows.empty() && m_last_step == clock.step) {
            return;
        }
        Observables o = m_model.observe();
        o.set(Column::strain, clock.strain());
        m_csv.write_row(std::vector<std::optional<double>>(o.values.begin(), o.values.end()));
        m_rows.push_back(o);
        m_last_step = clock.step;
    }

    /// Mean and error of each column over the rows at strain >= from.
    nlohmann::json averages(double from, long& samples) const {
        nlohmann::json out = nlohmann::json::object();
        samples = 0;
        for (std::size_t c = 1; c < column_count; ++c) {
            std::vector<double> x;
            for (const Observables& row : m_rows) {
                const auto value = row.values[c];
                if (*row.get(Column::strain) >= from - 1e-12 && value) {
                    x.push_back(*value);
                }
            }
            const Average a = naive_average(x);
            samples = std::max(samples, a.samples);
            auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
            out[std::string(column_names[c])] = {{"mean", number(a.mean)},
                                                 {"stderr", number(a.stderr_of_mean)}};
        }
        return out;
    }

  private:
    const Model& m_model;
    CsvWriter m_csv;
    std::vector<Observables> m_rows;
    long m_last_step = -1;
};

void write_profile(const Model& model, const std::filesystem::path& path) {
    const std::vector<double> u = model.flow().mean_profile();
    std::vector<std::vector<double>> rows;
    rows.reserve(u.size());
    for (std::size_t j = 0; j < u.size(); ++j) {
        rows.push_back({model.grid().coordinate(Location::Center, 1, static_cast<int>(j)), u[j]});
    }
    write_csv_atomic(path, {"y", "u"}, rows);
}

std::string format_seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f s", s);
    return buf;
}

} // namespace

RunResult run_case(const Parameters& params, const RunOptions& options) {
    const auto t0 = std::chrono::steady_clock::now();
    // Nothing is written before the directory is accepted and the model is built: a refused
    // directory or a case this build cannot run leaves the disk as it was.
    check_run_directory(options.directory, options.force);
    Model model(params);
    create_run_directory(options.directory, options.force);
    const std::filesystem::path& dir = options.directory;

    write_file_atomic(dir / "config.toml", to_toml(params));
    LogFile log(dir / "log.txt");
    log.line(std::string("fibershear ") + k_version);
    if (!options.command_line.empty()) {
        log.line("command: " + options.command_line);
    }
    log.line("threads: " + std::to_string(omp_get_max_threads()));
    for (const DerivedQuantity& q : derived_quantities(params)) {
        log.line(q.name + " = " + q.value + " (" + q.note + ")");
    }
    log.line("resolved parameters (config.toml):");
    std::istringstream resolved(to_toml(params));
    for (std::string text; std::getline(resolved, text);) {
        if (!text.empty() && text[0] != '#') {
            log.line("  " + text.substr(0, text.find("  #")));
        }
    }
    if (params.output.snapshot_every > 0.0 || params.output.flow_snapshot_every > 0.0 ||
        params.output.checkpoint_every > 0.0 || params.output.trajectories) {
        log.warning("snapshots, trajectories and checkpoints are not written by this build "
                    "(issues 5 and 6); their output keys are ignored");
    }
    if (params.output.every < params.time.dt) {
        log.warning("output.every is below time.dt: one time-series row per step");
    }

    const long steps = Simulation::steps_for(params.time.strain, params.time.dt);
    Simulation sim(model, steps);
    sim.set_progress(options.progress, options.progress_interval);
    auto series = std::make_unique<TimeSeries>(model, dir / "timeseries.csv");
    TimeSeries& ts = *series;
    // The row comes before the check, so that the state that stopped the run is on record.
    sim.add_output({"timeseries.csv", Schedule::every_strain(params.output.every), true, true,
                    [&ts](const Clock& c) { ts.write(c); }});
    sim.add_output({"stability check", Schedule::every_strain(params.output.every), false, true,
                    [&model](const Clock& c) { model.check_stability(c.step, c.strain()); }});
    sim.add_output({"profile.csv", Schedule::never(), false, true,
                    [&model, &dir](const Clock&) { write_profile(model, dir / "profile.csv"); }});
    log.line("running " + std::to_string(steps) + " steps of dt = " +
             format_real(params.time.dt) + " to strain " +
             format_real(static_cast<double>(steps) * params.time.dt));

    nlohmann::json summary;
    summary["fibershear_version"] = k_version;
    summary["parameters"] = to_json(params);
    summary["fibers"] = {{"count", model.fiber_count()},
                         {"volume_fraction", model.fiber_volume_fraction()}};
    auto finish_summary = [&](const std::string& status) {
        long samples = 0;
        summary["status"] = status;
        summary["steps"] = sim.clock().step;
        summary["strain"] = sim.clock().strain();
        summary["wall_seconds"] = sim.wall_seconds();
        summary["averages"] = ts.averages(params.time.averaging_start(), samples);
        summary["averaging"] = {
            {"from", params.time.averaging_start()},
            {"samples", samples},
            {"method", "plain mean, naive stderr s/sqrt(n) (placeholder until block averaging, "
                       "issue 5)"}};
        nlohmann::json timings = nlohmann::json::object();
        for (const auto& [name, seconds] : model.timings()) {
            timings[name] = seconds;
        }
        for (const Simulation::Output& o : sim.outputs()) {
            timings["output: " + o.name] = o.seconds;
        }
        summary["timings"] = timings;
        write_json_atomic(dir / "summary.json", summary);
    };

    try {
        sim.run();
    } catch (const InstabilityError& e) {
        log.line(std::string("stopped by an instability: ") + e.what());
        finish_summary("instability");
        throw;
    }
    finish_summary("done");
    if (summary["averaging"]["samples"].get<long>() < 10) {
        log.warning("the averaging window holds fewer than 10 time-series rows: the error "
                    "bars are not trustworthy");
    }

    double accounted = 0.0;
    log.line("timings (wall seconds):");
    for (const auto& [name, seconds] : summary["timings"].items()) {
        log.line("  " + name + ": " + format_seconds(seconds.get<double>()));
        accounted += seconds.get<double>();
    }
    log.line("  other: " + format_seconds(sim.wall_seconds() - accounted));
    log.line("  time loop: " + format_seconds(sim.wall_seconds()));
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    log.line("done: " + std::to_string(sim.clock().step) + " steps, strain " +
             format_real(sim.clock().strain()) + ", " + format_seconds(total) + " in all");

    RunResult result;
    result.steps = sim.clock().step;
    result.strain = sim.clock().strain();
    result.wall_seconds = sim.wall_seconds();
    result.summary = summary;
    return result;
}

std::string summary_text(const nlohmann::json& summary) {
    std::ostringstream os;
    const long steps = summary.value("steps", 0L);
    const double wall = summary.value("wall_seconds", 0.0);
    char line[256];
    std::snprintf(line, sizeof line, "strain %.6g in %ld steps, %.2f s wall (%.1f steps/s)\n",
                  summary.value("strain", 0.0), steps, wall,
                  wall > 0.0 ? static_cast<double>(steps) / wall : 0.0);
    os << line;
    os << "fibers: " << summary["fibers"].value("count", 0L) << ", volume fraction "
       << summary["fibers"].value("volume_fraction", 0.0) << "\n";
    const auto& averaging = summary["averaging"];
    os << "averages from strain " << averaging.value("from", 0.0) << " ("
       << averaging.value("samples", 0L) << " rows; naive error bars):\n";
    for (std::string_view name : column_names) {
        if (name == "strain" || !summary["averages"].contains(std::string(name))) {
            continue;
        }
        const auto& a = summary["averages"][std::string(name)];
        if (a["mean"].is_null()) {
            continue;
        }
        if (a["stderr"].is_null()) {
            std::snprintf(line, sizeof line, "  %-20s = %.8g\n", std::string(name).c_str(),
                          a["mean"].get<double>());
        } else {
            std::snprintf(line, sizeof line, "  %-20s = %.8g +- %.2g\n",
                          std::string(name).c_str(), a["mean"].get<double>(),
                          a["stderr"].get<double>());
        }
        os << line;
    }
    return os.str();
}

} // namespace fibershear
