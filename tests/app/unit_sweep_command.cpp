// `fibershear sweep` as users run it: every point runs as a child process,
// sweep.csv gets the swept column and the averaged quantities, a rerun skips finished points,
// an interrupted sweep resumes without redoing them, bad input runs nothing, failures and
// signals give the documented exit statuses.
#include "io/Config.hpp"
#include "io/CsvTable.hpp"
#include "support/CommandRun.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <thread>

extern char** environ;

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::CommandTest;
using testing::read_text;
using testing::write_text;

/// A flow-only sweep over two Reynolds numbers: 8^3 cells, 300 steps each (a fraction of a
/// second). Couette flow started linear stays linear, so every point's wall shear stress is 1.
const char* const k_sweep = R"([domain]
size = [1.0, 1.0, 1.0]
cells = [8, 8, 8]
[time]
dt = 0.002
strain = 0.6
[output]
every = 0.02
[fibers]
volume_fraction = 0.0
[sweep.values]
"flow.reynolds" = [0.1, 1.0]
)";

const char* const k_point0 = "point_000_flow.reynolds=0.1";
const char* const k_point1 = "point_001_flow.reynolds=1";

using SweepCommand = CommandTest;

/// `fibershear sweep FILE --out out --threads 1` started in `dir` in the background, stderr to
/// `err`; its pid (0 when it could not be started).
pid_t start_sweep(const fs::path& dir, const std::string& file, const fs::path& err) {
    std::string shell = "cd '" + dir.string() + "' && exec '" FIBERSHEAR_EXE "' sweep " + file +
                        " --out out --threads 1 2> '" + err.string() + "' > /dev/null";
    std::string sh = "/bin/sh";
    std::string flag = "-c";
    char* argv[] = {sh.data(), flag.data(), shell.data(), nullptr};
    pid_t pid = 0;
    return posix_spawn(&pid, "/bin/sh", nullptr, nullptr, argv, environ) == 0 ? pid : 0;
}

TEST_F(SweepCommand, RunsEveryPointAndWritesTheTable) {
    write_text(dir() / "re.toml", k_sweep);
    const CommandResult r = run("sweep re.toml --out out --jobs 2");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("point 1 of 2"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("point 2 of 2"), std::string::npos) << r.err;
    for (const char* point : {k_point0, k_point1}) {
        const fs::path p = dir() / "out" / point;
        EXPECT_TRUE(fs::exists(p / "case.toml")) << point;
        const auto summary = nlohmann::json::parse(read_text(p / "summary.json"));
        EXPECT_EQ(summary["status"], "done");
        // The child ran the resolved case of its point, not the base case.
        EXPECT_DOUBLE_EQ(summary["parameters"]["flow"]["reynolds"].get<double>(),
                         point == k_point0 ? 0.1 : 1.0);
    }
    const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
    ASSERT_EQ(table.rows(), 2u);
    EXPECT_EQ(table.columns().front(), "flow.reynolds");
    EXPECT_EQ(*table.number(0, 0), 0.1);
    EXPECT_EQ(*table.number(1, 0), 1.0);
    const std::size_t wall = table.column_index("wall_shear_stress");
    ASSERT_TRUE(table.has_column("wall_shear_stress_stderr"));
    for (std::size_t row = 0; row < 2; ++row) {
        // The linear profile is an exact steady solution: round-off only.
        EXPECT_NEAR(*table.number(row, wall), 1.0, 1e-10);
    }
}

TEST_F(SweepCommand, RerunSkipsFinishedPoints) {
    write_text(dir() / "re.toml", k_sweep);
    ASSERT_EQ(run("sweep re.toml --out out").status, 0);
    const fs::path summary = dir() / "out" / k_point0 / "summary.json";
    const auto written = fs::last_write_time(summary);
    const CommandResult again = run("sweep re.toml --out out");
    ASSERT_EQ(again.status, 0) << again.err;
    EXPECT_NE(again.out.find("0 run, 2 skipped"), std::string::npos) << again.out;
    EXPECT_NE(again.err.find("point 1 of 2 (" + std::string(k_point0) +
                             ": flow.reynolds=0.1): finished before, skipped"),
              std::string::npos)
        << again.err;
    EXPECT_EQ(fs::last_write_time(summary), written);
    EXPECT_EQ(CsvTable::read(dir() / "out" / "sweep.csv").rows(), 2u);
}

