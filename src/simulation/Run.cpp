#include "simulation/Run.hpp"

#include "core/Error.hpp"
#include "core/Version.hpp"
#include "io/Checkpoint.hpp"
#include "io/Config.hpp"
#include "io/FlowSnapshot.hpp"
#include "io/Output.hpp"
#include "io/Trajectories.hpp"
#include "io/VtkWriter.hpp"
#include "rheology/Averaging.hpp"
#include "simulation/DerivedQuantities.hpp"
#include "simulation/Model.hpp"
#include "simulation/ModelCheckpoint.hpp"
#include "simulation/Observables.hpp"
#include "simulation/Simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

namespace {

/// Fewer rows than this in the averaging window make the error bars untrustworthy.
constexpr long k_min_averaging_rows = 10;
const std::string few_rows_warning = "the averaging window holds fewer than 10 time-series "
                                     "rows: the error bars are not trustworthy";

/// A core_shear_rate below this (in gamma_dot) makes the middle half of the gap a plug.
constexpr double k_plug_core_shear_rate = 0.5;

/// The start of plug_warning's text.
constexpr std::string_view plug_warning_start = "the middle half of the gap moves as a plug";

/// The warning of a run whose middle half of the gap does not shear.
std::string plug_warning(double core) {
    std::ostringstream os;
    os << plug_warning_start << " (core_shear_rate " << core << " gamma_dot, below "
       << k_plug_core_shear_rate
       << "): the walls shear only the layers beside it, so eta_r is their stress, which grows "
          "with the gap, and not a viscosity of the suspension (docs/rheology.md)";
    return os.str();
}

/// The strain of a clock as written in the outputs: step dt rounded to 12 significant digits,
/// so that 6 steps of 0.01 read "0.06" and not "0.060000000000000005" (step dt is exact to a
/// few ulps, far below the 12 digits).
double output_strain(const Clock& clock) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.12g", clock.strain());
    return std::strtod(buf, nullptr);
}

/// Whether a CSV row's strain (its first field) lies at or before `strain` (to round-off).
bool row_at_or_before(const std::string& row, double strain) {
    return std::strtod(row.c_str(), nullptr) <= strain + 1e-9 * std::max(1.0, std::abs(strain));
}

/// Keeps the header and the rows of `path` at or before `strain` (a resumed run continues after
/// its checkpoint); returns the kept data rows. `header`, when given, is the header this build
/// writes: a file written by an earlier build whose columns are its first ones gets it, and its
/// rows get empty cells for the new columns (absent values); any other header is an IoError, as
/// is a file that cannot be read.
std::vector<std::string> truncate_rows_after(const std::filesystem::path& path, double strain,
                                             const std::string& header = {}) {
    std::ifstream in(path);
    if (!in) {
        throw IoError("cannot read " + path.string() + " to resume");
    }
    std::string found;
    std::getline(in, found);
    std::string padding;
    if (!header.empty() && found != header) {
        if (!header.starts_with(found + ",")) {
            throw IoError(path.string() + " has the columns \"" + found +
                          "\", which are not the first of this build's \"" + header +
                          "\": it cannot be resumed");
        }
        padding.assign(static_cast<std::size_t>(std::count(header.begin(), header.end(), ',') -
                                                std::count(found.begin(), found.end(), ',')),
                       ',');
        found = header;
    }
    std::vector<std::string> kept;
    std::string text = found + "\n";
    for (std::string row; std::getline(in, row);) {
        if (!row.empty() && row_at_or_before(row, strain)) {
            kept.push_back(row + padding);
            text += kept.back() + "\n";
        }
    }
    write_file_atomic(path, text);
    return kept;
}

/// A time-series row read back from timeseries.csv (empty cells absent).
Observables parse_row(const std::string& row) {
    Observables o;
    std::size_t c = 0;
    std::size_t begin = 0;
    while (c < column_count && begin <= row.size()) {
        const std::size_t comma = std::min(row.find(',', begin), row.size());
        if (comma > begin) {
            o.values[c] = std::strtod(row.c_str() + begin, nullptr);
        }
        ++c;
        begin = comma + 1;
    }
    return o;
}

