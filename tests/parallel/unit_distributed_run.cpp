// One run on every MPI rank (run_case with MpiRanks, docs/scaling.md "Running on several
// ranks"), against the serial run of the same case on rank 0 alone: the start-up Couette flow's
// timeseries.csv and profile.csv within 1e-12 relative on every column (bitwise on one rank),
// the same files; a checkpoint of the run on every rank resumed on every rank (bitwise the
// uninterrupted run) and on rank 0 alone (the serial numerics from there); a stop request of one
// rank stopping every rank at the same step with a checkpoint; a case with fibers in the explicit
// coupling scheme refused on several ranks before anything is written; the partition's diagnostics
// and gather on a random flow against NavierStokes. Run by CTest under mpiexec on 1, 2 and 3 ranks.

#include "core/Error.hpp"
#include "fluid/FlowPartition.hpp"
#include "fluid/NavierStokes.hpp"
#include "io/Checkpoint.hpp"
#include "io/Config.hpp"
#include "parallel/DistributedRunSupport.hpp"
#include "parallel/MpiRun.hpp"
#include "parallel/MpiTestMain.hpp"
#include "simulation/Run.hpp"

#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::csv_rows;
using testing::on_rank_zero;
using testing::remove_scratch;
using testing::run;
using testing::text_of;
using testing::world;

/// A fresh directory for this test, the same on every rank.
fs::path scratch(const std::string& name) {
    return testing::scratch("fibershear_distributed_run", name);
}

/// Start-up Couette flow (examples/startup.toml) on 4 x 16 x 4 cells, which splits over up to
/// 3 ranks: 200 steps, a row every 10.
Parameters startup_case(double strain = 0.02) {
    std::ostringstream toml;
    toml << "[flow]\nreynolds = 0.1\ninitial = \"rest\"\n"
         << "[domain]\nsize = [0.5, 2.0, 0.5]\ncells = [4, 16, 4]\n"
         << "[time]\ndt = 1e-4\nstrain = " << strain << "\naverage_from = 0.0\n"
         << "[output]\nevery = 0.001\n";
    return parse_config(toml.str());
}

/// The largest relative difference of two CSV files of numbers with the same header, row count
/// and empty cells (a failed expectation otherwise); 0 for equal values.
double max_relative_difference(const fs::path& a, const fs::path& b) {
    const auto ra = csv_rows(a);
    const auto rb = csv_rows(b);
    EXPECT_FALSE(ra.empty()) << a;
    EXPECT_EQ(ra.size(), rb.size()) << a << " and " << b;
    if (ra.empty() || ra.size() != rb.size()) {
        return 1.0;
    }
    EXPECT_EQ(ra[0], rb[0]) << "headers of " << a << " and " << b;
    double worst = 0.0;
    for (std::size_t r = 1; r < ra.size(); ++r) {
        EXPECT_EQ(ra[r].size(), rb[r].size()) << "row " << r;
        for (std::size_t c = 0; c < std::min(ra[r].size(), rb[r].size()); ++c) {
            EXPECT_EQ(ra[r][c].empty(), rb[r][c].empty()) << "row " << r << " column " << c;
            if (ra[r][c].empty() || rb[r][c].empty()) {
                continue;
            }
            const double x = std::stod(ra[r][c]);
            const double y = std::stod(rb[r][c]);
            if (x != y) {
                worst = std::max(worst, std::abs(x - y) / std::max(std::abs(x), std::abs(y)));
            }
        }
    }
    return worst;
}

/// The names of the files under `dir`, relative to it, sorted.
std::vector<std::string> files_under(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        if (entry.is_regular_file()) {
            names.push_back(fs::relative(entry.path(), dir).string());
        }
    }
    std::sort(names.begin(), names.end());
    return names;
}

/// The fluid state of the newest checkpoint in `run_dir`.
std::vector<std::vector<double>> checkpoint_state(const fs::path& run_dir) {
    const CheckpointReader in(run_dir / "checkpoint");
    std::vector<std::vector<double>> state;
    for (const char* name : {"fluid/u", "fluid/v", "fluid/w", "fluid/p", "fluid/convection_u",
                             "fluid/convection_v", "fluid/convection_w"}) {
        state.push_back(in.get_doubles(name));
    }
    state.push_back({static_cast<double>(in.get_int64("clock/step")), in.get_double("fluid/time")});
    return state;
}

