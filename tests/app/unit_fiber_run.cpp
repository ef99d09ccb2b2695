// The outputs of a fiber run (docs/design.md section 6): snapshots, trajectories, summary.json with
// the realised fiber count and block averages, the log's per-output fiber lines, and the last
// snapshot written when an instability stops the run.
#include "../support/CommandRun.hpp"
#include "simulation/Run.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::CommandTest;
using testing::lines_of;
using testing::read_text;
using testing::write_text;

/// 26 fibers (phi = 0.01, AR 16) in a 2^3 box of 16^3 cells, 30 steps of dt = 0.01.
const std::string k_case = "[domain]\nsize = [2, 2, 2]\ncells = [16, 16, 16]\n"
                           "[time]\ndt = 0.01\nstrain = 0.3\naverage_from = 0.1\n"
                           "[fibers]\nvolume_fraction = 0.01\n"
                           "[output]\nevery = 0.02\ntrajectories = true\n"
                           "snapshot_every = 0.1\nflow_snapshot_every = 0.1\n";

using FiberRun = CommandTest;

TEST_F(FiberRun, WritesSnapshotsTrajectoriesAndTheFiberSummary) {
    write_text(dir() / "case.toml", k_case);
    const CommandResult r = run("run case.toml --out out");
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path out = dir() / "out";

    // Strain column: step dt to 12 significant digits (6 dt = 0.06, not 0.060000000000000005).
    const std::vector<std::string> rows = lines_of(read_text(out / "timeseries.csv"));
    ASSERT_EQ(rows.size(), 17u); // header + strain 0, 0.02, ..., 0.3
    EXPECT_EQ(rows[4].substr(0, rows[4].find(',')), "0.06");
    EXPECT_EQ(rows[16].substr(0, rows[16].find(',')), "0.3");

    // Snapshots at strain 0, 0.1, 0.2, 0.3.
    for (const char* name : {"fibers_000003.vtp", "flow_000003.h5", "fibers.pvd", "flow.xmf"}) {
        EXPECT_TRUE(fs::exists(out / "snapshots" / name)) << name;
    }
    EXPECT_FALSE(fs::exists(out / "snapshots" / "fibers_000004.vtp"));
    // Trajectories: one row per fiber per time-series row.
    EXPECT_EQ(lines_of(read_text(out / "trajectories.csv")).size(), 1u + 16u * 26u);
    EXPECT_FALSE(fs::is_empty(out / "checkpoint"));

    const nlohmann::json s = nlohmann::json::parse(read_text(out / "summary.json"));
    EXPECT_EQ(s["status"], "done");
    EXPECT_EQ(s["fibers"]["count"], 26);
    // n (pi/4) / AR^2 / V.
    EXPECT_NEAR(s["fibers"]["volume_fraction"].get<double>(),
                26.0 * std::numbers::pi / 4.0 / 256.0 / 8.0, 1e-15);
    const auto& eta = s["averages"]["eta_r"];
    for (const char* key : {"mean", "stderr", "block_length", "blocks"}) {
        EXPECT_TRUE(eta.contains(key)) << key;
    }
    EXPECT_EQ(s["averaging"]["samples"], 11); // strain 0.1 to 0.3
    // docs/design.md section 4 point 3: the wall sees the bulk stress (no Reynolds stress at
    // Re = 0.1 in laminar flow). The fibers add a few 1e-3 to eta_r at phi = 0.01 with the
    // implicit coupling (8e-6 with the explicit one); the two estimates must agree to a
    // quarter of that (they differ by the transient of the fluid between wall and bulk).
    const auto& check = s["wall_stress_check"];
    ASSERT_TRUE(check.is_object()) << s.dump(2);
    const double fiber_part = check["eta_r"]["mean"].get<double>() - 1.0;
    EXPECT_GT(fiber_part, 1e-6);
    EXPECT_LT(std::abs(check["difference"].get<double>()), 0.25 * fiber_part) << check.dump();
    // At phi = 0.01 the fibers barely change the Couette profile: the middle half of the gap
    // shears at the nominal rate, no plug, and the summary on stdout says so.
    const auto& flow = s["flow_check"];
    ASSERT_TRUE(flow.is_object()) << s.dump(2);
    EXPECT_NEAR(flow["core_shear_rate"]["mean"].get<double>(), 1.0, 0.05) << flow.dump();
    EXPECT_FALSE(flow["plug"].get<bool>());
    EXPECT_NE(r.out.find("flow check: the middle half of the gap shears at"), std::string::npos)
        << r.out;
    EXPECT_EQ(r.out.find("a plug"), std::string::npos) << r.out;
    // The same summary with the middle of the gap at rest names the plug.
    nlohmann::json plug = s;
    plug["flow_check"]["core_shear_rate"]["mean"] = 0.01;
    plug["flow_check"]["plug"] = true;
    EXPECT_NE(summary_text(plug).find("at 0.01 gamma_dot: a plug, so eta_r is the wall layers'"),
              std::string::npos)
        << summary_text(plug);

    const std::string log = read_text(out / "log.txt");
    EXPECT_NE(log.find("fibers: 26 placed"), std::string::npos);
    EXPECT_NE(log.find("strain 0.06: contacts per fiber"), std::string::npos);
    EXPECT_NE(log.find("inextensibility error"), std::string::npos);
    EXPECT_NE(log.find("no-slip residual rms"), std::string::npos);
    // ... and where its largest value is: which point, how far from a wall.
    EXPECT_NE(log.find(" gamma_dot L at fiber "), std::string::npos);
    EXPECT_NE(log.find(" L from a wall"), std::string::npos);
    EXPECT_NE(log.find("fibers: interactions"), std::string::npos); // fiber part timings
    // The progress line shows eta_r of the fiber stress, not the wall's.
    EXPECT_NE(r.err.find("eta_r 1.00"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("(wall)"), std::string::npos) << r.err;
}

TEST_F(FiberRun, InstabilityWritesALastSnapshotFirst) {
    write_text(dir() / "case.toml", k_case);
    // A stretch limit of 1e-15 is below the round-off of the segment lengths after a step of
    // the fiber solve (a few ulps, 4e-15 measured): a check soon after the start stops it.
    const CommandResult r = run("run case.toml --out out --set limits.max_stretch=1e-15");
    EXPECT_EQ(r.status, 3) << r.err;
    const fs::path snapshots = dir() / "out" / "snapshots";
    EXPECT_TRUE(fs::exists(snapshots / "fibers_000001.vtp")); // 0 = the start, 1 = the stop
    EXPECT_TRUE(fs::exists(snapshots / "flow_000001.h5"));
    EXPECT_NE(read_text(snapshots / "fibers.pvd").find("fibers_000001.vtp"), std::string::npos)
        << read_text(snapshots / "fibers.pvd");
    EXPECT_NE(r.err.find("limits.max_stretch"), std::string::npos) << r.err;
    const nlohmann::json s = nlohmann::json::parse(read_text(dir() / "out" / "summary.json"));
    EXPECT_EQ(s["status"], "instability");
}

} // namespace
} // namespace fibershear
