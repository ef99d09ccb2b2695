// Fiber-fiber interactions in real flow: two fibers crossing at
// right angles that the shear drives together do not pass through each other at K = 100 (one
// pair record for their one contact) and do with the paper's literal stiffness; a dense
// phi = 0.15 run with contacts stays stable, off the walls and with small overlaps at K = 100,
// and overlaps deeply with the paper's stiffness; two parallel fibers squeezed by the shear
// approach more slowly once inside the lubrication range, smoothly, and separate.
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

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
    // Fiber 0's end rode over fiber 1 (beyond its axis in x), with fiber 0's axis still
    // above: had it passed through, the overlap would have exceeded 0.2 d. K = 100 holds the
    // measured overlap at 3.2e-3 d with the implicit coupling (6e-4 d with the explicit one,
    // whose fibers are pushed apart against their own inertia only); 1e-2 d is 3 times that
    // and 20 times below 0.2 d. With the implicit coupling both fibers move against the
    // fluid's resistance, so fiber 0's end clears fiber 1 by less (measured 0.0096 L; 0.07 L
    // with the explicit coupling) and the contact ends at strain 2.4.
    EXPECT_GT(end_x - cross_x, 0.0);
    EXPECT_GT(end_x - cross_x, 0.1 * d);
    EXPECT_LT(max_overlap, 1e-2);
    EXPECT_GT(f.center(0)[1], f.center(1)[1]);
}

TEST(Interactions, CrossedFibersPassThroughWithThePapersLiteralStiffness) {
    // The evidence for the default contact.stiffness (docs/design.md 4.5): the same collision with
    // the literal Hertz law F_n = F0 (|delta|/L)^1.5, F0 = 24/(Gamma Re) = 24 fiber force units
    // at Gamma = 10. K = 100 needs |delta| = 9e-4 d for the ~57 units the collision brings;
    // the literal law needs |delta| of order L: nothing stops the fibers.
    Parameters p = parse_config(std::string(crossing_case) +
                                "[contact]\nstiffness = \"paper\"\n[limits]\nmax_overlap = 100\n");
    Model model(p);
    const Suspension& s = *model.suspension();
    double max_overlap = 0.0;
    for (long n = 1; n <= 15000; ++n) {
        model.step();
        for (const PairForce& pair : s.interactions().pairs()) {
            max_overlap = std::max(max_overlap, pair.overlap);
        }
    }
    model.check_stability(15000, 1.5);
    const FiberSet& f = s.fibers();
    std::printf("crossing, literal stiffness: max overlap %.3f d, centre y offset %.4f d\n",
                max_overlap, (f.center(0)[1] - f.center(1)[1]) * 16.0);
    // Fiber 0's end meets fiber 1 0.8 d above its axis: an overlap of 0.2 d + h_r = 0.25 d
    // means the end has sunk to the height of fiber 1's axis. Measured 0.218 d (K = 100:
    // 9e-4 d); 0.15 d, 170 times the K = 100 overlap, says the end went most of the way in.
    EXPECT_GT(max_overlap, 0.15);
}

/// A dense run: phi = 0.15, AR = 16, 2 x 2 x 2 L at 32^3, dt = 1e-4, strain 0.3, started
/// disordered (fibers.placement = "random" within 0.4 rad of x: the lattice start stays
/// nearly aligned and has no contact for several strain units). Returns the largest overlap
/// (d), the contacts per fiber at the end, the smallest wall distance (L) over all steps.
struct DenseRun {
    double max_overlap = 0.0;
    double contacts = 0.0;
    double min_wall = 1e300;
    long fibers = 0;
};

