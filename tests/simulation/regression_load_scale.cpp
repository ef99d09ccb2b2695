// The friction law's load scale F0 = c 6 pi eta d^2 gamma_dot / Gamma: with the
// rate-independent Hertz stiffness, the shear rate Gamma and the factor c = contact.load_scale
// must enter the physics only as c / Gamma, so that every reading of the paper's ambiguous unit
// of F0 is a shift of one curve eta_r(Gamma / c) (docs/design.md section 4 point 5). A dense
// suspension with contacts is stepped 100 times at (c, Gamma) = (8, 80) and (1, 10): both give
// F0 from the one correctly rounded quotient c / Gamma = 0.1, so the runs must agree bit for
// bit (any other use of Gamma would break that). The same run at (1, 80) must differ, or the
// comparison would prove nothing: its contacts carry eight times smaller F0, hence a different
// Brizmer mu.
#include "support/DenseSuspension.hpp"

#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>

namespace fibershear {
namespace {

constexpr int steps = 100;

struct Outcome {
    std::unique_ptr<Model> model;
    double mu_sum = 0.0; ///< mu_avg summed over the steps
    long contact_steps = 0;
};

Outcome run(double shear_rate, const std::string& contact_extra) {
    Outcome out{std::make_unique<Model>(testing::dense_case(shear_rate, contact_extra))};
    testing::squeeze_to_mid_plane(*out.model);
    if (::testing::Test::HasFatalFailure()) {
        return out;
    }
    for (int s = 0; s < steps; ++s) {
        out.model->step();
        out.model->check_stability(s + 1, (s + 1) * 1e-4);
        const InteractionDiagnostics d = out.model->suspension()->interactions().diagnostics();
        out.mu_sum += d.mu_avg;
        out.contact_steps += d.contacts;
    }
    return out;
}

TEST(LoadScale, RunDependsOnGammaAndLoadScaleOnlyThroughTheirRatio) {
    const Outcome scaled = run(80.0, "load_scale = 8\n");
    ASSERT_FALSE(HasFatalFailure());
    const Outcome plain = run(10.0, "");
    const Outcome other = run(80.0, "");
    ASSERT_GT(plain.contact_steps, 0) << "no contact: the load scale was never used";
    std::cout << "contact pair-steps " << plain.contact_steps << ", mean mu "
              << plain.mu_sum / steps << " at Gamma/c = 10, " << other.mu_sum / steps
              << " at Gamma/c = 80\n";

    EXPECT_EQ(scaled.contact_steps, plain.contact_steps);
    EXPECT_EQ(scaled.mu_sum, plain.mu_sum);
    const VectorField& u1 = scaled.model->flow().velocity();
    const VectorField& u2 = plain.model->flow().velocity();
    EXPECT_EQ(testing::first_difference(u1.x, u2.x), -1) << "u";
    EXPECT_EQ(testing::first_difference(u1.y, u2.y), -1) << "v";
    EXPECT_EQ(testing::first_difference(u1.z, u2.z), -1) << "w";
    const testing::PointDifference same = testing::position_difference(
        scaled.model->suspension()->fibers(), plain.model->suspension()->fibers());
    EXPECT_EQ(same.count, 0) << "fiber points differ, by up to " << same.largest << " L";

    // Brizmer's mu falls with the load ratio |F_n| / F0: at Gamma / c = 80 it is lower.
    EXPECT_LT(other.mu_sum, plain.mu_sum);
    const testing::PointDifference moved = testing::position_difference(
        other.model->suspension()->fibers(), plain.model->suspension()->fibers());
    std::cout << "Gamma 80 against 10: " << moved.count << " points differ, by up to "
              << moved.largest << " L\n";
    EXPECT_GT(moved.count, 0) << "the friction load scale changed nothing";
}

} // namespace
} // namespace fibershear
