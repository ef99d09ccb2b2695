// Fiber solve, interpolation and spreading: ns per fiber point per step at 1e3, 1e4 and 1e5
// fibers of 17 points at phi ~ 0.15, dx = L/16, the box growing with n (5 x 8 x 5 L with 1e4
// fibers is the paper's 80 x 128 x 80 case), 1 and 2 threads. Fibers lie along x on a lattice
// (4 per 5 L row, rows 0.15 L apart in y and 0.1 L in z), in a linear shear.
//
//   bench_fibers --benchmark_counters_tabular=true
// The counter ns_per_point is the (real) time per step divided by the number of points;
// BM_CouplingStep adds its parts (interp_ns, spread_ns, solve_ns, wall-clock, from
// ImmersedFibers::timers()). On a loaded machine compare the CPU column too.
#include "coupling/ImmersedBoundary.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fibers/FiberKernels.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/FiberSolver.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <memory>

using namespace fibershear;

namespace {

constexpr int points = 17;

/// The lattice case for n fibers (a multiple of 1000): grid, fibers, a shear flow.
struct Case {
    StaggeredGrid grid;
    FiberSet fibers;
    VectorField u, force;

    explicit Case(int n)
        : grid(80, 128, 80 * n / 10000, 1.0 / 16.0), fibers(n, points), u(grid), force(grid) {
        const int rows_y = 50;
        const int rows_z = n / 4 / rows_y;
        const double ds = fibers.segment_length();
        int f = 0;
        for (int k = 0; k < rows_z; ++k) {
            for (int j = 0; j < rows_y; ++j) {
                for (int a = 0; a < 4; ++a, ++f) {
                    const double y = 0.25 + 0.15 * j + 0.01;
                    const double z = (k + 0.5) * grid.lz() / rows_z;
                    for (int p = 0; p < points; ++p) {
                        const Vec3 x{0.1 + 1.25 * a + p * ds, y, z};
                        fibers.position.set(fibers.index(f, p), x);
                        fibers.previous_position.set(fibers.index(f, p), x);
                    }
                }
            }
        }
        const double ly = grid.ly();
        for (int k = -1; k <= u.x.nk(); ++k) {
            for (int j = -1; j <= u.x.nj(); ++j) {
                for (int i = -1; i <= u.x.ni(); ++i) {
                    u.x(i, j, k) = grid.coordinate(Location::FaceX, 1, j) - 0.5 * ly;
                }
            }
        }
    }
};

/// One case per fiber count, built once (the 1e5 case holds 2 x 8.4e6-cell vector fields).
Case& get_case(int n) {
    static std::unique_ptr<Case> cached;
    static int cached_n = 0;
    if (cached_n != n) {
        cached.reset();
        cached = std::make_unique<Case>(n);
        cached_n = n;
    }
    return *cached;
}

void set_counter(benchmark::State& state, std::size_t total_points) {
    state.counters["ns_per_point"] = benchmark::Counter(
        static_cast<double>(total_points),
        benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
    state.counters["points"] = static_cast<double>(total_points);
}

void BM_FiberSolve(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    FiberParams params;
    params.points = points;
    params.bending_rigidity = 0.07;
    ImmersedFibers immersed(c.grid, c.fibers, params, 0.1, 1e-4);
    immersed.initialize(c.u); // the fibers move with the shear: a realistic tension solve
    FiberSolver solver(points, bending_coefficient(0.07, params.slenderness(), 0.1), 1e-4);
    for (auto _ : state) {
        solver.step(c.fibers);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
}

void BM_Interpolate(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    PointArrays out;
    out.resize(c.fibers.total_points());
    for (auto _ : state) {
        interpolate(c.grid, c.u, c.fibers.position, out);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
}

void BM_Spread(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    Spreader spreader(c.grid);
    PointArrays force;
    force.resize(c.fibers.total_points());
    force.fill(1.0);
    const std::vector<double> weight(c.fibers.total_points(), 1e-3);
    for (auto _ : state) {
        // As in ImmersedFibers::advance (spread overwrites the field: no separate clear).
        spreader.spread(c.fibers.position, force, weight, c.force);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
}

/// (1/2) curl u at every point (the rotational coupling's interpolation).
void BM_InterpolateRotation(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    PointArrays out;
    out.resize(c.fibers.total_points());
    for (auto _ : state) {
        interpolate_rotation(c.grid, c.u, c.fibers.position, out);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
}

/// Spreading of forces and rotlets together, as the rotational coupling does.
void BM_SpreadWithTorques(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    Spreader spreader(c.grid);
    PointArrays force, torque;
    force.resize(c.fibers.total_points());
    torque.resize(c.fibers.total_points());
    force.fill(1.0);
    torque.fill(1e-3);
    const std::vector<double> weight(c.fibers.total_points(), 1e-3);
    for (auto _ : state) {
        spreader.spread(c.fibers.position, force, weight, c.force, &torque);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
}

/// The whole coupled sub-step (ImmersedFibers::advance: wall check, interpolation, force,
/// spreading, fiber solve) of the lattice in shear; the fibers move with the flow. The third
/// argument is fibers.rotational_coupling x 100 (50: the default; 0: off).
void BM_CouplingStep(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Case& c = get_case(n);
    FiberParams params;
    params.points = points;
    params.bending_rigidity = 0.07;
    params.rotational_coupling = 0.01 * static_cast<double>(state.range(2));
    ImmersedFibers immersed(c.grid, c.fibers, params, 0.1, 1e-4);
    immersed.initialize(c.u);
    for (auto _ : state) {
        immersed.advance(c.u, c.force);
        benchmark::ClobberMemory();
    }
    set_counter(state, c.fibers.total_points());
    const CouplingTimers& t = immersed.timers();
    const double per = 1e9 / (static_cast<double>(state.iterations()) *
                              static_cast<double>(c.fibers.total_points()));
    state.counters["interp_ns"] = t.interpolation * per;
    state.counters["spread_ns"] = t.spreading * per;
    state.counters["solve_ns"] = t.fiber_solve * per;
}

void fiber_args(benchmark::internal::Benchmark* b) {
    for (int n : {1000, 10000, 100000}) {
        for (int threads : {1, 2}) {
            b->Args({n, threads});
        }
    }
    b->ArgNames({"fibers", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

void coupling_args(benchmark::internal::Benchmark* b) {
    for (int n : {1000, 10000, 100000}) {
        for (int threads : {1, 2}) {
            for (int beta : {50, 0}) {
                b->Args({n, threads, beta});
            }
        }
    }
    b->ArgNames({"fibers", "threads", "beta100"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

} // namespace

BENCHMARK(BM_FiberSolve)->Apply(fiber_args);
BENCHMARK(BM_Interpolate)->Apply(fiber_args);
BENCHMARK(BM_Spread)->Apply(fiber_args);
BENCHMARK(BM_InterpolateRotation)->Apply(fiber_args);
BENCHMARK(BM_SpreadWithTorques)->Apply(fiber_args);
BENCHMARK(BM_CouplingStep)->Apply(coupling_args);

BENCHMARK_MAIN();
