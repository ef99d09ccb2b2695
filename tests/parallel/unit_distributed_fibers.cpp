// Fibers across ranks (docs/scaling.md, "Fibers across ranks"): run_case of a dense case with
// contacts (phi 0.12, AR 16, the reduced studies' 2 x 2.5 x 2 box of 32 x 40 x 32 cells, 100
// steps) on every rank against the serial run of the same case on rank 0 alone: timeseries.csv
// within 1e-12 relative on every column (each column's largest difference printed), contacts
// in it, the final fibers and friction springs of the checkpoints within 1e-12; a run stopped
// at step 50 on every rank and resumed on every rank (bitwise the uninterrupted run) and on
// rank 0 alone (within 1e-12); the explicit scheme and slabs of fewer than 2 z cells refused on
// several ranks before anything is written. Run by CTest under mpiexec on 1, 2 and 3 ranks.

#include "core/Error.hpp"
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
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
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

/// examples/studies/reduced/base.toml at phi 0.12 with an isotropic start (more crossings,
/// sooner contacts), to `strain` at dt = 1e-4, a row every 10 steps.
Parameters dense_case(double strain = 0.01) {
    std::ostringstream toml;
    toml << "[flow]\nreynolds = 0.1\n"
         << "[domain]\nsize = [2.0, 2.5, 2.0]\ncells = [32, 40, 32]\n"
         << "[time]\ndt = 1e-4\nstrain = " << strain << "\naverage_from = 0.0\n"
         << "[fibers]\nvolume_fraction = 0.12\naspect_ratio = 16\npoints = 17\n"
         << "bending_rigidity = 0.07\nseed = 1\nplacement = \"random\"\n"
         << "orientation_spread = 1.5707963267948966\n"
         << "[contact]\nshear_rate = 10\nroughness = 0.05\nfriction = \"load-dependent\"\n"
         << "stiffness = 100\n"
         << "[output]\nevery = 0.001\n";
    return parse_config(toml.str());
}

/// A fresh directory for this test, the same on every rank.
fs::path scratch(const std::string& name) {
    return testing::scratch("fibershear_distributed_fibers", name);
}

/// Per column of two CSV files with the same header: the largest relative difference of its
/// numbers over the rows (a failed expectation for another shape or empty cell pattern).
std::vector<std::pair<std::string, double>> column_differences(const fs::path& a,
                                                               const fs::path& b) {
    const auto ra = csv_rows(a);
    const auto rb = csv_rows(b);
    std::vector<std::pair<std::string, double>> out;
    EXPECT_FALSE(ra.empty()) << a;
    EXPECT_EQ(ra.size(), rb.size()) << a << " and " << b;
    if (ra.empty() || ra.size() != rb.size()) {
        return {{"(shape)", 1.0}};
    }
    EXPECT_EQ(ra[0], rb[0]) << "headers of " << a << " and " << b;
    for (const std::string& name : ra[0]) {
        out.emplace_back(name, 0.0);
    }
    for (std::size_t r = 1; r < ra.size(); ++r) {
        EXPECT_EQ(ra[r].size(), rb[r].size()) << "row " << r;
        for (std::size_t c = 0; c < std::min({ra[r].size(), rb[r].size(), out.size()}); ++c) {
            EXPECT_EQ(ra[r][c].empty(), rb[r][c].empty()) << "row " << r << " column " << c;
            if (ra[r][c].empty() || rb[r][c].empty()) {
                continue;
            }
            const double x = std::stod(ra[r][c]);
            const double y = std::stod(rb[r][c]);
            if (x != y) {
                out[c].second =
                    std::max(out[c].second, std::abs(x - y) / std::max(std::abs(x), std::abs(y)));
            }
        }
    }
    return out;
}

/// The column `name` of a CSV file, as numbers (empty cells skipped).
std::vector<double> column(const fs::path& file, const std::string& name) {
    const auto rows = csv_rows(file);
    std::vector<double> values;
    if (rows.empty()) {
        return values;
    }
    const auto at = std::find(rows[0].begin(), rows[0].end(), name);
    if (at == rows[0].end()) {
        return values;
    }
    const auto c = static_cast<std::size_t>(at - rows[0].begin());
    for (std::size_t r = 1; r < rows.size(); ++r) {
        if (c < rows[r].size() && !rows[r][c].empty()) {
            values.push_back(std::stod(rows[r][c]));
        }
    }
    return values;
}

/// The fibers and friction springs of the newest checkpoint in `run_dir`.
std::vector<std::vector<double>> fiber_state(const fs::path& run_dir) {
    const CheckpointReader in(run_dir / "checkpoint");
    std::vector<std::vector<double>> state;
    for (const char* name : {"position", "previous_position", "velocity", "fluid_velocity",
                             "coupling_force", "interaction_force"}) {
        for (const char* c : {"/x", "/y", "/z"}) {
            state.push_back(in.get_doubles(std::string("fibers/") + name + c));
        }
    }
    state.push_back(in.get_doubles("fibers/tension"));
    state.push_back(in.get_doubles("contacts/values"));
    const std::vector<std::int64_t> ids = in.get_int64s("contacts/fibers");
    state.emplace_back(ids.begin(), ids.end());
    state.push_back({static_cast<double>(in.get_int64("clock/step"))});
    return state;
}

