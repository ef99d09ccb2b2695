// `fibershear fit` as users run it (docs/design.md section 6): it recovers the
// seed paper's fitted laws from tables generated from them, per group, as text and as JSON,
// weighted by the <y>_stderr column, and refuses bad input with exit status 2.
#include "support/CommandRun.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace fibershear {
namespace {

using testing::CommandResult;
using testing::CommandTest;
using testing::write_text;

/// Shortest round-trip text of a number (as sweep.csv has them).
std::string num(double v) {
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, v).ptr;
    return std::string(text, end);
}

/// The paper's power laws (seed_power_law.csv) at phi 0.05 and 0.15, sampled at Gamma 1 ..
/// 1000, times (1 + 0.02 s_i) with a fixed +-1 pattern s_i, stderr 2 % of the value: a
/// sweep.csv as `fibershear sweep` writes it (the group column first, then x).
std::string power_law_table(bool noisy) {
    const double gammas[] = {1, 3, 10, 30, 100, 300, 1000};
    const double signs[] = {1, -1, -1, 1, 1, -1, 1};
    const struct { double phi, k, m; } laws[] = {{0.05, 2.86, 0.156}, {0.15, 26.47, 0.381}};
    std::string text = "fibers.volume_fraction,contact.shear_rate,eta_r,eta_r_stderr\n";
    for (const auto& law : laws) {
        for (int i = 0; i < 7; ++i) {
            const double exact = law.k * std::pow(gammas[i], -law.m);
            const double y = noisy ? exact * (1.0 + 0.02 * signs[i]) : exact;
            text +=
                num(law.phi) + "," + num(gammas[i]) + "," + num(y) + "," + num(0.02 * exact) + "\n";
        }
    }
    return text;
}

using FitCommand = CommandTest;

TEST_F(FitCommand, PowerLawPerGroupRecoversExactParameters) {
    write_text(dir() / "sweep.csv", power_law_table(false));
    const CommandResult r =
        run("fit sweep.csv --model power-law --group-by fibers.volume_fraction --json");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["model"], "power-law");
    EXPECT_EQ(j["x"], "contact.shear_rate"); // the default x of the power law
    EXPECT_EQ(j["stderr_column"], "eta_r_stderr");
    ASSERT_EQ(j["groups"].size(), 2u);
    EXPECT_EQ(j["groups"][0]["group"], "0.05");
    EXPECT_EQ(j["groups"][1]["group"], "0.15");
    // Exact data: the optimum is the law itself, to the solver's tolerance.
    EXPECT_NEAR(j["groups"][0]["parameters"]["k"]["value"].get<double>(), 2.86, 1e-6);
    EXPECT_NEAR(j["groups"][0]["parameters"]["m"]["value"].get<double>(), 0.156, 1e-7);
    EXPECT_NEAR(j["groups"][1]["parameters"]["k"]["value"].get<double>(), 26.47, 1e-5);
    EXPECT_NEAR(j["groups"][1]["parameters"]["m"]["value"].get<double>(), 0.381, 1e-7);
    EXPECT_EQ(j["groups"][1]["dof"], 5);
    EXPECT_EQ(j["groups"][1]["residuals"].size(), 7u);
    EXPECT_LT(j["groups"][1]["chi2"].get<double>(), 1e-12);
}

TEST_F(FitCommand, NoisyPowerLawWithinItsErrorBars) {
    write_text(dir() / "sweep.csv", power_law_table(true));
    const CommandResult r =
        run("fit sweep.csv --model power-law --group-by fibers.volume_fraction --json");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const double k_true[] = {2.86, 26.47};
    const double m_true[] = {0.156, 0.381};
    for (int g = 0; g < 2; ++g) {
        const auto& p = j["groups"][g]["parameters"];
        const double k = p["k"]["value"].get<double>();
        const double k_err = p["k"]["stderr"].get<double>();
        const double m = p["m"]["value"].get<double>();
        const double m_err = p["m"]["stderr"].get<double>();
        // 2 % errors on 7 points over three decades: k to about 1.3 %, m to about 0.004.
        // Three standard errors is a generous bound for one fixed noise pattern.
        EXPECT_GT(k_err, 0.005 * k_true[g]);
        EXPECT_LT(k_err, 0.03 * k_true[g]);
        EXPECT_NEAR(k, k_true[g], 3.0 * k_err);
        EXPECT_NEAR(m, m_true[g], 3.0 * m_err);
        // chi2 of the +-2 % pattern with 2 % errors: 7 (one per point) less what the two
        // parameters absorb.
        EXPECT_GT(j["groups"][g]["chi2"].get<double>(), 2.0);
        EXPECT_LT(j["groups"][g]["chi2"].get<double>(), 7.0);
    }
}

