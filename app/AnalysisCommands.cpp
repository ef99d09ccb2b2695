#include "AnalysisCommands.hpp"

#include "core/Error.hpp"
#include "io/Config.hpp"
#include "io/CsvTable.hpp"
#include "io/Output.hpp"
#include "io/Plot.hpp"
#include "io/Sweep.hpp"
#include "rheology/Fit.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

extern char** environ;

namespace fibershear {

namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// fit

struct FitSetup {
    FitData data;
    std::vector<std::string> groups; ///< one key per row when grouped
    std::string x_column;
    std::string y_column;
    std::string stderr_column; ///< empty when unweighted
};

std::string default_x(const std::string& model) {
    return model == "power-law" ? "contact.shear_rate" : "fibers.volume_fraction";
}

void check_model(const std::string& model) {
    if (model != "power-law" && model != "maron-pierce") {
        throw InputError("fit: --model must be power-law or maron-pierce, got '" + model + "'");
    }
}

FitSetup fit_setup(const CsvTable& table, const std::string& model, const std::string& x_column,
                   const std::string& y_column, const std::string& group_by, bool unweighted) {
    FitSetup setup;
    setup.x_column = x_column.empty() ? default_x(model) : x_column;
    setup.y_column = y_column.empty() ? std::string("eta_r") : y_column;
    setup.data.x = table.numbers(setup.x_column);
    setup.data.y = table.numbers(setup.y_column);
    const std::string err = setup.y_column + "_stderr";
    if (!unweighted && table.has_column(err)) {
        setup.stderr_column = err;
        setup.data.y_stderr = table.numbers(err);
    }
    if (!group_by.empty()) {
        setup.groups = table.texts(group_by);
    }
    return setup;
}

std::function<FitResult(const FitData&)> fitter(const std::string& model,
                                                std::optional<double> beta) {
    if (model == "power-law") {
        if (beta) {
            throw InputError("fit: --beta applies to --model maron-pierce only");
        }
        return [](const FitData& d) { return fit_power_law(d); };
    }
    MaronPierceOptions options;
    options.beta = beta;
    return [options](const FitData& d) { return fit_maron_pierce(d, options); };
}

std::vector<GroupFit> run_fits(const FitSetup& setup, const std::string& model,
                               std::optional<double> beta) {
    const auto fit = fitter(model, beta);
    if (setup.groups.empty()) {
        return {GroupFit{"", fit(setup.data)}};
    }
    return fit_groups(setup.data, setup.groups, fit);
}

std::string law_text(const std::string& model) {
    return model == "power-law" ? "y = k x^-m" : "y = alpha (1 - x/phi_m)^-beta";
}

nlohmann::ordered_json fit_json(const FitResult& fit) {
    nlohmann::ordered_json j;
    nlohmann::ordered_json parameters = nlohmann::ordered_json::object();
    for (const FitParameter& p : fit.parameters) {
        parameters[p.name] = {{"value", p.value}, {"stderr", p.stderr_value}, {"fixed", p.fixed}};
    }
    j["parameters"] = parameters;
    j["chi2"] = fit.chi2;
    j["dof"] = fit.dof;
    j["weighted"] = fit.weighted;
    j["iterations"] = fit.iterations;
    nlohmann::ordered_json residuals = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < fit.x.size(); ++i) {
        residuals.push_back({{"x", fit.x[i]}, {"residual", fit.residuals[i]}});
    }
    j["residuals"] = residuals;
    return j;
}

