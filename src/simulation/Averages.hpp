#pragma once
/// \file Averages.hpp
/// Mean and standard error of a time series over the averaging window.
///
/// PLACEHOLDER (issue 5, item 4): a plain mean and the naive standard error s / sqrt(n) that
/// ignores the correlation between successive rows, so it underestimates the error of a
/// correlated series. The rheology module's block averaging replaces naive_average; callers
/// use only this one function.

#include <cmath>
#include <limits>
#include <vector>

namespace fibershear {

/// Mean and standard error of a sample; stderr is NaN (null in JSON) below two samples, both
/// are NaN for an empty sample.
struct Average {
    double mean = std::numeric_limits<double>::quiet_NaN();
    double stderr_of_mean = std::numeric_limits<double>::quiet_NaN();
    long samples = 0;
};

/// Plain mean and naive standard error (see the file comment).
inline Average naive_average(const std::vector<double>& x) {
    Average a;
    a.samples = static_cast<long>(x.size());
    if (x.empty()) {
        return a;
    }
    double sum = 0.0;
    for (const double v : x) {
        sum += v;
    }
    a.mean = sum / static_cast<double>(x.size());
    if (x.size() < 2) {
        return a;
    }
    double squares = 0.0;
    for (const double v : x) {
        squares += (v - a.mean) * (v - a.mean);
    }
    const double n = static_cast<double>(x.size());
    a.stderr_of_mean = std::sqrt(squares / (n - 1.0) / n);
    return a;
}

} // namespace fibershear
