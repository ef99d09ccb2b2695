// Fiber-fiber interactions in real flow (issue 4, "What it must show"): two fibers crossing at
// right angles that the shear drives together do not pass through each other, and their one
// contact is one pair record.
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace fibershear {
namespace {

// Box 2 x 1 x 1.5 L at dx = L/16 (= d at AR 16, = ds). Fiber 0 along x, its axis 0.4 d above
// mid-channel (it moves at +0.4 d gamma_dot L); fiber 1 along z, 0.4 d below (at -0.4 d), just
// beyond fiber 0's right end: axis distance from that end 0.0673 L, a surface gap of
// 0.077 d > h_r. The shear closes the 0.045 L gap in x at 0.8 d per unit strain; from then on
// fiber 0's end rides onto fiber 1 and fiber 0 lies across it. Their axes are 0.8 d apart in y,
// so passing through would need an overlap of at least 0.2 d + h_r.
const char* const crossing_case = R"(
[domain]
size = [2.0, 1.0, 1.5]
cells = [32, 16, 24]
[time]
dt = 1e-4
strain = 2.5
[[fibers.list]]
center = [0.7, 0.525, 0.75]
direction = [1.0, 0.0, 0.0]
[[fibers.list]]
center = [1.245, 0.475, 0.75]
direction = [0.0, 0.0, 1.0]
)";

TEST(Interactions, CrossedFibersDrivenTogetherDoNotPassThrough) {
    Model model(parse_config(crossing_case));
    ASSERT_EQ(model.fiber_count(), 2);
    const Suspension& s = *model.suspension();
    const double d = 1.0 / 16.0;
    const long steps = 25000; // strain 2.5
    double max_overlap = 0.0; // in d
    double max_normal = 0.0;
    std::size_t max_records = 0;
    long contact_steps = 0;
    for (long n = 1; n <= steps; ++n) {
        model.step();
        const auto& pairs = s.interactions().pairs();
        max_records = std::max(max_records, pairs.size());
        for (const PairForce& p : pairs) {
            max_overlap = std::max(max_overlap, p.overlap);
            max_normal = std::max(max_normal, p.normal_force);
            contact_steps += p.in_contact ? 1 : 0;
        }
        if (n % 5000 == 0) {
            model.check_stability(n, 1e-4 * static_cast<double>(n));
        }
    }
    const FiberSet& f = s.fibers();
    const double end_x = f.position.get(f.index(0, f.points_per_fiber() - 1))[0];
    const double cross_x = f.center(1)[0];
    std::printf("crossing: max overlap %.2e d, max |F_n| %.3g, contact in %ld of %ld steps, "
                "fiber 0's end %.4f L past fiber 1\n",
                max_overlap, max_normal, contact_steps, steps, end_x - cross_x);
    // The contact must have happened (else the test proves nothing) ...
    EXPECT_GT(contact_steps, steps / 2);
    EXPECT_GT(max_normal, 0.0);
    // ... and been one contact: one record for the pair at every step (a kinked node once gave
    // two minima 1e-4 segments apart, each carrying the full force).
    EXPECT_EQ(max_records, 1u);
    // Fiber 0 now lies across fiber 1 (its end beyond fiber 1's axis by more than d), with its
    // axis still above: had it passed through, the overlap would have exceeded 0.2 d. K = 100
    // holds the measured overlap at 6e-4 d; 1e-2 d is 16 times that and 20 times below 0.2 d.
    EXPECT_GT(end_x - cross_x, d);
    EXPECT_LT(max_overlap, 1e-2);
    EXPECT_GT(f.center(0)[1], f.center(1)[1]);
}

} // namespace
} // namespace fibershear