nlohmann::json number(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

/// log.txt, written by rank 0; on the other ranks (never opened) its lines go nowhere.
class RunLog {
  public:
    /// Opens log.txt (LogFile); on rank 0 only.
    void open(const std::filesystem::path& path, bool append) { m_file.emplace(path, append); }
    void line(std::string_view text) {
        if (m_file) {
            m_file->line(text);
        }
    }
    void warning(std::string_view text) {
        if (m_file) {
            m_file->warning(text);
        }
    }

  private:
    std::optional<LogFile> m_file;
};

/// The time-series observer: computes the observables, appends a flushed CSV row, and keeps
/// the rows for the averages. On several ranks every rank computes the observables (a
/// reduction) and rank 0 writes the file.
class TimeSeries {
  public:
    /// `rows`: the rows already in the file of a resumed run (appended to), else none (a new
    /// file). Collective.
    TimeSeries(const Model& model, const std::filesystem::path& path, bool append,
               std::vector<Observables> rows)
        : m_model(model), m_rows(std::move(rows)) {
        run_on_root(model.ranks(), [&] {
            m_csv.emplace(path, std::vector<std::string>(column_names.begin(), column_names.end()),
                          append);
        });
    }

    /// Writes the row of this step (once) and returns it. Collective.
    const Observables& write(const Clock& clock) {
        if (!m_rows.empty() && m_last_step == clock.step) {
            return m_rows.back();
        }
        Observables o = m_model.observe();
        o.set(Column::strain, output_strain(clock));
        run_on_root(m_model.ranks(), [&] {
            m_csv->write_row(std::vector<std::optional<double>>(o.values.begin(), o.values.end()));
        });
        m_rows.push_back(o);
        m_last_step = clock.step;
        return m_rows.back();
    }

    /// Block average (rheology/Averaging) of column `c` over the rows at strain >= from, or of
    /// `f(row)` when given; nullopt when no row of the window has the value.
    std::optional<WindowAverage>
    average(double from, std::size_t c,
            const std::function<std::optional<double>(const Observables&)>& f = {}) const {
        std::vector<double> strain;
        std::vector<double> values;
        for (const Observables& row : m_rows) {
            const std::optional<double> v = f ? f(row) : row.values[c];
            const double s = *row.get(Column::strain);
            if (v && s >= from - 1e-9 * std::max(1.0, std::abs(from))) {
                strain.push_back(s);
                values.push_back(*v);
            }
        }
        if (values.empty()) {
            return std::nullopt;
        }
        return average_window(strain, values, strain.front());
    }

    /// summary.json "averages" (and the warnings of each column, prefixed by its name).
    nlohmann::json averages(double from, long& samples, std::vector<std::string>& warnings) const {
        nlohmann::json out = nlohmann::json::object();
        samples = 0;
        for (std::size_t c = 1; c < column_count; ++c) {
            const std::string name(column_names[c]);
            const std::optional<WindowAverage> a = average(from, c);
            if (!a) {
                out[name] = {
                    {"mean", nullptr}, {"stderr", nullptr}, {"block_length", 0}, {"blocks", 0}};
                continue;
            }
            samples = std::max(samples, static_cast<long>(a->samples));
            out[name] = {{"mean", number(a->mean)},
                         {"stderr", a->samples > 1 ? number(a->stderr_mean) : nlohmann::json()},
                         {"block_length", a->block_length},
                         {"blocks", a->blocks},
                         {"too_short", a->too_short},
                         {"drifting", a->drifting}};
            for (const std::string& w : a->warnings) {
                warnings.push_back(std::string(name).append(": ").append(w));
            }
        }
        return out;
    }

    /// docs/design.md section 4 point 3: on average the wall shear stress is the bulk stress eta_r
    /// plus the Reynolds stress, so eta_r and wall_shear_stress - reynolds_stress must agree within
    /// their errors. Null without fibers (no eta_r column).
    nlohmann::json wall_stress_check(double from) const {
        const auto eta = average(from, static_cast<std::size_t>(Column::eta_r));
        const auto wall = average(from, 0, [](const Observables& row) -> std::optional<double> {
            const auto w = row.get(Column::wall_shear_stress);
            const auto r = row.get(Column::reynolds_stress);
            if (!w || !r) {
                return std::nullopt;
            }
            return *w - *r;
        });
        if (!eta || !wall) {
            return nullptr;
        }
        return {{"eta_r", {{"mean", number(eta->mean)}, {"stderr", number(eta->stderr_mean)}}},
                {"wall_minus_reynolds",
                 {{"mean", number(wall->mean)}, {"stderr", number(wall->stderr_mean)}}},
                {"difference", number(eta->mean - wall->mean)},
                {"difference_stderr", number(std::hypot(eta->stderr_mean, wall->stderr_mean))}};
    }

    /// Whether the suspension shears across the gap: the window mean of core_shear_rate and
    /// whether it lies below k_plug_core_shear_rate (a plug). Null without fibers (no eta_r).
    nlohmann::json flow_check(double from) const {
        const auto eta = average(from, static_cast<std::size_t>(Column::eta_r));
        const auto core = average(from, static_cast<std::size_t>(Column::core_shear_rate));
        if (!eta || !core) {
            return nullptr;
        }
        return {{"core_shear_rate",
                 {{"mean", number(core->mean)}, {"stderr", number(core->stderr_mean)}}},
                {"plug", core->mean < k_plug_core_shear_rate}};
    }

  private:
    const Model& m_model;
    std::optional<CsvWriter> m_csv; ///< on rank 0
    std::vector<Observables> m_rows;
    long m_last_step = -1;
};

/// Snapshot entries stored in a checkpoint under `prefix` (index int64, strain double).
void put_entries(CheckpointWriter& out, const std::string& prefix,
                 const std::vector<SnapshotEntry>& entries) {
    std::vector<std::int64_t> index;
    std::vector<double> strain;
    for (const SnapshotEntry& e : entries) {
        index.push_back(e.index);
        strain.push_back(e.strain);
    }
    out.put(prefix + "/count", static_cast<std::int64_t>(entries.size()));
    if (!entries.empty()) {
        out.put(prefix + "/index", std::span<const std::int64_t>(index));
        out.put(prefix + "/strain", std::span<const double>(strain));
    }
}

std::vector<SnapshotEntry> get_entries(const CheckpointReader& in, const std::string& prefix) {
    std::vector<SnapshotEntry> entries;
    if (!in.contains(prefix + "/count") || in.get_int64(prefix + "/count") == 0) {
        return entries;
    }
    const std::vector<std::int64_t> index = in.get_int64s(prefix + "/index");
    const std::vector<double> strain = in.get_doubles(prefix + "/strain");
    for (std::size_t e = 0; e < index.size() && e < strain.size(); ++e) {
        entries.push_back({static_cast<int>(index[e]), strain[e]});
    }
    return entries;
}

/// profile.csv: the mean velocity profile `u` at the cell centres of `grid` in y.
void write_profile_csv(const StaggeredGrid& grid, const std::vector<double>& u,
                       const std::filesystem::path& path) {
    std::vector<std::vector<double>> rows;
    rows.reserve(u.size());
    for (std::size_t j = 0; j < u.size(); ++j) {
        rows.push_back({grid.coordinate(Location::Center, 1, static_cast<int>(j)), u[j]});
    }
    write_csv_atomic(path, {"y", "u"}, rows);
}

std::string format_seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f s", s);
    return buf;
}