DenseRun dense_run(const std::string& contact) {
    Model model(parse_config("[domain]\nsize = [2.0, 2.0, 2.0]\ncells = [32, 32, 32]\n"
                             "[time]\ndt = 1e-4\nstrain = 0.3\n"
                             "[fibers]\nvolume_fraction = 0.15\nplacement = \"random\"\n"
                             "orientation_spread = 0.4\n" +
                             contact));
    const Suspension& s = *model.suspension();
    EXPECT_NEAR(model.fiber_volume_fraction(), 0.15, 1e-3);
    DenseRun r;
    r.fibers = model.fiber_count();
    for (long n = 1; n <= 3000; ++n) {
        model.step();
        const InteractionDiagnostics d = s.interactions().diagnostics();
        r.max_overlap = std::max(r.max_overlap, d.max_overlap);
        r.min_wall = std::min(r.min_wall, d.min_wall_distance);
        r.contacts = d.contacts_per_fiber;
        if (n % 500 == 0) {
            EXPECT_NO_THROW(model.check_stability(n, 1e-4 * static_cast<double>(n)));
        }
    }
    return r;
}

TEST(Interactions, DenseRunStaysStableWithContactsAndSmallOverlaps) {
    // Default contact law (K = 100). Measured: 0.30 contacts per fiber at strain 0.3, max
    // overlap over every step 1.9e-2 d (brief peaks: the output samples every 0.05 strain
    // see 4e-3 to 5e-3 d), min wall distance 0.125 L > 1.5 dx. The bound 0.05 d is 2.6 times
    // that and a fourteenth of what the paper's literal law gives in the same run (below).
    const DenseRun r = dense_run("");
    std::printf("dense run, K = 100: %ld fibers, max overlap %.2e d, contacts per fiber %.3f "
                "at strain 0.3, min wall distance %.4f L\n",
                r.fibers, r.max_overlap, r.contacts, r.min_wall);
    EXPECT_GT(r.contacts, 0.1);
    EXPECT_GT(r.max_overlap, 0.0);
    EXPECT_LT(r.max_overlap, 0.05);
    EXPECT_GT(r.min_wall, 1.5 / 16.0);
}

TEST(Interactions, DenseRunWithThePapersLiteralStiffnessOverlapsDeeply) {
    // contact.stiffness = "paper" (F_n = F0 (|delta|/L)^1.5) with the overlap stop raised:
    // the same run, the evidence for the default (docs/interactions.md). Measured with the
    // explicit coupling: overlaps grow with strain, 0.71 d at strain 0.3 (0.89 d at 0.5):
    // fibers go through each other, 37 times the K = 100 overlap. With the implicit coupling
    // the fibers move against the fluid's full resistance and close in more slowly: 0.19 d
    // at strain 0.3, still ten times the K = 100 overlap; 0.1 d is five times its bound.
    const DenseRun r = dense_run("[contact]\nstiffness = \"paper\"\n[limits]\nmax_overlap = 10\n");
    std::printf("dense run, paper stiffness: max overlap %.3f d, contacts per fiber %.3f, "
                "min wall distance %.4f L\n",
                r.max_overlap, r.contacts, r.min_wall);
    EXPECT_GT(r.max_overlap, 0.1);
    EXPECT_GT(r.min_wall, 1.5 / 16.0);
}

} // namespace
} // namespace fibershear

