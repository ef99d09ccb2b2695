// `fibershear sweep` (docs/design.md section 6, docs/rheology.md "Commands"): every point of
// a sweep file runs as a child process `fibershear run` (ChildProcess.hpp), and sweep.csv
// collects their averages.
#include "AnalysisCommands.hpp"
#include "ChildProcess.hpp"

#include "analysis/SlurmScripts.hpp"
#include "analysis/Sweep.hpp"
#include "core/Error.hpp"
#include "io/Checkpoint.hpp"
#include "io/Config.hpp"
#include "io/Output.hpp"
#include "simulation/CostModel.hpp"
#include "simulation/Model.hpp"

#include <omp.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace fibershear {

namespace {

namespace fs = std::filesystem;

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

/// The file's text, or "" when it cannot be read.
std::string read_text(const fs::path& path) {
    return read_whole_file(path).value_or(std::string());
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

/// True when an unfinished point can go on from its checkpoint: it was started with the
/// same case (its case.toml is `case_text`, or parses to the same parameters: same_case), and
/// `fibershear run` wrote its config.toml and at least one checkpoint file.
bool resumable_point(const fs::path& point_dir, const std::string& case_text) {
    std::error_code ec;
    const fs::path stored = point_dir / "case.toml";
    if (!fs::is_regular_file(stored, ec) || !same_case(read_text(stored), case_text) ||
        !fs::is_regular_file(point_dir / "config.toml", ec) ||
        !fs::is_directory(point_dir / "checkpoint", ec)) {
        return false;
    }
    for (const auto& entry : fs::directory_iterator(point_dir / "checkpoint", ec)) {
        if (entry.path().extension() == ".h5") {
            return true;
        }
    }
    return false;
}

/// The strain of an unfinished point's newest checkpoint (its step times the case's dt), where
/// the point can go on from it (resumable_point); else nothing.
std::optional<double> checkpoint_strain(const fs::path& point_dir, const std::string& case_text,
                                        const Parameters& params) {
    if (!resumable_point(point_dir, case_text)) {
        return std::nullopt;
    }
    const std::vector<CheckpointEntry> checkpoints = list_checkpoints(point_dir / "checkpoint");
    if (checkpoints.empty()) {
        return std::nullopt;
    }
    return static_cast<double>(checkpoints.front().step) * params.time.dt;
}

/// Appends `file` to `file`.previous (the output of the earlier attempts of a resumed point).
void keep_previous(const fs::path& file) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
        return;
    }
    const fs::path previous = file.string() + ".previous";
    std::ofstream out(previous, std::ios::app | std::ios::binary);
    out << read_text(file);
}

/// `--results STORE`, before anything runs: a point finished in the store with the same case
/// is copied into the sweep directory (so that the sweep skips it and sweep.csv has its row);
/// one finished there with another case is refused unless `force` (then it is rerun and
/// replaced).
void take_stored_points(const SweepSpec& spec, const std::vector<std::string>& cases,
                        const fs::path& store, const fs::path& dir, bool force, std::ostream& err) {
    for (const SweepPoint& point : spec.points) {
        const fs::path point_dir = dir / point.directory;
        const StoredPoint stored = stored_point(store / point.directory, cases[point.index]);
        if (stored == StoredPoint::different && !force) {
            throw InputError("sweep: " + point_name(spec, point) + ": the results store " +
                             store.string() +
                             " holds it finished with a different case; --force reruns every "
                             "point and replaces it, or choose another --results");
        }
        if (stored == StoredPoint::same && !force && !point_finished(point_dir)) {
            store_point(store / point.directory, point_dir);
            err << "sweep: " << point_name(spec, point) << ": finished in the results store "
                << store.string() << ", taken from there" << std::endl;
        }
    }
}

