#include "simulation/CostModel.hpp"

#include "io/Config.hpp"

#include <cmath>

namespace fibershear {

double CostEstimate::wall_seconds(int threads, const CostConstants& k) const {
    return core_seconds /
           std::pow(static_cast<double>(threads < 1 ? 1 : threads), k.thread_exponent);
}

double cost_per_cell(double cells, const CostConstants& k) {
    if (cells <= k.small_grid) {
        return k.per_cell;
    }
    if (cells >= k.large_grid) {
        return k.per_cell_large;
    }
    const double t = std::log(cells / k.small_grid) / std::log(k.large_grid / k.small_grid);
    return k.per_cell + t * (k.per_cell_large - k.per_cell);
}

CostEstimate estimate_cost(const Parameters& p, const CostConstants& k) {
    const auto& c = p.domain.cells;
    const double cells = static_cast<double>(c[0]) * c[1] * c[2];
    const double fibers = static_cast<double>(requested_fiber_count(p));
    const double points = fibers * p.fibers.points;
    const double segments = fibers * (p.fibers.points - 1);
    const double phi = fibers * p.fibers.section() / p.domain.volume();
    const double per_point =
        p.coupling.scheme == CouplingScheme::implicit ? k.per_point_implicit : k.per_point_explicit;
    CostEstimate e;
    const double substeps = p.coupling.substeps;
    e.seconds_per_step = cost_per_cell(cells, k) * cells + per_point * points +
                         (substeps - 1.0) * k.per_point_substep * points +
                         substeps * k.per_segment_per_phi * phi * segments;
    e.seconds_per_strain = e.seconds_per_step / p.time.dt;
    e.core_seconds = e.seconds_per_strain * p.time.strain;
    return e;
}

} // namespace fibershear
