// Stress identity of docs/design.md section 4 point 3: the bulk fiber stress (stresslet + pair
// virial) gives eta_r = 1 + Sigma^f_xy equal to the wall shear stress minus the Reynolds
// stress column, in a dilute and a dense (phi = 0.15) suspension of fibers along y that the
// shear turns over (their stress rises from 0 as they rotate).
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace fibershear {
namespace {

// Box 1.5^3 L at 24^3 (dx = d = L/16); n x n fibers along y (tilted by about 0.05 toward x,
// jitter 0.02) at the centre height on a square lattice of pitch 1.5/n in x and z.
std::string array_case(int nx, int nz, double tilt_jitter) {
    std::string text = "[domain]\nsize = [1.5, 1.5, 1.5]\ncells = [24, 24, 24]\n"
                       "[time]\ndt = 1e-4\nstrain = 0.3\n";
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double pitch_x = 1.5 / nx;
    const double pitch_z = 1.5 / nz;
    char line[200];
    for (int i = 0; i < nx; ++i) {
        for (int k = 0; k < nz; ++k) {
            std::snprintf(line, sizeof line,
                          "[[fibers.list]]\ncenter = [%.6f, %.6f, %.6f]\n"
                          "direction = [%.6f, 1.0, %.6f]\n",
                          (i + 0.5) * pitch_x, 0.75 + 0.02 * u(rng), (k + 0.5) * pitch_z,
                          0.05 + tilt_jitter * u(rng), tilt_jitter * u(rng));
            text += line;
        }
    }
    return text;
}

struct Identity {
    double eta_r = 0.0;    ///< window mean of 1 + Sigma^f_xy
    double momentum = 0.0; ///< window mean of wall_shear_stress - reynolds_stress
    double pair_xy = 0.0;  ///< window mean of the pair virial's xy part
};

Identity run_identity_text(const std::string& text, double phi_expected, const char* name) {
    Model model(parse_config(text));
    EXPECT_NEAR(model.fiber_volume_fraction(), phi_expected, 0.005);
    Identity id;
    int samples = 0;
    for (long s = 1; s <= 3000; ++s) {
        model.step();
        if (s > 1000 && s % 50 == 0) { // window: strain 0.1 to 0.3
            const Observables o = model.observe();
            id.eta_r += *o.get(Column::eta_r);
            id.momentum += *o.get(Column::wall_shear_stress) - *o.get(Column::reynolds_stress);
            const BulkStress b = model.suspension()->stress();
            id.pair_xy += b.contact(0, 1) + b.lubrication(0, 1);
            ++samples;
        }
    }
    model.check_stability(3000, 0.3);
    id.eta_r /= samples;
    id.momentum /= samples;
    id.pair_xy /= samples;
    std::printf("%s, %ld fibers, phi = %.4f: eta_r = %.5f, wall - Reynolds = %.5f, "
                "pair xy = %.2e\n",
                name, model.fiber_count(), model.fiber_volume_fraction(), id.eta_r, id.momentum,
                id.pair_xy);
    return id;
}

Identity run_identity(int nx, int nz, double tilt_jitter, double phi_expected) {
    return run_identity_text(array_case(nx, nz, tilt_jitter), phi_expected, "array");
}

// Tolerance. In steady state the identity is exact up to the discretisation of the moment;
// here the fiber stress grows (d eta_r / d gamma of about 1.5 (eta_r - 1) over the window), and
// the wall feels it only after the momentum diffuses across the channel, a lag of about
// Re Ly^2 / pi^2 = 0.023: the wall stress trails 1 + Sigma^f_xy by about 3.5% of eta_r - 1
// (2.3% measured in a 2 L channel at strain 0.3). Allowed: 6% of eta_r - 1 plus 1e-5.
void expect_identity(const Identity& id) {
    const double tol = 0.06 * (id.eta_r - 1.0) + 1e-5;
    EXPECT_GT(id.eta_r - 1.0, 0.0);
    EXPECT_NEAR(id.momentum, id.eta_r, tol);
}

TEST(Stress, EtaFromFiberStressEqualsWallStressDilute) {
    expect_identity(run_identity(1, 1, 0.02, 0.0009));
}

TEST(Stress, EtaFromFiberStressEqualsWallStressDense) {
    // 13 x 13 fibers: phi = 169 (pi/4) / 256 / 3.375 = 0.154, surface gaps 0.85 d.
    expect_identity(run_identity(13, 13, 0.02, 0.154));
}

TEST(Stress, EtaFromFiberStressEqualsWallStressDenseLubricated) {
    // 20 x 8 fibers: pitch 0.075 L in x (surface gaps 0.2 d < d/4: every x-neighbour pair is
    // in lubrication range from the start), phi = 160 (pi/4) / 256 / 3.375 = 0.145.
    const Identity id = run_identity(20, 8, 0.004, 0.145);
    expect_identity(id);
    EXPECT_NE(id.pair_xy, 0.0);
}

TEST(Stress, EtaFromFiberStressEqualsWallStressDenseWithContacts) {
    // phi = 0.15 started disordered (random sequential addition within 0.4 rad of x), so that
    // fibers meet from the first steps and the pair virial (contact and lubrication) carries
    // part of the stress: measured 0.3 contacts per fiber at strain 0.3 in the 2 L box of
    // validation_interactions. Measured with the implicit coupling: 165 fibers, eta_r
    // 5.11351 against wall - Reynolds 5.11135, the pair virial 0.061 (1.5 % of eta_r - 1;
    // with the explicit coupling eta_r was 1.268 and the pair virial 0.014): the pair term must
    // be ten times the identity's residual, so that the test sees it.
    const std::string text = "[domain]\nsize = [1.5, 1.5, 1.5]\ncells = [24, 24, 24]\n"
                             "[time]\ndt = 1e-4\nstrain = 0.3\n"
                             "[fibers]\nvolume_fraction = 0.15\nplacement = \"random\"\n"
                             "orientation_spread = 0.4\n";
    const Identity id = run_identity_text(text, 0.15, "random start");
    std::printf("pair share of eta_r - 1: %.3f\n", id.pair_xy / (id.eta_r - 1.0));
    expect_identity(id);
    EXPECT_GT(id.pair_xy, 10.0 * std::abs(id.eta_r - id.momentum));
}

} // namespace
} // namespace fibershear