TEST_F(SweepCommand, FailedPointReportsItsStatusAndTheSweepResumes) {
    write_text(dir() / "re.toml", k_sweep);
    // Point 2 cannot write its summary.json (a directory stands in its way): an I/O failure
    // of that run alone, exit status 4 for the sweep.
    fs::create_directories(dir() / "out" / k_point1 / "summary.json" / "blocker");
    const CommandResult first = run("sweep re.toml --out out");
    EXPECT_EQ(first.status, 4) << first.err;
    EXPECT_NE(first.err.find("point 2 of 2 (" + std::string(k_point1)), std::string::npos)
        << first.err;
    EXPECT_NE(first.err.find("failed"), std::string::npos) << first.err;
    // The partial table: point 1's results, point 2's row empty.
    {
        const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
        ASSERT_EQ(table.rows(), 2u);
        const std::size_t wall = table.column_index("wall_shear_stress");
        EXPECT_TRUE(table.number(0, wall).has_value());
        EXPECT_FALSE(table.number(1, wall).has_value());
    }
    const fs::path summary0 = dir() / "out" / k_point0 / "summary.json";
    const auto written = fs::last_write_time(summary0);

    fs::remove_all(dir() / "out" / k_point1 / "summary.json");
    const CommandResult second = run("sweep re.toml --out out");
    ASSERT_EQ(second.status, 0) << second.err;
    EXPECT_NE(second.out.find("1 run, 1 skipped"), std::string::npos) << second.out;
    EXPECT_EQ(fs::last_write_time(summary0), written); // point 1 not redone
    const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
    const std::size_t wall = table.column_index("wall_shear_stress");
    EXPECT_NEAR(*table.number(1, wall), 1.0, 1e-10);
}

TEST_F(SweepCommand, BadPointRunsNothing) {
    // The second point's dt exceeds the flow solver's limit at its CFL number: an input error
    // found before the first point starts.
    std::string text = k_sweep;
    text.replace(text.find("[sweep.values]"), std::string::npos,
                 "[sweep]\nmode = \"zip\"\n[sweep.values]\n\"flow.reynolds\" = [0.1, 1.0]\n"
                 "\"limits.cfl\" = [0.5, 0.001]\n");
    write_text(dir() / "bad.toml", text);
    const CommandResult r = run("sweep bad.toml --out out");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("point_001"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("time.dt"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir() / "out"));

    write_text(dir() / "unknown.toml", "[sweep.values]\n\"flow.reynold\" = [1.0]\n");
    const CommandResult u = run("sweep unknown.toml --out out");
    EXPECT_EQ(u.status, 2);
    EXPECT_NE(u.err.find("flow.reynolds"), std::string::npos) << u.err; // the hint
}

TEST_F(SweepCommand, ChangedCaseIsRefusedUnlessForced) {
    write_text(dir() / "re.toml", k_sweep);
    ASSERT_EQ(run("sweep re.toml --out out").status, 0);
    std::string text = k_sweep;
    text.replace(text.find("strain = 0.6"), 12, "strain = 0.4");
    write_text(dir() / "re.toml", text);
    const CommandResult refused = run("sweep re.toml --out out");
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("different case"), std::string::npos) << refused.err;
    const CommandResult forced = run("sweep re.toml --out out --force");
    ASSERT_EQ(forced.status, 0) << forced.err;
    EXPECT_NE(forced.out.find("2 run, 0 skipped"), std::string::npos) << forced.out;
    const auto summary =
        nlohmann::json::parse(read_text(dir() / "out" / k_point0 / "summary.json"));
    EXPECT_NEAR(summary["strain"].get<double>(), 0.4, 1e-12);
}