/// max |a - b| / max |a| over every array of two states.
double state_difference(const std::vector<std::vector<double>>& a,
                        const std::vector<std::vector<double>>& b) {
    EXPECT_EQ(a.size(), b.size());
    double worst = 0.0;
    for (std::size_t s = 0; s < std::min(a.size(), b.size()); ++s) {
        EXPECT_EQ(a[s].size(), b[s].size()) << "array " << s;
        double scale = 0.0;
        double diff = 0.0;
        for (std::size_t i = 0; i < std::min(a[s].size(), b[s].size()); ++i) {
            scale = std::max(scale, std::abs(a[s][i]));
            diff = std::max(diff, std::abs(a[s][i] - b[s][i]));
        }
        worst = std::max(worst, scale > 0.0 ? diff / scale : diff);
    }
    return worst;
}

TEST(DistributedRun, StartupCouetteGivesTheSerialOutputs) {
    const fs::path dir = scratch("startup");
    const Parameters params = startup_case();
    run(params, dir / "serial", true);
    const RunResult result = run(params, dir / "ranks", false);
    EXPECT_EQ(result.steps, 200);
    if (on_rank_zero()) {
        EXPECT_EQ(result.summary.value("status", ""), "done");
        EXPECT_EQ(files_under(dir / "serial"), files_under(dir / "ranks"));
        const double ts = max_relative_difference(dir / "serial" / "timeseries.csv",
                                                  dir / "ranks" / "timeseries.csv");
        const double profile =
            max_relative_difference(dir / "serial" / "profile.csv", dir / "ranks" / "profile.csv");
        std::printf("%d ranks: timeseries.csv max relative difference %.3g, profile.csv %.3g\n",
                    world().size(), ts, profile);
        EXPECT_LE(ts, 1e-12);
        EXPECT_LE(profile, 1e-12);
        if (world().size() == 1) { // NavierStokes itself: the same bytes
            EXPECT_EQ(text_of(dir / "serial" / "timeseries.csv"),
                      text_of(dir / "ranks" / "timeseries.csv"));
        }
        // The final checkpoints (serial format, gathered) hold the same state.
        const double state =
            state_difference(checkpoint_state(dir / "serial"), checkpoint_state(dir / "ranks"));
        std::printf("final checkpoint state: max relative difference %.3g\n", state);
        EXPECT_LE(state, 1e-12);
    } else {
        EXPECT_TRUE(result.summary.is_null());
    }
    remove_scratch(dir);
}

TEST(DistributedRun, FlowSnapshotsAreTheSerialOnes) {
    const fs::path dir = scratch("snapshots");
    Parameters params = startup_case(0.005);
    params.output.flow_snapshot_every = 0.0025;
    run(params, dir / "serial", true);
    run(params, dir / "ranks", false);
    if (on_rank_zero()) {
        const std::vector<std::string> names = files_under(dir / "serial");
        EXPECT_EQ(names, files_under(dir / "ranks"));
        EXPECT_TRUE(fs::exists(dir / "ranks" / "snapshots" / "flow_000002.h5"));
        EXPECT_EQ(text_of(dir / "serial" / "snapshots" / "flow.xmf"),
                  text_of(dir / "ranks" / "snapshots" / "flow.xmf"));
    }
    remove_scratch(dir);
}

