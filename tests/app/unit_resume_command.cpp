// `fibershear resume` and the signal handling of a run: a run stopped
// part-way and resumed from its checkpoint writes the same timeseries.csv, text for text, as a
// run that never stopped; SIGTERM finishes the step, writes a checkpoint and exits 143.
//
// Bitwise equality is the right reference: the checkpoint holds the whole state the next step
// reads (simulation/ModelCheckpoint.hpp), the run is single-threaded (OMP_NUM_THREADS=1 in
// CommandRun), and the rows are shortest round-trip decimals, so any lost bit of state shows.
#include "../support/CommandRun.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::CommandTest;
using testing::read_text;
using testing::write_text;

/// Startup Couette flow from rest in a 2^3 box of 16^3 cells: 30 steps of dt = 0.01 to strain
/// 0.3, a row every 0.02. The flow develops, so every row differs from the last.
const std::string k_flow = "[domain]\nsize = [2, 2, 2]\ncells = [16, 16, 16]\n"
                           "[flow]\ninitial = \"rest\"\n"
                           "[time]\ndt = 0.01\nstrain = 0.3\naverage_from = 0.1\n"
                           "[output]\nevery = 0.02\n";

/// The same box with 26 fibers (phi = 0.01), trajectories, fiber and flow snapshots.
const std::string k_fibers = "[domain]\nsize = [2, 2, 2]\ncells = [16, 16, 16]\n"
                             "[time]\ndt = 0.01\nstrain = 0.3\naverage_from = 0.1\n"
                             "[fibers]\nvolume_fraction = 0.01\n"
                             "[output]\nevery = 0.02\ntrajectories = true\n"
                             "snapshot_every = 0.1\nflow_snapshot_every = 0.1\n";

std::size_t line_count(const std::string& text) {
    std::size_t n = 0;
    for (const char c : text) {
        n += c == '\n' ? 1 : 0;
    }
    return n;
}

class Resume : public CommandTest {
  protected:
    /// Runs `case_text` to its end into `full`, and to `half_strain` into `half` then resumes
    /// `half` to the end; both must exit 0.
    void run_both(const std::string& case_text, const std::string& half_strain) {
        write_text(dir() / "case.toml", case_text);
        const CommandResult full = run("run case.toml --out full");
        ASSERT_EQ(full.status, 0) << full.err;
        const CommandResult half = run("run case.toml --out half --set time.strain=" + half_strain);
        ASSERT_EQ(half.status, 0) << half.err;
        ASSERT_FALSE(list_checkpoint_files(dir() / "half").empty());
        const CommandResult resumed = run("resume half --strain 0.3");
        ASSERT_EQ(resumed.status, 0) << resumed.err;
    }

    static std::vector<fs::path> list_checkpoint_files(const fs::path& run_dir) {
        std::vector<fs::path> files;
        if (fs::is_directory(run_dir / "checkpoint")) {
            for (const auto& e : fs::directory_iterator(run_dir / "checkpoint")) {
                files.push_back(e.path());
            }
        }
        return files;
    }
};

TEST_F(Resume, FlowOnlyRunStoppedHalfWayGivesTheSameRows) {
    // 0.14 is a row strain, so the half run's final row is one of the full run's rows.
    run_both(k_flow, "0.14");
    const std::string expected = read_text(dir() / "full" / "timeseries.csv");
    EXPECT_EQ(line_count(expected), 17u); // header + strain 0, 0.02, ..., 0.3
    EXPECT_EQ(read_text(dir() / "half" / "timeseries.csv"), expected);
    const std::string summary = read_text(dir() / "half" / "summary.json");
    EXPECT_NE(summary.find("\"status\": \"done\""), std::string::npos) << summary;
    EXPECT_NE(summary.find("\"steps\": 30"), std::string::npos) << summary;
    EXPECT_NE(read_text(dir() / "half" / "log.txt").find("resumed from"), std::string::npos);
    // Back to a strain the checkpoint is already past: refused, the files untouched.
    const CommandResult back = run("resume half --strain 0.2");
    EXPECT_EQ(back.status, 2);
    EXPECT_NE(back.err.find("past it"), std::string::npos) << back.err;
    EXPECT_EQ(read_text(dir() / "half" / "timeseries.csv"), expected);
}

TEST_F(Resume, FiberRunStoppedHalfWayGivesTheSameRowsAndTrajectories) {
    run_both(k_fibers, "0.16");
    EXPECT_EQ(read_text(dir() / "half" / "timeseries.csv"),
              read_text(dir() / "full" / "timeseries.csv"));
    EXPECT_EQ(read_text(dir() / "half" / "trajectories.csv"),
              read_text(dir() / "full" / "trajectories.csv"));
    // The resume took its fibers from the checkpoint without placing them first.
    EXPECT_NE(read_text(dir() / "half" / "log.txt").find("from the checkpoint (not placed)"),
              std::string::npos);
    // The snapshot collections continue: strains 0, 0.1, 0.16 (end of the half run), 0.2, 0.3.
    const std::string pvd = read_text(dir() / "half" / "snapshots" / "fibers.pvd");
    EXPECT_NE(pvd.find("fibers_000004.vtp"), std::string::npos) << pvd;
}

