// `fibershear plot` as users run it: a run directory gives its time-series
// PNGs; a sweep.csv gives eta_r against the swept parameter, and with --fit the curve drawn is
// the fitted law (checked point by point in the figure's kept gnuplot script).
#include "support/CommandRun.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::CommandTest;
using testing::read_text;
using testing::write_text;

bool is_png(const fs::path& path) {
    const std::string head = read_text(path).substr(0, 8);
    return head == std::string("\x89PNG\r\n\x1a\n", 8);
}

/// The rows of the inline data block `$dN` of a gnuplot script.
std::vector<std::pair<double, double>> data_block(const std::string& script, int n) {
    std::vector<std::pair<double, double>> rows;
    const std::string start = "$d" + std::to_string(n) + " << EOD\n";
    const std::size_t at = script.find(start);
    if (at == std::string::npos) {
        return rows;
    }
    std::istringstream in(script.substr(at + start.size()));
    for (std::string line; std::getline(in, line) && line != "EOD";) {
        std::istringstream cells(line);
        double x = 0.0;
        double y = 0.0;
        cells >> x >> y;
        rows.emplace_back(x, y);
    }
    return rows;
}

using PlotCommand = CommandTest;

TEST_F(PlotCommand, RunDirectoryGivesTimeSeriesFigures) {
    write_text(dir() / "couette.toml", "[domain]\nsize = [1.0, 1.0, 1.0]\ncells = [8, 8, 8]\n"
                                       "[time]\ndt = 0.002\nstrain = 0.4\n[output]\nevery = 0.02\n"
                                       "[fibers]\nvolume_fraction = 0.0\n");
    ASSERT_EQ(run("run couette.toml --out run").status, 0);
    const CommandResult r = run("plot run");
    ASSERT_EQ(r.status, 0) << r.err;
    // Without fibers only the wall shear stress has numbers: the viscosity figure shows it,
    // the figures of empty columns (N1, N2, mu_avg, contacts) are left out; the run's
    // profile.csv gives the velocity across the gap.
    EXPECT_TRUE(is_png(dir() / "run" / "viscosity.png"));
    EXPECT_TRUE(is_png(dir() / "run" / "profile.png"));
    EXPECT_EQ(r.out, (fs::path("run") / "viscosity.png").string() + "\n" +
                         (fs::path("run") / "profile.png").string() + "\n");
    EXPECT_NE(read_text(dir() / "run" / "viscosity.gp").find("wall_shear_stress"),
              std::string::npos);
    for (const char* name : {"normal_stress.png", "friction.png", "contacts.png"}) {
        EXPECT_FALSE(fs::exists(dir() / "run" / name)) << name;
    }
    // Its timeseries.csv names the same run; --out puts the figures elsewhere.
    const CommandResult other = run("plot run/timeseries.csv --out figures");
    ASSERT_EQ(other.status, 0) << other.err;
    EXPECT_TRUE(is_png(dir() / "figures" / "viscosity.png"));
    // A fit needs a sweep table.
    EXPECT_EQ(run("plot run --fit power-law").status, 2);
}

TEST_F(PlotCommand, SweepTableWithFittedCurves) {
    // The paper's power laws at phi 0.05 and 0.15 (seed_power_law.csv), exact.
    std::ostringstream csv;
    csv.precision(17);
    csv << "fibers.volume_fraction,contact.shear_rate,eta_r,eta_r_stderr\n";
    for (const auto& [phi, k, m] : {std::tuple{0.05, 2.86, 0.156}, {0.15, 26.47, 0.381}}) {
        for (double gamma : {1.0, 10.0, 100.0, 1000.0}) {
            const double y = k * std::pow(gamma, -m);
            csv << phi << "," << gamma << "," << y << "," << 0.02 * y << "\n";
        }
    }
    write_text(dir() / "sweep.csv", csv.str());
    const CommandResult r = run("plot sweep.csv --x contact.shear_rate --group-by "
                                "fibers.volume_fraction --fit power-law");
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path png = dir() / "eta_r_vs_contact.shear_rate.png";
    EXPECT_TRUE(is_png(png)) << r.out;
    const std::string script = read_text(dir() / "eta_r_vs_contact.shear_rate.gp");
    EXPECT_NE(script.find("set logscale x"), std::string::npos); // Gamma spans 3 decades
    EXPECT_NE(script.find("power-law fit: k = 2.86, m = 0.156"), std::string::npos) << script;
    // $d0, $d1: the two groups' points with error bars; $d2, $d3: their fitted curves.
    EXPECT_EQ(data_block(script, 0).size(), 4u);
    const auto curve = data_block(script, 3);
    ASSERT_EQ(curve.size(), 200u);
    EXPECT_NEAR(curve.front().first, 1.0, 1e-9);
    EXPECT_NEAR(curve.back().first, 1000.0, 1e-6);
    for (const auto& [x, y] : curve) {
        // The script keeps 10 significant digits.
        EXPECT_NEAR(y, 26.47 * std::pow(x, -0.381), 1e-8 * y) << x;
    }

    const CommandResult named = run("plot sweep.csv --x contact.shear_rate --out mine.png");
    ASSERT_EQ(named.status, 0) << named.err;
    EXPECT_TRUE(is_png(dir() / "mine.png"));
}

TEST_F(PlotCommand, BadInputIsExitStatus2) {
    EXPECT_EQ(run("plot nowhere").status, 2);
    write_text(dir() / "sweep.csv", "contact.shear_rate,eta_r\n1,3\n10,2\n100,1.5\n");
    const CommandResult column = run("plot sweep.csv --y N1");
    EXPECT_EQ(column.status, 2);
    EXPECT_NE(column.err.find("N1"), std::string::npos) << column.err;
    EXPECT_EQ(run("plot sweep.csv --fit exponential").status, 2);
}

} // namespace
} // namespace fibershear
