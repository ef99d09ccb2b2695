// Block averaging and the steady-state warnings on synthetic series with known statistics:
// AR(1) x_t = r x_{t-1} + sqrt(1 - r^2) e_t has unit variance and, for N samples, the exact
// variance of the mean (1/N) [(1 + r)/(1 - r) - 2 r (1 - r^N) / (N (1 - r)^2)].
#include "rheology/Averaging.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace fibershear;

namespace {

std::vector<double> ar1(std::size_t n, double r, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    std::vector<double> x(n);
    double value = normal(rng); // start in the stationary distribution
    const double kick = std::sqrt(1.0 - r * r);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = value;
        value = r * value + kick * normal(rng);
    }
    return x;
}

double exact_stderr_of_ar1_mean(std::size_t n, double r) {
    const double nn = static_cast<double>(n);
    const double var =
        ((1.0 + r) / (1.0 - r) - 2.0 * r * (1.0 - std::pow(r, nn)) / (nn * (1.0 - r) * (1.0 - r))) /
        nn;
    return std::sqrt(var);
}

constexpr std::size_t seeds = 200;

} // namespace

TEST(BlockAverage, Ar1StandardErrorIsRightWithinItsOwnUncertainty) {
    const std::size_t n = 1u << 14;
    const double r = 0.9; // statistical inefficiency (1 + r)/(1 - r) = 19
    const double exact = exact_stderr_of_ar1_mean(n, r);
    double sum_ratio = 0.0;
    double sum_pull = 0.0;
    double sum_pull2 = 0.0;
    std::size_t within = 0;
    for (std::size_t seed = 1; seed <= seeds; ++seed) {
        const WindowAverage a = block_average(ar1(n, r, seed));
        ASSERT_TRUE(a.plateau_found);
        EXPECT_GE(a.blocks, 16u);
        sum_ratio += a.stderr_mean / exact;
        within += std::abs(a.stderr_mean - exact) < 2.0 * a.stderr_error ? 1 : 0;
        const double pull = a.mean / a.stderr_mean; // the true mean is 0
        sum_pull += pull;
        sum_pull2 += pull * pull;
    }
    const double mean_ratio = sum_ratio / seeds;
    const double pull_mean = sum_pull / seeds;
    const double pull_std = std::sqrt(sum_pull2 / seeds - pull_mean * pull_mean);
    // Each estimate has a relative error stderr_error/stderr of about 1/sqrt(2 * 31) = 13 %;
    // the mean over 200 seeds is known to about 1 %, and the blocking bias at the chosen block
    // length (512 samples against a correlation time of 9.5) is about -2 %: 5 % allows both.
    EXPECT_NEAR(mean_ratio, 1.0, 0.05);
    // About 95 % of the estimates lie within two of their own error bars of the truth.
    EXPECT_GE(within, static_cast<std::size_t>(0.90 * seeds));
    // The pull of the mean: 0 +- 0.07 and std 1 +- 0.05 over 200 seeds (plus t-tails).
    EXPECT_NEAR(pull_mean, 0.0, 0.21);
    EXPECT_NEAR(pull_std, 1.0, 0.15);
    RecordProperty("mean_stderr_ratio", std::to_string(mean_ratio));
    RecordProperty("pull_std", std::to_string(pull_std));
}

TEST(BlockAverage, IndependentSamplesGiveTheNaiveError) {
    const std::size_t n = 4096;
    const WindowAverage a = block_average(ar1(n, 0.0, 7));
    EXPECT_NEAR(a.stderr_mean, 1.0 / std::sqrt(static_cast<double>(n)), 3.0 * a.stderr_error);
    EXPECT_NEAR(a.statistical_inefficiency, 1.0, 0.3);
    EXPECT_FALSE(a.too_short);
}

TEST(BlockAverage, StationarySeriesIsRarelyFlaggedAsDrifting) {
    // The trend test's false-alarm rate is trend_alpha = 1 %: 2 of 200 expected; more than 10
    // has a binomial probability below 1e-4 (the seeds are fixed, so this is deterministic).
    std::size_t alarms = 0;
    for (std::size_t seed = 1; seed <= seeds; ++seed) {
        alarms += block_average(ar1(1u << 13, 0.9, 1000 + seed)).drifting ? 1 : 0;
    }
    EXPECT_LE(alarms, 10u);
    RecordProperty("false_alarms_of_200", static_cast<int>(alarms));
}

TEST(BlockAverage, DriftingSeriesIsFlagged) {
    // A linear drift of 1 (unit variance noise) over 8192 samples, r = 0.9: about 8 standard
    // errors of the trend (sqrt(12) stderr_mean = 0.12), flagged essentially always.
    std::size_t flagged = 0;
    const std::size_t n = 1u << 13;
    for (std::size_t seed = 1; seed <= seeds; ++seed) {
        std::vector<double> x = ar1(n, 0.9, 5000 + seed);
        for (std::size_t i = 0; i < n; ++i) {
            x[i] += static_cast<double>(i) / static_cast<double>(n);
        }
        const WindowAverage a = block_average(x);
        flagged += a.drifting ? 1 : 0;
        if (seed == 1) {
            EXPECT_NEAR(a.trend, 1.0, 5.0 * a.trend_stderr);
            EXPECT_FALSE(a.warnings.empty());
        }
    }
    EXPECT_GE(flagged, static_cast<std::size_t>(0.95 * seeds));
}

TEST(BlockAverage, ShortWindowIsFlagged) {
    // 64 samples of a series with correlation time 100: no plateau, no trustworthy error bar.
    const WindowAverage a = block_average(ar1(64, 0.99, 3));
    EXPECT_TRUE(a.too_short);
    EXPECT_FALSE(a.warnings.empty());
    EXPECT_TRUE(block_average(std::vector<double>{2.0}).too_short);
    EXPECT_THROW(block_average(std::vector<double>{}), InputError);
}

TEST(BlockAverage, ConstantSeriesHasZeroErrorAndNoDrift) {
    const WindowAverage a = block_average(std::vector<double>(100, 3.5));
    EXPECT_DOUBLE_EQ(a.mean, 3.5);
    EXPECT_EQ(a.stderr_mean, 0.0);
    EXPECT_FALSE(a.drifting);
}

TEST(BlockAverage, WindowStartsAtTheGivenStrain) {
    std::vector<double> strain;
    std::vector<double> value;
    for (int i = 0; i <= 100; ++i) {
        strain.push_back(0.1 * i);
        value.push_back(i < 50 ? 100.0 : 1.0 + 0.01 * (i % 2));
    }
    const WindowAverage a = average_window(strain, value, 5.0);
    EXPECT_EQ(a.samples, 51u); // strain 5.0 (round-off tolerant) to 10.0
    EXPECT_NEAR(a.mean, 1.0 + 0.01 * 25.0 / 51.0, 1e-12);
    EXPECT_THROW(average_window(strain, std::vector<double>(3), 0.0), InputError);
}
