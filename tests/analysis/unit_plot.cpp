// Figures through gnuplot: PNG files are produced (non-empty, PNG signature), atomically (no
// temporary left behind), and a missing column gives an error naming it.
#include "analysis/Plot.hpp"

#include "core/Error.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

fs::path fresh_directory(const std::string& name) {
    const fs::path dir =
        fs::temp_directory_path() / ("fibershear_plot_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

void write(const fs::path& path, const std::string& text) {
    std::ofstream(path) << text;
}

std::string read(const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

bool is_png(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    char head[8] = {};
    in.read(head, 8);
    return in.gcount() == 8 && static_cast<unsigned char>(head[0]) == 0x89 &&
           std::string(head + 1, 3) == "PNG";
}

std::string timeseries(bool with_mu) {
    std::string text = "strain,eta_r,eta_hydro,eta_contact,N1,N2,N1_contact,N2_contact,";
    text += with_mu ? "mu_avg," : "";
    text += "friction_ratio,contacts_per_fiber,wall_shear_stress\n";
    for (int i = 0; i <= 50; ++i) {
        const double t = 0.2 * i;
        const double eta = 3.0 + std::exp(-t) + 0.1 * std::sin(3.0 * t);
        text += std::to_string(t) + "," + std::to_string(eta) + "," +
                std::to_string(1.5 + 0.2 * std::exp(-t)) + "," + std::to_string(eta - 1.5) +
                ",0.8,-0.3,0.6,-0.2," + (with_mu ? "0.45," : "") + "0.4," +
                std::to_string(2.0 + 0.1 * i / 50.0) + "," + std::to_string(eta + 0.05) + "\n";
    }
    return text;
}

std::size_t leftover_temporaries(const fs::path& dir) {
    std::size_t n = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        n += entry.path().filename().string().front() == '.' ? 1 : 0;
    }
    return n;
}

} // namespace

TEST(Plot, GnuplotHasAPngTerminal) {
    const std::string terminal = png_terminal();
    EXPECT_TRUE(terminal == "pngcairo" || terminal == "png");
    PlotOptions missing;
    missing.gnuplot = "/nonexistent/gnuplot";
    EXPECT_THROW(png_terminal(missing), IoError);
}

TEST(Plot, RunDirectoryGivesFourPngFigures) {
    const fs::path dir = fresh_directory("run");
    write(dir / "timeseries.csv", timeseries(true));
    const auto pngs = plot_run(dir);
    ASSERT_EQ(pngs.size(), 4u);
    for (const char* name : {"viscosity", "normal_stress", "friction", "contacts"}) {
        const fs::path png = dir / (std::string(name) + ".png");
        ASSERT_TRUE(fs::exists(png)) << png;
        EXPECT_GT(fs::file_size(png), 1000u) << png;
        EXPECT_TRUE(is_png(png)) << png;
        EXPECT_TRUE(fs::exists(dir / (std::string(name) + ".gp")));
    }
    EXPECT_EQ(leftover_temporaries(dir), 0u);
    // With the run's profile.csv, a fifth figure: the velocity across the gap.
    write(dir / "profile.csv", "y,u\n0.25,-0.9\n0.75,0\n1.25,0\n1.75,0.9\n");
    const auto with_profile = plot_run(dir);
    ASSERT_EQ(with_profile.size(), 5u);
    EXPECT_TRUE(is_png(dir / "profile.png"));
    // Its script holds the Couette line through the centres: u = y - Ly/2, Ly = 4 x 0.5.
    const std::string script = read(dir / "profile.gp");
    EXPECT_NE(script.find("-0.75 0.25"), std::string::npos) << script;
    EXPECT_NE(script.find("0.75 1.75"), std::string::npos) << script;
    fs::remove_all(dir);
}

TEST(Plot, MissingColumnIsAClearError) {
    const fs::path dir = fresh_directory("missing");
    write(dir / "timeseries.csv", timeseries(false));
    try {
        plot_run(dir);
        ADD_FAILURE() << "a timeseries without mu_avg was plotted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("mu_avg"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "viscosity.png")); // checked before drawing anything
    EXPECT_THROW(plot_run(dir / "nonexistent"), IoError);
    fs::remove_all(dir);
}

TEST(Plot, SweepWithErrorBarsGroupsAndAFittedCurve) {
    const fs::path dir = fresh_directory("sweep");
    // Two groups, one unfinished point (empty cells) that must be skipped.
    write(dir / "sweep.csv", "contact.shear_rate,fibers.aspect_ratio,eta_r,eta_r_stderr\n"
                             "1,10,5.0,0.2\n10,10,3.9,0.2\n100,10,3.1,0.1\n1000,10,2.6,0.1\n"
                             "1,16,9.0,0.4\n10,16,6.5,0.3\n100,16,,\n1000,16,4.0,0.2\n");
    SweepPlotSpec spec;
    spec.group_column = "fibers.aspect_ratio";
    PlotCurve curve{"k Gamma^-m", {}, {}};
    for (int i = 0; i <= 30; ++i) {
        const double g = std::pow(10.0, 0.1 * i);
        curve.x.push_back(g);
        curve.y.push_back(5.0 * std::pow(g, -0.09));
    }
    spec.curves.push_back(curve);
    const fs::path png = plot_sweep(dir / "sweep.csv", spec);
    EXPECT_EQ(png, dir / "eta_r_vs_contact.shear_rate.png");
    ASSERT_TRUE(fs::exists(png));
    EXPECT_GT(fs::file_size(png), 1000u);
    EXPECT_TRUE(is_png(png));
    EXPECT_EQ(leftover_temporaries(dir), 0u);

    SweepPlotSpec wrong;
    wrong.y_column = "viscosity";
    EXPECT_THROW(plot_sweep(dir / "sweep.csv", wrong), InputError);
    fs::remove_all(dir);
}

TEST(Plot, BudgetStacksTheSolventTheHydrodynamicAndTheContactParts) {
    const fs::path dir = fresh_directory("budget");
    // eta_r = eta_hydro + eta_contact on each finished row; the last row is unfinished.
    write(dir / "sweep.csv", "label,contact.shear_rate,eta_r,eta_r_stderr,eta_hydro,eta_contact\n"
                             "base,10,2.5,0.1,2.0,0.5\nmu5,10,3.25,0.2,2.25,1.0\nslow,1,,,,\n");
    const fs::path png = plot_budget(dir / "sweep.csv");
    EXPECT_EQ(png, dir / "budget_eta_r.png");
    ASSERT_TRUE(fs::exists(png));
    EXPECT_TRUE(is_png(png));
    EXPECT_EQ(leftover_temporaries(dir), 0u);
    // The script beside it: one bar per finished row, labelled from the label column, the
    // tallest box the sum of the parts (= eta_r), then the hydrodynamic part, then 1.
    std::ifstream in(dir / "budget_eta_r.gp");
    std::stringstream script;
    script << in.rdbuf();
    const std::string text = script.str();
    EXPECT_NE(text.find("set xtics rotate by -35 ('base' 0, 'mu5' 1)"), std::string::npos) << text;
    EXPECT_NE(text.find("$d0 << EOD\n0 2.5\n1 3.25\nEOD"), std::string::npos) << text;
    EXPECT_NE(text.find("$d1 << EOD\n0 2\n1 2.25\nEOD"), std::string::npos) << text;
    EXPECT_NE(text.find("$d2 << EOD\n0 1\n1 1\nEOD"), std::string::npos) << text;
    EXPECT_NE(text.find("$d3 << EOD\n0 2.5 0.1\n1 3.25 0.2\nEOD"), std::string::npos) << text;
    // Categories from another column, and a table without the parts.
    EXPECT_NO_THROW(plot_budget(dir / "sweep.csv", "contact.shear_rate", dir / "by_gamma.png"));
    write(dir / "flow.csv", "label,eta_r\nbase,1.0\n");
    EXPECT_THROW(plot_budget(dir / "flow.csv"), InputError);
    fs::remove_all(dir);
}