/// `--reuse ROOT`, before anything runs (after the results store's own points): a point not
/// finished here that a study below ROOT finished with the same case is copied from there, its
/// log.txt noting where from (so that a report does not count its cost twice).
void take_reused_points(const SweepSpec& spec, const std::vector<std::string>& cases,
                        const fs::path& root, const fs::path& store, const fs::path& dir,
                        std::ostream& err) {
    const std::vector<FinishedPoint> finished = finished_points_below(root);
    for (const SweepPoint& point : spec.points) {
        const fs::path point_dir = dir / point.directory;
        if (point_finished(point_dir)) {
            continue;
        }
        const FinishedPoint* same =
            find_same_case(finished, cases[point.index], {point_dir, store / point.directory});
        if (same == nullptr) {
            continue;
        }
        store_point(same->dir, point_dir);
        LogFile(point_dir / "log.txt", true)
            .line("reused: finished as " + same->dir.string() +
                  " with the same case; not run "
                  "again");
        err << "sweep: " << point_name(spec, point) << ": the same case finished as "
            << same->dir.string() << ", taken from there" << std::endl;
    }
}

/// `--results STORE`, after the points ran: every finished point not yet in the store with
/// its case is copied there, then the sweep file and sweep.csv.
void store_sweep(const SweepSpec& spec, const std::vector<std::string>& cases, const fs::path& file,
                 const fs::path& dir, const fs::path& store) {
    for (const SweepPoint& point : spec.points) {
        const fs::path point_dir = dir / point.directory;
        if (point_finished(point_dir) &&
            stored_point(store / point.directory, cases[point.index]) != StoredPoint::same) {
            store_point(point_dir, store / point.directory);
        }
    }
    write_file_atomic(store / "sweep.toml", read_text(file));
    if (fs::is_regular_file(dir / "sweep.csv")) {
        write_file_atomic(store / "sweep.csv", read_text(dir / "sweep.csv"));
    }
}

/// `--collect`: sweep.csv from the points' summaries, and how many have finished.
int collect_sweep(const SweepSpec& spec, const fs::path& dir, std::ostream& out) {
    if (!fs::is_directory(dir)) {
        throw InputError("sweep --collect: no sweep directory " + dir.string());
    }
    std::size_t finished = 0;
    std::string missing;
    for (const SweepPoint& point : spec.points) {
        if (point_finished(dir / point.directory)) {
            ++finished;
        } else {
            if (!missing.empty()) {
                missing += ' ';
            }
            missing += std::to_string(point.index);
        }
    }
    const fs::path csv = write_sweep_csv(spec, dir);
    out << "fibershear sweep: " << dir.string() << ": " << finished << " of " << spec.points.size()
        << " points finished" << (missing.empty() ? "" : " (unfinished tasks: " + missing + ")")
        << "\n"
        << "table: " << csv.string() << "\n";
    return 0;
}

/// The absolute path of `program` on $PATH, or empty.
fs::path find_on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path == nullptr ? "" : path);
    for (std::string entry; std::getline(dirs, entry, ':');) {
        const fs::path candidate = fs::path(entry.empty() ? "." : entry) / program;
        if (::access(candidate.c_str(), X_OK) == 0) {
            return fs::absolute(candidate);
        }
    }
    return {};
}

/// The job id that `sbatch --parsable` printed ("ID" or "ID;cluster").
std::string job_id(const fs::path& sbatch_stdout) {
    std::string id = last_line(sbatch_stdout);
    id = id.substr(0, id.find(';'));
    const bool numeric = !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c)) != 0;
    });
    if (!numeric) {
        throw IoError("sbatch printed no job id (" + sbatch_stdout.string() + ")");
    }
    return id;
}

