// The slab-decomposed flow step (src/parallel/DistributedFlow) against the serial
// NavierStokes, on however many ranks mpiexec starts (CTest runs 1, 2 and 3). Every rank builds
// the same whole random initial velocity and body force (same seed) and steps the serial solver
// on the whole field; the distributed flow gets its slabs by scatter_vector from rank 0, and
// each rank compares its slab with the serial field's planes after the steps. The distributed
// step uses the serial step's point kernels in the same order and a solver that is bit-equal to
// the serial one on this machine (tests/parallel/unit_distributed_spectral_solver.cpp), so the
// slabs can differ only by round-off; the tolerance is a relative max difference of 1e-12.
//
// Checks are made on values reduced over all ranks, so every rank takes the same branch and
// meets the same collectives.

#include "fluid/NavierStokes.hpp"
#include "fluid/Operators.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"
#include "parallel/DistributedFlow.hpp"
#include "parallel/MpiEnvironment.hpp"
#include "parallel/MpiTestMain.hpp"
#include "parallel/SlabFields.hpp"

#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

using namespace fibershear;
using fibershear::testing::expect_refused;
using fibershear::testing::max_over_ranks;
using fibershear::testing::on_rank_zero;

namespace {

/// max over all ranks of |slab - whole| on the slab's stored points (global z = z0 + k), over
/// max |whole| (stored points; 1 if the whole field is zero).
template <Location Loc>
double relative_difference(const Field<Loc>& slab, const Field<Loc>& whole, int z0) {
    double difference = 0.0;
    for (int k = 0; k < slab.nk(); ++k) {
        for (int j = 0; j < slab.nj(); ++j) {
            for (int i = 0; i < slab.ni(); ++i) {
                difference = std::max(difference, std::abs(slab(i, j, k) - whole(i, j, z0 + k)));
            }
        }
    }
    double scale = 0.0;
    for (int k = 0; k < whole.nk(); ++k) {
        for (int j = 0; j < whole.nj(); ++j) {
            for (int i = 0; i < whole.ni(); ++i) {
                scale = std::max(scale, std::abs(whole(i, j, k)));
            }
        }
    }
    return max_over_ranks(difference) / (scale > 0.0 ? scale : 1.0);
}

/// The largest relative_difference of u, v, w and p, each printed on rank 0 under `label`.
double flow_difference(const DistributedFlow& flow, const NavierStokes& serial,
                       const std::string& label) {
    const int z0 = flow.z_begin();
    const double du = relative_difference(flow.velocity().x, serial.velocity().x, z0);
    const double dv = relative_difference(flow.velocity().y, serial.velocity().y, z0);
    const double dw = relative_difference(flow.velocity().z, serial.velocity().z, z0);
    const double dp = relative_difference(flow.pressure(), serial.pressure(), z0);
    if (on_rank_zero()) {
        std::printf("  %s: relative max difference u %.2e, v %.2e, w %.2e, p %.2e\n", label.c_str(),
                    du, dv, dw, dp);
    }
    return std::max({du, dv, dw, dp});
}

/// Every stored point of f set to offset(j) + amplitude * uniform(-1, 1), x fastest.
template <Location Loc, class Offset>
void fill_random(Field<Loc>& f, std::mt19937_64& rng, double amplitude, Offset&& offset) {
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = 0; j < f.nj(); ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                f(i, j, k) = offset(j) + amplitude * uniform(rng);
            }
        }
    }
}