std::string short_number(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

// ---------------------------------------------------------------------------------------------
// sweep: child processes and signals

/// The most points a sweep runs at once (--jobs), the size of the signal handler's table.
constexpr std::size_t k_max_jobs = 256;

volatile std::sig_atomic_t g_stop_signal = 0;
/// Running children: 0 free, -1 reserved, > 0 a pid. The handler forwards the signal to
/// each, since the children run in their own process groups (so that a terminal's Ctrl-C
/// reaches each of them once, through us, and we know to stop).
std::array<std::atomic<pid_t>, k_max_jobs> g_children{};

extern "C" void forward_signal(int signal_number) {
    g_stop_signal = signal_number;
    for (auto& child : g_children) {
        const pid_t pid = child.load();
        if (pid > 0) {
            ::kill(pid, signal_number);
        }
    }
}

/// Installs forward_signal for SIGINT and SIGTERM while alive; restores the old handlers.
class SignalForwarding {
  public:
    SignalForwarding() {
        g_stop_signal = 0;
        struct sigaction action {};
        action.sa_handler = forward_signal;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_RESTART;
        sigaction(SIGINT, &action, &m_old_int);
        sigaction(SIGTERM, &action, &m_old_term);
    }
    ~SignalForwarding() {
        sigaction(SIGINT, &m_old_int, nullptr);
        sigaction(SIGTERM, &m_old_term, nullptr);
    }
    SignalForwarding(const SignalForwarding&) = delete;
    SignalForwarding& operator=(const SignalForwarding&) = delete;

  private:
    struct sigaction m_old_int {};
    struct sigaction m_old_term {};
};

std::string last_line(const fs::path& path) {
    std::ifstream in(path);
    std::string line;
    std::string last;
    while (std::getline(in, line)) {
        if (!line.empty()) {
            last = line;
        }
    }
    return last;
}

std::string read_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Runs `args` (args[0] the executable) with stdout and stderr redirected to files, in its
/// own process group, registered for signal forwarding; returns the raw wait status.
int spawn_and_wait(const std::vector<std::string>& args, const fs::path& out_file,
                   const fs::path& err_file) {
    std::size_t slot = k_max_jobs;
    for (std::size_t s = 0; s < k_max_jobs; ++s) {
        pid_t expected = 0;
        if (g_children[s].compare_exchange_strong(expected, -1)) {
            slot = s;
            break;
        }
    }
    if (slot == k_max_jobs) {
        throw std::runtime_error("more than " + std::to_string(k_max_jobs) + " running points");
    }
    std::vector<char*> argv;
    for (const std::string& a : args) {
        argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_file.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_file.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setpgroup(&attributes, 0);
    posix_spawnattr_setflags(&attributes,
                             static_cast<short>(POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF));
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &actions, &attributes, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (rc != 0) {
        g_children[slot].store(0);
        throw IoError("cannot start " + args[0] + ": " + std::strerror(rc));
    }
    g_children[slot].store(pid);
    if (g_stop_signal != 0) {
        ::kill(pid, g_stop_signal); // the signal came between the spawn and the store
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    g_children[slot].store(0);
    return status;
}

/// The resolved case of each point (config.toml form), after validate_sweep_points.
std::vector<std::string> resolved_cases(const SweepSpec& spec) {
    std::vector<std::string> cases;
    for (const SweepPoint& point : spec.points) {
        std::ostringstream text;
        text << point.case_table(spec.base);
        cases.push_back(to_toml(parse_config(text.str(), {}, spec.source + " " + point.directory)));
    }
    return cases;
}

std::string point_name(const SweepSpec& spec, const SweepPoint& point) {
    return "point " + std::to_string(point.index + 1) + " of " +
           std::to_string(spec.points.size()) + " (" + point.directory + ": " +
           describe_point(point) + ")";
}

/// Runs `body`, mapping exceptions to exit statuses.
int guarded(const std::function<int()>& body) {
    try {
        return body();
    } catch (...) {
        return report_exception(std::current_exception(), std::cerr);
    }
}

void finish(int* exit_status, int status) {
    if (exit_status != nullptr) {
        *exit_status = status;
        return;
    }
    std::cout.flush();
    std::cerr.flush();
    std::exit(status);
}

} // namespace

int report_exception(const std::exception_ptr& error, std::ostream& err) {
    try {
        std::rethrow_exception(error);
    } catch (const InputError& e) {
        err << "error: " << e.what() << "\n";
        return static_cast<int>(ExitStatus::bad_input);
    } catch (const InstabilityError& e) {
        err << "error: instability: " << e.what() << "\n";
        return static_cast<int>(ExitStatus::instability);
    } catch (const IoError& e) {
        err << "error: I/O: " << e.what() << "\n";
        return static_cast<int>(ExitStatus::io_failure);
    } catch (const std::exception& e) {
        err << "error: internal: " << e.what() << "\n";
        return 1;
    } catch (...) {
        err << "error: internal: unknown exception\n";
        return 1;
    }
}

int command_fit(const FitCommand& command, std::ostream& out) {
    check_model(command.model);
    if (!fs::is_regular_file(command.file)) {
        throw InputError("fit: " + command.file + ": no such file");
    }
    const CsvTable table = CsvTable::read(command.file);
    const FitSetup setup = fit_setup(table, command.model, command.x_column, command.y_column,
                                     command.group_by, command.unweighted);
    const std::vector<GroupFit> fits = run_fits(setup, command.model, command.beta);

    if (command.json) {
        nlohmann::ordered_json j;
        j["model"] = command.model;
        j["file"] = command.file;
        j["x"] = setup.x_column;
        j["y"] = setup.y_column;
        j["stderr_column"] = nullptr;
        if (!setup.stderr_column.empty()) {
            j["stderr_column"] = setup.stderr_column;
        }
        if (command.group_by.empty()) {
            const nlohmann::ordered_json one = fit_json(fits.front().fit);
            for (const auto& [key, value] : one.items()) {
                j[key] = value;
            }
        } else {
            j["group_by"] = command.group_by;
            nlohmann::ordered_json groups = nlohmann::ordered_json::array();
            for (const GroupFit& g : fits) {
                nlohmann::ordered_json entry;
                entry["group"] = g.group;
                const nlohmann::ordered_json one = fit_json(g.fit);
                for (const auto& [key, value] : one.items()) {
                    entry[key] = value;
                }
                groups.push_back(entry);
            }
            j["groups"] = groups;
        }
        out << j.dump(2) << "\n";
        return 0;
    }

    out << "fit " << command.model << ": " << law_text(command.model) << ", x = " << setup.x_column
        << ", y = " << setup.y_column << ", "
        << (setup.stderr_column.empty() ? std::string("unweighted")
                                        : "weighted by " + setup.stderr_column)
        << " (" << command.file << ")\n";
    for (const GroupFit& g : fits) {
        if (!command.group_by.empty()) {
            out << "\n" << command.group_by << " = " << g.group << ":\n";
        }
        out << describe_fit(g.fit);
    }
    return 0;
}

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

int command_sweep(const SweepCommand& command, std::ostream& out, std::ostream& err) {
    const fs::path file(command.file);
    const SweepSpec spec = load_sweep(file);
    validate_sweep_points(spec);
    const std::vector<std::string> cases = resolved_cases(spec);
    const fs::path dir =
        command.out.empty() ? fs::path("runs") / file.stem() : fs::path(command.out);
    if (command.dry_run) {
        out << spec.source << ": " << spec.points.size() << " valid points (" << spec.mode
            << "), into " << dir.string() << "\n";
        for (const SweepPoint& point : spec.points) {
            const Parameters params = parse_config(cases[point.index]);
            const auto& cells = params.domain.cells;
            const double cell_count = static_cast<double>(cells[0]) * cells[1] * cells[2];
            out << "  " << point_name(spec, point) << ": " << requested_fiber_count(params)
                << " fibers, " << format_number(cell_count) << " cells, "
                << std::llround(params.time.strain / params.time.dt) << " steps"
                << (point_finished(dir / point.directory) ? ", finished" : "") << "\n";
        }
        return 0;
    }
    if (command.jobs < 1 || static_cast<std::size_t>(command.jobs) > k_max_jobs) {
        throw InputError("sweep: --jobs must be in 1.." + std::to_string(k_max_jobs));
    }

    // A finished point run with another case would be skipped and mixed into the table.
    if (!command.force) {
        for (const SweepPoint& point : spec.points) {
            const fs::path point_dir = dir / point.directory;
            const fs::path stored = point_dir / "case.toml";
            if (point_finished(point_dir) && fs::exists(stored) &&
                read_text(stored) != cases[point.index]) {
                throw InputError("sweep: " + point_name(spec, point) +
                                 " finished with a different case (" + stored.string() +
                                 "); --force reruns every point, or choose another --out");
            }
        }
    }

    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
        throw IoError("cannot create " + dir.string() + ": " + ec.message());
    }
    write_file_atomic(dir / "sweep.toml", read_text(file));

    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) {
        throw IoError("cannot find the fibershear executable (/proc/self/exe): " + ec.message());
    }
    const int threads =
        command.threads > 0 ? command.threads : std::max(1, omp_get_max_threads() / command.jobs);

    std::mutex mutex;
    std::map<std::size_t, int> statuses; // exit status of each point that failed
    const RunPointFn run = [&](const SweepPoint& point, const toml::table&,
                               const fs::path& point_dir, PointState) {
        fs::create_directories(point_dir);
        write_file_atomic(point_dir / "case.toml", cases[point.index]);
        const fs::path stdout_file = point_dir / "run.stdout";
        const fs::path stderr_file = point_dir / "run.stderr";
        const int raw =
            spawn_and_wait({exe.string(), "run", (point_dir / "case.toml").string(), "--out",
                            point_dir.string(), "--force", "--threads", std::to_string(threads)},
                           stdout_file, stderr_file);
        int status = 1;
        if (WIFEXITED(raw)) {
            status = WEXITSTATUS(raw);
        } else if (WIFSIGNALED(raw)) {
            status = 128 + WTERMSIG(raw);
        }
        if (status == 0) {
            return;
        }
        {
            std::lock_guard<std::mutex> lock(mutex);
            statuses[point.index] = status;
        }
        std::string why = last_line(stderr_file);
        why = "exit status " + std::to_string(status) + (why.empty() ? "" : ": " + why) + " (" +
              stderr_file.string() + ")";
        switch (status) {
        case 2:
            throw InputError(why);
        case 3:
            throw InstabilityError(why);
        case 4:
            throw IoError(why);
        default:
            throw std::runtime_error(why);
        }
    };

    SweepRunOptions options;
    options.jobs = command.jobs;
    options.redo_finished = command.force;
    options.progress = &err;
    options.stop_requested = [] { return g_stop_signal != 0; };
    err << "sweep: " << spec.points.size() << " points into " << dir.string() << ", "
        << command.jobs << " at once, " << threads << " thread" << (threads == 1 ? "" : "s")
        << " each" << std::endl;
    SweepOutcome outcome;
    int stop_signal = 0;
    {
        SignalForwarding forwarding;
        outcome = run_sweep(spec, dir, run, options);
        stop_signal = g_stop_signal;
    }

    out << "fibershear sweep: " << dir.string() << ": " << spec.points.size() << " points, "
        << outcome.ran.size() << " run, " << outcome.skipped.size()
        << " skipped (finished before), " << outcome.failed.size() << " failed, "
        << outcome.not_started.size() << " not started\n"
        << "table: " << outcome.csv.string() << "\n";
    int status = 0;
    for (const auto& [index, message] : outcome.failed) {
        err << "error: " << point_name(spec, spec.points[index]) << " failed: " << message << "\n";
        if (status == 0) {
            const auto it = statuses.find(index);
            const int code = it == statuses.end() ? 1 : it->second;
            status = (code == 2 || code == 3 || code == 4) ? code : 1;
        }
    }
    if (stop_signal != 0) {
        err << "sweep: interrupted by signal " << stop_signal << "; rerun the same command to "
            << "resume (finished points are skipped)\n";
        return 128 + stop_signal;
    }
    return status;
}

