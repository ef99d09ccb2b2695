// The study files of examples/studies (docs/studies.md): every point of every
// sweep parses and validates as `fibershear check` would (so a study file cannot drift from
// the input keys), the full-scale ones are at the seed paper's scale, the reduced ones at its
// resolution, every point respects the contact step limit and stays below the paper's jamming
// fraction, and the reduced set fits its budget under the documented cost model.
#include "analysis/Sweep.hpp"
#include "core/Parameters.hpp"
#include "io/Config.hpp"
#include "simulation/CostModel.hpp"
#include "simulation/DerivedQuantities.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {
namespace {

namespace fs = std::filesystem;

const fs::path k_studies = fs::path(FIBERSHEAR_SOURCE_DIR) / "examples" / "studies";

std::vector<fs::path> sweep_files(const std::string& scale) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(k_studies / scale)) {
        if (entry.path().extension() == ".toml" && entry.path().filename() != "base.toml") {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<Parameters> points_of(const fs::path& file) {
    const SweepSpec spec = load_sweep(file);
    validate_sweep_points(spec); // throws InputError naming the point
    std::vector<Parameters> points;
    for (const SweepPoint& point : spec.points) {
        std::ostringstream text;
        text << point.case_table(spec.base);
        points.push_back(parse_config(text.str(), {}, file.string()));
    }
    return points;
}

/// The seed paper's jamming fractions (seed_jamming_aspect_ratio.csv): a point at or above
/// phi_m does not flow.
double paper_phi_m(double aspect_ratio) {
    const std::map<int, double> phi_m{{10, 0.47}, {12, 0.42}, {14, 0.32}, {16, 0.22}};
    return phi_m.at(static_cast<int>(std::lround(aspect_ratio)));
}

/// Planning cost of one point in core-seconds: the code's cost model (simulation/CostModel),
/// the one `fibershear check` prints.
double core_seconds(const Parameters& p) {
    return estimate_cost(p).core_seconds;
}

void check_common(const fs::path& file, const Parameters& p) {
    SCOPED_TRACE(file.string());
    EXPECT_EQ(p.fibers.points, 17);
    EXPECT_GT(p.fibers.volume_fraction, 0.0);
    EXPECT_LT(p.fibers.volume_fraction, paper_phi_m(p.fibers.aspect_ratio));
    // The contacts' step (time.dt / coupling.substeps) within the contact's stability estimate.
    EXPECT_LE(p.time.dt / p.coupling.substeps, contact_dt_estimate(p.contact))
        << "roughness " << p.contact.roughness;
    EXPECT_LT(p.time.averaging_start(), p.time.strain);
    // The paper's resolution: dx = ds = L/16.
    EXPECT_DOUBLE_EQ(p.domain.spacing(), 1.0 / 16.0);
}

TEST(StudyFiles, FullScaleStudiesAreAtThePapersScale) {
    const std::vector<fs::path> files = sweep_files("full");
    ASSERT_GE(files.size(), 5u);
    for (const fs::path& file : files) {
        const std::vector<Parameters> points = points_of(file);
        EXPECT_GE(points.size(), 8u) << file;
        for (const Parameters& p : points) {
            check_common(file, p);
            EXPECT_EQ(p.domain.size, (std::array<double, 3>{5.0, 8.0, 5.0})) << file;
            EXPECT_EQ(p.domain.cells, (std::array<int, 3>{80, 128, 80})) << file;
            EXPECT_LE(p.time.dt, 1e-4) << file;
        }
    }
}

TEST(StudyFiles, ReducedStudiesFitTheirBudget) {
    const std::vector<fs::path> files = sweep_files("reduced");
    std::set<std::string> reduced_names;
    std::size_t count = 0;
    double total = 0.0;
    for (const fs::path& file : files) {
        reduced_names.insert(file.filename().string());
        for (const Parameters& p : points_of(file)) {
            check_common(file, p);
            EXPECT_LT(p.domain.volume(), 200.0 / 4.0) << file; // smaller than the paper's box
            EXPECT_GE(p.time.strain, 30.0) << file;
            ++count;
            total += core_seconds(p);
        }
    }
    // Every study exists at both scales.
    for (const fs::path& file : sweep_files("full")) {
        if (file.filename() != "roughness_shear_rate.toml") {
            EXPECT_TRUE(reduced_names.count(file.filename().string())) << file;
        }
    }
    EXPECT_EQ(reduced_names.size(), 5u);
    EXPECT_GE(count, 16u);
    EXPECT_LE(count, 24u);
    // At strain 30 (a steady state, docs/sensitivity.md) within one working day on 2 cores
    // (two points at a time, one thread each): about 3.8 h by the cost model.
    EXPECT_LT(total / 2.0, 6.0 * 3600.0) << "estimated " << total / 7200.0 << " h";
    RecordProperty("reduced_points", static_cast<int>(count));
    RecordProperty("reduced_estimate_hours_on_2_cores", std::to_string(total / 7200.0));
}

TEST(StudyFiles, PredictionStudiesShareOneLoadScaleAndStartIsotropic) {
    // The prediction studies are run with the one load scale that the calibration fitted and
    // nothing else tuned (docs/reproduction.md): every point of every file (and the explicit
    // coupling's points of the calibration) at the same c, from an isotropic start, at the
    // reduced base's resolution and length.
    std::vector<fs::path> files = sweep_files("prediction");
    files.push_back(k_studies / "calibration" / "explicit.toml");
    ASSERT_GE(files.size(), 7u);
    std::set<double> load_scales;
    for (const fs::path& file : files) {
        for (const Parameters& p : points_of(file)) {
            check_common(file, p);
            EXPECT_DOUBLE_EQ(p.fibers.orientation_spread, std::numbers::pi / 2.0) << file;
            EXPECT_EQ(p.fibers.placement, FiberPlacement::random) << file;
            EXPECT_GE(p.time.strain, 30.0) << file;
            EXPECT_GT(p.output.checkpoint_every, 0.0) << file; // resumable across sessions
            EXPECT_TRUE(case_warnings(p).empty()) << file;     // within the validated dt
            if (file.filename() != "shear_rate_default.toml") {
                load_scales.insert(p.contact.load_scale);
            } else {
                EXPECT_EQ(p.contact.load_scale, 1.0) << file;
            }
        }
    }
    EXPECT_EQ(load_scales.size(), 1u);
    EXPECT_GT(*load_scales.begin(), 1.0);
}

TEST(StudyFiles, StudiesInThePapersGapShareItsGeometryAndOneLoadScale) {
    // The studies between walls 8 L apart (examples/studies/gap8, docs/studies.md): every point
    // in the 2 x 8 x 2 L box at the paper's resolution, from an isotropic start, resumable,
    // within the validated step, and at one load scale (the 8 L calibration's) but for the
    // default reading's file (c = 1).
    const std::vector<fs::path> files = sweep_files("gap8");
    ASSERT_FALSE(files.empty());
    std::set<double> load_scales;
    for (const fs::path& file : files) {
        for (const Parameters& p : points_of(file)) {
            check_common(file, p);
            EXPECT_EQ(p.domain.size, (std::array<double, 3>{2.0, 8.0, 2.0})) << file;
            EXPECT_EQ(p.domain.cells, (std::array<int, 3>{32, 128, 32})) << file;
            EXPECT_DOUBLE_EQ(p.fibers.orientation_spread, std::numbers::pi / 2.0) << file;
            EXPECT_EQ(p.fibers.placement, FiberPlacement::random) << file;
            EXPECT_TRUE(p.start.from.empty()) << file; // a fresh placement, not a warm start
            EXPECT_GE(p.time.strain, 20.0) << file;
            EXPECT_GT(p.output.checkpoint_every, 0.0) << file;
            EXPECT_TRUE(case_warnings(p).empty()) << file;
            if (file.filename() == "shear_rate_default.toml") {
                EXPECT_EQ(p.contact.load_scale, 1.0) << file;
            } else {
                load_scales.insert(p.contact.load_scale);
            }
        }
    }
    ASSERT_EQ(load_scales.size(), 1u);
    EXPECT_GT(*load_scales.begin(), 1.0);
}

TEST(StudyFiles, SecondSeedsInThePapersGapAreTheirStudiesPointsButForTheSeed) {
    // gap8/seeds.toml and calibration/gap8_seed2.toml (docs/reproduction.md, "Two seeds"): each
    // point is a point of another study in that gap, or of its calibration, with seed 2 for
    // seed 1, so that the report finds its pair; and together they cover each study.
    std::vector<std::pair<fs::path, Parameters>> firsts;
    std::vector<fs::path> sources = sweep_files("gap8");
    sources.push_back(k_studies / "calibration" / "gap8.toml");
    for (const fs::path& file : sources) {
        if (file.filename() != "seeds.toml") {
            for (const Parameters& p : points_of(file)) {
                firsts.emplace_back(file, p);
            }
        }
    }
    std::set<std::string> covered;
    for (const fs::path& file :
         {k_studies / "gap8" / "seeds.toml", k_studies / "calibration" / "gap8_seed2.toml"}) {
        const std::vector<Parameters> points = points_of(file);
        ASSERT_FALSE(points.empty()) << file;
        for (const Parameters& p : points) {
            EXPECT_EQ(p.fibers.seed, 2u) << file;
            // Every study that runs this case (one case may serve two: AR 12, phi 0.10 at
            // Gamma 10 is both a volume fraction and a roughness point).
            std::size_t matches = 0;
            for (const auto& [source, first] : firsts) {
                Parameters q = first;
                q.fibers.seed = p.fibers.seed;
                if (first.fibers.seed == 1u && q == p) {
                    ++matches;
                    covered.insert(source.parent_path().filename().string() + "/" +
                                   source.stem().string());
                }
            }
            EXPECT_GT(matches, 0u) << file << ": a point with no first seed";
        }
    }
    EXPECT_EQ(covered,
              (std::set<std::string>{"calibration/gap8", "gap8/shear_rate", "gap8/volume_fraction",
                                     "gap8/roughness", "gap8/friction", "gap8/bending_rigidity"}));
}

TEST(StudyFiles, EverySweepFileUnderExamplesStudiesIsValid) {
    // The calibration, time-step and sensitivity sweeps too: every point parses and validates.
    std::size_t files = 0;
    for (const auto& entry : fs::recursive_directory_iterator(k_studies)) {
        if (entry.path().extension() != ".toml" || entry.path().filename() == "base.toml") {
            continue;
        }
        ++files;
        SCOPED_TRACE(entry.path().string());
        const std::vector<Parameters> points = points_of(entry.path());
        EXPECT_FALSE(points.empty());
        for (const Parameters& p : points) {
            EXPECT_DOUBLE_EQ(p.domain.spacing(), 1.0 / 16.0);
            EXPECT_LT(p.time.averaging_start(), p.time.strain);
        }
    }
    EXPECT_GE(files, 21u);
}

} // namespace
} // namespace fibershear