/// `--scheduler slurm`: the array and collecting scripts in DIR/slurm, and with `--submit`
/// both submitted, the collection after the array (afterany).
int write_scheduler_scripts(const SweepCommand& command, const SweepSpec& spec, const fs::path& exe,
                            const fs::path& dir, std::ostream& out, std::ostream& err) {
    if (command.scheduler != "slurm") {
        throw InputError("sweep: --scheduler '" + command.scheduler + "': must be \"slurm\"");
    }
    if (command.task) {
        throw InputError("sweep: --task runs one point; it does not take --scheduler");
    }
    SlurmOptions options;
    options.partition = command.partition;
    options.time_limit = command.time_limit;
    options.cpus_per_task = command.threads > 0 ? command.threads : command.cpus_per_task;
    options.ntasks = command.ntasks;
    check_slurm_time_limit(options.time_limit);
    if (options.cpus_per_task < 1) {
        throw InputError("sweep: --cpus-per-task must be >= 1");
    }
    const fs::path abs_dir = fs::absolute(dir).lexically_normal();
    const fs::path abs_file = fs::absolute(command.file).lexically_normal();
    const std::string name = "fibershear-" + fs::path(command.file).stem().string();
    fs::create_directories(abs_dir / "slurm");
    write_file_atomic(abs_dir / "sweep.toml", read_text(abs_file));
    const fs::path array = abs_dir / "slurm" / "array.sbatch";
    const fs::path collect = abs_dir / "slurm" / "collect.sbatch";
    write_file_atomic(
        array, slurm_array_script(options, spec.points.size(), name, exe, abs_file, abs_dir));
    write_file_atomic(collect, slurm_collect_script(options, name, exe, abs_file, abs_dir));
    for (const fs::path& script : {array, collect}) {
        fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec,
                        fs::perm_options::add);
    }
    out << "fibershear sweep: " << spec.points.size() << " points as a Slurm job array\n"
        << "array script:   " << array.string() << "\n"
        << "collect script: " << collect.string() << "\n";
    if (!command.submit) {
        out << "submit with: jobid=$(sbatch --parsable " << array.string()
            << ") && sbatch --dependency=afterany:$jobid " << collect.string() << "\n";
        return 0;
    }
    const fs::path sbatch = find_on_path("sbatch");
    if (sbatch.empty()) {
        throw InputError("sweep --submit: sbatch is not on the PATH; the scripts are written (" +
                         array.string() + "): submit them on the cluster");
    }
    const fs::path log = abs_dir / "slurm" / "sbatch.out";
    const fs::path log_err = abs_dir / "slurm" / "sbatch.err";
    auto submit = [&](const std::vector<std::string>& args) {
        const int status = spawn_and_wait(args, log, log_err);
        if (status != 0) {
            throw IoError("sbatch failed with status " + std::to_string(status) + ": " +
                          last_line(log_err));
        }
        return job_id(log);
    };
    const std::string array_id = submit({sbatch.string(), "--parsable", array.string()});
    const std::string collect_id = submit(
        {sbatch.string(), "--parsable", "--dependency=afterany:" + array_id, collect.string()});
    out << "submitted: array job " << array_id << ", collecting job " << collect_id << "\n";
    err << "sweep: follow the tasks in " << (abs_dir / "slurm").string() << "/task_*.out\n";
    return 0;
}

/// `--ntasks N > 1`: a build with MPI, and no point with fibers (the fibers are not
/// distributed across ranks yet, docs/scaling.md). InputError naming the first that fails.
void check_ranks(const SweepCommand& command, const SweepSpec& spec,
                 const std::vector<std::string>& cases) {
    if (command.ntasks < 1) {
        throw InputError("sweep: --ntasks must be >= 1");
    }
    if (command.ntasks == 1) {
        return;
    }
#ifndef FIBERSHEAR_HAVE_MPI
    throw InputError("sweep: --ntasks " + std::to_string(command.ntasks) +
                     ": this fibershear is built without MPI (docs/scaling.md, \"Building on a "
                     "cluster\"); --ntasks 1 runs each point on one rank");
#endif
    for (const SweepPoint& point : spec.points) {
        // What `mpirun -np N fibershear run` refuses of a case with fibers, refused before any
        // point runs.
        try {
            Model::refuse_fibers_on_ranks(parse_config(cases[point.index]), command.ntasks);
        } catch (const InputError& e) {
            throw InputError("sweep: --ntasks " + std::to_string(command.ntasks) + ": " +
                             point_name(spec, point) + ": " + e.what() + " (here: --ntasks 1)");
        }
    }
}