/// What a resumed run takes from its checkpoint; an empty state for a new run.
struct ResumeState {
    Clock clock;
    std::vector<SnapshotEntry> fiber_entries;
    std::vector<SnapshotEntry> flow_entries;
    std::string checkpoint; ///< the file it was loaded from
};

/// The run directory: a new run checks and creates it; a resumed one loads its newest
/// checkpoint into `model` (InputError when there is none or it lies past time.strain).
/// Collective: rank 0 creates the directory and reads the checkpoint (the snapshot entries and
/// the checkpoint's name are its alone), the model's load scatters it.
ResumeState open_run_directory(const Parameters& params, const RunOptions& options, Model& model) {
    const std::filesystem::path& dir = options.directory;
    const RunRanks& ranks = model.ranks();
    ResumeState state;
    state.clock.dt = params.time.dt;
    if (!options.resume) {
        run_on_root(ranks, [&] { create_run_directory(dir, options.force); });
        return state;
    }
    std::optional<CheckpointReader> in;
    run_on_root(ranks, [&] {
        if (list_checkpoints(dir / "checkpoint").empty()) {
            throw InputError("cannot resume " + dir.string() + ": no checkpoint in " +
                             (dir / "checkpoint").string());
        }
        in.emplace(dir / "checkpoint");
    });
    load_model(model, state.clock, in ? &*in : nullptr);
    if (state.clock.step > Simulation::steps_for(params.time.strain, params.time.dt)) {
        throw InputError("cannot resume " + dir.string() + " to time.strain = " +
                         format_real(params.time.strain) + ": its checkpoint is at strain " +
                         format_number(output_strain(state.clock)) +
                         ", past it (give --strain S with a larger S)");
    }
    if (in) {
        state.fiber_entries = get_entries(*in, "run/fiber_snapshots");
        state.flow_entries = get_entries(*in, "run/flow_snapshots");
        state.checkpoint = in->path().string();
    }
    return state;
}

