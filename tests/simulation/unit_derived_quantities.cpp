// The derived quantities of `fibershear check` (docs/design.md section 2): each coefficient
// against its value by hand, and the contact step estimate against its formula.
#include "simulation/DerivedQuantities.hpp"

#include "io/Config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace fibershear {
namespace {

TEST(DerivedQuantities, CoefficientsFollowTheDesign) {
    const Parameters p = parse_config("[flow]\nreynolds = 0.1\n[fibers]\naspect_ratio = 16\n"
                                      "bending_rigidity = 0.07\nvolume_fraction = 0.01\n"
                                      "[contact]\nshear_rate = 10\n");
    auto value = [&](const std::string& name) {
        for (const DerivedQuantity& q : derived_quantities(p)) {
            if (q.name == name) {
                return std::stod(q.value);
            }
        }
        ADD_FAILURE() << name << " not reported";
        return 0.0;
    };
    // B = B~ / ((pi/4) r_p^2 Re) = 0.07 / (pi/4 / 256 * 0.1) = 228.1645...
    EXPECT_NEAR(value("B"), 0.07 * 256.0 * 4.0 / (std::numbers::pi * 0.1), 1e-9);
    // F0 = 24 / (Gamma Re) = 24
    EXPECT_NEAR(value("F0"), 24.0, 1e-12);
    // n = phi V / ((pi/4) r_p^2) = 0.01 * 8 / (pi / 1024) = 26.07... -> 26
    EXPECT_EQ(value("fibers"), 26.0);
    EXPECT_EQ(requested_fiber_count(p), 26);
}

TEST(DerivedQuantities, ContactStepEstimate) {
    ContactParams c;
    c.stiffness = 100.0;
    c.roughness = 0.05;
    EXPECT_NEAR(contact_dt_estimate(c), 1.5e-4, 1e-18); // 1.5e-3 / sqrt(100)
    c.roughness = 0.0125;                               // sqrt(eps_r / 0.05) = 1/2
    EXPECT_NEAR(contact_dt_estimate(c), 0.75e-4, 1e-18);
}

TEST(DerivedQuantities, WarnsAboveTheValidatedContactStep) {
    // The validated step is 1e-4 at K = 100, eps_r = 0.05, scaled as sqrt(eps_r / K).
    const auto case_at = [](const std::string& dt, const std::string& contact) {
        return parse_config("[time]\ndt = " + dt +
                            "\n[fibers]\nvolume_fraction = 0.05\n[contact]\n" + contact);
    };
    const auto warnings = [&](const std::string& dt, const std::string& contact) {
        return case_warnings(case_at(dt, contact));
    };
    EXPECT_DOUBLE_EQ(validated_contact_dt(case_at("1e-4", "stiffness = 100\n").contact), 1e-4);
    EXPECT_TRUE(warnings("1e-4", "stiffness = 100\n").empty());
    const std::vector<std::string> above = warnings("2e-4", "stiffness = 100\n");
    ASSERT_EQ(above.size(), 1u);
    EXPECT_NE(above[0].find("time.dt = 2e-04 is above"), std::string::npos) << above[0];
    EXPECT_NE(above[0].find(", 1e-04 ("), std::string::npos) << above[0];
    // Stiffer contacts, and smoother fibers, need a smaller step.
    EXPECT_EQ(warnings("6e-5", "stiffness = 400\n").size(), 1u);
    EXPECT_TRUE(warnings("5e-5", "stiffness = 400\n").empty());
    EXPECT_EQ(warnings("5e-5", "roughness = 0.01\n").size(), 1u);
    EXPECT_TRUE(warnings("4e-5", "roughness = 0.01\n").empty());
    // No fibers, or the paper's rate-dependent law: no such limit.
    EXPECT_TRUE(case_warnings(parse_config("[time]\ndt = 2e-4\n")).empty());
    EXPECT_TRUE(warnings("2e-4", "stiffness = \"paper\"\n").empty());
    // With fiber sub-steps the contacts' step is time.dt / coupling.substeps.
    const auto substepped = [](const std::string& dt, int substeps) {
        return case_warnings(parse_config(
            "[time]\ndt = " + dt + "\n[fibers]\nvolume_fraction = 0.05\n[coupling]\nsubsteps = " +
            std::to_string(substeps) + "\n"));
    };
    EXPECT_TRUE(substepped("2e-4", 2).empty());
    const std::vector<std::string> half = substepped("3e-4", 2);
    ASSERT_EQ(half.size(), 1u);
    EXPECT_NE(half[0].find("time.dt / coupling.substeps = 0.00015 is above"), std::string::npos)
        << half[0];
    EXPECT_EQ(substepped("4e-4", 2).size(), 2u); // the contacts' step and the flow's
    // More than 2 sub-steps: validated only with the contacts at half their validated step
    // (6 sub-steps of 5e-5 in the 8 L gap; 3 of 1e-4 moved N2 at phi 0.15).
    const std::vector<std::string> many = substepped("3e-4", 3);
    ASSERT_EQ(many.size(), 1u);
    EXPECT_NE(many[0].find("coupling.substeps = 3 with time.dt / coupling.substeps = 1e-04: "
                           "more than 2 fiber sub-steps are validated only with the contacts at "
                           "half the validated step, 5e-05"),
              std::string::npos)
        << many[0];
    EXPECT_TRUE(substepped("2e-4", 4).empty());
    EXPECT_TRUE(substepped("3e-4", 6).empty());
    // The flow step: 3e-4 at Re 0.1 and dx = L/16 (nu dt / dx^2 = 0.768), whatever the
    // sub-steps; 4e-4 stopped on a fiber through a wall.
    const std::vector<std::string> flow = substepped("4e-4", 8);
    ASSERT_EQ(flow.size(), 1u);
    EXPECT_NE(flow[0].find("time.dt = 4e-04 is above the largest flow step validated with "
                           "fibers, 3e-04 (nu dt / dx^2 = 0.768"),
              std::string::npos)
        << flow[0];
    // Above phi 0.10 the flow step is 1e-4 (nu dt / dx^2 = 0.256): at phi 0.15 in the 8 L gap,
    // against 1e-4 in 2 sub-steps, 3e-4 in 6 moved eta_r by -4 % and 2e-4 in 4 the contacts.
    const auto dense = [](const std::string& phi, const std::string& dt, int substeps) {
        return case_warnings(
            parse_config("[time]\ndt = " + dt + "\n[fibers]\nvolume_fraction = " + phi +
                         "\n[coupling]\nsubsteps = " + std::to_string(substeps) + "\n"));
    };
    EXPECT_TRUE(dense("0.10", "3e-4", 6).empty());
    EXPECT_TRUE(dense("0.15", "1e-4", 2).empty());
    EXPECT_EQ(dense("0.15", "3e-4", 6).size(), 1u);
    const std::vector<std::string> dense_flow = dense("0.15", "2e-4", 4);
    ASSERT_EQ(dense_flow.size(), 1u);
    EXPECT_NE(dense_flow[0].find("time.dt = 2e-04 is above the largest flow step validated with "
                                 "fibers, 1e-04 (nu dt / dx^2 = 0.768 up to phi 0.10, 0.256 above"),
              std::string::npos)
        << dense_flow[0];
    // It scales with Re dx^2: at Re 1 the same grid allows ten times the step.
    const Parameters re1 = parse_config("[flow]\nreynolds = 1.0\n[time]\ndt = 2e-3\n[fibers]\n"
                                        "volume_fraction = 0.05\n[coupling]\nsubsteps = 16\n");
    EXPECT_NEAR(validated_flow_dt(re1), 3e-3, 1e-12);
    for (const std::string& w : case_warnings(re1)) {
        EXPECT_EQ(w.find("flow step"), std::string::npos) << w; // only the contacts' step
    }
}

} // namespace
} // namespace fibershear
