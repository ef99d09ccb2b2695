#pragma once
/// \file Averaging.hpp
/// Steady-state averages of a time series (docs/design.md section 6, summary.json "averages";
/// docs/rheology.md): the mean over a window, its standard error by Flyvbjerg-Petersen
/// blocking (J. Chem. Phys. 91, 461, 1989) with the block length chosen by the criterion of
/// Lee, Kusnetsov and Needs (Phys. Rev. E 83, 066706, 2011), and two warnings: the window is
/// too short for a trustworthy error bar, or the series still drifts (a trend test on the
/// block means).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace fibershear {

/// Settings of block_average.
struct AveragingOptions {
    /// Fewer blocks than this at the chosen block length: the error bar is not trustworthy
    /// (its own relative error is 1/sqrt(2 (blocks - 1)), 24 % at 10 blocks).
    std::size_t min_blocks = 10;
    /// Two-sided significance of the trend test: its false-alarm rate on a stationary series.
    double trend_alpha = 0.01;
};

/// One level of the blocking transformation.
struct BlockingLevel {
    std::size_t block_length = 1; ///< samples per block, 2^level
    std::size_t blocks = 0;       ///< number of blocks at this level
    double stderr_mean = 0.0;     ///< standard error of the mean estimated at this level
    double stderr_error = 0.0;    ///< its own standard error, stderr / sqrt(2 (blocks - 1))
};

/// The average of a window of a time series.
struct WindowAverage {
    double mean = 0.0;            ///< mean of all samples of the window
    double stderr_mean = 0.0;     ///< standard error of the mean (chosen blocking level)
    double stderr_error = 0.0;    ///< uncertainty of stderr_mean
    std::size_t samples = 0;      ///< samples in the window
    std::size_t block_length = 0; ///< samples per block at the chosen level
    std::size_t blocks = 0;       ///< blocks at the chosen level
    /// Statistical inefficiency s = n stderr^2 / var = 1 + 2 sum_k rho_k (twice the integrated
    /// autocorrelation time, in samples): 1 for independent samples, (1 + r)/(1 - r) for AR(1).
    double statistical_inefficiency = 1.0;
    double trend = 0.0;         ///< linear-fit change of the series over the whole window
    double trend_stderr = 0.0;  ///< its standard error from the block means
    double trend_p_value = 1.0; ///< two-sided p-value of trend = 0 (Student t, blocks - 2 dof)
    bool plateau_found = false; ///< the block-length criterion was met at some level
    bool too_short = false;     ///< fewer than min_blocks blocks, or no plateau
    bool drifting = false;      ///< trend_p_value < trend_alpha
    std::vector<BlockingLevel> levels; ///< every blocking level, for diagnostics
    std::vector<std::string> warnings; ///< human-readable reasons for too_short / drifting
};

/// Mean and blocked standard error of `series` (equally spaced samples). Throws InputError for
/// an empty series; a single sample gives stderr 0 with too_short set.
WindowAverage block_average(std::span<const double> series, const AveragingOptions& options = {});

/// block_average over the samples with strain >= `from` (the averaging window from
/// time.average_from to the end). `strain` and `values` have the same length.
WindowAverage average_window(std::span<const double> strain, std::span<const double> values,
                             double from, const AveragingOptions& options = {});

} // namespace fibershear
