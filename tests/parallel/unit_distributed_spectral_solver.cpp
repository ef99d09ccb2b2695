// The slab-decomposed FFT-tridiagonal solver (src/parallel) against the serial SpectralSolver
// and against an exact discrete solution, on however many ranks mpiexec starts (CTest runs 1,
// 2 and 3). Every rank builds the whole random right-hand side (same seed), solves it with the
// serial solver, and compares its own z-slab of the distributed solution with the serial one.
// The two make the same transforms (one 2-D r2c plan there, 1-D r2c and c2c plans here) and
// the same tridiagonal arithmetic term by term, so they can differ only by the transforms'
// round-off, amplified by at most the condition number of the y systems. With Debian 12's
// FFTW 3.3.10 the difference is exactly 0 (the 2-D plan does the same row and column
// transforms); the tolerance, 1e-12 relative, leaves room for an FFTW that plans otherwise.
//
// Checks are made on values reduced over all ranks (so every rank takes the same branch and
// meets the same collectives); main() also fails every rank if any rank failed.

#include "fluid/SpectralSolver.hpp"
#include "parallel/DistributedSpectralSolver.hpp"
#include "parallel/MpiEnvironment.hpp"
#include "parallel/MpiTestMain.hpp"
#include "parallel/SlabDecomposition.hpp"

#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace fibershear;
using fibershear::testing::expect_refused;
using fibershear::testing::max_over_ranks;
using fibershear::testing::on_rank_zero;

namespace {

const char* name(BoundaryKind kind) {
    switch (kind) {
    case BoundaryKind::NeumannCenter:
        return "NeumannCenter";
    case BoundaryKind::DirichletGhost:
        return "DirichletGhost";
    case BoundaryKind::DirichletFace:
        return "DirichletFace";
    }
    return "?";
}

constexpr BoundaryKind all_kinds[] = {BoundaryKind::NeumannCenter, BoundaryKind::DirichletGhost,
                                      BoundaryKind::DirichletFace};

/// Calls cell(i, p, k) for every unknown of np planes of nz x nx cells, x fastest.
template <class Cell> void for_each_cell(int np, int nz, int nx, Cell&& cell) {
    for (int p = 0; p < np; ++p) {
        for (int k = 0; k < nz; ++k) {
            for (int i = 0; i < nx; ++i) {
                cell(i, p, k);
            }
        }
    }
}

/// One (a, b) of the tests: a Crank-Nicolson Helmholtz problem, b = dt/(2 Re) of order dx^2,
/// and the pressure Poisson problem as NavierStokes solves it (a = 0, b = -1).
struct Coefficients {
    double a;
    double b;
};
std::vector<Coefficients> coefficients(double dx) {
    return {{1.0, 0.3 * dx * dx}, {0.0, -1.0}};
}

/// max |phi_distributed - phi_serial| over all ranks' slabs / max |phi_serial|, for a random
/// rhs (zero sum when a = 0), solved by `distributed` and by a serial solver of the same grid.
double relative_difference(const StaggeredGrid& grid, DistributedSpectralSolver& distributed,
                           BoundaryKind kind, double a, double b, unsigned seed) {
    SpectralSolver serial(grid);
    const int np = serial.planes(kind);
    const int nx = grid.nx();
    const int nz = grid.nz();
    FftwBuffer whole = serial.make_buffer(kind);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    double sum = 0.0;
    for_each_cell(np, nz, nx, [&](int i, int p, int k) {
        const double r = uniform(rng);
        whole[serial.plane_index(i, p, k)] = r;
        sum += r;
    });
    if (a == 0.0) {
        const double mean = sum / (static_cast<double>(np) * nz * nx);
        for_each_cell(np, nz, nx,
                      [&](int i, int p, int k) { whole[serial.plane_index(i, p, k)] -= mean; });
    }
    FftwBuffer local = distributed.make_buffer(kind);
    const int z0 = distributed.z_begin();
    for_each_cell(np, distributed.local_nz(), nx, [&](int i, int p, int k) {
        local[distributed.plane_index(i, p, k)] = whole[serial.plane_index(i, p, z0 + k)];
    });
    serial.solve_in_place(kind, a, b, whole.get());
    distributed.solve_in_place(kind, a, b, local.get());
    double difference = 0.0;
    double scale = 0.0;
    for_each_cell(np, nz, nx, [&](int i, int p, int k) {
        const double s = whole[serial.plane_index(i, p, k)];
        scale = std::max(scale, std::abs(s));
        if (k >= z0 && k < z0 + distributed.local_nz()) {
            const double d = local[distributed.plane_index(i, p, k - z0)];
            difference = std::max(difference, std::abs(d - s));
        }
    });
    return max_over_ranks(difference) / scale;
}

void expect_equal_to_serial(const StaggeredGrid& grid) {
    DistributedSpectralSolver distributed(grid, MPI_COMM_WORLD);
    unsigned seed = 1;
    // One solver for every kind and coefficient, in turn: the plane count changes between
    // kinds, and a solve must leave nothing behind that the next one sees.
    for (BoundaryKind kind : all_kinds) {
        for (const Coefficients& c : coefficients(grid.dx())) {
            SCOPED_TRACE(std::string(name(kind)) + " a = " + std::to_string(c.a) +
                         " b = " + std::to_string(c.b));
            const double difference =
                relative_difference(grid, distributed, kind, c.a, c.b, seed++);
            EXPECT_LT(difference, 1e-12);
            if (on_rank_zero()) {
                std::printf("  %d x %d x %d, %s, a = %g, b = %g: relative difference %.2e\n",
                            grid.nx(), grid.ny(), grid.nz(), name(kind), c.a, c.b, difference);
            }
        }
    }
}

/// Modified wavenumber of DFT index m of an n-point periodic second difference, computed here
/// from the discrete operator, not taken from the solver.
double discrete_eigenvalue(int m, int n, double dx) {
    // (cos(t + d) - 2 cos t + cos(t - d)) / dx^2 = (2 cos d - 2) cos t / dx^2.
    return (2.0 * std::cos(2.0 * std::numbers::pi * m / n) - 2.0) / (dx * dx);
}

} // namespace