/// A Couette flow perturbed by 0.3 U_wall times random numbers on every face (not divergence
/// free: the first projection makes it so) and a random body force of amplitude 1, the same
/// on every rank, given to both solvers (the distributed one by scatter from rank 0).
void set_perturbed(NavierStokes& serial, DistributedFlow& flow, unsigned seed) {
    std::mt19937_64 rng(seed);
    const StaggeredGrid& grid = serial.grid();
    const double half = serial.wall_velocity();
    VectorField& u = serial.velocity();
    fill_random(u.x, rng, 0.3 * half,
                [&](int j) { return grid.coordinate(Location::FaceX, 1, j) - half; });
    fill_random(u.y, rng, 0.3 * half, [](int) { return 0.0; });
    fill_random(u.z, rng, 0.3 * half, [](int) { return 0.0; });
    VectorField& f = serial.body_force();
    fill_random(f.x, rng, 1.0, [](int) { return 0.0; });
    fill_random(f.y, rng, 1.0, [](int) { return 0.0; });
    fill_random(f.z, rng, 1.0, [](int) { return 0.0; });
    serial.pressure().fill(0.0);
    serial.reset_history();
    const bool root = on_rank_zero();
    scatter_vector(root ? &serial.velocity() : nullptr, flow.velocity(), flow.decomposition(),
                   flow.communicator());
    scatter_vector(root ? &serial.body_force() : nullptr, flow.body_force(), flow.decomposition(),
                   flow.communicator());
    flow.pressure().fill(0.0);
    flow.reset_history();
}

/// 20 steps of the perturbed flow at `reynolds`, both solvers; returns the largest relative
/// slab difference of u, v, w, p, and checks the diagnostics on the way.
double stepped_difference(const StaggeredGrid& grid, double reynolds, unsigned seed) {
    const double dt = NavierStokes::max_stable_dt(grid, 0.2);
    NavierStokes serial(grid, reynolds, dt);
    DistributedFlow flow(grid, reynolds, dt, MPI_COMM_WORLD);
    set_perturbed(serial, flow, seed);
    // The diagnostics of the same (not divergence-free) field: the max reductions give the
    // serial value exactly; the wall sum is added in another order.
    EXPECT_EQ(flow.max_divergence(), serial.max_divergence());
    EXPECT_EQ(flow.cfl(), serial.cfl());
    EXPECT_NEAR(flow.wall_shear_stress(), serial.wall_shear_stress(),
                1e-13 * std::abs(serial.wall_shear_stress()));
    for (int n = 0; n < 20; ++n) {
        serial.step();
        flow.step();
    }
    const std::string label = std::to_string(grid.nx()) + " x " + std::to_string(grid.ny()) +
                              " x " + std::to_string(grid.nz()) +
                              ", Re = " + std::to_string(reynolds) + ", 20 steps";
    const double difference = flow_difference(flow, serial, label);
    const double tau_s = serial.wall_shear_stress();
    const double tau_d = flow.wall_shear_stress();
    const double div_s = serial.max_divergence();
    const double div_d = flow.max_divergence();
    const double cfl_s = serial.cfl();
    const double cfl_d = flow.cfl();
    if (on_rank_zero()) {
        std::printf("    wall shear stress %.15f vs %.15f (relative %.2e); max divergence "
                    "%.2e vs %.2e; cfl relative %.2e\n",
                    tau_d, tau_s, std::abs(tau_d - tau_s) / std::abs(tau_s), div_d, div_s,
                    std::abs(cfl_d - cfl_s) / cfl_s);
    }
    EXPECT_NEAR(tau_d, tau_s, 1e-12 * std::abs(tau_s));
    EXPECT_NEAR(cfl_d, cfl_s, 1e-12 * cfl_s);
    EXPECT_LT(div_s, 1e-12);
    EXPECT_LT(div_d, 1e-12);
    EXPECT_NEAR(div_d, div_s, 1e-13);
    EXPECT_EQ(flow.step_count(), serial.step_count());
    EXPECT_DOUBLE_EQ(flow.time(), serial.time());
    return difference;
}

/// max over the whole storage (ghosts included) of |a - b|.
template <Location Loc> double storage_difference(const Field<Loc>& a, const Field<Loc>& b) {
    double d = 0.0;
    for (std::size_t n = 0; n < a.size(); ++n) {
        d = std::max(d, std::abs(a.data()[n] - b.data()[n]));
    }
    return d;
}

} // namespace

