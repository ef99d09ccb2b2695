// The `fibershear` command as users run it: exit statuses, messages,
// the refused run directory, and a tiny flow-only run that writes every output file.
#include "../support/CommandRun.hpp"
#include "io/Config.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;
using testing::lines_of;

struct Result {
    int status = -1;
    std::string out;
    std::string err;
};

std::string read_file(const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<std::string> split(const std::string& line, char sep = ',') {
    std::vector<std::string> fields;
    std::string field;
    std::istringstream in(line);
    while (std::getline(in, field, sep)) {
        fields.push_back(field);
    }
    if (!line.empty() && line.back() == sep) {
        fields.emplace_back();
    }
    return fields;
}

/// Each test works in its own scratch directory, removed afterwards.
class Command : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("fibershear_app_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }

    Result run(const std::string& args) {
        const fs::path out = m_dir / "stdout.txt";
        const fs::path err = m_dir / "stderr.txt";
        const std::string command = "cd '" + m_dir.string() + "' && '" FIBERSHEAR_EXE "' " + args +
                                    " > '" + out.string() + "' 2> '" + err.string() + "'";
        const int raw = std::system(command.c_str());
        Result r;
        r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        r.out = read_file(out);
        r.err = read_file(err);
        fs::remove(out);
        fs::remove(err);
        return r;
    }

    fs::path m_dir;
};

/// A flow-only case that runs in a fraction of a second: 8^3 cells, 300 steps (the built-in
/// default case with its fibers taken out).
const std::string k_tiny =
    "--set fibers.volume_fraction=0 --set 'domain.cells=[8,8,8]' --set time.dt=0.001 "
    "--set time.strain=0.3 --set output.every=0.05 "
    "--set time.average_from=0.2 --set flow.initial=rest";

TEST_F(Command, BadKeyExitsTwoNamesTheKeyAndWritesNothing) {
    const Result r = run("run --set flow.reynold=1 --out out");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error: unknown key 'flow.reynold'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("flow.reynolds"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(m_dir / "out"));
    EXPECT_FALSE(fs::exists(m_dir / "runs"));
}

TEST_F(Command, EveryConfigErrorClassExitsTwoBeforeWriting) {
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--set flow.reynolds=-1", "flow.reynolds = -1: must be > 0"},
        {"--set 'domain.cells=[0,8,8]'", "domain.cells"},
        {"--set 'domain.size=[2,2,2.1]'", "same in every direction"},
        {"--set time.dt=0.5", "time.dt = 0.5"},
        {"--set fibers.points=1.5", "fibers.points must be an integer"},
        {"--set contact.stiffness=soft", "contact.stiffness"},
        {"--set fibers.volume_fraction=0.1 "
         "--set 'fibers.list=[{center=[1,1,1],direction=[1,0,0]}]'",
         "exclusive"},
        {"no-such-case.toml", "cannot read the case file 'no-such-case.toml'"},
    };
    for (const auto& [args, expected] : cases) {
        const Result r = run("run " + args + " --out out");
        EXPECT_EQ(r.status, 2) << args;
        EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
        EXPECT_FALSE(fs::exists(m_dir / "out")) << args;
    }
    const Result threads = run("run --threads 0 --out out");
    EXPECT_EQ(threads.status, 2);
    EXPECT_FALSE(fs::exists(m_dir / "out"));
}

TEST_F(Command, ExistingNonEmptyDirectoryIsRefusedWithoutForce) {
    fs::create_directories(m_dir / "out");
    { std::ofstream(m_dir / "out" / "keep.txt") << "precious\n"; }
    const Result r = run("run " + k_tiny + " --out out");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(m_dir / "out")) {
        entries.push_back(e.path().filename());
    }
    EXPECT_EQ(entries, std::vector<fs::path>{"keep.txt"});
    EXPECT_EQ(read_file(m_dir / "out" / "keep.txt"), "precious\n");

    const Result forced = run("run " + k_tiny + " --out out --force");
    EXPECT_EQ(forced.status, 0) << forced.err;
    EXPECT_TRUE(fs::exists(m_dir / "out" / "summary.json"));

    // An existing empty directory is fine without --force.
    fs::create_directories(m_dir / "empty");
    EXPECT_EQ(run("run " + k_tiny + " --out empty").status, 0);
}

