// Sweeps: expansion (product and zip), errors, the base case, resume of an interrupted sweep
// with a fake run function, and the contents of sweep.csv.
#include "analysis/Sweep.hpp"

#include "core/Error.hpp"
#include "io/Config.hpp"
#include "io/CsvTable.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <string>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

fs::path fresh_directory(const std::string& name) {
    const fs::path dir =
        fs::temp_directory_path() / ("fibershear_sweep_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string read(const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// A stand-in for `fibershear run`: eta_r = 2 + Gamma / 100 with stderr 0.1, N1 = phi.
void fake_run(const SweepPoint&, const toml::table& case_table, const fs::path& dir, PointState) {
    fs::create_directories(dir);
    const double gamma = case_table["contact"]["shear_rate"].value<double>().value_or(10.0);
    const double phi = case_table["fibers"]["volume_fraction"].value<double>().value_or(0.0);
    nlohmann::ordered_json summary;
    summary["status"] = "done";
    summary["averages"]["eta_r"] = {{"mean", 2.0 + gamma / 100.0}, {"stderr", 0.1}};
    summary["averages"]["N1"] = {{"mean", phi}, {"stderr", nullptr}};
    std::ofstream(dir / "summary.json") << summary.dump(2);
}

const char* two_key_sweep = R"(
[fibers]
volume_fraction = 0.1
aspect_ratio = 16

[sweep]
mode = "product"
[sweep.values]
"fibers.volume_fraction" = [0.05, 0.1]
"contact.shear_rate" = [1, 10, 100]
)";

} // namespace

TEST(Sweep, ProductExpansionFollowsFileOrderFirstKeySlowest) {
    const SweepSpec spec = parse_sweep(two_key_sweep, ".", "test");
    ASSERT_EQ(spec.keys.size(), 2u);
    EXPECT_EQ(spec.keys[0], "fibers.volume_fraction"); // file order, not alphabetical
    EXPECT_EQ(spec.keys[1], "contact.shear_rate");
    ASSERT_EQ(spec.points.size(), 6u);
    EXPECT_EQ(spec.points[0].directory,
              "point_000_fibers.volume_fraction=0.05_contact.shear_rate=1");
    EXPECT_EQ(spec.points[2].directory,
              "point_002_fibers.volume_fraction=0.05_contact.shear_rate=100");
    EXPECT_EQ(spec.points[3].directory,
              "point_003_fibers.volume_fraction=0.1_contact.shear_rate=1");
    std::set<std::string> names;
    for (const auto& p : spec.points) {
        names.insert(p.directory);
    }
    EXPECT_EQ(names.size(), 6u);
    // The point's case: base with overrides, types preserved (integer 100 stays an integer).
    const toml::table c = spec.points[5].case_table(spec.base);
    EXPECT_EQ(c["contact"]["shear_rate"].value<std::int64_t>(), 100);
    EXPECT_DOUBLE_EQ(*c["fibers"]["volume_fraction"].value<double>(), 0.1);
    EXPECT_DOUBLE_EQ(*c["fibers"]["aspect_ratio"].value<double>(), 16.0); // from the base
    EXPECT_EQ(spec.points[5].overrides[1].toml_text(), "100");
    EXPECT_EQ(spec.points[0].overrides[0].toml_text(), "0.05");
}

TEST(Sweep, ZipExpansionAndMismatchedLengths) {
    const SweepSpec zip = parse_sweep(R"(
[sweep]
mode = "zip"
[sweep.values]
"fibers.aspect_ratio" = [10, 12, 16]
"domain.cells" = [[16, 24, 16], [32, 48, 32], [48, 72, 48]]
"contact.friction" = ["none", "constant", "load-dependent"]
)",
                                      ".", "zip");
    ASSERT_EQ(zip.points.size(), 3u);
    EXPECT_EQ(zip.points[1].directory,
              "point_001_fibers.aspect_ratio=12_domain.cells=32x48x32_contact.friction=constant");
    EXPECT_EQ(zip.points[1].overrides[1].toml_text(), "[32, 48, 32]");
    EXPECT_EQ(zip.points[1].overrides[2].toml_text(), "\"constant\"");
    EXPECT_EQ(zip.points[1].overrides[2].csv_text(), "constant");
    try {
        parse_sweep(R"(
[sweep]
mode = "zip"
[sweep.values]
"fibers.aspect_ratio" = [10, 12, 16]
"contact.shear_rate" = [1, 10]
)",
                    ".", "bad");
        ADD_FAILURE() << "mismatched zip lengths accepted";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("has 3"), std::string::npos) << what;
        EXPECT_NE(what.find("has 2"), std::string::npos) << what;
    }
}

