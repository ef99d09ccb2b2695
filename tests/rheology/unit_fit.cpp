// Least-squares fits recover known parameters from synthetic noisy data with honest errors:
// over many seeds the pull (fit - true) / stderr has mean ~0 and standard deviation ~1.
#include "rheology/Fit.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

using namespace fibershear;

namespace {

constexpr int seeds = 300;

struct PullStats {
    double sum = 0.0;
    double sum2 = 0.0;
    int n = 0;
    void add(double pull) {
        sum += pull;
        sum2 += pull * pull;
        ++n;
    }
    double mean() const { return sum / n; }
    double std() const { return std::sqrt(sum2 / n - mean() * mean()); }
};

// Over 300 seeds the pull mean is known to +-0.06 and its std to +-0.04 (one sigma); the
// bounds below are about 3 sigma, widened a little for the first-order (linearised) errors of
// a nonlinear model at a few per cent noise.
void expect_honest(const PullStats& p, const std::string& what) {
    EXPECT_NEAR(p.mean(), 0.0, 0.2) << what;
    EXPECT_NEAR(p.std(), 1.0, 0.15) << what;
    ::testing::Test::RecordProperty(what + "_pull",
                                    std::to_string(p.mean()) + " +- " + std::to_string(p.std()));
}

FitData noisy(const std::vector<double>& x, double relative_noise, std::uint64_t seed,
              double (*law)(double, const double*), const double* params, bool weighted) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    FitData d;
    for (double xi : x) {
        const double truth = law(xi, params);
        const double sigma = relative_noise * truth;
        d.x.push_back(xi);
        d.y.push_back(truth + sigma * normal(rng));
        if (weighted) {
            d.y_stderr.push_back(sigma);
        }
    }
    return d;
}

double power_law_of(double x, const double* p) {
    return power_law(x, p[0], p[1]);
}
double maron_pierce_of(double x, const double* p) {
    return maron_pierce(x, p[0], p[1], p[2]);
}

const std::vector<double> shear_rates{1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
const std::vector<double> fractions{0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40};

} // namespace

TEST(Fit, PowerLawRecoversExactDataExactly) {
    const double p[2] = {7.58, 0.232}; // seed paper, phi = 0.10
    FitData d = noisy(shear_rates, 0.0, 1, power_law_of, p, false);
    const FitResult r = fit_power_law(d);
    EXPECT_NEAR(r.parameter("k").value, 7.58, 1e-8);
    EXPECT_NEAR(r.parameter("m").value, 0.232, 1e-9);
    EXPECT_EQ(r.dof, 8);
    EXPECT_NEAR(r.chi2, 0.0, 1e-16);
    EXPECT_EQ(r.model_name(), "power-law");
}

TEST(Fit, WeightedPowerLawHasHonestUncertainties) {
    const double p[2] = {7.58, 0.232};
    PullStats k;
    PullStats m;
    double chi2 = 0.0;
    for (int s = 1; s <= seeds; ++s) {
        const FitResult r = fit_power_law(noisy(shear_rates, 0.03, s, power_law_of, p, true));
        ASSERT_TRUE(r.weighted);
        k.add((r.parameter("k").value - p[0]) / r.parameter("k").stderr_value);
        m.add((r.parameter("m").value - p[1]) / r.parameter("m").stderr_value);
        chi2 += r.chi2 / r.dof;
    }
    expect_honest(k, "k");
    expect_honest(m, "m");
    EXPECT_NEAR(chi2 / seeds, 1.0, 0.06); // reduced chi2 ~ 1 +- sqrt(2/8)/sqrt(300) = 0.03
}

TEST(Fit, UnweightedPowerLawScalesErrorsByTheScatter) {
    // 20 points, errors from sqrt(chi2/dof): the pull follows Student's t with 18 dof,
    // std sqrt(18/16) = 1.06.
    std::vector<double> x;
    for (int i = 0; i < 20; ++i) {
        x.push_back(std::pow(10.0, 3.0 * i / 19.0));
    }
    const double p[2] = {2.86, 0.156};
    PullStats m;
    for (int s = 1; s <= seeds; ++s) {
        // Constant absolute noise so that unweighted least squares is the right estimator.
        std::mt19937_64 rng(static_cast<std::uint64_t>(s));
        std::normal_distribution<double> normal(0.0, 0.05);
        FitData d;
        for (double xi : x) {
            d.x.push_back(xi);
            d.y.push_back(power_law(xi, p[0], p[1]) + normal(rng));
        }
        const FitResult r = fit_power_law(d);
        ASSERT_FALSE(r.weighted);
        m.add((r.parameter("m").value - p[1]) / r.parameter("m").stderr_value);
    }
    EXPECT_NEAR(m.mean(), 0.0, 0.2);
    EXPECT_NEAR(m.std(), 1.06, 0.15);
}