TEST(DistributedFlow, CouetteFlowStaysCouette) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    DistributedFlow flow(grid, 10.0, NavierStokes::max_stable_dt(grid, 0.2), MPI_COMM_WORLD);
    for (int n = 0; n < 20; ++n) {
        flow.step();
    }
    const double half = flow.wall_velocity();
    double error = 0.0;
    const VectorField& u = flow.velocity();
    for (int k = 0; k < flow.local_nz(); ++k) {
        for (int j = 0; j < grid.ny(); ++j) {
            const double y = grid.coordinate(Location::FaceX, 1, j);
            for (int i = 0; i < grid.nx(); ++i) {
                error =
                    std::max({error, std::abs(u.x(i, j, k) - (y - half)), std::abs(u.y(i, j, k)),
                              std::abs(u.z(i, j, k)), std::abs(flow.pressure()(i, j, k))});
            }
        }
    }
    const double relative = max_over_ranks(error) / half;
    const double tau = flow.wall_shear_stress();
    const double divergence = flow.max_divergence();
    if (on_rank_zero()) {
        std::printf("  Couette after 20 steps: max |u - (y - Ly/2)|, |v|, |w|, |p| over Ly/2 "
                    "%.2e; wall shear stress - 1 = %.2e; max divergence %.2e\n",
                    relative, tau - 1.0, divergence);
    }
    EXPECT_LT(relative, 1e-13);
    EXPECT_NEAR(tau, 1.0, 1e-12);
    EXPECT_LT(divergence, 1e-13);
}

TEST(DistributedFlow, EqualsSerialOn12x10x9) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    EXPECT_LT(stepped_difference(grid, 0.1, 11), 1e-12);
    EXPECT_LT(stepped_difference(grid, 10.0, 12), 1e-12);
}

TEST(DistributedFlow, EqualsSerialOn16x12x16) {
    const StaggeredGrid grid(16, 12, 16, 1.0 / 16.0);
    EXPECT_LT(stepped_difference(grid, 0.1, 21), 1e-12);
    EXPECT_LT(stepped_difference(grid, 10.0, 22), 1e-12);
}

TEST(DistributedFlow, EqualsSerialWithOneZPlanePerRankOnThreeRanks) {
    // nz = 3: on 3 ranks every slab is one plane, its own first and last, so each stencil in z
    // reads both neighbours' planes.
    const StaggeredGrid grid(8, 6, 3, 0.125);
    EXPECT_LT(stepped_difference(grid, 10.0, 51), 1e-12);
}

TEST(DistributedFlow, ResultDoesNotDependOnTheThreadCount) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    const double dt = NavierStokes::max_stable_dt(grid, 0.2);
    const int saved = omp_get_max_threads();
    VectorField velocity[2];
    CenterField pressure[2];
    double tau[2] = {0.0, 0.0};
    const int threads[2] = {1, 3};
    for (int run = 0; run < 2; ++run) {
        omp_set_num_threads(threads[run]);
        NavierStokes serial(grid, 10.0, dt);
        DistributedFlow flow(grid, 10.0, dt, MPI_COMM_WORLD);
        set_perturbed(serial, flow, 31);
        for (int n = 0; n < 10; ++n) {
            flow.step();
        }
        velocity[run] = flow.velocity();
        pressure[run] = flow.pressure();
        tau[run] = flow.wall_shear_stress();
    }
    omp_set_num_threads(saved);
    const double d = std::max({storage_difference(velocity[0].x, velocity[1].x),
                               storage_difference(velocity[0].y, velocity[1].y),
                               storage_difference(velocity[0].z, velocity[1].z),
                               storage_difference(pressure[0], pressure[1])});
    EXPECT_EQ(max_over_ranks(d), 0.0);
    EXPECT_EQ(tau[0], tau[1]);
}

