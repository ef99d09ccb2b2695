#include "rheology/Averaging.hpp"

#include "core/Error.hpp"

#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace fibershear {

namespace {

double mean_of(std::span<const double> x) {
    double sum = 0.0;
    for (double v : x) {
        sum += v;
    }
    return sum / static_cast<double>(x.size());
}

/// Standard error of the mean of `x` treating its entries as independent.
double naive_stderr(std::span<const double> x) {
    const std::size_t n = x.size();
    if (n < 2) {
        return 0.0;
    }
    const double m = mean_of(x);
    double ss = 0.0;
    for (double v : x) {
        ss += (v - m) * (v - m);
    }
    return std::sqrt(ss / (static_cast<double>(n) * static_cast<double>(n - 1)));
}

__attribute__((format(printf, 1, 2))) std::string format(const char* fmt, ...) {
    char buffer[320];
    std::va_list args;
    va_start(args, fmt);
    std::vsnprintf(buffer, sizeof buffer, fmt, args);
    va_end(args);
    return buffer;
}

/// Ordinary least-squares slope of y against its index and the slope's standard error.
void linear_trend(std::span<const double> y, double& slope, double& slope_stderr) {
    const std::size_t n = y.size();
    const double t_mean = 0.5 * static_cast<double>(n - 1);
    const double y_mean = mean_of(y);
    double stt = 0.0;
    double sty = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) - t_mean;
        stt += t * t;
        sty += t * (y[i] - y_mean);
    }
    slope = sty / stt;
    double ss = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double r = y[i] - y_mean - slope * (static_cast<double>(i) - t_mean);
        ss += r * r;
    }
    slope_stderr = std::sqrt(ss / static_cast<double>(n - 2) / stt);
}

} // namespace

WindowAverage block_average(std::span<const double> series, const AveragingOptions& options) {
    if (series.empty()) {
        throw InputError("averaging: the averaging window holds no samples");
    }
    WindowAverage out;
    out.samples = series.size();
    out.mean = mean_of(series);
    if (series.size() < 2) {
        out.too_short = true;
        out.warnings.push_back("averaging window holds a single sample: no error bar");
        return out;
    }

    // Blocking transformation: each level averages neighbouring pairs of the previous one
    // (an odd last entry is dropped); the variance of the mean estimated from the blocks rises
    // with the block length until blocks are longer than the correlation time, then plateaus.
    std::vector<double> blocks(series.begin(), series.end());
    std::vector<std::vector<double>> block_means; // block values kept for the trend test
    std::size_t block_length = 1;
    while (blocks.size() >= 2) {
        BlockingLevel level;
        level.block_length = block_length;
        level.blocks = blocks.size();
        level.stderr_mean = naive_stderr(blocks);
        level.stderr_error =
            level.stderr_mean / std::sqrt(2.0 * static_cast<double>(level.blocks - 1));
        out.levels.push_back(level);
        block_means.push_back(blocks);
        std::vector<double> next(blocks.size() / 2);
        for (std::size_t i = 0; i < next.size(); ++i) {
            next[i] = 0.5 * (blocks[2 * i] + blocks[2 * i + 1]);
        }
        blocks = std::move(next);
        block_length *= 2;
    }

    // Lee, Kusnetsov and Needs (2011), eq. (14): the smallest block length B with
    // B^3 > 2 n (sigma_B / sigma_1)^4 balances the bias of short blocks against the noise of few.
    const double n = static_cast<double>(series.size());
    const double sigma0 = out.levels.front().stderr_mean;
    std::size_t chosen = out.levels.size();
    if (sigma0 > 0.0) {
        for (std::size_t k = 0; k < out.levels.size(); ++k) {
            const double b = static_cast<double>(out.levels[k].block_length);
            const double ratio = out.levels[k].stderr_mean / sigma0;
            if (b * b * b > 2.0 * n * ratio * ratio * ratio * ratio) {
                chosen = k;
                break;
            }
        }
    } else {
        chosen = 0; // a constant series: the error is exactly zero at every level
    }
    out.plateau_found = chosen < out.levels.size();
    if (!out.plateau_found) {
        // No plateau: take the largest estimate among levels with at least 4 blocks (or the
        // last level), the conservative choice, and say so.
        chosen = 0;
        for (std::size_t k = 0; k < out.levels.size(); ++k) {
            if (out.levels[k].blocks >= 4 &&
                out.levels[k].stderr_mean > out.levels[chosen].stderr_mean) {
                chosen = k;
            }
        }
    }
    const BlockingLevel& level = out.levels[chosen];
    out.stderr_mean = level.stderr_mean;
    out.stderr_error = level.stderr_error;
    out.block_length = level.block_length;
    out.blocks = level.blocks;
    const double naive_variance = sigma0 * sigma0;
    out.statistical_inefficiency =
        naive_variance > 0.0 ? (out.stderr_mean * out.stderr_mean) / naive_variance : 1.0;

    if (!out.plateau_found) {
        out.too_short = true;
        out.warnings.push_back(format(
            "the standard error does not plateau: the window (%.0f samples) is too short for "
            "the correlation time; the error bar %.3g is a lower bound",
            n, out.stderr_mean));
    } else if (out.blocks < options.min_blocks) {
        out.too_short = true;
        out.warnings.push_back(
            format("only %.0f blocks of %.0f samples in the averaging window (want >= %.0f): the "
                   "error bar is uncertain",
                   static_cast<double>(out.blocks), static_cast<double>(out.block_length),
                   static_cast<double>(options.min_blocks)));
    }

    // Trend test on the (nearly independent) block means of the chosen level.
    const std::vector<double>& means = block_means[chosen];
    if (means.size() >= 4 && out.stderr_mean > 0.0) {
        double slope = 0.0;
        double slope_stderr = 0.0;
        linear_trend(means, slope, slope_stderr);
        const double span = static_cast<double>(means.size());
        out.trend = slope * span;
        out.trend_stderr = slope_stderr * span;
        const double t = slope_stderr > 0.0 ? std::abs(slope / slope_stderr) : 0.0;
        out.trend_p_value = 2.0 * gsl_cdf_tdist_Q(t, static_cast<double>(means.size() - 2));
        out.drifting = out.trend_p_value < options.trend_alpha;
        if (out.drifting) {
            out.warnings.push_back(
                format("the series still drifts: change over the window %.3g +- %.3g "
                       "(p = %.2g): not yet steady",
                       out.trend, out.trend_stderr, out.trend_p_value));
        }
    }
    return out;
}

WindowAverage average_window(std::span<const double> strain, std::span<const double> values,
                             double from, const AveragingOptions& options) {
    if (strain.size() != values.size()) {
        throw InputError("averaging: strain and value columns differ in length");
    }
    // Output strains are sums of floating-point intervals: allow round-off at the window edge.
    const double tolerance = 1e-9 * std::max(1.0, std::abs(from));
    std::size_t first = 0;
    while (first < strain.size() && strain[first] < from - tolerance) {
        ++first;
    }
    return block_average(values.subspan(first), options);
}

} // namespace fibershear