void register_analysis_commands(CLI::App& app, int* exit_status) {
    struct State {
        FitCommand fit;
        PlotCommand plot;
        SweepCommand sweep;
        double fit_beta = 0.0;
        double plot_beta = 0.0;
        CLI::Option* fit_beta_option = nullptr;
        CLI::Option* plot_beta_option = nullptr;
    };
    auto state = std::make_shared<State>();

    CLI::App* fit = app.add_subcommand(
        "fit", "fit eta_r = k Gamma^-m or alpha (1 - phi/phi_m)^-beta to a CSV (sweep.csv)");
    fit->add_option("file", state->fit.file, "CSV file with a header line")->required();
    fit->add_option("--model", state->fit.model, "power-law or maron-pierce")
        ->required()
        ->check(CLI::IsMember({"power-law", "maron-pierce"}));
    fit->add_option("--x", state->fit.x_column,
                    "x column (default contact.shear_rate, or fibers.volume_fraction)");
    fit->add_option("--y", state->fit.y_column, "y column (default eta_r); weighted by <y>_stderr");
    state->fit_beta_option =
        fit->add_option("--beta", state->fit_beta, "Maron-Pierce: fix the exponent (e.g. 1)");
    fit->add_option("--group-by", state->fit.group_by, "one fit per distinct value of COLUMN");
    fit->add_flag("--json", state->fit.json, "print JSON instead of text");
    fit->add_flag("--unweighted", state->fit.unweighted, "ignore the <y>_stderr column");
    fit->callback([state, exit_status] {
        if (state->fit_beta_option->count() > 0) {
            state->fit.beta = state->fit_beta;
        }
        finish(exit_status, guarded([&] { return command_fit(state->fit, std::cout); }));
    });

    CLI::App* plot = app.add_subcommand(
        "plot", "PNG figures: a run directory's time series, or a sweep.csv (eta_r vs x)");
    plot->add_option("target", state->plot.target, "run directory, timeseries.csv or sweep.csv")
        ->required();
    plot->add_option("--x", state->plot.x_column, "sweep.csv: x column (default: the first)");
    plot->add_option("--y", state->plot.y_column, "sweep.csv: y column (default eta_r)");
    plot->add_option("--group-by", state->plot.group_by, "sweep.csv: one series per value");
    plot->add_option("--fit", state->plot.fit,
                     "sweep.csv: overlay a fitted power-law or maron-pierce")
        ->check(CLI::IsMember({"power-law", "maron-pierce"}));
    state->plot_beta_option =
        plot->add_option("--beta", state->plot_beta, "with --fit maron-pierce: fixed exponent");
    plot->add_option("--out", state->plot.out,
                     "run directory: folder for the PNGs; sweep.csv: the PNG's path");
    plot->callback([state, exit_status] {
        if (state->plot_beta_option->count() > 0) {
            state->plot.beta = state->plot_beta;
        }
        finish(exit_status, guarded([&] { return command_plot(state->plot, std::cout); }));
    });

    CLI::App* sweep = app.add_subcommand(
        "sweep", "run every point of a sweep file (a base case and lists of values)");
    sweep->add_option("file", state->sweep.file, "sweep file (TOML)")->required();
    sweep->add_option("--jobs", state->sweep.jobs, "points run at once (default 1)")
        ->check(CLI::Range(1, static_cast<int>(k_max_jobs)));
    sweep->add_option("--out", state->sweep.out, "sweep directory (default runs/<sweep stem>)");
    sweep->add_flag("--force", state->sweep.force, "rerun finished points too");
    sweep->add_flag("--dry-run", state->sweep.dry_run,
                    "validate and list the points (fibers, cells, steps); run nothing");
    sweep
        ->add_option("--threads", state->sweep.threads,
                     "OpenMP threads per point (default: all threads / jobs)")
        ->check(CLI::PositiveNumber);
    sweep->callback([state, exit_status] {
        finish(exit_status,
               guarded([&] { return command_sweep(state->sweep, std::cout, std::cerr); }));
    });
}

} // namespace fibershear