TEST(DistributedRun, CheckpointResumesOnEveryRankAndOnOne) {
    const fs::path dir = scratch("resume");
    const Parameters full = startup_case(0.02);
    Parameters half = full;
    half.time.strain = 0.01;
    run(full, dir / "whole", false);
    run(full, dir / "serial_whole", true);
    run(half, dir / "half", false); // a finished run checkpoints at its end
    if (on_rank_zero()) {
        fs::copy(dir / "half", dir / "on_ranks", fs::copy_options::recursive);
        fs::copy(dir / "half", dir / "on_one", fs::copy_options::recursive);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    const RunResult on_ranks = run(full, dir / "on_ranks", false, true);
    const RunResult on_one = run(full, dir / "on_one", true, true);
    if (on_rank_zero()) {
        EXPECT_EQ(on_ranks.steps, 200);
        EXPECT_EQ(on_one.steps, 200);
        // The same ranks: bitwise the uninterrupted run.
        EXPECT_EQ(text_of(dir / "whole" / "timeseries.csv"),
                  text_of(dir / "on_ranks" / "timeseries.csv"));
        EXPECT_EQ(text_of(dir / "whole" / "profile.csv"),
                  text_of(dir / "on_ranks" / "profile.csv"));
        EXPECT_EQ(
            state_difference(checkpoint_state(dir / "whole"), checkpoint_state(dir / "on_ranks")),
            0.0);
        // One rank: the serial step from the gathered state. Its final state is the serial
        // uninterrupted run's, bit for bit, and the distributed one's within round-off.
        EXPECT_EQ(state_difference(checkpoint_state(dir / "serial_whole"),
                                   checkpoint_state(dir / "on_one")),
                  0.0);
        const double state =
            state_difference(checkpoint_state(dir / "whole"), checkpoint_state(dir / "on_one"));
        const double ts = max_relative_difference(dir / "whole" / "timeseries.csv",
                                                  dir / "on_one" / "timeseries.csv");
        std::printf("resumed on 1 rank: final state %.3g, timeseries.csv %.3g (max relative "
                    "difference to the uninterrupted run on %d)\n",
                    state, ts, world().size());
        EXPECT_LE(state, 1e-12);
        EXPECT_LE(ts, 1e-12);
    }
    remove_scratch(dir);
}

TEST(DistributedRun, AStopRequestOfOneRankStopsEveryRank) {
    const fs::path dir = scratch("stop");
    const Parameters params = startup_case(0.02);
    RunOptions options;
    options.directory = dir / "stopped";
    options.ranks = &world();
    const bool last = world().rank() == world().size() - 1;
    int calls = 0;
    // The last rank alone is signalled, after its 57th step.
    options.stop_signal = [&] { return last && ++calls >= 57 ? SIGTERM : 0; };
    const RunResult stopped = run_case(params, options);
    EXPECT_EQ(stopped.signal, SIGTERM);
    EXPECT_EQ(stopped.steps, 57);
    MPI_Barrier(MPI_COMM_WORLD);
    if (on_rank_zero()) {
        EXPECT_EQ(stopped.summary.value("status", ""), "interrupted");
        EXPECT_TRUE(fs::exists(dir / "stopped" / "checkpoint" / "checkpoint_57.h5"));
    }
    run(params, dir / "stopped", false, true);
    run(params, dir / "whole", false);
    if (on_rank_zero()) {
        EXPECT_EQ(text_of(dir / "whole" / "timeseries.csv"),
                  text_of(dir / "stopped" / "timeseries.csv"));
    }
    remove_scratch(dir);
}

TEST(DistributedRun, ExplicitFibersAreRefusedOnSeveralRanksBeforeAnythingIsWritten) {
    if (world().size() == 1) {
        GTEST_SKIP() << "one rank runs fibers";
    }
    Parameters params = startup_case();
    params.fibers.list.push_back({{0.25, 1.0, 0.25}, {1.0, 0.0, 0.0}});
    params.coupling.scheme = CouplingScheme::explicit_;
    testing::expect_run_refused(params, scratch("fibers"), "across ranks is not implemented");
}

TEST(DistributedRun, TooManyRanksForTheGridAreRefused) {
    if (world().size() == 1) {
        GTEST_SKIP() << "one rank takes any grid";
    }
    Parameters params = startup_case();
    params.domain.cells = {2, 16, 4}; // nx/2 + 1 = 2 kx modes
    params.domain.size = {0.25, 2.0, 0.5};
    if (world().size() <= 2) {
        params.domain.cells = {4, 16, 1};
        params.domain.size = {0.5, 2.0, 0.125};
    }
    const fs::path dir = scratch("limit");
    RunOptions options;
    options.directory = dir / "run";
    options.ranks = &world();
    try {
        run_case(params, options);
        ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("min(nz, nx/2 + 1)"), std::string::npos) << e.what();
    }
    MPI_Barrier(MPI_COMM_WORLD);
    EXPECT_FALSE(fs::exists(dir / "run"));
    remove_scratch(dir);
}

TEST(DistributedRun, CountedAllGatherPutsEveryRanksValuesInRankOrder) {
    // Rank r sends r + 1 values, 100 r + i: every rank gets 0 | 100 101 | 200 201 202 | ...
    const MpiRanks& ranks = world();
    std::vector<int> counts;
    for (int r = 0; r < ranks.size(); ++r) {
        counts.push_back(r + 1);
    }
    std::vector<double> mine;
    for (int i = 0; i <= ranks.rank(); ++i) {
        mine.push_back(100.0 * ranks.rank() + i);
    }
    std::vector<double> all(1, -1.0); // resized by the gather
    ranks.all_gather_counted(mine, counts, all);
    std::vector<double> expected;
    for (int r = 0; r < ranks.size(); ++r) {
        for (int i = 0; i <= r; ++i) {
            expected.push_back(100.0 * r + i);
        }
    }
    EXPECT_EQ(all, expected);
    // A second gather of fewer values reuses the buffer: the same storage, the new size.
    const double* storage = all.data();
    const std::vector<int> ones(static_cast<std::size_t>(ranks.size()), 1);
    const double one = ranks.rank();
    ranks.all_gather_counted(std::span<const double>(&one, 1), ones, all);
    EXPECT_EQ(all.size(), static_cast<std::size_t>(ranks.size()));
    EXPECT_EQ(all.data(), storage);
    EXPECT_EQ(all.back(), static_cast<double>(ranks.size() - 1));
    // Counts that do not match this rank's values are a programming error, found on every
    // rank before any message.
    std::vector<int> wrong = counts;
    for (int& c : wrong) {
        ++c;
    }
    EXPECT_THROW(ranks.all_gather_counted(mine, wrong, all), std::logic_error);
    wrong.pop_back();
    EXPECT_THROW(ranks.all_gather_counted(mine, wrong, all), std::logic_error);
}