namespace fibershear {
namespace {

/// Surface gap h of two fibers along z (axis distance of their centres minus d), in d, with
/// lubrication on or off, every 500 steps up to strain 1. The shear squeezes them: fiber 0
/// upstream-above, fiber 1 downstream-below, on the compressional axis (45 degrees).
std::vector<double> squeeze_gaps(bool lubrication, const char* scheme = "implicit") {
    const double d = 1.0 / 16.0;
    const double cx = 0.6 * d;  // half the centre offset along x
    const double cy = 0.55 * d; // half the offset along y: kinematically the gap closes to 0.1 d
    char text[600];
    std::snprintf(text, sizeof text,
                  "[domain]\nsize = [1.5, 1.0, 1.5]\ncells = [24, 16, 24]\n"
                  "[time]\ndt = 1e-4\nstrain = 1.0\n[lubrication]\nenabled = %s\n"
                  "[coupling]\nscheme = \"%s\"\n"
                  "[[fibers.list]]\ncenter = [%.6f, %.6f, 0.75]\ndirection = [0, 0, 1]\n"
                  "[[fibers.list]]\ncenter = [%.6f, %.6f, 0.75]\ndirection = [0, 0, 1]\n",
                  lubrication ? "true" : "false", scheme, 0.75 - cx, 0.5 + cy, 0.75 + cx, 0.5 - cy);
    Model model(parse_config(text));
    const FiberSet& f = model.suspension()->fibers();
    std::vector<double> gaps;
    for (long n = 1; n <= 14000; ++n) {
        model.step();
        if (n % 500 == 0) {
            const Vec3 r = f.center(0) - f.center(1);
            gaps.push_back((std::sqrt(r[0] * r[0] + r[1] * r[1]) - d) / d);
        }
    }
    return gaps;
}

TEST(Interactions, LubricationBarelySlowsTheApproachWithTheImplicitCoupling) {
    // The same squeeze with the default implicit coupling: the massless fibers pass the
    // lubrication forces to the fluid, where the two fibers' kernels (1.1 dx apart) overlap
    // and the equal and opposite forces largely cancel. Measured minimum gap 0.1050 d with
    // lubrication against 0.1000 d without (0.146 against 0.100 with the explicit coupling,
    // below): the correction acts, in the right direction, but weakly (a known limitation,
    // docs/interactions.md).
    const std::vector<double> with = squeeze_gaps(true);
    const std::vector<double> without = squeeze_gaps(false);
    const double min_with = *std::min_element(with.begin(), with.end());
    const double min_without = *std::min_element(without.begin(), without.end());
    EXPECT_GT(min_with, min_without + 0.003);
    EXPECT_LT(min_with, min_without + 0.02);
}

TEST(Interactions, FlowSqueezedParallelFibersApproachSlowerWithLubrication) {
    // The explicit coupling, whose light fibers answer the lubrication force with their own
    // inertia: the law's effect in flow.
    // Two fibers along z, offset 1.2 d in x and 1.1 d in y (gap 0.63 d): the shear brings them
    // together and past each other; without any interaction force the gap would close to
    // 0.1 d. The lubrication correction acts only below h = d/4; the IBM's own resistance acts
    // at every gap. Measured (strain 1.4): identical runs until the gap reaches d/4 (strain
    // 0.55), then a minimum gap of 0.146 d with lubrication against 0.100 d without.
    const std::vector<double> with = squeeze_gaps(true, "explicit");
    const std::vector<double> without = squeeze_gaps(false, "explicit");
    std::size_t closest = 0;
    for (std::size_t k = 0; k < with.size(); ++k) {
        std::printf("strain %.2f gap/d with %.4f without %.4f\n", 0.05 * static_cast<double>(k + 1),
                    with[k], without[k]);
        if (with[k] < with[closest]) {
            closest = k;
        }
        // Beyond the lubrication range the two runs are the same run (to round-off).
        if (without[k] > 0.26 && (k == 0 || without[k - 1] > 0.26)) {
            EXPECT_NEAR(with[k], without[k], 1e-9) << k;
        }
    }
    const double min_without = *std::min_element(without.begin(), without.end());
    // Inside it, lubrication slows the approach: a minimum gap larger by 0.046 d (0.02 d
    // required), still above the roughness (no contact), ...
    EXPECT_GT(with[closest], min_without + 0.02);
    EXPECT_GT(with[closest], 0.05);
    // ... smoothly (the gap falls monotonically to its minimum and grows after it: no bounce),
    // and the fibers separate afterwards.
    for (std::size_t k = 1; k < with.size(); ++k) {
        if (k <= closest) {
            EXPECT_LT(with[k], with[k - 1]) << k;
        } else {
            EXPECT_GT(with[k], with[k - 1]) << k;
        }
    }
    EXPECT_GT(with.back(), with[closest] + 0.03);
}

} // namespace
} // namespace fibershear