TEST(Sweep, LabelsNameThePointsAndLeadTheTable) {
    const fs::path dir = fresh_directory("labels");
    const SweepSpec spec = parse_sweep(R"(
[sweep]
mode = "zip"
labels = ["base", "rough.2"]
[sweep.values]
"contact.shear_rate" = [10, 1000]
"contact.roughness" = [0.05, 0.2]
)",
                                       ".", "test");
    ASSERT_EQ(spec.points.size(), 2u);
    EXPECT_EQ(spec.points[0].directory, "point_000_base");
    EXPECT_EQ(spec.points[1].directory, "point_001_rough.2");
    run_sweep(spec, dir, fake_run);
    const CsvTable table = CsvTable::read(dir / "sweep.csv");
    ASSERT_EQ(table.rows(), 2u);
    EXPECT_EQ(table.columns().front(), "label");
    EXPECT_EQ(table.texts("label")[1], "rough.2");
    EXPECT_EQ(table.texts("contact.roughness")[1], "0.2");
    EXPECT_DOUBLE_EQ(table.numbers("eta_r")[1], 12.0);
    fs::remove_all(dir);

    auto message = [](const std::string& text) {
        try {
            parse_sweep(text, ".", "test");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const std::string values = "[sweep.values]\n\"contact.shear_rate\" = [1, 10]\n";
    EXPECT_NE(message("[sweep]\nlabels = [\"a\"]\n" + values).find("array of 2 strings"),
              std::string::npos);
    EXPECT_NE(message("[sweep]\nlabels = [\"a\", \"b/c\"]\n" + values).find("names a directory"),
              std::string::npos);
    EXPECT_NE(message("[sweep]\nlabels = [\"a\", \"a\"]\n" + values).find("given twice"),
              std::string::npos);
    EXPECT_NE(message("[sweep]\nlabels = [1, 2]\n" + values).find("sweep.labels"),
              std::string::npos);
}

TEST(Sweep, SameCaseComparesTheParametersNotTheText) {
    const std::string text = to_toml(parse_config("[fibers]\nvolume_fraction = 0.05\n"));
    EXPECT_TRUE(same_case(text, text));
    // An older build's resolved case, without a key added since (at its default).
    std::string older = text;
    const std::size_t at = older.find("\nload_scale = ");
    ASSERT_NE(at, std::string::npos);
    older.erase(at + 1, older.find('\n', at + 1) - at);
    EXPECT_TRUE(same_case(older, text));
    std::string scaled = text;
    scaled.replace(scaled.find("load_scale = 1.0"), 16, "load_scale = 2.0");
    EXPECT_FALSE(same_case(scaled, text));
    EXPECT_FALSE(same_case("[fibers]\nvolume_fraction = 0.06\n", text));
    EXPECT_FALSE(same_case("= broken", text));
}

TEST(Sweep, BadSweepFilesAreClearErrors) {
    auto fails = [](const std::string& text, const std::string& needle) {
        try {
            parse_sweep(text, ".", "s");
            ADD_FAILURE() << "accepted: " << text;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    fails("[fibers]\nvolume_fraction = 0.1\n", "[sweep]");
    fails("[sweep]\nmode = \"product\"\n", "sweep.values");
    fails("[sweep.values]\n\"shear_rate\" = [1, 2]\n", "section.key");
    fails("[sweep.values]\n\"contact.shear_rat\" = [1, 2]\n", "contact.shear_rate");
    fails("[sweep.values]\n\"contact.shear_rate\" = []\n", "non-empty");
    fails("[sweep.values]\n\"contact.shear_rate\" = 10\n", "non-empty");
    fails("[sweep]\nmode = \"grid\"\n[sweep.values]\n\"contact.shear_rate\" = [1]\n", "zip");
    fails("[sweep]\nmodes = \"zip\"\n[sweep.values]\n\"contact.shear_rate\" = [1]\n",
          "sweep.modes");
    fails("base = \"no_such_case.toml\"\n[sweep.values]\n\"contact.shear_rate\" = [1]\n",
          "no_such_case.toml");
}

TEST(Sweep, BaseFileWithInlineSectionsOverIt) {
    const fs::path dir = fresh_directory("base");
    std::ofstream(dir / "case.toml") << "[contact]\nroughness = 0.01\nshear_rate = 5\n"
                                        "[fibers]\naspect_ratio = 12\n";
    std::ofstream(dir / "study.toml") << "base = \"case.toml\"\n[contact]\nroughness = 0.05\n"
                                         "[sweep.values]\n\"contact.shear_rate\" = [1, 2]\n";
    const SweepSpec spec = load_sweep(dir / "study.toml");
    const toml::table c = spec.points[1].case_table(spec.base);
    EXPECT_DOUBLE_EQ(*c["contact"]["roughness"].value<double>(), 0.05);   // inline wins
    EXPECT_DOUBLE_EQ(*c["fibers"]["aspect_ratio"].value<double>(), 12.0); // from the file
    EXPECT_EQ(c["contact"]["shear_rate"].value<std::int64_t>(), 2);       // swept value
    fs::remove_all(dir);
}

TEST(Sweep, InterruptedSweepResumesWithoutRedoingFinishedPoints) {
    const fs::path dir = fresh_directory("resume");
    const SweepSpec spec = parse_sweep(two_key_sweep, ".", "test");
    std::mutex mutex;
    std::vector<std::size_t> calls;
    // First pass: the run of point 4 is interrupted (leaves a directory, no summary).
    auto interrupted = [&](const SweepPoint& p, const toml::table& c, const fs::path& d,
                           PointState s) {
        {
            std::lock_guard<std::mutex> lock(mutex);
            calls.push_back(p.index);
        }
        if (p.index == 4) {
            fs::create_directories(d);
            std::ofstream(d / "summary.json") << "{\"status\": \"runn"; // cut short
            throw std::runtime_error("interrupted");
        }
        fake_run(p, c, d, s);
    };
    const SweepOutcome first = run_sweep(spec, dir, interrupted, 1);
    EXPECT_EQ(first.ran.size(), 5u);
    ASSERT_EQ(first.failed.size(), 1u);
    EXPECT_EQ(first.failed[0].first, 4u);
    EXPECT_EQ(first.failed[0].second, "interrupted");
    EXPECT_FALSE(point_finished(dir / spec.points[4].directory));
    EXPECT_TRUE(point_finished(dir / spec.points[3].directory));

    calls.clear();
    std::vector<PointState> states;
    auto resumed = [&](const SweepPoint& p, const toml::table& c, const fs::path& d, PointState s) {
        calls.push_back(p.index);
        states.push_back(s);
        fake_run(p, c, d, s);
    };
    const SweepOutcome second = run_sweep(spec, dir, resumed, 1);
    ASSERT_EQ(calls.size(), 1u); // only the interrupted point runs again
    EXPECT_EQ(calls[0], 4u);
    EXPECT_EQ(states[0], PointState::partial);
    EXPECT_EQ(second.skipped.size(), 5u);
    EXPECT_TRUE(second.failed.empty());

    calls.clear();
    const SweepOutcome third = run_sweep(spec, dir, resumed, 1);
    EXPECT_TRUE(calls.empty());
    EXPECT_EQ(third.skipped.size(), 6u);
    fs::remove_all(dir);
}

TEST(Sweep, SweepCsvHasSweptKeysThenAveragesAndStderrs) {
    const fs::path dir = fresh_directory("csv");
    const SweepSpec spec = parse_sweep(two_key_sweep, ".", "test");
    // Point 1 never finishes: its row keeps the swept values with empty results.
    auto run = [&](const SweepPoint& p, const toml::table& c, const fs::path& d, PointState s) {
        if (p.index == 1) {
            throw std::runtime_error("instability");
        }
        fake_run(p, c, d, s);
    };
    const SweepOutcome outcome = run_sweep(spec, dir, run, 2); // two at a time
    EXPECT_EQ(outcome.csv, dir / "sweep.csv");
    const CsvTable table = CsvTable::read(outcome.csv);
    const std::vector<std::string> expected{
        "fibers.volume_fraction", "contact.shear_rate", "eta_r", "eta_r_stderr", "N1", "N1_stderr"};
    EXPECT_EQ(table.columns(), expected);
    ASSERT_EQ(table.rows(), 6u);
    const auto gamma = table.numbers("contact.shear_rate");
    const auto phi = table.numbers("fibers.volume_fraction");
    const auto eta = table.numbers("eta_r");
    const auto eta_err = table.numbers("eta_r_stderr");
    const auto n1_err = table.numbers("N1_stderr");
    const double rates[3] = {1.0, 10.0, 100.0};
    for (std::size_t r = 0; r < 6; ++r) {
        EXPECT_DOUBLE_EQ(gamma[r], rates[r % 3]);
        EXPECT_DOUBLE_EQ(phi[r], r < 3 ? 0.05 : 0.1);
        if (r == 1) {
            EXPECT_TRUE(std::isnan(eta[r])); // unfinished: empty cell
        } else {
            EXPECT_DOUBLE_EQ(eta[r], 2.0 + gamma[r] / 100.0);
            EXPECT_DOUBLE_EQ(eta_err[r], 0.1);
        }
        EXPECT_TRUE(std::isnan(n1_err[r])); // null stderr: empty cell
    }
    EXPECT_NE(read(outcome.csv).find("0.05,1,2.01,0.1,0.05,\n"), std::string::npos)
        << read(outcome.csv);
    fs::remove_all(dir);
}

TEST(Sweep, FinishedMeansACompletedSummary) {
    const fs::path dir = fresh_directory("finished");
    EXPECT_FALSE(point_finished(dir / "none"));
    std::ofstream(dir / "summary.json") << R"({"status": "instability"})";
    EXPECT_FALSE(point_finished(dir));
    std::ofstream(dir / "summary.json") << R"({"status": "done"})";
    EXPECT_TRUE(point_finished(dir));
    std::ofstream(dir / "summary.json") << R"({"status": "interrupted"})";
    EXPECT_FALSE(point_finished(dir));
    // Only what `fibershear run` writes counts: no other spelling of "finished".
    std::ofstream(dir / "summary.json") << R"({"status": "completed"})";
    EXPECT_FALSE(point_finished(dir));
    std::ofstream(dir / "summary.json") << R"({"completed": true})";
    EXPECT_FALSE(point_finished(dir));
    fs::remove_all(dir);
}

TEST(Sweep, EveryPointIsValidatedBeforeAnythingRuns) {
    const SweepSpec good = parse_sweep(
        "[fibers]\nvolume_fraction = 0.01\n[sweep.values]\n\"contact.shear_rate\" = [1, 10]\n", ".",
        "good");
    EXPECT_NO_THROW(validate_sweep_points(good));
    const SweepSpec bad = parse_sweep(
        "[fibers]\nvolume_fraction = 0.01\n[sweep.values]\n\"contact.shear_rate\" = [1, -10]\n",
        ".", "bad");
    try {
        validate_sweep_points(bad);
        ADD_FAILURE() << "a negative shear rate passed";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("point_001"), std::string::npos) << e.what();
    }
}

TEST(CsvTable, QuotesCommentsEmptyCellsAndErrors) {
    const CsvTable t =
        CsvTable::parse("# a comment\nx,name,y\n1,\"a, b\",2.5\n2,,\n\n3,\"q\"\"\",nan\n", "t.csv");
    ASSERT_EQ(t.rows(), 3u);
    EXPECT_EQ(t.cell(0, 1), "a, b");
    EXPECT_EQ(t.cell(2, 1), "q\"");
    EXPECT_FALSE(t.number(1, 2).has_value());
    EXPECT_TRUE(std::isnan(t.numbers("y")[1]));
    EXPECT_DOUBLE_EQ(t.numbers("y")[0], 2.5);
    try {
        t.column_index("eta_r");
        ADD_FAILURE();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("x, name, y"), std::string::npos) << e.what();
    }
    EXPECT_THROW(t.numbers("name"), InputError);
    EXPECT_THROW(CsvTable::parse("a,b\n1,2,3\n"), InputError);
    EXPECT_THROW(CsvTable::parse("a,a\n1,2\n"), InputError);
    EXPECT_THROW(CsvTable::parse("a\n\"open\n"), InputError);
    EXPECT_THROW(CsvTable::read("/nonexistent/sweep.csv"), IoError);
    EXPECT_EQ(csv_escape("[32, 48, 32]"), "\"[32, 48, 32]\"");
}