TEST(SlabDecomposition, SplitIsBalancedAndCoversEveryIndexOnce) {
    for (int n = 1; n <= 40; ++n) {
        for (int parts = 1; parts <= n; ++parts) {
            std::vector<int> owners(static_cast<std::size_t>(n), 0);
            int next = 0;
            for (int part = 0; part < parts; ++part) {
                const IndexRange r = split_evenly(n, parts, part);
                EXPECT_EQ(r.begin, next) << n << " on " << parts;
                EXPECT_EQ(r.count, n / parts + (part < n % parts ? 1 : 0)) << n << " on " << parts;
                for (int i = r.begin; i < r.end(); ++i) {
                    ++owners[static_cast<std::size_t>(i)];
                }
                next = r.end();
            }
            EXPECT_EQ(next, n);
            for (int o : owners) {
                EXPECT_EQ(o, 1) << n << " on " << parts;
            }
        }
    }
    // The two splits of a real grid, 12 x 9 cells on 4 ranks: z 9 = 3 + 2 + 2 + 2,
    // kx 0..6: 7 = 2 + 2 + 2 + 1.
    const int z_counts[] = {3, 2, 2, 2};
    const int kx_counts[] = {2, 2, 2, 1};
    for (int r = 0; r < 4; ++r) {
        const SlabDecomposition d(12, 9, 4, r);
        EXPECT_EQ(d.modes_x(), 7);
        EXPECT_EQ(d.z_slab().count, z_counts[r]);
        EXPECT_EQ(d.kx_slab().count, kx_counts[r]);
        EXPECT_EQ(d.z_slab(3).end(), 9);
        EXPECT_EQ(d.kx_slab(3).end(), 7);
    }
}

TEST(SlabDecomposition, RefusesMoreRanksThanZCellsOrKxModes) {
    EXPECT_EQ(SlabDecomposition::max_ranks(32, 5), 5);
    EXPECT_EQ(SlabDecomposition::max_ranks(4, 9), 3);
    EXPECT_NO_THROW(SlabDecomposition(32, 5, 5, 4));
    expect_refused([] { const SlabDecomposition refused(32, 5, 6, 0); },
                   {"P <= min(nz, nx/2 + 1) = 5"}, "6 ranks for nz = 5");
    expect_refused([] { const SlabDecomposition refused(4, 9, 4, 0); },
                   {"P <= min(nz, nx/2 + 1) = 3"}, "4 ranks for nx/2 + 1 = 3");
    EXPECT_THROW(SlabDecomposition(12, 9, 2, 2), std::invalid_argument);
}

TEST(DistributedSpectralSolver, RefusesMoreRanksThanZCells) {
    const int ranks = comm_size(MPI_COMM_WORLD);
    if (ranks < 2) {
        GTEST_SKIP() << "needs 2 or more ranks";
    }
    const StaggeredGrid grid(12, 4, ranks - 1, 0.1); // one z cell too few
    expect_refused([&] { const DistributedSpectralSolver solver(grid, MPI_COMM_WORLD); },
                   {"P <= min(nz, nx/2 + 1) = " + std::to_string(ranks - 1)},
                   std::to_string(ranks) + " ranks for nz = " + std::to_string(ranks - 1));
}

TEST(DistributedSpectralSolver, EqualsSerialOnASmallOddGrid) {
    // nz = 9: odd, split 5 + 4 on 2 ranks; nx = 12: 7 kx modes (4 + 3), with a Nyquist mode.
    expect_equal_to_serial(StaggeredGrid(12, 10, 9, 0.1));
}

TEST(DistributedSpectralSolver, EqualsSerialOnAnOddNx) {
    // nx = 9: no Nyquist mode, 5 kx modes; nz = 15.
    expect_equal_to_serial(StaggeredGrid(9, 7, 15, 0.2));
}