TEST_F(Command, TinyFlowOnlyRunWritesEveryOutput) {
    const Result r = run("run " + k_tiny + " --out out --threads 1");
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path out = m_dir / "out";
    for (const char* name :
         {"config.toml", "log.txt", "timeseries.csv", "profile.csv", "summary.json"}) {
        EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
    }
    // Progress on stderr, summary on stdout.
    EXPECT_NE(r.err.find("steps/s"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("wall_shear_stress"), std::string::npos) << r.out;

    // timeseries.csv: the columns of docs/design.md section 6 in that order, a row at strain 0, one
    // every 0.05 and the last at the final strain 0.3.
    const auto rows = lines_of(read_file(out / "timeseries.csv"));
    ASSERT_EQ(rows.size(), 8U);
    EXPECT_EQ(rows[0], "strain,eta_r,eta_hydro,eta_contact,N1,N2,N1_contact,N2_contact,"
                       "reynolds_stress,mu_avg,friction_ratio,contacts_per_fiber,end_to_end,"
                       "orbit_constant,wall_shear_stress,max_overlap,max_divergence,mu_load,"
                       "sliding_fraction,core_shear_rate");
    const auto header = split(rows[0]);
    const auto column = [&](const std::string& name) {
        return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) -
                                        header.begin());
    };
    for (std::size_t i = 1; i < rows.size(); ++i) {
        const auto fields = split(rows[i]);
        ASSERT_EQ(fields.size(), header.size()) << rows[i];
        EXPECT_NEAR(std::stod(fields[0]), 0.05 * static_cast<double>(i - 1), 1e-12);
        // The divergence after a projection is at round-off.
        EXPECT_LT(std::stod(fields[column("max_divergence")]), 1e-10) << rows[i];
        EXPECT_TRUE(fields[column("eta_r")].empty()); // no fiber stress in a flow-only build
    }
    // Started from rest, the walls shear a thin layer: wall stress far above 1 at first. The
    // slowest start-up mode decays as exp(-4 pi^2 t / (Re Ly^2)) = exp(-98.7 t), 1e-13 at
    // t = 0.3, so the last row is the Couette value 1 to well within 1e-8.
    EXPECT_GT(std::stod(split(rows[1])[column("wall_shear_stress")]), 2.0);
    EXPECT_NEAR(std::stod(split(rows.back())[column("wall_shear_stress")]), 1.0, 1e-8);
    // The middle half of the gap: at strain 0 the walls have not yet reached it (its slope is
    // the start-up's, far below 1), at the end it shears at the Couette rate.
    EXPECT_LT(std::stod(split(rows[1])[column("core_shear_rate")]), 0.5);
    EXPECT_NEAR(std::stod(split(rows.back())[column("core_shear_rate")]), 1.0, 1e-8);

    // profile.csv: y at the 8 cell centres, u = y - Ly/2 (the same decay argument).
    const auto profile = lines_of(read_file(out / "profile.csv"));
    ASSERT_EQ(profile.size(), 9U);
    EXPECT_EQ(profile[0], "y,u");
    for (std::size_t j = 0; j < 8; ++j) {
        const auto fields = split(profile[j + 1]);
        ASSERT_EQ(fields.size(), 2U);
        const double y = (static_cast<double>(j) + 0.5) * 0.25;
        EXPECT_NEAR(std::stod(fields[0]), y, 1e-14);
        EXPECT_NEAR(std::stod(fields[1]), y - 1.0, 1e-8);
    }

    // summary.json: realised fibers, steps, resolved parameters, averages of every column over
    // strain >= 0.2 (rows at 0.2, 0.25, 0.3).
    const nlohmann::json s = nlohmann::json::parse(read_file(out / "summary.json"));
    EXPECT_EQ(s["status"], "done");
    EXPECT_EQ(s["steps"], 300);
    EXPECT_NEAR(s["strain"].get<double>(), 0.3, 1e-12);
    EXPECT_GT(s["wall_seconds"].get<double>(), 0.0);
    EXPECT_EQ(s["fibers"]["count"], 0);
    EXPECT_EQ(s["fibers"]["volume_fraction"], 0.0);
    EXPECT_EQ(s["parameters"]["flow"]["initial"], "rest");
    EXPECT_EQ(s["parameters"]["domain"]["cells"], nlohmann::json::array({8, 8, 8}));
    EXPECT_EQ(s["averaging"]["samples"], 3);
    for (std::size_t c = 1; c < header.size(); ++c) {
        ASSERT_TRUE(s["averages"].contains(header[c])) << header[c];
        EXPECT_TRUE(s["averages"][header[c]].contains("mean")) << header[c];
        EXPECT_TRUE(s["averages"][header[c]].contains("stderr")) << header[c];
    }
    EXPECT_NEAR(s["averages"]["wall_shear_stress"]["mean"].get<double>(), 1.0, 1e-8);
    EXPECT_TRUE(s["averages"]["eta_r"]["mean"].is_null());
    // Three rows in the window: the warning reaches summary.json, stderr and the advice line.
    ASSERT_FALSE(s["averaging"]["warnings"].empty());
    EXPECT_NE(s["averaging"]["warnings"][0].get<std::string>().find("fewer than 10"),
              std::string::npos);
    EXPECT_NE(r.err.find("warning: the averaging window holds fewer than 10"), std::string::npos)
        << r.err;
    // The per-quantity diagnostics stay in log.txt and summary.json: the terminal gets a
    // status column in the summary table and one line of advice after it.
    EXPECT_EQ(r.err.find("does not plateau"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("still drifts"), std::string::npos) << r.err;
    int table_rows = 0;
    for (const std::string& text : lines_of(r.out)) {
        if (text.rfind("  ", 0) == 0 && text.find(" = ") != std::string::npos) {
            ++table_rows;
            const std::string state = text.substr(text.find_last_of(' ') + 1);
            EXPECT_TRUE(state == "steady" || state == "drifting" || state == "short") << text;
        }
    }
    EXPECT_EQ(table_rows, 4) << r.out; // reynolds_stress, wall_shear_stress, max_divergence,
                                       // core_shear_rate
    EXPECT_NE(r.out.find("the averaging window holds 3 rows (fewer than 10): raise time.strain"),
              std::string::npos)
        << r.out;

    // config.toml is the resolved input: reading it back gives the same parameters.
    const std::vector<std::string> sets{
        "fibers.volume_fraction=0", "domain.cells=[8,8,8]",  "time.dt=0.001",    "time.strain=0.3",
        "output.every=0.05",        "time.average_from=0.2", "flow.initial=rest"};
    EXPECT_EQ(load_config(out / "config.toml"), load_config(std::nullopt, sets));

    const std::string log = read_file(out / "log.txt");
    EXPECT_NE(log.find("threads: 1"), std::string::npos);
    EXPECT_NE(log.find("initial = \"rest\""), std::string::npos); // the parameters
    EXPECT_NE(log.find("fluid: helmholtz"), std::string::npos);
    EXPECT_NE(log.find("done: 300 steps"), std::string::npos);
}

