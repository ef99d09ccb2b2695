// A dilute suspension in the full Model step: 50 random fibers (AR 16, 17 points, B~ = 0.07)
// at phi = 0.02 in plane Couette flow, with the paper's dx = ds = L/16 and dt = 1e-4, for a
// strain of 0.2 (2000 steps).
//  - The run finishes without instability (Model::check_stability after every step: finite
//    fields, CFL, stretch, overlaps).
//  - Inextensibility: the largest relative segment-length error stays below 1e-3 at every
//    step. The tension equation's penalty term (Huang, Shin and Sung 2007) keeps the error at
//    the level of the per-step drift, of order (dt |grad U| )^2 ~ 1e-8 in a unit shear; 1e-3 is
//    the bound asked of the coupling, far above that and far below the 0.1 the stability check
//    uses.
//  - Momentum: the coupling force is the only exchange between fibers and fluid, so every step
//    (a) the force spread to the grid, summed over all faces times dx^3, equals the net force
//    the fibers exert on the fluid, sum_p w_p F_p (ImmersedFibers::net_coupling_force; the
//    implicit scheme's body force carries the last step's, its increment goes into u*), and
//    (b) that equals minus the net force on the fibers, sum_p w_p (-F_p), recomputed here from
//    the per-point coupling forces and weights. The three-point kernel's weights sum to one in
//    each direction (Roma, Peskin and Berger 1999) and no point is within 1.5 dx of a wall,
//    so no spread force is lost: both sides agree to the round-off of summing a few 1e4
//    terms, bounded by 1e-11 times the sum of |w_p F_p| (about 1e3 times the unit round-off,
//    the sums run over up to 1e4 terms of both signs).
#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iostream>

namespace fibershear {
namespace {

Parameters dilute_case() {
    // V = 2.125 x 1.8125 x 2 = 7.703 L^3: n = round(0.02 V / ((pi/4) / 16^2)) = 50.
    return parse_config("[flow]\nreynolds = 0.1\n"
                        "[domain]\nsize = [2.125, 1.8125, 2.0]\ncells = [34, 29, 32]\n"
                        "[time]\ndt = 1e-4\nstrain = 0.2\n"
                        "[fibers]\nvolume_fraction = 0.02\naspect_ratio = 16\npoints = 17\n"
                        "bending_rigidity = 0.07\nseed = 11\n"
                        "[contact]\nshear_rate = 10\nroughness = 0.05\n"
                        "friction = \"load-dependent\"\nstiffness = 100\n");
}

template <Location Loc> double field_sum(const Field<Loc>& f) {
    double s = 0.0;
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = 0; j < f.nj(); ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                s += f(i, j, k);
            }
        }
    }
    return s;
}

class DiluteFibers : public ::testing::TestWithParam<CouplingScheme> {};