TEST_F(SweepCommand, AnUnstablePointIsStoredWithItsDiagnosis) {
    // Point 1 is Command.InstabilityExitsThreeWithTheDiagnosisInTheLog's case: Crank-Nicolson
    // from rest at dt / (Re dx^2) = 2e4 overshoots and crosses the CFL limit after one step.
    // Point 2, at Re = 100 (dt / (Re dx^2) = 0.02), decays as it should. Both are stored;
    // the sweep exits 3.
    write_text(dir() / "unstable.toml", R"([domain]
size = [2.0, 2.0, 2.0]
cells = [8, 8, 8]
[flow]
initial = "rest"
[time]
dt = 0.125
strain = 2.0
[output]
every = 0.125
[fibers]
volume_fraction = 0.0
[sweep.values]
"flow.reynolds" = [1e-4, 100.0]
)");
    const CommandResult r = run("sweep unstable.toml --out run --results store --jobs 1");
    EXPECT_EQ(r.status, 3) << r.err;
    const fs::path unstable = dir() / "store" / "point_000_flow.reynolds=1e-04";
    ASSERT_TRUE(fs::exists(unstable / "summary.json")) << r.err;
    EXPECT_NE(read_text(unstable / "summary.json").find("\"instability\""), std::string::npos);
    EXPECT_NE(read_text(unstable / "log.txt").find("stopped by an instability: step 1"),
              std::string::npos);
    EXPECT_NE(read_text(dir() / "store" / "point_001_flow.reynolds=100" / "summary.json")
                  .find("\"done\""),
              std::string::npos);

    // The next session: the same case would stop at the same step again, so the stored
    // diagnosis stands and nothing runs; the finished point is taken from the store.
    const std::string stored_log = read_text(unstable / "log.txt");
    const CommandResult listed = run("sweep unstable.toml --out run2 --results store --dry-run");
    EXPECT_NE(listed.out.find("stopped on an instability (stored"), std::string::npos)
        << listed.out;
    const CommandResult again = run("sweep unstable.toml --out run2 --results store --jobs 1");
    EXPECT_EQ(again.status, 3) << again.err;
    EXPECT_NE(again.err.find("not run again (--force runs it): "
                             "2"), // the stored log's last line, with its time stamp
              std::string::npos)
        << again.err;
    EXPECT_NE(again.err.find("stopped by an instability: step 1"), std::string::npos) << again.err;
    EXPECT_FALSE(fs::exists(dir() / "run2" / "point_000_flow.reynolds=1e-04" / "log.txt"));
    EXPECT_EQ(read_text(unstable / "log.txt"), stored_log);
    EXPECT_NE(again.err.find("taken from there"), std::string::npos) << again.err;
    // --force runs it again (and it stops again).
    const CommandResult forced =
        run("sweep unstable.toml --out run3 --results store --jobs 1 --force");
    EXPECT_EQ(forced.status, 3) << forced.err;
    EXPECT_TRUE(fs::exists(dir() / "run3" / "point_000_flow.reynolds=1e-04" / "log.txt"));
}