TEST(Fit, MaronPierceWithFixedBetaHasHonestUncertainties) {
    const double p[3] = {1.54, 0.47, 1.0}; // seed paper, AR 10
    PullStats alpha;
    PullStats phi_m;
    for (int s = 1; s <= seeds; ++s) {
        MaronPierceOptions options;
        options.beta = 1.0;
        const FitResult r =
            fit_maron_pierce(noisy(fractions, 0.03, 100 + s, maron_pierce_of, p, true), options);
        EXPECT_TRUE(r.parameter("beta").fixed);
        EXPECT_EQ(r.parameter("beta").value, 1.0);
        EXPECT_EQ(r.dof, 6);
        alpha.add((r.parameter("alpha").value - p[0]) / r.parameter("alpha").stderr_value);
        phi_m.add((r.parameter("phi_m").value - p[1]) / r.parameter("phi_m").stderr_value);
    }
    expect_honest(alpha, "alpha");
    expect_honest(phi_m, "phi_m");
}

TEST(Fit, MaronPierceWithFreeBetaRecoversAllThree) {
    const double p[3] = {2.0, 0.30, 1.5};
    const std::vector<double> x{0.02, 0.05, 0.08, 0.11, 0.14, 0.17, 0.20, 0.23, 0.26, 0.28};
    const FitResult exact = fit_maron_pierce(noisy(x, 0.0, 1, maron_pierce_of, p, false));
    EXPECT_NEAR(exact.parameter("alpha").value, 2.0, 1e-7);
    EXPECT_NEAR(exact.parameter("phi_m").value, 0.30, 1e-8);
    EXPECT_NEAR(exact.parameter("beta").value, 1.5, 1e-7);
    PullStats beta;
    PullStats phi_m;
    for (int s = 1; s <= seeds; ++s) {
        const FitResult r = fit_maron_pierce(noisy(x, 0.01, 700 + s, maron_pierce_of, p, true));
        EXPECT_FALSE(r.parameter("beta").fixed);
        beta.add((r.parameter("beta").value - p[2]) / r.parameter("beta").stderr_value);
        phi_m.add((r.parameter("phi_m").value - p[1]) / r.parameter("phi_m").stderr_value);
    }
    expect_honest(beta, "beta");
    expect_honest(phi_m, "phi_m");
}

TEST(Fit, BadInputGivesClearErrors) {
    FitData two{{1.0, 10.0}, {3.0, 2.0}, {}};
    EXPECT_THROW(fit_power_law(two), InputError);
    FitData negative{{-1.0, 1.0, 10.0}, {3.0, 2.0, 1.0}, {}};
    EXPECT_THROW(fit_power_law(negative), InputError);
    FitData zero_error{{1.0, 10.0, 100.0}, {3.0, 2.0, 1.0}, {0.1, 0.0, 0.1}};
    EXPECT_THROW(fit_power_law(zero_error), InputError);
    const double p[3] = {1.54, 0.47, 1.0};
    FitData mp = noisy(fractions, 0.0, 1, maron_pierce_of, p, false);
    MaronPierceOptions inside;
    inside.beta = 1.0;
    inside.phi_m_start = 0.30; // below the largest phi (0.40)
    try {
        fit_maron_pierce(mp, inside);
        ADD_FAILURE() << "phi_m start inside the data accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("phi_m"), std::string::npos) << e.what();
    }
    FitData three{{0.1, 0.2, 0.3}, {1.0, 2.0, 3.0}, {}};
    EXPECT_THROW(fit_maron_pierce(three), InputError); // beta free needs 4 points
    // Empty cells (NaN) are dropped before counting.
    FitData gaps{{1.0, 2.0, NAN, 10.0}, {3.0, NAN, 1.0, 2.0}, {}};
    EXPECT_THROW(fit_power_law(gaps), InputError);
}

TEST(Fit, OneFitPerGroup) {
    const double a[2] = {2.86, 0.156};
    const double b[2] = {18.2, 0.375};
    FitData d;
    std::vector<std::string> group;
    for (double g : shear_rates) {
        d.x.push_back(g);
        d.y.push_back(power_law_of(g, a));
        group.push_back("0.05");
        d.x.push_back(g);
        d.y.push_back(power_law_of(g, b));
        group.push_back("0.15");
    }
    const std::vector<GroupFit> fits = fit_groups(d, group, fit_power_law);
    ASSERT_EQ(fits.size(), 2u);
    EXPECT_EQ(fits[0].group, "0.05");
    EXPECT_NEAR(fits[0].fit.parameter("m").value, 0.156, 1e-9);
    EXPECT_EQ(fits[1].group, "0.15");
    EXPECT_NEAR(fits[1].fit.parameter("k").value, 18.2, 1e-7);
    EXPECT_NEAR(fits[1].fit.evaluate(10.0), power_law_of(10.0, b), 1e-9);
}

TEST(Fit, DescribedAsNameValueErrorLines) {
    const double p[3] = {1.54, 0.47, 1.0};
    MaronPierceOptions options;
    options.beta = 1.0;
    const FitResult r =
        fit_maron_pierce(noisy(fractions, 0.03, 5, maron_pierce_of, p, true), options);
    const std::string text = describe_fit(r);
    EXPECT_EQ(text.rfind("alpha = ", 0), 0u) << text;
    EXPECT_NE(text.find("\nphi_m = "), std::string::npos) << text;
    EXPECT_NE(text.find(" +- "), std::string::npos) << text;
    EXPECT_NE(text.find("beta = 1 (fixed)"), std::string::npos) << text;
    EXPECT_NE(text.find("(dof 6, weighted)"), std::string::npos) << text;
    EXPECT_NE(text.find("residual x = 0.4: "), std::string::npos) << text;
}