/// Where a warm start (start.from) took its state.
struct WarmStart {
    std::string checkpoint; ///< the file
    long step = 0;          ///< its step and strain in the run that wrote it
    double strain = 0.0;
};

/// start.from: a run directory (its newest checkpoint), a checkpoint directory or a checkpoint
/// file, loaded into `model` (InputError when there is none or it cannot start this case).
/// Collective: rank 0 reads (the WarmStart is filled there only) and the load scatters.
WarmStart warm_start(Model& model, const std::string& from) {
    namespace fs = std::filesystem;
    const fs::path path(from);
    std::error_code ec;
    const auto reader = [&]() {
        if (fs::is_directory(path / "checkpoint", ec)) {
            return CheckpointReader(path / "checkpoint");
        }
        if (fs::is_directory(path, ec)) {
            return CheckpointReader(path);
        }
        if (fs::is_regular_file(path, ec)) {
            return CheckpointReader::open_file(path);
        }
        throw InputError("start.from: no run directory, checkpoint directory or checkpoint file "
                         "at '" +
                         from + "'");
    };
    std::optional<CheckpointReader> in;
    run_on_root(model.ranks(), [&] { in.emplace(reader()); });
    load_initial_state(model, in ? &*in : nullptr);
    if (!in) {
        return {};
    }
    Clock clock{static_cast<long>(in->get_int64("clock/step")), in->get_double("clock/dt")};
    return {in->path().string(), clock.step, output_strain(clock)};
}

/// The head of log.txt: version, command, threads, derived quantities, resolved parameters.
void log_header(RunLog& log, const Parameters& params, const Model& model,
                const RunOptions& options) {
    log.line(std::string("fibershear ") + version);
    if (!options.command_line.empty()) {
        log.line("command: " + options.command_line);
    }
    log.line("threads: " + std::to_string(omp_get_max_threads()));
    if (model.ranks().size() > 1) {
        log.line("MPI ranks: " + std::to_string(model.ranks().size()) +
                 " (the flow in z-slabs, docs/scaling.md)");
    }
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
    if (params.output.every < params.time.dt) {
        log.warning("output.every is below time.dt: one time-series row per step");
    }
    for (const std::string& warning : case_warnings(params)) {
        log.warning(warning);
    }
    log.line("fibers: " + std::to_string(model.fiber_count()) +
             (options.resume || !params.start.from.empty() ? " from the checkpoint (not placed)"
                                                           : " placed") +
             ", volume fraction " + format_real(model.fiber_volume_fraction()));
}

/// A resumed run drops the rows written after its checkpoint (the run that wrote them went
/// on past it) and continues the files from there, so that its rows are those of a run that
/// never stopped. Returns the time-series rows kept.
std::vector<Observables> keep_rows_until_checkpoint(const Parameters& params,
                                                    const RunOptions& options,
                                                    const ResumeState& state, RunLog& log) {
    std::vector<Observables> rows;
    if (!options.resume) {
        return rows;
    }
    const std::filesystem::path& dir = options.directory;
    const double strain = output_strain(state.clock);
    std::string header;
    for (const std::string_view name : column_names) {
        if (!header.empty()) {
            header += ',';
        }
        header += name;
    }
    for (const std::string& row : truncate_rows_after(dir / "timeseries.csv", strain, header)) {
        rows.push_back(parse_row(row));
    }
    if (params.output.trajectories && std::filesystem::exists(dir / "trajectories.csv")) {
        truncate_rows_after(dir / "trajectories.csv", strain);
    }
    log.line("resumed from " + state.checkpoint + " at step " + std::to_string(state.clock.step) +
             ", strain " + format_number(strain) + " (" + std::to_string(rows.size()) +
             " time-series rows kept)");
    return rows;
}