TEST_F(SweepCommand, ResultsStoreKeepsFinishedPointsAndANewRunDirectorySkipsThem) {
    write_text(dir() / "re.toml", k_sweep);
    const CommandResult first = run("sweep re.toml --out run1 --results store");
    ASSERT_EQ(first.status, 0) << first.err;
    for (const char* point : {k_point0, k_point1}) {
        for (const char* file :
             {"case.toml", "config.toml", "log.txt", "timeseries.csv", "summary.json"}) {
            EXPECT_EQ(read_text(dir() / "store" / point / file),
                      read_text(dir() / "run1" / point / file))
                << point << "/" << file;
        }
        // What a report needs, and nothing a session should not commit.
        EXPECT_FALSE(fs::exists(dir() / "store" / point / "checkpoint")) << point;
        EXPECT_FALSE(fs::exists(dir() / "store" / point / "run.stderr")) << point;
    }
    EXPECT_EQ(read_text(dir() / "store" / "sweep.csv"), read_text(dir() / "run1" / "sweep.csv"));
    EXPECT_EQ(read_text(dir() / "store" / "sweep.toml"), k_sweep);

    // The next session: the run directory is gone, the store is committed. Nothing reruns,
    // and the table is the same.
    fs::remove_all(dir() / "run1");
    const CommandResult again = run("sweep re.toml --out run2 --results store");
    ASSERT_EQ(again.status, 0) << again.err;
    EXPECT_NE(again.out.find("0 run, 2 skipped"), std::string::npos) << again.out;
    EXPECT_NE(again.err.find("taken from there"), std::string::npos) << again.err;
    EXPECT_EQ(read_text(dir() / "run2" / "sweep.csv"), read_text(dir() / "store" / "sweep.csv"));
    const CommandResult listed = run("sweep re.toml --out run3 --results store --dry-run");
    EXPECT_NE(listed.out.find(std::string(k_point1) + ": flow.reynolds=1): 0 fibers"),
              std::string::npos)
        << listed.out;
    EXPECT_NE(listed.out.find("core-hours, finished"), std::string::npos) << listed.out;

    // A stored point of another case is refused, and replaced with --force.
    std::string text = k_sweep;
    text.replace(text.find("strain = 0.6"), 12, "strain = 0.4");
    write_text(dir() / "re.toml", text);
    const CommandResult refused = run("sweep re.toml --out run4 --results store");
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("results store"), std::string::npos) << refused.err;
    EXPECT_FALSE(fs::exists(dir() / "run4" / k_point0));
    const CommandResult forced = run("sweep re.toml --out run4 --results store --force");
    ASSERT_EQ(forced.status, 0) << forced.err;
    const auto summary =
        nlohmann::json::parse(read_text(dir() / "store" / k_point0 / "summary.json"));
    EXPECT_NEAR(summary["strain"].get<double>(), 0.4, 1e-12);
}

TEST_F(SweepCommand, ReuseTakesAPointAnotherStudyFinishedWithTheSameCase) {
    // Study A runs Re 0.1 and 1; study B sweeps Re 1 and 10 and names its points otherwise:
    // its Re 1 point is A's case, taken from A's store, its Re 10 point runs.
    write_text(dir() / "a.toml", k_sweep);
    ASSERT_EQ(run("sweep a.toml --out run_a --results results/a").status, 0);
    std::string b = k_sweep;
    b.replace(b.find("[0.1, 1.0]"), 10, "[1.0, 10.0]");
    b += "[sweep]\nlabels = [\"one\", \"ten\"]\n";
    write_text(dir() / "b.toml", b);
    const CommandResult listed = run("sweep b.toml --out run_b --results results/b --reuse "
                                     "results --dry-run");
    ASSERT_EQ(listed.status, 0) << listed.err;
    const auto lines = testing::lines_of(listed.out);
    ASSERT_EQ(lines.size(), 4u) << listed.out;
    EXPECT_NE(lines[1].find("point_000_one: flow.reynolds=1): 0 fibers"), std::string::npos);
    EXPECT_NE(lines[1].find(", the same case finished as results/a/point_001_flow.reynolds=1 "
                            "(--reuse takes it)"),
              std::string::npos)
        << listed.out;
    EXPECT_EQ(lines[2].find("the same case"), std::string::npos) << listed.out;
    // Of the two points of one cost, only the one that runs is still to run.
    const auto hours = [&](const std::string& before) {
        const std::size_t at = listed.out.rfind(before);
        const std::size_t first = listed.out.rfind(' ', at - 1) + 1;
        return std::stod(listed.out.substr(first, at - first));
    };
    EXPECT_NEAR(hours(" still to run") / hours(" core-hours in all"), 0.5, 0.01) << listed.out;
    const CommandResult r = run("sweep b.toml --out run_b --results results/b --reuse results");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("point 1 of 2 (point_000_one: flow.reynolds=1): the same case finished "
                         "as"),
              std::string::npos)
        << r.err;
    const fs::path taken = dir() / "run_b" / "point_000_one";
    EXPECT_FALSE(fs::exists(taken / "run.stdout")); // not run
    EXPECT_TRUE(fs::exists(dir() / "run_b" / "point_001_ten" / "run.stdout"));
    EXPECT_EQ(read_text(taken / "timeseries.csv"),
              read_text(dir() / "results" / "a" / k_point1 / "timeseries.csv"));
    const std::string log = read_text(dir() / "results" / "b" / "point_000_one" / "log.txt");
    EXPECT_NE(log.find(" reused: finished as "), std::string::npos) << log;
    EXPECT_EQ(CsvTable::read(dir() / "results" / "b" / "sweep.csv").rows(), 2u);
    // A point is never taken from its own directories, and --force runs everything.
    const CommandResult forced =
        run("sweep b.toml --out run_c --results results/c --reuse results --force");
    ASSERT_EQ(forced.status, 0) << forced.err;
    EXPECT_TRUE(fs::exists(dir() / "run_c" / "point_000_one" / "run.stdout"));
}

