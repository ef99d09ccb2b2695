#include "rheology/Microstructure.hpp"

#include "core/Error.hpp"

#include <string>

namespace fibershear {

namespace {

/// The mean over all fibers of value(f) (0 for an empty set), summed in parallel.
template <typename Value> double mean_over_fibers(const FiberSet& fibers, const Value& value) {
    const int nf = fibers.count();
    if (nf == 0) {
        return 0.0;
    }
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int f = 0; f < nf; ++f) {
        sum += value(f);
    }
    return sum / nf;
}

} // namespace

double mean_end_to_end(const FiberSet& fibers) {
    return mean_over_fibers(fibers, [&](int f) { return norm(fibers.end_to_end(f)); });
}

double mean_orbit_constant(const FiberSet& fibers, double equivalent_aspect_ratio) {
    return mean_over_fibers(fibers, [&](int f) {
        const Vec3 r = fibers.end_to_end(f);
        const double length = norm(r);
        // A fiber folded onto itself has no end-to-end direction: count it as the neutral
        // C_b = 1/2 (C = 1) rather than dividing by zero.
        return length > 0.0 ? orbit_constant_b(r / length, equivalent_aspect_ratio) : 0.5;
    });
}

} // namespace fibershear
