// The cost model of `fibershear check` (simulation/CostModel.hpp): its scaling with the
// steps, the cells and the fibers, and its distance from costs measured on the development
// machine (docs/performance.md, "Cost model"), which it must stay within 30 % of.
#include "simulation/CostModel.hpp"

#include "io/Config.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <string>
#include <tuple>
#include <utility>

namespace fibershear {
namespace {

/// The built-in default case (AR 16, 17 points, dt 1e-4, implicit) in another box.
Parameters default_case_in(const char* size, const char* cells, double phi, double strain) {
    return parse_config(default_case_toml(),
                        {std::string("domain.size=") + size, std::string("domain.cells=") + cells,
                         "fibers.volume_fraction=" + std::to_string(phi),
                         "time.strain=" + std::to_string(strain)});
}

/// The reduced studies' box at phi 0.10, strain 20.
Parameters reduced_base() {
    return default_case_in("[2.0,2.5,2.0]", "[32,40,32]", 0.10, 20.0);
}

TEST(CostModel, ScalesWithStepsCellsAndFibers) {
    const Parameters base = reduced_base();
    const CostEstimate e = estimate_cost(base);
    Parameters p = base;
    p.time.dt = 0.5e-4;
    EXPECT_DOUBLE_EQ(estimate_cost(p).core_seconds, 2.0 * e.core_seconds);
    EXPECT_DOUBLE_EQ(estimate_cost(p).seconds_per_step, e.seconds_per_step);
    p = base;
    p.time.strain = 40.0;
    EXPECT_DOUBLE_EQ(estimate_cost(p).core_seconds, 2.0 * e.core_seconds);
    EXPECT_DOUBLE_EQ(e.seconds_per_strain, e.seconds_per_step * 1e4);

    // Flow only: the cost per cell alone, linear in the cells.
    const CostConstants k;
    p = base;
    p.fibers.volume_fraction = 0.0;
    EXPECT_NEAR(estimate_cost(p).seconds_per_step, k.per_cell * 40960.0, 1e-15);
    // The fibers: points at c_p, segments at a cost that grows with phi.
    const double fibers = static_cast<double>(requested_fiber_count(base));
    const double phi = fibers * base.fibers.section() / base.domain.volume();
    EXPECT_NEAR(e.seconds_per_step,
                k.per_cell * 40960.0 + k.per_point_implicit * 17.0 * fibers +
                    k.per_segment_per_phi * phi * 16.0 * fibers,
                1e-12);
    // Fiber sub-steps: each beyond the first a fiber solve per point and the interactions
    // again; the flow and the transfers once per step.
    p = base;
    p.coupling.substeps = 4;
    EXPECT_NEAR(
        estimate_cost(p).seconds_per_step - e.seconds_per_step,
        3.0 * (k.per_point_substep * 17.0 * fibers + k.per_segment_per_phi * phi * 16.0 * fibers),
        1e-12);
    p = base;
    p.coupling.scheme = CouplingScheme::explicit_;
    EXPECT_GT(estimate_cost(p).seconds_per_step, e.seconds_per_step);
    // The cost per cell: the reduced grid's up to its 40960 cells, the paper's from its
    // 819200 on, log-linear between (the geometric mean of the two grids gets the mean).
    EXPECT_EQ(cost_per_cell(1000.0), k.per_cell);
    EXPECT_EQ(cost_per_cell(40960.0), k.per_cell);
    EXPECT_EQ(cost_per_cell(819200.0), k.per_cell_large);
    EXPECT_EQ(cost_per_cell(1e8), k.per_cell_large);
    EXPECT_NEAR(cost_per_cell(std::sqrt(40960.0 * 819200.0)), 0.5 * (k.per_cell + k.per_cell_large),
                1e-20);
    // Twice the threads: 2^0.58 = 1.50 times faster (the paper's size, 85.0 / 56.7 ms).
    EXPECT_NEAR(e.wall_seconds(1) / e.wall_seconds(2), 1.4948, 1e-3);
}

TEST(CostModel, WithinThirtyPercentOfTheMeasuredCosts) {
    // Measured on the development machine with the release build, one thread per run, two
    // runs at a time (docs/performance.md, "Cost model"): whole study runs of 30 strain units
    // from an isotropic start (results/prediction/, log.txt "s in all"), in seconds per strain
    // unit. The reduced base at phi 0.10, AR 16 (constant mu 0.5, prediction/friction):
    // 902 s;
    EXPECT_NEAR(estimate_cost(reduced_base()).seconds_per_strain / (902.0 / 30.0), 1.0, 0.30);
    // the volume-fraction study's AR 12 and 10 points in 2 fiber sub-steps
    // (prediction/volume_fraction_substeps): AR 12 at phi 0.15 (1052 s) and 0.25 (1802 s),
    // AR 10 at phi 0.24 (1273 s).
    for (const auto& [ar, phi, seconds] :
         {std::tuple{12, 0.15, 1052.0}, {12, 0.25, 1802.0}, {10, 0.24, 1273.0}}) {
        const Parameters p = parse_config(default_case_toml(),
                                          {"domain.size=[2.0,2.5,2.0]", "domain.cells=[32,40,32]",
                                           "fibers.aspect_ratio=" + std::to_string(ar),
                                           "fibers.volume_fraction=" + std::to_string(phi),
                                           "coupling.substeps=2", "time.strain=30"});
        EXPECT_NEAR(estimate_cost(p).core_seconds / seconds, 1.0, 0.30) << ar << " " << phi;
    }
    // fiber sub-steps: the reduced base from its start at phi 0.10 and 0.15, dt 3e-4 in 3
    // sub-steps against dt 1e-4, 0.3 strain units on a quiet machine with this build (the
    // batched fiber solve; docs/performance.md, "Cost model"): 2.97 s against 6.70 s at
    // phi 0.10, 5.06 s against 9.97 s at phi 0.15. The model's share of the flow and the
    // transfers against the fiber solve and the interactions gives the ratio within 15 %.
    for (const auto& [phi, measured] :
         {std::pair{0.10, 2.97 / 6.70}, std::pair{0.15, 5.06 / 9.97}}) {
        Parameters one = default_case_in("[2.0,2.5,2.0]", "[32,40,32]", phi, 10.0);
        Parameters three = one;
        three.time.dt = 3e-4;
        three.coupling.substeps = 3;
        EXPECT_NEAR(estimate_cost(three).seconds_per_strain /
                        estimate_cost(one).seconds_per_strain / measured,
                    1.0, 0.15)
            << phi;
    }
    // the paper's size, phi 0.15, lattice start: bench_step's whole step on one thread,
    // 85.0 ms implicit and 92.9 ms explicit (docs/performance.md, "The paper's size, native
    // build"), and the flow alone, bench_fluid's 30.1 ms (docs/performance.md, "The flow step
    // against its FFT floor").
    Parameters paper = default_case_in("[5.0,8.0,5.0]", "[80,128,80]", 0.15, 1.0);
    EXPECT_NEAR(estimate_cost(paper).seconds_per_step / 0.0850, 1.0, 0.30);
    Parameters flow = paper;
    flow.fibers.volume_fraction = 0.0;
    EXPECT_NEAR(estimate_cost(flow).seconds_per_step / 0.0301, 1.0, 0.30);
    paper.coupling.scheme = CouplingScheme::explicit_;
    EXPECT_NEAR(estimate_cost(paper).seconds_per_step / 0.0929, 1.0, 0.30);
}

} // namespace
} // namespace fibershear