TEST_F(SweepCommand, SignalStopsTheSweepWithStatus143) {
    // One point long enough (16^3 cells, 40000 steps: tens of seconds) to be interrupted.
    write_text(dir() / "long.toml", R"([domain]
size = [1.0, 1.0, 1.0]
cells = [16, 16, 16]
[time]
dt = 0.001
strain = 40.0
[output]
every = 1.0
[fibers]
volume_fraction = 0.0
[sweep.values]
"flow.reynolds" = [0.1, 1.0]
)");
    const fs::path err = dir() / "sweep.err";
    const pid_t pid = start_sweep(dir(), "long.toml", err);
    ASSERT_GT(pid, 0);
    // Wait until the first point's child is running.
    const auto start = std::chrono::steady_clock::now();
    while (read_text(err).find(": running") == std::string::npos &&
           std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ::kill(pid, SIGTERM);
    int raw = 0;
    ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
    ASSERT_TRUE(WIFEXITED(raw)) << read_text(err);
    EXPECT_EQ(WEXITSTATUS(raw), 143) << read_text(err);
    const std::string text = read_text(err);
    EXPECT_NE(text.find("interrupted by signal 15"), std::string::npos) << text;
    // The first point was stopped, the second never started; the table is there, empty.
    EXPECT_FALSE(fs::exists(dir() / "out" / "point_001_flow.reynolds=1"));
    const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
    EXPECT_EQ(table.rows(), 2u);
}

TEST_F(SweepCommand, InterruptedPointResumesFromItsCheckpointAsIfUninterrupted) {
    // Start-up Couette flow (from rest, so that the state evolves), 24^3 cells, 2000 steps,
    // a checkpoint every 0.2 strain: stopped after its first checkpoint, the point goes on
    // from its newest one when the sweep is rerun, and ends as an uninterrupted run does.
    write_text(dir() / "startup.toml", R"([domain]
size = [1.0, 1.0, 1.0]
cells = [24, 24, 24]
[flow]
initial = "rest"
[time]
dt = 0.001
strain = 2.0
average_from = 1.0
[output]
every = 0.05
checkpoint_every = 0.2
[fibers]
volume_fraction = 0.0
[sweep]
labels = ["startup"]
[sweep.values]
"flow.reynolds" = [1.0]
)");
    const fs::path point = dir() / "out" / "point_000_startup";
    const fs::path err = dir() / "sweep.err";
    const pid_t pid = start_sweep(dir(), "startup.toml", err);
    ASSERT_GT(pid, 0);
    auto has_checkpoint = [&] {
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(point / "checkpoint", ec)) {
            if (entry.path().extension() == ".h5") {
                return true;
            }
        }
        return false;
    };
    const auto start = std::chrono::steady_clock::now();
    while (!has_checkpoint() &&
           std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::kill(pid, SIGTERM);
    int raw = 0;
    ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
    ASSERT_TRUE(WIFEXITED(raw)) << read_text(err);
    ASSERT_EQ(WEXITSTATUS(raw), 143) << read_text(err);
    const auto stopped = nlohmann::json::parse(read_text(point / "summary.json"));
    ASSERT_EQ(stopped["status"], "interrupted") << "the point finished before the signal";
    const double stopped_at = stopped["strain"].get<double>();
    EXPECT_GT(stopped_at, 0.0);
    EXPECT_LT(stopped_at, 2.0);

    // --dry-run gives the study's state: this point interrupted at its newest checkpoint (its
    // step times dt), and the cost model's share of the strain still to run.
    std::int64_t newest = -1;
    for (const auto& entry : fs::directory_iterator(point / "checkpoint")) {
        const std::string name = entry.path().filename().string(); // checkpoint_<step>.h5
        if (entry.path().extension() == ".h5") {
            newest = std::max<std::int64_t>(newest, std::stoll(name.substr(11)));
        }
    }
    ASSERT_GT(newest, 0);
    const CommandResult status = run("sweep startup.toml --out out --dry-run");
    ASSERT_EQ(status.status, 0) << status.err;
    EXPECT_NE(status.out.find(", interrupted: its newest checkpoint at strain " +
                              format_real(static_cast<double>(newest) * 0.001) + " of " +
                              format_real(2.0) + " (a rerun resumes from it)"),
              std::string::npos)
        << status.out;
    const auto hours = [](const std::string& text, const std::string& before) {
        const std::size_t at = text.rfind(before);
        const std::size_t first = text.rfind(' ', at - 1) + 1;
        return std::stod(text.substr(first, at - first));
    };
    const double all = hours(status.out, " core-hours in all");
    const double left = hours(status.out, " still to run");
    EXPECT_NEAR(left / all, 1.0 - static_cast<double>(newest) * 0.001 / 2.0, 0.01) << status.out;

    const CommandResult resumed = run("sweep startup.toml --out out --threads 1");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    EXPECT_NE(resumed.err.find("resumed from its checkpoint"), std::string::npos) << resumed.err;
    EXPECT_NE(read_text(point / "log.txt").find("resum"), std::string::npos);
    EXPECT_TRUE(fs::exists(point / "run.stdout.previous"));

    // The same case run in one go: the same time series and averages, to the last bit.
    const CommandResult whole = run("run out/point_000_startup/case.toml --out whole --threads 1");
    ASSERT_EQ(whole.status, 0) << whole.err;
    EXPECT_EQ(read_text(point / "timeseries.csv"), read_text(dir() / "whole" / "timeseries.csv"));
    const auto a = nlohmann::json::parse(read_text(point / "summary.json"));
    const auto b = nlohmann::json::parse(read_text(dir() / "whole" / "summary.json"));
    EXPECT_EQ(a["averages"], b["averages"]);
    const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
    ASSERT_EQ(table.rows(), 1u);
    EXPECT_EQ(table.numbers("wall_shear_stress")[0],
              b["averages"]["wall_shear_stress"]["mean"].get<double>());
}

TEST_F(SweepCommand, SlurmArrayTasksRunThePointsAndTheCollectingJobWritesTheTable) {
    // Each task's body run as Slurm runs it: the script under bash, SLURM_ARRAY_TASK_ID set.
    write_text(dir() / "re.toml", k_sweep);
    const CommandResult scripts =
        run("sweep re.toml --out out --scheduler slurm --partition debug --time 0:10:00");
    ASSERT_EQ(scripts.status, 0) << scripts.err;
    const fs::path slurm = dir() / "out" / "slurm";
    ASSERT_TRUE(fs::exists(slurm / "array.sbatch")) << scripts.out;
    EXPECT_NE(read_text(slurm / "array.sbatch").find("#SBATCH --array=0-1\n"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir() / "out" / k_point0)); // nothing runs here
    auto bash = [&](const std::string& env, const std::string& script) {
        const std::string command = "cd / && env " + env + " bash '" + (slurm / script).string() +
                                    "' > '" + (dir() / "task.out").string() + "' 2>&1";
        const int raw = std::system(command.c_str());
        return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    };
    for (const char* task : {"1", "0"}) {
        ASSERT_EQ(bash(std::string("SLURM_ARRAY_TASK_ID=") + task + " SLURM_CPUS_PER_TASK=1",
                       "array.sbatch"),
                  0)
            << read_text(dir() / "task.out");
        EXPECT_FALSE(fs::exists(dir() / "out" / "sweep.csv")); // tasks never write the table
    }
    // A task whose point is finished ends at once.
    ASSERT_EQ(bash("SLURM_ARRAY_TASK_ID=0 SLURM_CPUS_PER_TASK=1", "array.sbatch"), 0);
    EXPECT_NE(read_text(dir() / "task.out").find("finished before"), std::string::npos);
    ASSERT_EQ(bash("SLURM_JOB_ID=7", "collect.sbatch"), 0) << read_text(dir() / "task.out");
    EXPECT_NE(read_text(dir() / "task.out").find("2 of 2 points finished"), std::string::npos);
    const CsvTable table = CsvTable::read(dir() / "out" / "sweep.csv");
    ASSERT_EQ(table.rows(), 2u);
    // The same numbers as the points run by a local sweep.
    const CommandResult local = run("sweep re.toml --out local --jobs 2");
    ASSERT_EQ(local.status, 0) << local.err;
    const CsvTable reference = CsvTable::read(dir() / "local" / "sweep.csv");
    for (std::size_t row = 0; row < 2; ++row) {
        EXPECT_EQ(table.numbers("wall_shear_stress")[row],
                  reference.numbers("wall_shear_stress")[row]);
    }
    EXPECT_NEAR(table.numbers("wall_shear_stress")[0], 1.0, 1e-12);
}

TEST_F(SweepCommand, SubmitCallsSbatchForTheArrayThenTheCollectionAfterIt) {
    write_text(dir() / "re.toml", k_sweep);
    // A stand-in sbatch that logs its arguments and prints a job id, as --parsable does.
    fs::create_directories(dir() / "bin");
    write_text(dir() / "bin" / "sbatch", "#!/bin/sh\necho \"$@\" >> '" +
                                             (dir() / "sbatch.log").string() +
                                             "'\necho \"4242;cluster\"\n");
    fs::permissions(dir() / "bin" / "sbatch", fs::perms::owner_all);
    // Without sbatch on the PATH: the scripts are written, and the message says what to do.
    fs::create_directories(dir() / "empty");
    const std::string without =
        "cd '" + dir().string() + "' && PATH='" + (dir() / "empty").string() +
        "' '" FIBERSHEAR_EXE "' sweep re.toml --out out --scheduler slurm --submit "
        "> out.txt 2>&1";
    const int no_sbatch = std::system(without.c_str());
    ASSERT_TRUE(WIFEXITED(no_sbatch));
    EXPECT_EQ(WEXITSTATUS(no_sbatch), 2);
    EXPECT_NE(read_text(dir() / "out.txt").find("sbatch is not on the PATH"), std::string::npos)
        << read_text(dir() / "out.txt");
    EXPECT_TRUE(fs::exists(dir() / "out" / "slurm" / "array.sbatch"));

    const std::string command = "cd '" + dir().string() + "' && PATH='" + (dir() / "bin").string() +
                                "':\"$PATH\" '" FIBERSHEAR_EXE
                                "' sweep re.toml --out out --scheduler slurm --submit "
                                "--cpus-per-task 2 > out.txt 2>&1";
    const int raw = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(raw));
    ASSERT_EQ(WEXITSTATUS(raw), 0) << read_text(dir() / "out.txt");
    const auto calls = testing::lines_of(read_text(dir() / "sbatch.log"));
    ASSERT_EQ(calls.size(), 2u);
    EXPECT_EQ(calls[0], "--parsable " + (dir() / "out" / "slurm" / "array.sbatch").string());
    EXPECT_EQ(calls[1], "--parsable --dependency=afterany:4242 " +
                            (dir() / "out" / "slurm" / "collect.sbatch").string());
    EXPECT_NE(read_text(dir() / "out.txt").find("array job 4242"), std::string::npos);
    EXPECT_NE(read_text(dir() / "out" / "slurm" / "array.sbatch").find("--cpus-per-task=2\n"),
              std::string::npos);
}

