// Schedules, the step count of a run, and the placeholder averages (simulation module).
#include "simulation/Schedule.hpp"
#include "simulation/Simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace fibershear {
namespace {

/// Steps (1..n) at which a schedule fires when stepped with `dt`.
std::vector<long> firings(Schedule s, double dt, long n, double wall_per_step = 0.0) {
    std::vector<long> out;
    Clock clock;
    clock.dt = dt;
    for (long step = 1; step <= n; ++step) {
        clock.step = step;
        const double wall = wall_per_step * static_cast<double>(step);
        if (s.due(clock, wall)) {
            out.push_back(step);
            s.fired(clock, wall);
        }
    }
    return out;
}

TEST(Schedule, EveryStepsFiresOnMultiples) {
    EXPECT_EQ(firings(Schedule::every_steps(3), 0.1, 10), (std::vector<long>{3, 6, 9}));
}

TEST(Schedule, EveryStrainFiresOnMultiplesDespiteRoundOff) {
    // 0.1 is not representable: step * 0.001 misses k * 0.1 by a few ulps either way; every
    // multiple must still fire at exactly its step, not one step late.
    EXPECT_EQ(firings(Schedule::every_strain(0.1), 0.001, 1000),
              (std::vector<long>{100, 200, 300, 400, 500, 600, 700, 800, 900, 1000}));
}

TEST(Schedule, EveryStrainFiresOncePastAnIntervalShorterThanTheStep) {
    // Interval 0.25, dt 0.1: the first step at or past 0.25, 0.5, 0.75, 1.0.
    EXPECT_EQ(firings(Schedule::every_strain(0.25), 0.1, 10), (std::vector<long>{3, 5, 8, 10}));
    // Interval below dt: every step, never twice.
    EXPECT_EQ(firings(Schedule::every_strain(0.01), 0.1, 4), (std::vector<long>{1, 2, 3, 4}));
}

TEST(Schedule, WallIntervalCountsFromTheLastFiring) {
    // 0.4 s per step, every 1 s: at 1.2 s (step 3), then 2.4 s (step 6), 3.6 s (step 9).
    EXPECT_EQ(firings(Schedule::every_wall_seconds(1.0), 0.1, 10, 0.4),
              (std::vector<long>{3, 6, 9}));
    EXPECT_TRUE(firings(Schedule::never(), 0.1, 10).empty());
}

TEST(Simulation, StepsReachTheStrain) {
    EXPECT_EQ(Simulation::steps_for(1.0, 1e-4), 10000);
    EXPECT_EQ(Simulation::steps_for(0.3, 0.1), 3); // 0.3/0.1 = 2.9999999999999996
    EXPECT_EQ(Simulation::steps_for(1.0, 0.3), 4); // past the end, never short of it
}

} // namespace
} // namespace fibershear