/// The scheduled outputs of a run besides the time series: snapshots, trajectories,
/// checkpoints and the profile, registered on the simulation by `wire`.
class RunOutputs {
  public:
    /// Collective: the writers are made on rank 0; the outputs fire on every rank.
    RunOutputs(const Parameters& params, const RunOptions& options, Model& model,
               const ResumeState& state, RunLog& log)
        : m_params(params), m_dir(options.directory), m_model(model), m_log(log),
          m_fiber_entries(state.fiber_entries), m_flow_entries(state.flow_entries),
          m_flow_snapshots_on(params.output.flow_snapshot_every > 0.0),
          m_fiber_snapshots_on(model.suspension() != nullptr && params.output.snapshot_every > 0.0),
          m_trajectories_on(model.suspension() != nullptr && params.output.trajectories),
          m_checkpoint_step(options.resume ? state.clock.step : -1) {
        run_on_root(model.ranks(), [&] {
            Suspension* fibers = model.suspension();
            if (fibers != nullptr && params.output.snapshot_every > 0.0) {
                m_fiber_snapshots = std::make_unique<FiberSnapshotWriter>(
                    m_dir / "snapshots", VtkEncoding::binary, m_fiber_entries);
            }
            if (m_flow_snapshots_on) {
                m_flow_snapshots = std::make_unique<FlowSnapshotWriter>(
                    m_dir / "snapshots", model.grid(), m_flow_entries);
            }
            if (fibers != nullptr && params.output.trajectories) {
                m_trajectories =
                    std::make_unique<TrajectoryWriter>(m_dir / "trajectories.csv", options.resume);
            }
        });
    }

    /// Adds the outputs to `sim`. Checkpoints come after the stability check (never one of a
    /// blown-up state) and always at the end, so that a finished run can be extended with
    /// `fibershear resume --strain`.
    void wire(Simulation& sim) {
        const OutputParams& out = m_params.output;
        if (m_fiber_snapshots_on) {
            sim.add_output({"fiber snapshots", Schedule::every_strain(out.snapshot_every), true,
                            true, [this](const Clock& c) { write_fiber_snapshot(c); }});
        }
        if (m_flow_snapshots_on) {
            sim.add_output({"flow snapshots", Schedule::every_strain(out.flow_snapshot_every), true,
                            true, [this](const Clock& c) { write_flow_snapshot(c); }});
        }
        if (m_trajectories_on) {
            sim.add_output({"trajectories.csv", Schedule::every_strain(out.every), true, true,
                            [this](const Clock& c) {
                                run_on_root(m_model.ranks(), [&] {
                                    m_trajectories->write(m_model.suspension()->fibers(),
                                                          output_strain(c));
                                });
                            }});
        }
        sim.add_output({"checkpoint",
                        out.checkpoint_every > 0.0 ? Schedule::every_strain(out.checkpoint_every)
                                                   : Schedule::never(),
                        false, true, [this](const Clock& c) { write_checkpoint(c); }});
        if (out.checkpoint_wall > 0.0) {
            sim.add_output({"checkpoint (wall clock)",
                            Schedule::every_wall_seconds(60.0 * out.checkpoint_wall), false, false,
                            [this](const Clock& c) { write_checkpoint(c); }});
        }
        sim.add_output({"profile.csv", Schedule::never(), false, true,
                        [this](const Clock&) { write_profile(); }});
    }

    /// Collective: every rank keeps every fiber; rank 0 writes them.
    void write_fiber_snapshot(const Clock& c) {
        if (m_fiber_snapshots_on && m_fiber_snapshot_step != c.step) {
            run_on_root(m_model.ranks(), [&] {
                m_fiber_snapshots->write(m_model.suspension()->fibers(), output_strain(c));
            });
            m_fiber_snapshot_step = c.step;
        }
    }

    /// Collective: the fields gathered to rank 0, which writes them.
    void write_flow_snapshot(const Clock& c) {
        if (m_flow_snapshots_on && m_flow_snapshot_step != c.step) {
            const WholeFlowView whole = m_model.partition().gather(false);
            run_on_root(m_model.ranks(), [&] {
                const VectorField& u = *whole.velocity;
                m_flow_snapshots->write(u.x, u.y, u.z, *whole.pressure, output_strain(c));
            });
            m_flow_snapshot_step = c.step;
        }
    }

    /// Collective: the state gathered to rank 0, which writes the serial checkpoint.
    void write_checkpoint(const Clock& c) {
        if (m_checkpoint_step == c.step) {
            return;
        }
        const WholeFlowView whole = m_model.partition().gather(true);
        run_on_root(m_model.ranks(), [&] {
            CheckpointWriter out(m_dir / "checkpoint", c.step);
            save_model(m_model, whole, c, out);
            put_entries(out, "run/fiber_snapshots",
                        m_fiber_snapshots ? m_fiber_snapshots->entries() : m_fiber_entries);
            put_entries(out, "run/flow_snapshots",
                        m_flow_snapshots ? m_flow_snapshots->entries() : m_flow_entries);
            const std::filesystem::path path = out.commit();
            m_log.line("checkpoint " + path.string() + " at step " + std::to_string(c.step) +
                       ", strain " + format_number(output_strain(c)));
        });
        m_checkpoint_step = c.step;
    }