TEST_F(Command, InstabilityExitsThreeWithTheDiagnosisInTheLog) {
    // Crank-Nicolson is A-stable but not L-stable: started from rest with dt / (Re dx^2) = 2e4
    // (Re = 1e-4, dx = 1/4, dt = 1/8, the largest dt the CFL limit allows) its stiff modes
    // flip sign instead of decaying, the cell next to a wall overshoots the wall speed
    // (|u| = 1.75 U) and the CFL number 0.5 |u| / U exceeds limits.cfl = 0.5 after one step.
    const Result r = run("run --set fibers.volume_fraction=0 --set 'domain.cells=[8,8,8]' "
                         "--set flow.reynolds=1e-4 "
                         "--set flow.initial=rest --set time.dt=0.125 --set time.strain=2 "
                         "--set output.every=0.125 --out out");
    EXPECT_EQ(r.status, 3) << r.err;
    EXPECT_NE(r.err.find("step 1, strain 0.125"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("CFL number"), std::string::npos) << r.err;
    const std::string log = read_file(m_dir / "out" / "log.txt");
    EXPECT_NE(log.find("stopped by an instability: step 1"), std::string::npos) << log;
    const nlohmann::json s = nlohmann::json::parse(read_file(m_dir / "out" / "summary.json"));
    EXPECT_EQ(s["status"], "instability");
    EXPECT_EQ(s["steps"], 1);
}

TEST_F(Command, AnUnwritableRunDirectoryExitsFour) {
    { std::ofstream(m_dir / "plain-file") << "x\n"; }
    const Result r = run("run " + k_tiny + " --out plain-file/run");
    EXPECT_EQ(r.status, 4) << r.err;
    EXPECT_NE(r.err.find("cannot create output directory"), std::string::npos) << r.err;
}

TEST_F(Command, DefaultRunDirectoryIsNamedAfterTheCase) {
    {
        std::ofstream(m_dir / "mycase.toml") << "[domain]\ncells = [8, 8, 8]\n"
                                                "[time]\ndt = 0.001\nstrain = 0.01\n";
    }
    const Result r = run("run mycase.toml --threads 2");
    ASSERT_EQ(r.status, 0) << r.err;
    std::vector<std::string> runs;
    for (const auto& e : fs::directory_iterator(m_dir / "runs")) {
        runs.push_back(e.path().filename().string());
    }
    ASSERT_EQ(runs.size(), 1U);
    EXPECT_EQ(runs[0].rfind("mycase-", 0), 0U) << runs[0];
    EXPECT_NE(read_file(m_dir / "runs" / runs[0] / "log.txt").find("threads: 2"),
              std::string::npos);
}

TEST_F(Command, CheckValidatesAndPrintsDerivedQuantities) {
    const Result ok = run("check '" FIBERSHEAR_SOURCE_DIR "/examples/couette.toml'");
    EXPECT_EQ(ok.status, 0) << ok.err;
    for (const char* part : {"fibers", "grid", "dx", "B ", "F0", "memory", "dt limit"}) {
        EXPECT_NE(ok.out.find(part), std::string::npos) << part << " in " << ok.out;
    }
    { std::ofstream(m_dir / "bad.toml") << "[flow]\nreynolds = 0\n"; }
    const Result bad = run("check bad.toml");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("flow.reynolds = 0: must be > 0"), std::string::npos) << bad.err;
    // Without a case: the built-in default case, the one `fibershear run` runs, with its cost.
    const Result builtin = run("check");
    EXPECT_EQ(builtin.status, 0) << builtin.err;
    EXPECT_NE(builtin.out.find("the built-in default case: valid"), std::string::npos);
    EXPECT_NE(builtin.out.find("fibers                       = 261"), std::string::npos)
        << builtin.out;
    EXPECT_NE(builtin.out.find("cost (1 thread)"), std::string::npos) << builtin.out;
}