TEST_F(SweepCommand, SeveralRanksPerPointAreRefusedWhereARunWouldBeAndWithoutMpi) {
    // A point with fibers runs on several ranks as `mpirun -np N fibershear run` does; what
    // that refuses (here the explicit scheme) is refused before anything runs, naming the
    // point, by the case (a build with MPI) or by the build (without).
    std::string fibers = k_sweep;
    fibers.replace(fibers.find("volume_fraction = 0.0"), 21, "volume_fraction = 0.02");
    write_text(dir() / "fibers.toml", fibers);
    const CommandResult with_fibers = run("sweep fibers.toml --out out --ntasks 2 --dry-run");
    const bool without_mpi = with_fibers.err.find("built without MPI") != std::string::npos;
    EXPECT_EQ(with_fibers.status, without_mpi ? 2 : 0) << with_fibers.err;
    std::string explicit_case = fibers;
    explicit_case.insert(explicit_case.find("[sweep.values]"),
                         "[coupling]\nscheme = \"explicit\"\n");
    write_text(dir() / "explicit.toml", explicit_case);
    const CommandResult explicit_scheme = run("sweep explicit.toml --out out --ntasks 2 --dry-run");
    EXPECT_EQ(explicit_scheme.status, 2);
    EXPECT_TRUE(without_mpi ||
                (explicit_scheme.err.find("--ntasks 2: point 1 of 2") != std::string::npos &&
                 explicit_scheme.err.find("coupling.scheme = \"explicit\" across ranks is not "
                                          "implemented") != std::string::npos))
        << explicit_scheme.err;
    write_text(dir() / "re.toml", k_sweep);
    const CommandResult flow = run("sweep re.toml --out out --ntasks 2 --dry-run");
    EXPECT_EQ(flow.status, without_mpi ? 2 : 0) << flow.err;
    EXPECT_EQ(run("sweep re.toml --out out --ntasks 0").status, 2);
    EXPECT_FALSE(fs::exists(dir() / "out" / k_point0));
    // The Slurm scripts ask for the ranks and pass them on to the task's sweep.
    if (!without_mpi) {
        ASSERT_EQ(run("sweep re.toml --out out --scheduler slurm --ntasks 4").status, 0);
        const std::string array = read_text(dir() / "out" / "slurm" / "array.sbatch");
        EXPECT_NE(array.find("#SBATCH --ntasks=4\n"), std::string::npos) << array;
        EXPECT_NE(array.find(" --ntasks 4\n"), std::string::npos) << array;
    }
}

TEST_F(SweepCommand, TaskOutOfRangeAndSchedulerOptionsAloneAreRefused) {
    write_text(dir() / "re.toml", k_sweep);
    const CommandResult task = run("sweep re.toml --out out --task 2");
    EXPECT_EQ(task.status, 2);
    EXPECT_NE(task.err.find("--task 2: must be in 0..1"), std::string::npos) << task.err;
    const CommandResult alone = run("sweep re.toml --out out --partition debug");
    EXPECT_EQ(alone.status, 2);
    EXPECT_NE(alone.err.find("--scheduler"), std::string::npos) << alone.err;
    EXPECT_EQ(run("sweep re.toml --out out --scheduler pbs").status, 2);
    EXPECT_FALSE(fs::exists(dir() / "out" / k_point0));
}

} // namespace
} // namespace fibershear