/// `text` with the last comma-separated field of every line removed.
std::string without_last_column(const std::string& text) {
    std::string out;
    std::size_t begin = 0;
    while (begin < text.size()) {
        const std::size_t end = text.find('\n', begin);
        const std::string line = text.substr(begin, end - begin);
        out += line.substr(0, line.rfind(',')) + "\n";
        begin = end + 1;
    }
    return out;
}

TEST_F(Resume, ATimeSeriesOfAnEarlierBuildGetsTheNewColumnsAndKeepsItsRows) {
    // A run of a build whose time series ended one column earlier (core_shear_rate was added
    // last): resumed by this build, the file gets this build's header, its old rows an empty
    // cell for the new column, and the rows after the checkpoint are those of the full run.
    run_both(k_flow, "0.14");
    const std::string full = read_text(dir() / "full" / "timeseries.csv");
    ASSERT_EQ(run("run case.toml --out old --set time.strain=0.14").status, 0);
    write_text(dir() / "old" / "timeseries.csv",
               without_last_column(read_text(dir() / "old" / "timeseries.csv")));
    const CommandResult resumed = run("resume old --strain 0.3");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    const std::string text = read_text(dir() / "old" / "timeseries.csv");
    const std::string stripped = without_last_column(full);
    std::size_t a = 0;
    std::size_t b = 0;
    for (int line = 0; line < 17; ++line) {
        const std::string got = text.substr(a, text.find('\n', a) - a);
        const std::string want = full.substr(b, full.find('\n', b) - b);
        if (line == 0 || line > 8) { // the header, and the rows after strain 0.14
            EXPECT_EQ(got, want) << "line " << line;
        } else {
            EXPECT_EQ(got, want.substr(0, want.rfind(',') + 1)) << "line " << line;
        }
        a = text.find('\n', a) + 1;
        b = full.find('\n', b) + 1;
    }
    EXPECT_EQ(a, text.size());
    EXPECT_EQ(without_last_column(text), stripped);

    // A time series whose columns are not this build's first ones is not resumed.
    ASSERT_EQ(run("run case.toml --out other --set time.strain=0.14").status, 0);
    std::string other = read_text(dir() / "other" / "timeseries.csv");
    other.replace(0, other.find(','), "time");
    write_text(dir() / "other" / "timeseries.csv", other);
    const CommandResult refused = run("resume other --strain 0.3");
    EXPECT_NE(refused.status, 0);
    EXPECT_NE(refused.err.find("cannot be resumed"), std::string::npos) << refused.err;
    EXPECT_EQ(read_text(dir() / "other" / "timeseries.csv"), other);
}

TEST_F(Resume, WithoutACheckpointIsAnInputError) {
    write_text(dir() / "case.toml", k_flow);
    fs::create_directories(dir() / "empty");
    write_text(dir() / "empty" / "config.toml", k_flow);
    const CommandResult r = run("resume empty");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("no checkpoint"), std::string::npos) << r.err;
    const CommandResult missing = run("resume nowhere");
    EXPECT_EQ(missing.status, 2);
    EXPECT_NE(missing.err.find("no config.toml"), std::string::npos) << missing.err;
}

TEST_F(Resume, OfAnotherCaseIsRefused) {
    write_text(dir() / "case.toml", k_flow);
    ASSERT_EQ(run("run case.toml --out a --set time.strain=0.2").status, 0);
    // Changed physics in config.toml: the checkpoint is of another case.
    std::string config = read_text(dir() / "a" / "config.toml");
    const std::size_t at = config.find("reynolds = ");
    ASSERT_NE(at, std::string::npos) << config;
    config.replace(at, config.find('\n', at) - at, "reynolds = 0.5");
    write_text(dir() / "a" / "config.toml", config);
    const CommandResult r = run("resume a --strain 0.3");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("reynolds"), std::string::npos) << r.err;
}

TEST_F(Resume, SigtermWritesACheckpointAndResumeFinishesTheRun) {
    // 2000 steps of 16^3 cells (about a second): long enough to be stopped part-way.
    write_text(dir() / "case.toml", k_flow);
    const std::string sets = " --set time.dt=0.005 --set time.strain=10 --set output.every=0.05";
    ASSERT_EQ(run("run case.toml --out full" + sets).status, 0);

    const std::string command = "cd '" + dir().string() + "' && OMP_NUM_THREADS=1 exec '" +
                                FIBERSHEAR_EXE "' run case.toml --out cut" + sets +
                                " > cut.stdout 2> cut.stderr";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    // Wait for a few rows, then SIGTERM.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (line_count(read_text(dir() / "cut" / "timeseries.csv")) < 6 &&
           std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    kill(pid, SIGTERM);
    int raw = 0;
    ASSERT_EQ(waitpid(pid, &raw, 0), pid);
    ASSERT_TRUE(WIFEXITED(raw)) << "killed by the signal instead of stopping";
    EXPECT_EQ(WEXITSTATUS(raw), 143) << read_text(dir() / "cut.stderr");
    const std::string summary = read_text(dir() / "cut" / "summary.json");
    ASSERT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos)
        << "the run finished before the signal: " << summary;
    EXPECT_FALSE(list_checkpoint_files(dir() / "cut").empty());
    EXPECT_NE(read_text(dir() / "cut.stderr").find("fibershear resume"), std::string::npos);

    const CommandResult resumed = run("resume cut");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    EXPECT_EQ(read_text(dir() / "cut" / "timeseries.csv"),
              read_text(dir() / "full" / "timeseries.csv"));
}

} // namespace
} // namespace fibershear