/// The command line that runs a point's `fibershear` arguments on `ntasks` ranks: as it is
/// for one, else under srun inside a Slurm job (the job's allocation) or mpiexec outside one.
std::vector<std::string> on_ranks(std::vector<std::string> argv, int ntasks, int threads) {
    if (ntasks <= 1) {
        return argv;
    }
    std::vector<std::string> launcher;
    if (std::getenv("SLURM_JOB_ID") != nullptr) {
        launcher = {find_on_path("srun").string(), "--ntasks=" + std::to_string(ntasks),
                    "--cpus-per-task=" + std::to_string(threads)};
        if (launcher.front().empty()) {
            throw InputError("sweep --ntasks: inside a Slurm job, but srun is not on the PATH");
        }
    } else {
        launcher = {find_on_path("mpiexec").string(), "-n", std::to_string(ntasks)};
        if (launcher.front().empty()) {
            throw InputError("sweep --ntasks: mpiexec is not on the PATH (an MPI installation "
                             "runs the points on several ranks)");
        }
    }
    launcher.insert(launcher.end(), argv.begin(), argv.end());
    return launcher;
}

} // namespace

int command_sweep(const SweepCommand& command, std::ostream& out, std::ostream& err) {
    const fs::path file(command.file);
    const SweepSpec spec = load_sweep(file);
    validate_sweep_points(spec);
    const std::vector<std::string> cases = resolved_cases(spec);
    check_ranks(command, spec, cases);
    const fs::path dir =
        command.out.empty() ? fs::path("runs") / file.stem() : fs::path(command.out);
    if (command.dry_run) {
        out << spec.source << ": " << spec.points.size() << " valid points (" << spec.mode
            << "), into " << dir.string() << "\n";
        const std::vector<FinishedPoint> reusable = command.reuse.empty()
                                                        ? std::vector<FinishedPoint>{}
                                                        : finished_points_below(command.reuse);
        // The study's state as well: each point finished (here or in the results store),
        // stopped on an instability, interrupted at its newest checkpoint, or not started, and
        // the core-hours the unfinished ones still need by the cost model.
        double core_seconds = 0.0;
        double core_seconds_left = 0.0;
        for (const SweepPoint& point : spec.points) {
            const Parameters params = parse_config(cases[point.index]);
            const auto& cells = params.domain.cells;
            const double cell_count = static_cast<double>(cells[0]) * cells[1] * cells[2];
            const double cost = estimate_cost(params).core_seconds;
            core_seconds += cost;
            const fs::path point_dir = dir / point.directory;
            const StoredPoint stored =
                command.results.empty()
                    ? StoredPoint::absent
                    : stored_point(fs::path(command.results) / point.directory, cases[point.index]);
            const bool finished = point_finished(point_dir) || stored == StoredPoint::same;
            const std::optional<double> reached =
                finished || stored == StoredPoint::unstable
                    ? std::nullopt
                    : checkpoint_strain(point_dir, cases[point.index], params);
            const double reached_strain = reached.value_or(0.0);
            // A point that --reuse takes from another study costs nothing more.
            const FinishedPoint* same =
                reusable.empty() || point_finished(point_dir)
                    ? nullptr
                    : find_same_case(reusable, cases[point.index],
                                     {point_dir, fs::path(command.results) / point.directory});
            if (!finished && stored != StoredPoint::unstable && same == nullptr) {
                const double done = std::clamp(reached_strain / params.time.strain, 0.0, 1.0);
                core_seconds_left += cost * (1.0 - done);
            }
            char hours[32];
            std::snprintf(hours, sizeof hours, "%.3g", cost / 3600.0);
            out << "  " << point_name(spec, point) << ": " << requested_fiber_count(params)
                << " fibers, " << format_number(cell_count) << " cells, "
                << std::llround(params.time.strain / params.time.dt) << " steps, about " << hours
                << " core-hours" << (finished ? ", finished" : "")
                << (stored == StoredPoint::unstable
                        ? ", stopped on an instability (stored; --force runs it again)"
                        : "");
            if (reached) {
                // An interrupted run leaves summary.json with that status; one under way (or
                // killed) has none yet.
                out << (point_status(point_dir) == "interrupted" ? ", interrupted"
                                                                 : ", under way or killed")
                    << ": its newest checkpoint at strain " << format_real(reached_strain) << " of "
                    << format_real(params.time.strain) << " (a rerun resumes from it)";
            }
            if (same != nullptr) {
                out << ", the same case finished as " << same->dir.string()
                    << " (--reuse takes it)";
            }
            out << "\n";
        }
        char total[160];
        std::snprintf(total, sizeof total,
                      "about %.3g core-hours in all, %.3g still to run (cost model, "
                      "docs/performance.md)\n",
                      core_seconds / 3600.0, core_seconds_left / 3600.0);
        out << "  " << total;
        return 0;
    }
    if (command.collect) {
        const int status = collect_sweep(spec, dir, out);
        if (!command.results.empty()) {
            store_sweep(spec, cases, file, dir, command.results);
        }
        return status;
    }
    if (command.jobs < 1 || static_cast<std::size_t>(command.jobs) > k_max_jobs) {
        throw InputError("sweep: --jobs must be in 1.." + std::to_string(k_max_jobs));
    }
    if (command.task &&
        (*command.task < 0 || static_cast<std::size_t>(*command.task) >= spec.points.size())) {
        throw InputError("sweep: --task " + std::to_string(*command.task) + ": must be in 0.." +
                         std::to_string(spec.points.size() - 1) + " (the points of " + spec.source +
                         ")");
    }

    // A finished point run with another case would be skipped and mixed into the table.
    if (!command.force) {
        for (const SweepPoint& point : spec.points) {
            const fs::path point_dir = dir / point.directory;
            const fs::path stored = point_dir / "case.toml";
            if (point_finished(point_dir) && fs::exists(stored) &&
                !same_case(read_text(stored), cases[point.index])) {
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
    const fs::path store(command.results);
    if (!store.empty() && command.scheduler.empty()) {
        take_stored_points(spec, cases, store, dir, command.force, err);
    }
    if (!command.reuse.empty() && !command.force) {
        take_reused_points(spec, cases, command.reuse, store, dir, err);
    }
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) {
        throw IoError("cannot find the fibershear executable (/proc/self/exe): " + ec.message());
    }
    if (!command.scheduler.empty()) {
        return write_scheduler_scripts(command, spec, exe, dir, out, err);
    }
    if (!command.task) { // array tasks run at once: the scripts' writer copied the file
        write_file_atomic(dir / "sweep.toml", read_text(file));
    }
    const int threads =
        command.threads > 0 ? command.threads : std::max(1, omp_get_max_threads() / command.jobs);

    std::mutex mutex;
    std::map<std::size_t, int> statuses; // exit status of each point that failed
    const RunPointFn run = [&](const SweepPoint& point, const toml::table&,
                               const fs::path& point_dir, PointState state) {
        if (!store.empty() && !command.force &&
            stored_point(store / point.directory, cases[point.index]) == StoredPoint::unstable) {
            // The same case stops at the same step again (the runs are deterministic, across
            // resumes too): its stored diagnosis stands.
            const fs::path log = store / point.directory / "log.txt";
            const std::string why = last_line(log);
            {
                std::lock_guard<std::mutex> lock(mutex);
                statuses[point.index] = static_cast<int>(ExitStatus::instability);
            }
            throw InstabilityError("stopped on an instability in an earlier sweep, not run "
                                   "again (--force runs it): " +
                                   (why.empty() ? std::string("see ") : why + " (") + log.string() +
                                   (why.empty() ? "" : ")"));
        }
        const fs::path stdout_file = point_dir / "run.stdout";
        const fs::path stderr_file = point_dir / "run.stderr";
        std::vector<std::string> argv;
        if (state == PointState::partial && !command.force &&
            resumable_point(point_dir, cases[point.index])) {
            // An interrupted point goes on from its newest checkpoint; its earlier output is
            // kept beside the new one.
            keep_previous(stdout_file);
            keep_previous(stderr_file);
            argv = {exe.string(), "resume", point_dir.string(), "--threads",
                    std::to_string(threads)};
            err << "sweep: " << point_name(spec, point) << ": resumed from its checkpoint"
                << std::endl;
        } else {
            fs::create_directories(point_dir);
            write_file_atomic(point_dir / "case.toml", cases[point.index]);
            argv = {exe.string(),
                    "run",
                    (point_dir / "case.toml").string(),
                    "--out",
                    point_dir.string(),
                    "--force",
                    "--threads",
                    std::to_string(threads)};
        }
        const int status =
            spawn_and_wait(on_ranks(argv, command.ntasks, threads), stdout_file, stderr_file);
        if (status == static_cast<int>(ExitStatus::ok)) {
            if (!store.empty()) {
                store_point(point_dir, store / point.directory);
            }
            return;
        }
        {
            std::lock_guard<std::mutex> lock(mutex);
            statuses[point.index] = status;
        }
        std::string why = last_line(stderr_file);
        why = "exit status " + std::to_string(status) + (why.empty() ? "" : ": " + why) + " (" +
              stderr_file.string() + ")";
        switch (static_cast<ExitStatus>(status)) {
        case ExitStatus::bad_input:
            throw InputError(why);
        case ExitStatus::instability:
            // A point that goes unstable is a result too (which step, which quantity): its
            // files are stored beside the finished ones, and a later sweep runs it again.
            if (!store.empty()) {
                store_point(point_dir, store / point.directory);
            }
            throw InstabilityError(why);
        case ExitStatus::io_failure:
            throw IoError(why);
        default:
            throw std::runtime_error(why);
        }
    };

    if (command.task) {
        const SweepPoint& point = spec.points[static_cast<std::size_t>(*command.task)];
        const fs::path point_dir = dir / point.directory;
        if (!command.force && point_finished(point_dir)) {
            err << "sweep: " << point_name(spec, point) << ": finished before, nothing to do\n";
            return 0;
        }
        const PointState state = fs::exists(point_dir) ? PointState::partial : PointState::fresh;
        err << "sweep: " << point_name(spec, point) << ": running, " << threads << " thread"
            << (threads == 1 ? "" : "s") << std::endl;
        SignalForwarding forwarding;
        try {
            run(point, point.case_table(spec.base), point_dir, state);
        } catch (const std::exception& e) {
            err << "error: " << point_name(spec, point) << " failed: " << e.what() << "\n";
            const int signal = forwarded_signal();
            if (signal != 0) {
                return interrupted_status(signal);
            }
            const auto it = statuses.find(point.index);
            return it == statuses.end() ? static_cast<int>(ExitStatus::internal_error) : it->second;
        }
        err << "sweep: " << point_name(spec, point) << ": done\n";
        return 0;
    }

    SweepRunOptions options;
    options.jobs = command.jobs;
    options.redo_finished = command.force;
    options.progress = &err;
    options.stop_requested = [] { return forwarded_signal() != 0; };
    err << "sweep: " << spec.points.size() << " points into " << dir.string() << ", "
        << command.jobs << " at once, " << threads << " thread" << (threads == 1 ? "" : "s")
        << " each" << std::endl;
    SweepOutcome outcome;
    int stop_signal = 0;
    {
        SignalForwarding forwarding;
        outcome = run_sweep(spec, dir, run, options);
        stop_signal = forwarded_signal();
    }

    if (!store.empty()) {
        store_sweep(spec, cases, file, dir, store);
        out << "results store: " << store.string() << "\n";
    }
    out << "fibershear sweep: " << dir.string() << ": " << spec.points.size() << " points, "
        << outcome.ran.size() << " run, " << outcome.skipped.size()
        << " skipped (finished before), " << outcome.failed.size() << " failed, "
        << outcome.not_started.size() << " not started\n"
        << "table: " << outcome.csv.string() << "\n";
    // The status of the first failed point, when it is one of a run's own; else internal.
    ExitStatus status = ExitStatus::ok;
    for (const auto& [index, message] : outcome.failed) {
        err << "error: " << point_name(spec, spec.points[index]) << " failed: " << message << "\n";
        if (status == ExitStatus::ok) {
            const auto it = statuses.find(index);
            const auto code = static_cast<ExitStatus>(
                it == statuses.end() ? static_cast<int>(ExitStatus::internal_error) : it->second);
            const bool known = code == ExitStatus::bad_input || code == ExitStatus::instability ||
                               code == ExitStatus::io_failure;
            status = known ? code : ExitStatus::internal_error;
        }
    }
    if (stop_signal != 0) {
        err << "sweep: interrupted by signal " << stop_signal << "; rerun the same command to "
            << "resume (finished points are skipped)\n";
        return interrupted_status(stop_signal);
    }
    return static_cast<int>(status);
}

} // namespace fibershear