    /// Collective: the profile reduced over the ranks, written by rank 0.
    void write_profile() const {
        const std::vector<double> u = m_model.mean_profile();
        run_on_root(m_model.ranks(),
                    [&] { write_profile_csv(m_model.grid(), u, m_dir / "profile.csv"); });
    }

  private:
    const Parameters& m_params;
    std::filesystem::path m_dir;
    Model& m_model;
    RunLog& m_log;
    std::vector<SnapshotEntry> m_fiber_entries;
    std::vector<SnapshotEntry> m_flow_entries;
    bool m_flow_snapshots_on;  ///< on every rank; the writer is on rank 0
    bool m_fiber_snapshots_on; ///< the same for the fiber snapshots
    bool m_trajectories_on;    ///< and trajectories.csv

    std::unique_ptr<FiberSnapshotWriter> m_fiber_snapshots;
    std::unique_ptr<FlowSnapshotWriter> m_flow_snapshots;
    std::unique_ptr<TrajectoryWriter> m_trajectories;
    long m_fiber_snapshot_step = -1;
    long m_flow_snapshot_step = -1;
    long m_checkpoint_step;
};

/// summary.json (written atomically) and its warnings: `status` ("done", "interrupted",
/// "instability"), clock, averages from time.average_from with the warnings of each column,
/// the wall-stress check, the averaging method, and the timings of the step and the outputs.
nlohmann::json write_summary(const std::string& status, const Parameters& params,
                             const Model& model, const Simulation& sim, const TimeSeries& ts,
                             const std::filesystem::path& dir, std::vector<std::string>& warnings) {
    nlohmann::json summary;
    summary["fibershear_version"] = version;
    summary["parameters"] = to_json(params);
    summary["fibers"] = {{"count", model.fiber_count()},
                         {"volume_fraction", model.fiber_volume_fraction()}};
    long samples = 0;
    warnings.clear();
    const double from = params.time.averaging_start();
    summary["status"] = status;
    summary["steps"] = sim.clock().step;
    summary["strain"] = output_strain(sim.clock());
    summary["wall_seconds"] = sim.wall_seconds();
    summary["averages"] = ts.averages(from, samples, warnings);
    if (samples < k_min_averaging_rows) {
        warnings.insert(warnings.begin(), few_rows_warning);
    }
    summary["wall_stress_check"] = ts.wall_stress_check(from);
    summary["flow_check"] = ts.flow_check(from);
    if (summary["flow_check"].is_object() && summary["flow_check"]["plug"].get<bool>()) {
        warnings.push_back(
            plug_warning(summary["flow_check"]["core_shear_rate"]["mean"].get<double>()));
    }
    summary["averaging"] = {
        {"from", from},
        {"samples", samples},
        {"method", "block averaging (Flyvbjerg-Petersen), block length by the criterion of "
                   "Lee, Kusnetsov and Needs (rheology/Averaging)"},
        {"warnings", warnings}};
    nlohmann::json timings = nlohmann::json::object();
    for (const auto& [name, seconds] : model.timings()) {
        timings[name] = seconds;
    }
    for (const Simulation::Output& o : sim.outputs()) {
        timings["output: " + o.name] = timings.value("output: " + o.name, 0.0) + o.seconds;
    }
    summary["timings"] = timings;
    write_json_atomic(dir / "summary.json", summary);
    return summary;
}

/// The tail of log.txt: the wall time of each part of the step and of each output, and the
/// totals.
void log_timings(RunLog& log, const nlohmann::json& summary, const Simulation& sim,
                 std::chrono::steady_clock::time_point start) {
    double accounted = 0.0;
    log.line("timings (wall seconds):");
    for (const auto& [name, seconds] : summary["timings"].items()) {
        log.line("  " + name + ": " + format_seconds(seconds.get<double>()));
        accounted += seconds.get<double>();
    }
    log.line("  other: " + format_seconds(sim.wall_seconds() - accounted));
    log.line("  time loop: " + format_seconds(sim.wall_seconds()));
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log.line(std::string(sim.stopped_early() ? "interrupted" : "done") + ": " +
             std::to_string(sim.clock().step) + " steps, strain " +
             format_number(output_strain(sim.clock())) + ", " + format_seconds(total) + " in all");
}

} // namespace