/// max |a - b| / max |a| over every array of two states (1 for arrays of other sizes).
double state_difference(const std::vector<std::vector<double>>& a,
                        const std::vector<std::vector<double>>& b) {
    EXPECT_EQ(a.size(), b.size());
    double worst = 0.0;
    for (std::size_t s = 0; s < std::min(a.size(), b.size()); ++s) {
        EXPECT_EQ(a[s].size(), b[s].size()) << "array " << s;
        if (a[s].size() != b[s].size()) {
            worst = 1.0;
            continue;
        }
        double scale = 0.0;
        double diff = 0.0;
        for (std::size_t i = 0; i < a[s].size(); ++i) {
            scale = std::max(scale, std::abs(a[s][i]));
            diff = std::max(diff, std::abs(a[s][i] - b[s][i]));
        }
        worst = std::max(worst, scale > 0.0 ? diff / scale : diff);
    }
    return worst;
}

/// Prints the columns whose largest difference is not 0, and returns the largest.
double report(const std::string& what,
              const std::vector<std::pair<std::string, double>>& differences) {
    double worst = 0.0;
    std::ostringstream os;
    os << what << ":";
    for (const auto& [name, d] : differences) {
        worst = std::max(worst, d);
        if (d > 0.0) {
            os << " " << name << " " << d;
        }
    }
    if (worst == 0.0) {
        os << " every column the same";
    }
    std::printf("%s\n", os.str().c_str());
    return worst;
}

TEST(DistributedFibers, DenseCaseWithContactsGivesTheSerialTimeSeries) {
    const fs::path dir = scratch("dense");
    const Parameters params = dense_case();
    run(params, dir / "serial", true);
    const RunResult result = run(params, dir / "ranks", false);
    EXPECT_EQ(result.steps, 100);
    if (on_rank_zero()) {
        const double worst =
            report("timeseries.csv, " + std::to_string(world().size()) + " ranks vs serial",
                   column_differences(dir / "serial" / "timeseries.csv",
                                      dir / "ranks" / "timeseries.csv"));
        EXPECT_LE(worst, 1e-12);
        const std::vector<double> contacts =
            column(dir / "serial" / "timeseries.csv", "contacts_per_fiber");
        ASSERT_FALSE(contacts.empty());
        const double most = *std::max_element(contacts.begin(), contacts.end());
        std::printf("contacts per fiber, serial: %g at the end, %g at most\n", contacts.back(),
                    most);
        EXPECT_GT(most, 0.0) << "no contact in the case: it does not test the contacts";
        const double fibers =
            state_difference(fiber_state(dir / "serial"), fiber_state(dir / "ranks"));
        std::printf("final fibers and springs, %d ranks vs serial: %g\n", world().size(), fibers);
        EXPECT_LE(fibers, 1e-12);
        if (world().size() == 1) {
            EXPECT_EQ(text_of(dir / "serial" / "timeseries.csv"),
                      text_of(dir / "ranks" / "timeseries.csv"));
        }
    }
    remove_scratch(dir);
}

TEST(DistributedFibers, CheckpointOnEveryRankResumesOnEveryRankAndOnOne) {
    const fs::path dir = scratch("restart");
    run(dense_case(), dir / "whole", false);
    run(dense_case(0.005), dir / "half", false);
    if (on_rank_zero()) {
        EXPECT_TRUE(fs::exists(dir / "half" / "checkpoint" / "checkpoint_50.h5"));
        fs::copy(dir / "half", dir / "half_on_one", fs::copy_options::recursive);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    run(dense_case(), dir / "half", false, true);
    run(dense_case(), dir / "half_on_one", true, true);
    if (on_rank_zero()) {
        // Resumed on the same ranks: the uninterrupted run, bit for bit.
        EXPECT_EQ(text_of(dir / "whole" / "timeseries.csv"),
                  text_of(dir / "half" / "timeseries.csv"));
        EXPECT_EQ(state_difference(fiber_state(dir / "whole"), fiber_state(dir / "half")), 0.0);
        // Resumed on one rank: the serial numerics from step 50 (the flow's reductions add in
        // the serial order there).
        const double worst =
            report("resumed on one rank vs uninterrupted on " + std::to_string(world().size()),
                   column_differences(dir / "whole" / "timeseries.csv",
                                      dir / "half_on_one" / "timeseries.csv"));
        EXPECT_LE(worst, 1e-12);
        const double fibers =
            state_difference(fiber_state(dir / "whole"), fiber_state(dir / "half_on_one"));
        std::printf("final fibers, resumed on one rank vs uninterrupted: %g\n", fibers);
        EXPECT_LE(fibers, 1e-12);
    }
    remove_scratch(dir);
}

/// run_case of `params` on every rank is refused, naming `expected`, before anything is
/// written.
void expect_refused(const Parameters& params, const std::string& name,
                    const std::string& expected) {
    testing::expect_run_refused(params, scratch(name), expected);
}

TEST(DistributedFibers, WhatIsNotDistributedIsRefusedOnSeveralRanks) {
    if (world().size() == 1) {
        GTEST_SKIP() << "one rank runs every case";
    }
    Parameters explicit_scheme = dense_case();
    explicit_scheme.coupling.scheme = CouplingScheme::explicit_;
    expect_refused(explicit_scheme, "explicit", "coupling.scheme = \"explicit\" across ranks");
    Parameters substeps = dense_case();
    substeps.coupling.substeps = 2;
    expect_refused(substeps, "substeps", "coupling.substeps = 2: fiber sub-steps across ranks");
    Parameters thin = dense_case();
    thin.domain.cells[2] = 2 * world().size() - 1;
    thin.domain.size[2] = thin.domain.cells[2] * thin.domain.spacing();
    expect_refused(thin, "thin", "at least 2 z cells per rank");
}

} // namespace
} // namespace fibershear