TEST_F(FitCommand, TextOutputHasValuesErrorsAndResiduals) {
    write_text(dir() / "sweep.csv", power_law_table(true));
    const CommandResult r =
        run("fit sweep.csv --model power-law --group-by fibers.volume_fraction");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("weighted by eta_r_stderr"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("fibers.volume_fraction = 0.15:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("k = "), std::string::npos);
    EXPECT_NE(r.out.find(" +- "), std::string::npos);
    EXPECT_NE(r.out.find("residual x = 1000: "), std::string::npos) << r.out;
}

TEST_F(FitCommand, MaronPierceWithFixedBetaRecoversPhiM) {
    // The paper's AR 16 jamming law (seed_jamming_aspect_ratio.csv): alpha 4.42, phi_m 0.22.
    std::string text = "fibers.volume_fraction,eta_r\n";
    for (double phi : {0.02, 0.05, 0.08, 0.11, 0.14, 0.17, 0.19}) {
        text += num(phi) + "," + num(4.42 / (1.0 - phi / 0.22)) + "\n";
    }
    write_text(dir() / "phi.csv", text);
    const CommandResult r = run("fit phi.csv --model maron-pierce --beta 1 --json");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["x"], "fibers.volume_fraction");
    EXPECT_TRUE(j["stderr_column"].is_null()); // no eta_r_stderr column: unweighted
    EXPECT_FALSE(j["weighted"].get<bool>());
    EXPECT_NEAR(j["parameters"]["alpha"]["value"].get<double>(), 4.42, 1e-6);
    EXPECT_NEAR(j["parameters"]["phi_m"]["value"].get<double>(), 0.22, 1e-8);
    EXPECT_EQ(j["parameters"]["beta"]["value"].get<double>(), 1.0);
    EXPECT_TRUE(j["parameters"]["beta"]["fixed"].get<bool>());

    const CommandResult free_beta = run("fit phi.csv --model maron-pierce --json");
    ASSERT_EQ(free_beta.status, 0) << free_beta.err;
    const auto f = nlohmann::json::parse(free_beta.out);
    EXPECT_NEAR(f["parameters"]["beta"]["value"].get<double>(), 1.0, 1e-6);
    EXPECT_FALSE(f["parameters"]["beta"]["fixed"].get<bool>());
}

TEST_F(FitCommand, BadInputIsExitStatus2) {
    write_text(dir() / "sweep.csv", power_law_table(false));
    const CommandResult column = run("fit sweep.csv --model power-law --x contact.shear");
    EXPECT_EQ(column.status, 2);
    EXPECT_NE(column.err.find("contact.shear"), std::string::npos) << column.err;
    EXPECT_NE(column.err.find("contact.shear_rate"), std::string::npos); // the columns it has
    EXPECT_EQ(run("fit sweep.csv --model power-law --beta 1").status, 2);
    EXPECT_EQ(run("fit sweep.csv --model exponential").status, 2);
    EXPECT_EQ(run("fit missing.csv --model power-law").status, 2);
    // Ungrouped, the two laws make one poor fit but a fit all the same; too few points fail.
    write_text(dir() / "two.csv", "contact.shear_rate,eta_r\n1,3\n10,2\n");
    const CommandResult few = run("fit two.csv --model power-law");
    EXPECT_EQ(few.status, 2);
    EXPECT_NE(few.err.find("at least"), std::string::npos) << few.err;
}

} // namespace
} // namespace fibershear