RunResult run_case(const Parameters& params, const RunOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    const std::filesystem::path& dir = options.directory;
    const RunRanks& ranks = options.ranks != nullptr ? *options.ranks : single_rank();
    // Nothing is written before the directory is accepted and the model is built (and, for a
    // resume, the checkpoint loaded): a refused directory, a case this build cannot run or a
    // checkpoint of another case leaves the disk as it was. On several ranks rank 0 writes
    // every file, and every rank stops with the error any step meets (run_on_root).
    Model::refuse_fibers_on_ranks(params, ranks);
    if (!options.resume) {
        run_on_root(ranks, [&] { check_run_directory(dir, options.force); });
    }
    // A resume or a warm start loads the fibers from a checkpoint: no placement for them.
    Model model(params, ranks,
                options.resume || !params.start.from.empty() ? FiberStart::from_checkpoint
                                                             : FiberStart::placed);
    std::optional<WarmStart> warm;
    if (!options.resume && !params.start.from.empty()) {
        warm = warm_start(model, params.start.from);
    }
    const ResumeState resumed = open_run_directory(params, options, model);

    RunLog log;
    std::vector<Observables> rows;
    run_on_root(ranks, [&] {
        write_file_atomic(dir / "config.toml", to_toml(params));
        log.open(dir / "log.txt", options.resume);
        log_header(log, params, model, options);
        if (warm) {
            log.line("warm start from " + warm->checkpoint + " (step " +
                     std::to_string(warm->step) + ", strain " + format_number(warm->strain) +
                     " of its run); strain counts from 0");
        }
        rows = keep_rows_until_checkpoint(params, options, resumed, log);
    });

    const long steps = Simulation::steps_for(params.time.strain, params.time.dt);
    Simulation sim(model, steps);
    if (options.resume) {
        sim.set_clock(resumed.clock);
    }
    sim.set_progress(ranks.rank() == 0 ? options.progress : nullptr, options.progress_interval);
    // The stop request of any rank stops every rank at the same step (mpirun passes a SIGTERM
    // on to every rank, a batch system may signal one).
    int stop_signal = 0;
    if (options.stop_signal) {
        sim.set_stop_request([&] {
            stop_signal = static_cast<int>(ranks.max(options.stop_signal()));
            return stop_signal != 0;
        });
    }
    TimeSeries ts(model, dir / "timeseries.csv", options.resume, std::move(rows));
    Suspension* fibers = model.suspension();
    // The row comes before the check, so that the state that stopped the run is on record.
    sim.add_output({"timeseries.csv", Schedule::every_strain(params.output.every), true, true,
                    [&](const Clock& c) {
                        const Observables& row = ts.write(c);
                        if (fibers != nullptr) {
                            std::ostringstream os;
                            os << "strain " << format_number(output_strain(c))
                               << ": contacts per fiber "
                               << row.get(Column::contacts_per_fiber).value_or(0.0)
                               << ", max overlap " << row.get(Column::max_overlap).value_or(0.0)
                               << " d, inextensibility error " << fibers->inextensibility_error();
                            const ImmersedFibers::Slip slip =
                                fibers->slip(model.partition().flow().velocity());
                            os << ", no-slip residual rms " << slip.rms << " max " << slip.max
                               << " gamma_dot L" << fibers->where(slip);
                            log.line(os.str());
                        }
                    }});
    sim.add_output({"stability check", Schedule::every_strain(params.output.every), false, true,
                    [&model](const Clock& c) { model.check_stability(c.step, c.strain()); }});
    RunOutputs outputs(params, options, model, resumed, log);
    outputs.wire(sim);
    run_on_root(ranks, [&] {
        log.line("running " + std::to_string(steps - sim.clock().step) +
                 " steps of dt = " + format_real(params.time.dt) + " to strain " +
                 format_real(static_cast<double>(steps) * params.time.dt));
    });

    std::vector<std::string> warnings;
    try {
        sim.run();
    } catch (const InstabilityError& e) {
        run_on_root(ranks,
                    [&] { log.line(std::string("stopped by an instability: ") + e.what()); });
        // The state that stopped the run, for a look in ParaView.
        try {
            outputs.write_fiber_snapshot(sim.clock());
            outputs.write_flow_snapshot(sim.clock());
        } catch (const IoError& io) {
            log.warning(std::string("the last snapshot was not written: ") + io.what());
        }
        run_on_root(ranks,
                    [&] { write_summary("instability", params, model, sim, ts, dir, warnings); });
        throw;
    }
    RunResult result;
    std::string status = "done";
    if (sim.stopped_early()) {
        result.signal = stop_signal;
        run_on_root(ranks, [&] {
            log.line("stopped by signal " + std::to_string(result.signal) + " at step " +
                     std::to_string(sim.clock().step) + "; resume with `fibershear resume " +
                     dir.string() + "`");
        });
        outputs.write_checkpoint(sim.clock());
        outputs.write_profile();
        status = "interrupted";
    }
    run_on_root(ranks, [&] {
        result.summary = write_summary(status, params, model, sim, ts, dir, warnings);
        // Every warning goes to log.txt; the per-quantity ones (one or two for each column) are
        // folded into the summary table's status column instead of crowding the terminal.
        for (const std::string& w : warnings) {
            log.warning(w);
            if (options.progress != nullptr &&
                (w == few_rows_warning || w.starts_with(plug_warning_start))) {
                *options.progress << "warning: " << w << "\n";
            }
        }
        log_timings(log, result.summary, sim, start);
    });

    result.steps = sim.clock().step;
    result.strain = output_strain(sim.clock());
    result.wall_seconds = sim.wall_seconds();
    return result;
}

