// A dense suspension (phi = 0.15, AR 16, the paper's dx = ds = L/16 and dt = 1e-4) stepped
// 100 times with one and with two threads: the velocity, the pressure and the fiber positions
// must agree bit for bit.
//
// Why bitwise and not "to round-off": every threaded loop of the step is written to be
// independent of the thread count (fluid: one FFTW plan per plane, each plane done by one
// thread; spreading: points read in a fixed bucket order; interactions: pairs swept in cell
// order and summed in a fixed order; fiber solves: one fiber per iteration). A single
// reordered sum would differ in the last bit, and in a dense run a last-bit difference does
// not stay small: contacts switch on at slightly different steps and the dynamics is chaotic,
// so after 100 steps a round-off seed grows to differences no tolerance could separate from a
// real bug. Requiring identity is the only test that is both strict and stable.
#include "support/DenseSuspension.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cstddef>
#include <iostream>
#include <memory>

namespace fibershear {
namespace {

using testing::dense_case;
using testing::first_difference;
using testing::squeeze_to_mid_plane;

constexpr int steps = 100;

std::unique_ptr<Model> run(int threads, long& pairs_seen, long& contact_steps) {
    omp_set_num_threads(threads);
    auto model = std::make_unique<Model>(dense_case());
    squeeze_to_mid_plane(*model);
    if (::testing::Test::HasFatalFailure()) {
        return model;
    }
    for (int s = 0; s < steps; ++s) {
        model->step();
        model->check_stability(s + 1, (s + 1) * 1e-4);
        for (const PairForce& pair : model->suspension()->interactions().pairs()) {
            ++pairs_seen;
            contact_steps += pair.in_contact ? 1 : 0;
        }
    }
    return model;
}

TEST(ThreadCount, DenseSuspensionIsBitwiseIndependentOfThreads) {
    long pairs1 = 0, contacts1 = 0, pairs2 = 0, contacts2 = 0;
    const auto one = run(1, pairs1, contacts1);
    ASSERT_FALSE(HasFatalFailure());
    const auto two = run(2, pairs2, contacts2);
    ASSERT_NE(one->suspension(), nullptr);
    ASSERT_EQ(one->fiber_count(), two->fiber_count());
    EXPECT_NEAR(one->fiber_volume_fraction(), 0.15, 0.005);
    // The run must exercise the interactions, or it proves nothing about their loops.
    EXPECT_GT(pairs1, 0);
    EXPECT_GT(contacts1, 0);
    std::cout << "fibers " << one->fiber_count() << ", pair-steps " << pairs1
              << ", contact pair-steps " << contacts1 << "\n";
    EXPECT_EQ(pairs1, pairs2);
    EXPECT_EQ(contacts1, contacts2);

    const VectorField& u1 = one->flow().velocity();
    const VectorField& u2 = two->flow().velocity();
    EXPECT_EQ(first_difference(u1.x, u2.x), -1) << "u";
    EXPECT_EQ(first_difference(u1.y, u2.y), -1) << "v";
    EXPECT_EQ(first_difference(u1.z, u2.z), -1) << "w";
    EXPECT_EQ(first_difference(one->flow().pressure(), two->flow().pressure()), -1) << "p";

    const testing::PointDifference moved =
        testing::position_difference(one->suspension()->fibers(), two->suspension()->fibers());
    EXPECT_EQ(moved.count, 0) << "fiber points differ, by up to " << moved.largest << " L";
}

} // namespace
} // namespace fibershear