TEST(DistributedSpectralSolver, EqualsSerialOnA32x40x32Grid) {
    expect_equal_to_serial(StaggeredGrid(32, 40, 32, 1.0 / 32.0));
}

TEST(DistributedSpectralSolver, RecoversASingleFourierModeExactly) {
    // phi = cos(2 pi (mx i / nx + mz k / nz) + 0.4) f(p): the discrete operator gives
    // (a - b (lx + lz)) phi - b (f(p+1) - 2 f(p) + f(p-1)) / dx^2 cos(...), with f's ghosts by
    // the boundary kind (walls at zero); the solve must return phi to round-off.
    const StaggeredGrid grid(12, 10, 9, 0.1);
    const double dx = grid.dx();
    DistributedSpectralSolver solver(grid, MPI_COMM_WORLD);
    const int modes[][2] = {{0, 0}, {2, 3}, {6, 1}, {1, 8}, {5, 4}};
    for (BoundaryKind kind : all_kinds) {
        const int np = solver.planes(kind);
        auto f = [&](int p) {
            if (p < 0) {
                return kind == BoundaryKind::NeumannCenter    ? 1.3 + std::sin(0.3)
                       : kind == BoundaryKind::DirichletGhost ? -(1.3 + std::sin(0.3))
                                                              : 0.0;
            }
            if (p >= np) {
                const double last = 1.3 + std::sin(0.7 * (np - 1) + 0.3);
                return kind == BoundaryKind::NeumannCenter    ? last
                       : kind == BoundaryKind::DirichletGhost ? -last
                                                              : 0.0;
            }
            return 1.3 + std::sin(0.7 * p + 0.3);
        };
        for (const Coefficients& c : coefficients(dx)) {
            for (const auto& mode : modes) {
                if (kind == BoundaryKind::NeumannCenter && c.a == 0.0 && mode[0] == 0 &&
                    mode[1] == 0) {
                    continue; // the singular mode: defined up to a constant, pinned
                }
                SCOPED_TRACE(std::string(name(kind)) + " a = " + std::to_string(c.a) + " mode " +
                             std::to_string(mode[0]) + ", " + std::to_string(mode[1]));
                const double lambda = discrete_eigenvalue(mode[0], grid.nx(), dx) +
                                      discrete_eigenvalue(mode[1], grid.nz(), dx);
                FftwBuffer buffer = solver.make_buffer(kind);
                auto wave = [&](int i, int k) {
                    return std::cos(2.0 * std::numbers::pi *
                                        (static_cast<double>(mode[0]) * i / grid.nx() +
                                         static_cast<double>(mode[1]) * k / grid.nz()) +
                                    0.4);
                };
                const int z0 = solver.z_begin();
                for_each_cell(np, solver.local_nz(), grid.nx(), [&](int i, int p, int k) {
                    const double second = (f(p + 1) - 2.0 * f(p) + f(p - 1)) / (dx * dx);
                    buffer[solver.plane_index(i, p, k)] =
                        ((c.a - c.b * lambda) * f(p) - c.b * second) * wave(i, z0 + k);
                });
                solver.solve_in_place(kind, c.a, c.b, buffer.get());
                double error = 0.0;
                for_each_cell(np, solver.local_nz(), grid.nx(), [&](int i, int p, int k) {
                    error = std::max(error, std::abs(buffer[solver.plane_index(i, p, k)] -
                                                     f(p) * wave(i, z0 + k)));
                });
                // |phi| <= max f = 2.3.
                EXPECT_LT(max_over_ranks(error) / 2.3, 1e-11);
            }
        }
    }
}

TEST(DistributedSpectralSolver, ResultDoesNotDependOnTheThreadCount) {
    const StaggeredGrid grid(12, 10, 9, 0.1);
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    DistributedSpectralSolver one(grid, MPI_COMM_WORLD);
    omp_set_num_threads(3);
    DistributedSpectralSolver three(grid, MPI_COMM_WORLD);
    omp_set_num_threads(saved);
    for (BoundaryKind kind : all_kinds) {
        FftwBuffer x1 = one.make_buffer(kind);
        FftwBuffer x3 = three.make_buffer(kind);
        std::mt19937_64 rng(42 + comm_rank(MPI_COMM_WORLD));
        std::uniform_real_distribution<double> uniform(-1.0, 1.0);
        for (std::size_t n = 0; n < one.buffer_size(kind); ++n) {
            x1[n] = uniform(rng);
            x3[n] = x1[n];
        }
        one.solve_in_place(kind, 1.0, 0.003, x1.get());
        three.solve_in_place(kind, 1.0, 0.003, x3.get());
        double difference = 0.0;
        for_each_cell(one.planes(kind), one.local_nz(), grid.nx(), [&](int i, int p, int k) {
            const std::size_t n = one.plane_index(i, p, k);
            difference = std::max(difference, std::abs(x1[n] - x3[n]));
        });
        EXPECT_EQ(max_over_ranks(difference), 0.0) << name(kind);
    }
}