TEST(Examples, EveryExampleIsValid) {
    int count = 0;
    for (const auto& e : fs::directory_iterator(fs::path(FIBERSHEAR_SOURCE_DIR) / "examples")) {
        if (e.path().extension() == ".toml" &&
            e.path().filename().string().find("sweep") == std::string::npos) {
            EXPECT_NO_THROW(load_config(e.path())) << e.path();
            ++count;
        }
    }
    EXPECT_GE(count, 3);
}

/// The cells of a docs/input.md table row, markdown removed: backquotes, escaped bars, and
/// the surrounding blanks.
std::vector<std::string> table_cells(const std::string& row) {
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < row.size(); ++i) {
        if (row[i] == '\\' && i + 1 < row.size() && row[i + 1] == '|') {
            cell += '|';
            ++i;
        } else if (row[i] == '|') {
            const auto first = cell.find_first_not_of(' ');
            const auto last = cell.find_last_not_of(' ');
            cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
            cell.clear();
        } else if (row[i] != '`') {
            cell += row[i];
        }
    }
    return cells;
}

TEST(Docs, EveryKeyIsDocumentedWithItsUnitRangeAndDefault) {
    // docs/input.md has one row per key: | `key` | unit | range | default | meaning |, with
    // the unit, range and default of the key table (a note in parentheses may follow the
    // default).
    const std::string docs = read_file(fs::path(FIBERSHEAR_SOURCE_DIR) / "docs" / "input.md");
    ASSERT_FALSE(docs.empty());
    for (const KeyInfo& key : config_keys()) {
        const std::string name(key.name);
        const std::size_t at = docs.find("\n| `" + name + "` |");
        ASSERT_NE(at, std::string::npos) << name << " has no row in docs/input.md";
        const std::string row = docs.substr(at + 1, docs.find('\n', at + 1) - at - 1);
        const std::vector<std::string> cells = table_cells(row);
        ASSERT_GE(cells.size(), 5U) << row;
        EXPECT_EQ(cells[1], key.unit) << name;
        EXPECT_EQ(cells[2], key.range) << name;
        std::string documented = cells[3];
        if (const auto note = documented.find(" ("); note != std::string::npos) {
            documented.resize(note);
        }
        // Numbers compare as numbers ("1e-4" in the docs, "1e-04" in config.toml).
        char* end = nullptr;
        const double number = std::strtod(documented.c_str(), &end);
        const std::string written(key.default_value);
        if (!documented.empty() && *end == '\0' && std::isfinite(number)) {
            EXPECT_EQ(number, std::strtod(written.c_str(), nullptr)) << name;
        } else {
            EXPECT_EQ(documented, written) << name;
        }
    }
}

} // namespace
} // namespace fibershear