TEST(SlabFields, ScatterHaloAndGatherRoundTrip) {
    const StaggeredGrid grid(7, 5, 9, 0.2);
    const int ranks = comm_size(MPI_COMM_WORLD);
    const SlabDecomposition d(grid.nx(), grid.nz(), ranks, comm_rank(MPI_COMM_WORLD));
    const StaggeredGrid local(grid.nx(), grid.ny(), d.z_slab().count, grid.dx());
    // A whole field with every storage value distinct, its z ghosts periodic copies.
    FaceYField whole(grid);
    for (std::size_t n = 0; n < whole.size(); ++n) {
        whole.data()[n] = 1.0 + static_cast<double>(n);
    }
    const long plane = whole.stride_k();
    std::copy_n(whole.data() + plane * grid.nz(), plane, whole.data());
    std::copy_n(whole.data() + plane, plane, whole.data() + plane * (grid.nz() + 1));
    FaceYField slab(local);
    scatter_field(on_rank_zero() ? &whole : nullptr, slab, d, MPI_COMM_WORLD);
    // Every plane of the slab, the two z ghost planes included, is the whole field's plane
    // z_begin + k (periodic), with its x and y ghost rows.
    double error = 0.0;
    for (int k = -1; k <= slab.nk(); ++k) {
        const int kg = (d.z_slab().begin + k + grid.nz()) % grid.nz();
        for (long n = 0; n < plane; ++n) {
            error = std::max(error, std::abs(slab.data()[slab.index(-1, -1, k) + n] -
                                             whole.data()[whole.index(-1, -1, kg) + n]));
        }
    }
    EXPECT_EQ(max_over_ranks(error), 0.0);
    FaceYField back(grid);
    gather_field(slab, on_rank_zero() ? &back : nullptr, d, MPI_COMM_WORLD);
    const double gathered = on_rank_zero() ? storage_difference(back, whole) : 0.0;
    EXPECT_EQ(max_over_ranks(gathered), 0.0);
}

TEST(DistributedFlow, GatheredVelocityEqualsSerial) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    const double dt = NavierStokes::max_stable_dt(grid, 0.2);
    NavierStokes serial(grid, 10.0, dt);
    DistributedFlow flow(grid, 10.0, dt, MPI_COMM_WORLD);
    set_perturbed(serial, flow, 41);
    for (int n = 0; n < 5; ++n) {
        serial.step();
        flow.step();
    }
    VectorField whole(grid);
    CenterField p(grid);
    const bool root = on_rank_zero();
    gather_vector(flow.velocity(), root ? &whole : nullptr, flow.decomposition(),
                  flow.communicator());
    gather_field(flow.pressure(), root ? &p : nullptr, flow.decomposition(), flow.communicator());
    // The whole storage, ghosts included: the gathered planes carry their x and y ghosts and
    // gather_slabs sets the z ghosts as the serial solver's fill_ghosts does.
    double d = 0.0;
    double scale = 0.0;
    if (root) {
        d = std::max({storage_difference(whole.x, serial.velocity().x),
                      storage_difference(whole.y, serial.velocity().y),
                      storage_difference(whole.z, serial.velocity().z),
                      storage_difference(p, serial.pressure())});
        scale = std::max({max_abs(serial.velocity().x), max_abs(serial.velocity().z),
                          max_abs(serial.pressure())});
        std::printf("  gathered after 5 steps: relative max difference %.2e\n", d / scale);
    }
    EXPECT_LT(max_over_ranks(root ? d / scale : 0.0), 1e-12);
}

TEST(DistributedFlow, RefusesMoreRanksThanZCells) {
    const int ranks = comm_size(MPI_COMM_WORLD);
    if (ranks < 2) {
        GTEST_SKIP() << "needs 2 or more ranks";
    }
    const StaggeredGrid grid(12, 4, ranks - 1, 0.1); // one z cell too few
    const std::string message =
        expect_refused([&] { const DistributedFlow flow(grid, 1.0, 0.01, MPI_COMM_WORLD); },
                       {"DistributedFlow: " + std::to_string(ranks) + " ranks",
                        "P <= min(nz, nx/2 + 1) = " + std::to_string(ranks - 1)},
                       std::to_string(ranks) + " ranks for nz = " + std::to_string(ranks - 1));
    if (on_rank_zero()) {
        std::printf("  refused: %s\n", message.c_str());
    }
}
