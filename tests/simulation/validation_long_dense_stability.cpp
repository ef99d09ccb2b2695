// Dense suspensions at the paper's resolution and dt = 1e-4 with contacts, started disordered
// (the reduced studies' box, 2 x 2.5 x 2 L at 32 x 40 x 32 cells, random sequential addition
// within 0.4 rad of x, seed 1), to strain 3: AR 16 and AR 10 at phi = 0.15 with the implicit
// coupling run without instability and with bounded overlaps; the same AR 10 case with the
// seed's explicit coupling blows up (measured: a fiber driven through the wall guard at
// strain 1.1, exit 3). Everything but the coupling is the same, so the controlled pair
// confirms that the explicit coupling caused the AR 10 blow-ups of the earlier reduced
// studies: thick fibers (d = 1.6 dx, each point q = 0.25 of the local fluid's mass) in
// contact, whose light explicit fibers the contact forces accelerate against their own
// inertia alone. Long: 3 x 30 000 steps of 190 to 480 fibers.
#include "core/Error.hpp"
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace fibershear {
namespace {

std::string dense_case(double aspect_ratio, const char* scheme) {
    return "[flow]\nreynolds = 0.1\n[domain]\nsize = [2.0, 2.5, 2.0]\ncells = [32, 40, 32]\n"
           "[time]\ndt = 1e-4\nstrain = 3.0\n"
           "[fibers]\nvolume_fraction = 0.15\naspect_ratio = " +
           std::to_string(aspect_ratio) +
           "\npoints = 17\nbending_rigidity = 0.07\nseed = 1\nplacement = \"random\"\n"
           "orientation_spread = 0.4\n"
           "[contact]\nshear_rate = 10\nroughness = 0.05\nstiffness = 100\n"
           "[coupling]\nscheme = \"" +
           std::string(scheme) + "\"\n";
}

/// Steps to strain 3 with the stability check every 0.05; the strain where it stopped (3 if
/// it did not) and the largest overlap seen (d).
struct DenseResult {
    double strain = 0.0;
    double max_overlap = 0.0;
    double contacts = 0.0;
};

DenseResult run_dense(double aspect_ratio, const char* scheme) {
    Model model(parse_config(dense_case(aspect_ratio, scheme)));
    DenseResult r;
    const long steps = 30000;
    try {
        for (long n = 1; n <= steps; ++n) {
            model.step();
            const InteractionDiagnostics d = model.suspension()->interactions().diagnostics();
            r.max_overlap = std::max(r.max_overlap, d.max_overlap);
            r.contacts = d.contacts_per_fiber;
            r.strain = 1e-4 * static_cast<double>(n);
            if (n % 500 == 0) {
                model.check_stability(n, r.strain);
            }
        }
    } catch (const InstabilityError& e) {
        std::printf("AR %g, %s: stopped at strain %.3f: %s\n", aspect_ratio, scheme, r.strain,
                    e.what());
        return r;
    }
    std::printf("AR %g, %s: %ld fibers to strain 3, max overlap %.3e d, %.2f contacts per "
                "fiber at the end\n",
                aspect_ratio, scheme, model.fiber_count(), r.max_overlap, r.contacts);
    return r;
}

TEST(DenseStability, ImplicitCouplingRunsAr16AndAr10ToStrain3) {
    for (double ar : {16.0, 10.0}) {
        const DenseResult r = run_dense(ar, "implicit");
        EXPECT_NEAR(r.strain, 3.0, 1e-9) << "AR " << ar;
        EXPECT_GT(r.contacts, 0.1) << "AR " << ar;
        EXPECT_LT(r.max_overlap, 0.05) << "AR " << ar; // as validation_interactions' bound
    }
}

TEST(DenseStability, ExplicitCouplingBlowsUpAtAr10) {
    const DenseResult r = run_dense(10.0, "explicit");
    EXPECT_LT(r.strain, 3.0);
}

} // namespace
} // namespace fibershear