TEST(DistributedRun, PartitionDiagnosticsAndGatherMatchNavierStokesOnARandomFlow) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    const double re = 10.0;
    const double dt = 0.2 * NavierStokes::max_stable_dt(grid, 1.0);
    NavierStokes serial(grid, re, dt);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> noise(-0.3, 0.3);
    VectorField& su = serial.velocity();
    for (FaceXField* f : {&su.x}) {
        for (int k = 0; k < f->nk(); ++k) {
            for (int j = 0; j < f->nj(); ++j) {
                for (int i = 0; i < f->ni(); ++i) {
                    (*f)(i, j, k) += noise(rng);
                }
            }
        }
    }
    for (int k = 0; k < su.y.nk(); ++k) {
        for (int j = 1; j < su.y.nj() - 1; ++j) {
            for (int i = 0; i < su.y.ni(); ++i) {
                su.y(i, j, k) += noise(rng);
            }
        }
    }
    serial.reset_history();

    std::unique_ptr<FlowPartition> flow = world().make_flow(grid, re, dt);
    const WholeFlowTarget target = flow->load_target();
    if (on_rank_zero()) {
        *target.velocity = serial.velocity();
        *target.pressure = serial.pressure();
    }
    flow->scatter();
    flow->flow().reset_history();
    for (int s = 0; s < 5; ++s) {
        serial.step();
        flow->flow().step();
    }
    const std::vector<double> profile = flow->mean_profile();
    const std::vector<double> serial_profile = serial.mean_profile();
    ASSERT_EQ(profile.size(), serial_profile.size());
    double worst = 0.0;
    for (std::size_t j = 0; j < profile.size(); ++j) {
        worst = std::max(worst, std::abs(profile[j] - serial_profile[j]) /
                                    std::max(std::abs(serial_profile[j]), 1e-300));
    }
    const double rs = flow->reynolds_stress();
    const double ws = flow->wall_shear_stress();
    EXPECT_NE(serial.reynolds_stress(), 0.0);
    EXPECT_LE(worst, 1e-12);
    EXPECT_LE(std::abs(rs - serial.reynolds_stress()), 1e-12 * std::abs(serial.reynolds_stress()));
    EXPECT_LE(std::abs(ws - serial.wall_shear_stress()),
              1e-12 * std::abs(serial.wall_shear_stress()));
    EXPECT_EQ(flow->flow().max_divergence(), serial.max_divergence());
    if (on_rank_zero()) {
        std::printf("%d ranks, random flow: mean profile %.3g, Reynolds stress %.3g, wall shear "
                    "stress %.3g (relative differences to NavierStokes)\n",
                    world().size(), worst,
                    std::abs(rs - serial.reynolds_stress()) / std::abs(serial.reynolds_stress()),
                    std::abs(ws - serial.wall_shear_stress()) /
                        std::abs(serial.wall_shear_stress()));
    }
    // The gathered state is the serial one, ghosts and history included.
    const WholeFlowView whole = flow->gather(true);
    if (on_rank_zero()) {
        ASSERT_NE(whole.velocity, nullptr);
        EXPECT_EQ(whole.velocity->x.size(), serial.velocity().x.size());
        EXPECT_TRUE(std::equal(whole.velocity->x.data(),
                               whole.velocity->x.data() + whole.velocity->x.size(),
                               serial.velocity().x.data()));
        EXPECT_TRUE(std::equal(whole.velocity->y.data(),
                               whole.velocity->y.data() + whole.velocity->y.size(),
                               serial.velocity().y.data()));
        EXPECT_TRUE(std::equal(whole.velocity->z.data(),
                               whole.velocity->z.data() + whole.velocity->z.size(),
                               serial.velocity().z.data()));
        EXPECT_TRUE(std::equal(whole.pressure->data(),
                               whole.pressure->data() + whole.pressure->size(),
                               serial.pressure().data()));
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(*whole.convection[static_cast<std::size_t>(c)], serial.convection_history(c));
        }
    } else {
        EXPECT_EQ(whole.velocity, nullptr);
    }
}

} // namespace
} // namespace fibershear
