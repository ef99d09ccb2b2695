// Model and Simulation: the instability diagnosis, the output firing sequence, and the input
// check's dt limit against the flow solver's own.
#include "core/Error.hpp"
#include "fluid/NavierStokes.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"
#include "simulation/Simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace fibershear {
namespace {

Parameters small_case() {
    return parse_config("[domain]\nsize = [1, 1, 1]\ncells = [8, 8, 8]\n"
                        "[time]\ndt = 0.001\nstrain = 0.01\n");
}

std::string instability_of(const Model& model) {
    try {
        model.check_stability(42, 0.042);
    } catch (const InstabilityError& e) {
        return e.what();
    }
    return "(stable)";
}

TEST(Model, CouetteStartIsStable) {
    Model model(small_case());
    EXPECT_EQ(instability_of(model), "(stable)");
    model.step();
    EXPECT_EQ(instability_of(model), "(stable)");
    // The resolved Couette state: unit wall stress, no Reynolds stress.
    const Observables o = model.observe();
    EXPECT_NEAR(*o.get(Column::wall_shear_stress), 1.0, 1e-12);
    EXPECT_NEAR(*o.get(Column::reynolds_stress), 0.0, 1e-14);
    EXPECT_NEAR(*o.get(Column::core_shear_rate), 1.0, 1e-12);
    EXPECT_FALSE(o.get(Column::eta_r).has_value());
}

TEST(Model, NonFiniteVelocityNamesStepStrainAndCell) {
    Model model(small_case());
    model.flow().velocity().y(3, 2, 1) = std::numeric_limits<double>::quiet_NaN();
    const std::string message = instability_of(model);
    EXPECT_NE(message.find("step 42"), std::string::npos) << message;
    EXPECT_NE(message.find("strain 0.042"), std::string::npos) << message;
    EXPECT_NE(message.find("v is not finite"), std::string::npos) << message;
    EXPECT_NE(message.find("(3, 2, 1)"), std::string::npos) << message;
}

TEST(Model, CflAboveTheLimitNamesTheFastestFace) {
    Model model(small_case());
    // dx = 1/8, dt = 1e-3: |w| = 1000 gives a CFL of 8, far above limits.cfl = 0.5.
    model.flow().velocity().z(5, 6, 7) = -1000.0;
    const std::string message = instability_of(model);
    EXPECT_NE(message.find("CFL number"), std::string::npos) << message;
    EXPECT_NE(message.find("limits.cfl = 0.5"), std::string::npos) << message;
    EXPECT_NE(message.find("|w| = 1000"), std::string::npos) << message;
    EXPECT_NE(message.find("(5, 6, 7)"), std::string::npos) << message;
}

TEST(Model, FiberCaseBuildsAndPlacesTheRequestedCount) {
    // Box 2 x 2 x 2 L, AR 16: one fiber occupies (pi/4) / 16^2 L^3, so phi = 0.01 asks for
    // n = round(0.01 * 8 / 0.0030680) = round(26.07) = 26 fibers, realised phi = 26 * 0.0030680
    // / 8 = 0.0099710.
    Parameters p = parse_config("[domain]\nsize = [2, 2, 2]\ncells = [32, 32, 32]\n"
                                "[time]\ndt = 1e-4\nstrain = 0.001\n"
                                "[fibers]\nvolume_fraction = 0.01\n");
    Model model(p);
    ASSERT_NE(model.suspension(), nullptr);
    EXPECT_EQ(model.fiber_count(), 26);
    EXPECT_NEAR(model.fiber_volume_fraction(), 26.0 * 0.25 * std::acos(-1.0) / 256.0 / 8.0, 1e-15);
    EXPECT_EQ(instability_of(model), "(stable)");
    model.step();
    EXPECT_EQ(instability_of(model), "(stable)");
    // With fibers the fiber columns are computed.
    EXPECT_TRUE(model.observe().get(Column::eta_r).has_value());
}

TEST(Config, DtLimitIsTheFlowSolversLimit) {
    // The input check and the solver must agree on the limit: both come from
    // advective_dt_limit (fluid/FluidKernels.hpp).
    for (const auto& [cells, size] :
         std::vector<std::pair<std::array<int, 3>, std::array<double, 3>>>{
             {{80, 128, 80}, {5.0, 8.0, 5.0}}, {{12, 20, 10}, {1.2, 2.0, 1.0}}}) {
        DomainParams d;
        d.cells = cells;
        d.size = size;
        for (const double cfl : {0.1, 0.5, 1.0}) {
            EXPECT_DOUBLE_EQ(stable_dt_limit(d, cfl),
                             NavierStokes::max_stable_dt(StaggeredGrid(d), cfl));
        }
    }
}

TEST(Simulation, OutputsFireOnScheduleAndAtTheFinalStrain) {
    Parameters p = small_case();
    p.time.strain = 0.0105; // 11 steps of 0.001, the last past the strain asked for
    Model model(p);
    const long steps = Simulation::steps_for(p.time.strain, p.time.dt);
    ASSERT_EQ(steps, 11);
    Simulation sim(model, steps);
    std::vector<long> series;
    std::vector<long> ends;
    sim.add_output({"series", Schedule::every_strain(0.004), true, true,
                    [&](const Clock& c) { series.push_back(c.step); }});
    sim.add_output(
        {"end", Schedule::never(), false, true, [&](const Clock& c) { ends.push_back(c.step); }});
    sim.run();
    EXPECT_EQ(series, (std::vector<long>{0, 4, 8, 11}));
    EXPECT_EQ(ends, (std::vector<long>{11}));
    EXPECT_EQ(sim.clock().step, 11);
    EXPECT_EQ(model.flow().step_count(), 11);
}

} // namespace
} // namespace fibershear
