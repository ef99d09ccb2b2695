// Warm starts (start.from): a case takes the fluid, fibers and friction springs of another
// case's checkpoint. A dense suspension with contacts runs 20 steps and checkpoints; a case
// with another dt and shear rate loads that state bit for bit and starts its clock and its
// convection history anew; the same case warm-started continues the straight run to within
// the one step that starts without Adams-Bashforth history; and a checkpoint of another grid
// or fiber count is refused, naming what differs.
#include "core/Error.hpp"
#include "io/Checkpoint.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"
#include "simulation/ModelCheckpoint.hpp"
#include "simulation/Run.hpp"
#include "support/DenseSuspension.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace fibershear {
namespace {

namespace fs = std::filesystem;

struct Checkpointed {
    fs::path dir;
    Parameters params;
    Model model;

    /// The dense case squeezed into contact, run `steps` steps and checkpointed into `dir`.
    Checkpointed(const std::string& name, long steps)
        : dir(fs::temp_directory_path() /
              ("fibershear_warm_" + name + "_" + std::to_string(::getpid()))),
          params(testing::dense_case()), model(params) {
        fs::remove_all(dir);
        testing::squeeze_to_mid_plane(model);
        for (long s = 0; s < steps; ++s) {
            model.step();
        }
        CheckpointWriter out(dir / "checkpoint", steps);
        save_model(model, Clock{steps, params.time.dt}, out);
        out.commit();
    }
    ~Checkpointed() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

double max_position_difference(const Model& a, const Model& b) {
    const FiberSet& x = a.suspension()->fibers();
    const FiberSet& y = b.suspension()->fibers();
    double worst = 0.0;
    for (std::size_t q = 0; q < x.total_points(); ++q) {
        worst = std::max(worst, norm(x.position.get(q) - y.position.get(q)));
    }
    return worst;
}

TEST(WarmStart, TakesTheStateOfAnotherCaseAndStartsItsClockAnew) {
    Checkpointed source("state", 20);
    ASSERT_GT(source.model.suspension()->interactions().contact_history().size(), 0u)
        << "the source must carry friction springs for the test to see them move over";

    Parameters other = source.params;
    other.time.dt = 5e-5;
    other.contact.shear_rate = 1.0;
    other.start.from = source.dir.string();
    Model warm(other);
    load_initial_state(warm, CheckpointReader(source.dir / "checkpoint"));

    EXPECT_EQ(testing::first_difference(warm.flow().velocity().x, source.model.flow().velocity().x),
              -1);
    EXPECT_EQ(testing::first_difference(warm.flow().velocity().y, source.model.flow().velocity().y),
              -1);
    EXPECT_EQ(testing::first_difference(warm.flow().pressure(), source.model.flow().pressure()),
              -1);
    EXPECT_EQ(max_position_difference(warm, source.model), 0.0);
    EXPECT_EQ(warm.suspension()->interactions().contact_history().size(),
              source.model.suspension()->interactions().contact_history().size());
    // A new clock and no convection history.
    EXPECT_EQ(warm.flow().step_count(), 0);
    EXPECT_EQ(warm.flow().time(), 0.0);
    EXPECT_FALSE(warm.flow().has_history());
    for (int s = 0; s < 5; ++s) {
        warm.step();
    }
    EXPECT_NO_THROW(warm.check_stability(5, 5 * other.time.dt));
}

TEST(WarmStart, TheSameCaseContinuesTheStraightRun) {
    // The straight run goes on 10 steps; the warm start of the same case from its step-20
    // state differs only by its first step's convection (forward Euler instead of AB2), a
    // change of order Re dt^2 |dH/dt| in the velocity: the fibers, carried by the fluid, stay
    // within 1e-9 L of the straight run. A state the warm start missed (the previous positions,
    // the coupling force, a spring) moves them by more than that in one step.
    Checkpointed source("continue", 20);
    Parameters same = source.params;
    same.start.from = source.dir.string();
    Model warm(same);
    load_initial_state(warm, CheckpointReader(source.dir / "checkpoint"));
    for (int s = 0; s < 10; ++s) {
        source.model.step();
        warm.step();
    }
    EXPECT_LT(max_position_difference(warm, source.model), 1e-9);
}

TEST(WarmStart, RefusesAnotherGridOrFiberCountNamingIt) {
    Checkpointed source("refuse", 1);
    const CheckpointReader in(source.dir / "checkpoint");
    Parameters finer = source.params;
    finer.domain.cells = {40, 30, 30};
    Model wrong_grid(finer);
    try {
        load_initial_state(wrong_grid, in);
        ADD_FAILURE() << "a checkpoint of another grid was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("domain.cells is [40, 30, 30] here and [32, 24, 24]"),
                  std::string::npos)
            << e.what();
    }
    Parameters fewer = source.params;
    fewer.fibers.volume_fraction = 0.10;
    Model wrong_count(fewer);
    try {
        load_initial_state(wrong_count, in);
        ADD_FAILURE() << "a checkpoint of another fiber count was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("the fiber count"), std::string::npos) << e.what();
    }
}

TEST(WarmStart, AMissingCheckpointStopsTheRunBeforeAnythingIsWritten) {
    Parameters p = parse_config("[domain]\nsize = [2, 2, 2]\ncells = [8, 8, 8]\n"
                                "[time]\ndt = 1e-3\nstrain = 0.01\n"
                                "[start]\nfrom = \"/nonexistent/run\"\n");
    EXPECT_EQ(p.start.from, "/nonexistent/run");
    const fs::path out =
        fs::temp_directory_path() / ("fibershear_warm_missing_" + std::to_string(::getpid()));
    fs::remove_all(out);
    RunOptions options;
    options.directory = out;
    try {
        run_case(p, options);
        ADD_FAILURE() << "a missing start.from ran";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("start.from: no run directory"), std::string::npos)
            << e.what();
    }
    EXPECT_FALSE(fs::exists(out));
    // The key reads and writes back, and its type is checked.
    EXPECT_NE(to_toml(p).find("from = \"/nonexistent/run\""), std::string::npos);
    EXPECT_THROW(parse_config("[start]\nfrom = 3\n"), InputError);
}

} // namespace
} // namespace fibershear