std::string averaging_advice(int quantities, int drifting, int short_window, double strain,
                             long samples) {
    std::ostringstream os;
    if (drifting == 0 && short_window == 0 && samples >= k_min_averaging_rows) {
        os << "all " << quantities << " quantities steady";
        return os.str();
    }
    if (drifting > 0) {
        os << drifting << " of " << quantities << " quantities still drift at strain "
           << format_number(strain);
    }
    if (short_window > 0 && drifting > 0) {
        os << ", " << short_window << " more have too short a window for their error bar";
    } else if (short_window > 0) {
        os << short_window << " of " << quantities
           << " quantities have too short a window for their error bar";
    }
    if (samples < k_min_averaging_rows) {
        os << (drifting + short_window > 0 ? "; " : "") << "the averaging window holds " << samples
           << " rows (fewer than " << k_min_averaging_rows << ")";
    }
    os << ": raise time.strain (details in log.txt and summary.json)";
    return os.str();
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
       << averaging.value("samples", 0L) << " rows; block-averaged error bars):\n";
    int quantities = 0;
    int drifting = 0;
    int short_window = 0;
    for (std::string_view name : column_names) {
        if (name == "strain" || !summary["averages"].contains(std::string(name))) {
            continue;
        }
        const auto& a = summary["averages"][std::string(name)];
        if (a["mean"].is_null()) {
            continue;
        }
        // steady: no trend and a trustworthy error bar; drifting: the trend test fails;
        // short: no trend found, but the window is too short for its error bar.
        const char* status = "steady";
        if (a.value("drifting", false)) {
            status = "drifting";
            ++drifting;
        } else if (a.value("too_short", false)) {
            status = "short";
            ++short_window;
        }
        ++quantities;
        char value[64];
        if (a["stderr"].is_null()) {
            std::snprintf(value, sizeof value, "%.8g", a["mean"].get<double>());
        } else {
            std::snprintf(value, sizeof value, "%.8g +- %.2g", a["mean"].get<double>(),
                          a["stderr"].get<double>());
        }
        std::snprintf(line, sizeof line, "  %-20s = %-30s %s\n", std::string(name).c_str(), value,
                      status);
        os << line;
    }
    os << averaging_advice(quantities, drifting, short_window, summary.value("strain", 0.0),
                           averaging.value("samples", 0L))
       << "\n";
    const auto& check = summary.value("wall_stress_check", nlohmann::json());
    if (check.is_object() && check["eta_r"]["mean"].is_number() &&
        check["wall_minus_reynolds"]["mean"].is_number()) {
        std::snprintf(line, sizeof line,
                      "wall stress check: eta_r %.6g vs wall - Reynolds stress %.6g "
                      "(difference %.2g +- %.2g)\n",
                      check["eta_r"]["mean"].get<double>(),
                      check["wall_minus_reynolds"]["mean"].get<double>(),
                      check.value("difference", 0.0), check.value("difference_stderr", 0.0));
        os << line;
    }
    const auto& flow = summary.value("flow_check", nlohmann::json());
    if (flow.is_object() && flow["core_shear_rate"]["mean"].is_number()) {
        std::snprintf(line, sizeof line,
                      "flow check: the middle half of the gap shears at %.3g gamma_dot%s\n",
                      flow["core_shear_rate"]["mean"].get<double>(),
                      flow.value("plug", false)
                          ? ": a plug, so eta_r is the wall layers' stress, not a viscosity"
                          : "");
        os << line;
    }
    return os.str();
}

} // namespace fibershear