TEST_P(DiluteFibers, ShortRunIsStableInextensibleAndConservesMomentum) {
    Parameters params = dilute_case();
    params.coupling.scheme = GetParam();
    const bool implicit = params.coupling.scheme == CouplingScheme::implicit;
    Model model(params);
    ASSERT_NE(model.suspension(), nullptr);
    ASSERT_EQ(model.fiber_count(), 50);
    EXPECT_NEAR(model.fiber_volume_fraction(), 0.02, 2e-4);

    const double dt = params.time.dt;
    const long steps = std::lround(params.time.strain / dt);
    const double cell_volume = std::pow(model.grid().dx(), 3);
    const Suspension& suspension = *model.suspension();
    const FiberSet& fibers = suspension.fibers();
    const std::vector<double>& weight = suspension.immersed().point_weights();

    Vec3 previous_net = suspension.immersed().net_coupling_force(); // F^0 = 0
    double worst_stretch = 0.0;
    double worst_momentum = 0.0; // largest residual relative to sum |w F|
    double largest_net = 0.0;
    long forced_steps = 0;
    long largest_net_step = 0;
    double largest_scale = 0.0;
    for (long s = 1; s <= steps; ++s) {
        model.step();
        ASSERT_NO_THROW(model.check_stability(s, static_cast<double>(s) * dt)) << "step " << s;
        const double stretch = suspension.inextensibility_error();
        worst_stretch = std::max(worst_stretch, stretch);
        ASSERT_LT(stretch, 1e-3) << "step " << s;

        const Vec3 net = suspension.immersed().net_coupling_force();
        const VectorField& g = model.flow().body_force();
        const Vec3 on_grid{field_sum(g.x) * cell_volume, field_sum(g.y) * cell_volume,
                           field_sum(g.z) * cell_volume};
        // The implicit scheme gives the fluid F^(n-1) (the last step's net force) in the
        // predictor's body force and the increment straight into u* after it (its transfer:
        // tests/coupling/unit_immersed_fibers.cpp); the explicit one F^n in the body force.
        const Vec3 spread = implicit ? previous_net : net;
        previous_net = net;
        Vec3 on_fibers{};
        double scale = 0.0;
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            const Vec3 wf = weight[q] * fibers.coupling_force.get(q);
            scale += norm(wf);
            if (implicit) {
                // A massless fiber passes on to the fluid exactly the forces from outside it
                // (interactions; the rotational couples carry no net force): tension and
                // bending sum to zero, so the fluid's gain is what the interactions put in.
                on_fibers -=
                    weight[q] * (fibers.interaction_force.get(q) + fibers.rotation_force.get(q));
                scale += norm(weight[q] * fibers.interaction_force.get(q));
            } else {
                on_fibers = on_fibers - wf; // the fiber feels -F (docs/design.md section 4 point 2)
            }
        }
        // The rotlets of the rotational coupling carry no net force, but their round-off
        // does reach the grid sum: their force scale is |N| / dx.
        double rotlet_scale = 0.0;
        for (std::size_t q = 0; q < fibers.total_points(); ++q) {
            rotlet_scale += norm(fibers.coupling_torque.get(q)) / model.grid().dx();
        }
        // Step 1 starts every fiber at the interpolated fluid velocity (exact for the linear
        // Couette profile): with the explicit scheme F = 0, and with it the fibers' residual
        // is exactly zero.
        forced_steps += scale > 0.0 ? 1 : 0;
        const double tol = 1e-11 * (scale + rotlet_scale);
        const double r_grid = norm(on_grid - spread);
        const double r_fibers = norm(on_fibers + net);
        ASSERT_LE(r_grid, tol) << "step " << s << ": spread " << on_grid.x << ", " << on_grid.y
                               << ", " << on_grid.z << " vs net " << net.x << ", " << net.y << ", "
                               << net.z;
        ASSERT_LE(r_fibers, tol) << "step " << s;
        worst_momentum =
            std::max(worst_momentum, std::max(r_grid, r_fibers) / (scale + rotlet_scale));
        if (norm(net) > largest_net) {
            largest_net = norm(net);
            largest_net_step = s;
        }
        largest_scale = std::max(largest_scale, scale);
    }
    // The momentum check must have seen coupling forces (all steps after the first).
    EXPECT_GE(forced_steps, steps - 1);
    const Observables o = model.observe();
    std::cout << "steps " << steps << ", worst stretch " << worst_stretch
              << ", worst momentum residual / sum|wF| " << worst_momentum
              << ", largest |net coupling force| " << largest_net << " at step " << largest_net_step
              << " (largest sum |w F| " << largest_scale << "), last |net| "
              << norm(suspension.immersed().net_coupling_force()) << ", eta_r "
              << *o.get(Column::eta_r) << "\n";
}

INSTANTIATE_TEST_SUITE_P(Schemes, DiluteFibers,
                         ::testing::Values(CouplingScheme::implicit, CouplingScheme::explicit_),
                         [](const ::testing::TestParamInfo<CouplingScheme>& scheme) {
                             return scheme.param == CouplingScheme::implicit ? "Implicit"
                                                                             : "Explicit";
                         });

} // namespace
} // namespace fibershear
