// Fiber solve, interpolation and spreading: ns per fiber point per step at 1e3, 1e4 and 1e5
// fibers of 17 points at phi ~ 0.15, dx = L/16, the box growing with n (5 x 8 x 5 L with 1e4
// fibers is the paper's 80 x 128 x 80 case), 1 and 2 threads. Fibers lie along x on a lattice
// (4 per 5 L row, rows 0.15 L apart in y and 0.1 L in z), in a linear shear.
//
//   bench_fibers --benchmark_counters_tabular=true
// The counter ns_per_point is the (real) time per step divided by the number of points;
// BM_CouplingStep adds its parts (interp_ns, spread_ns, solve_ns, wall-clock, from
// ImmersedFibers::timers()). On a loaded machine compare the CPU column too.
// BM_ImplicitStep is the implicit coupling's step on the studies' case (32 x 40 x 32 cells,
// dx = L/16, 326 fibers of 17 points at phi 0.10, AR 16, rotational coupling 0.5): counters
// per point per step for the two spreads with the kernel stencils (spread_ns; of which
// stencil_ns computes the stencils at X^n that both spreads and the interpolation use), the
// interpolation with the rotation and the rod rotation (interp_ns), the fiber solve
// (solve_ns), and their sum (coupling_ns); flow_ns is the flow's predictor and projection,
// cpu_coupling_ns the coupling's parts as CPU time of the calling thread (less sensitive to
// the load). BM_ImplicitTransfers times the same case's stencils, spreads and interpolation
// one by one, in cache (cold:0) and with every cache level evicted before each (cold:1), as
// the flow's passes leave them in the step: a cold transfer costs up to twice a warm one.
#include "coupling/ImmersedBoundary.hpp"
#include "coupling/ImmersedFibers.hpp"
#include "fibers/FiberKernels.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/FiberSolver.hpp"
#include "fluid/NavierStokes.hpp"
#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <ctime>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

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

double thread_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// The studies' reduced case (examples/studies/reduced/base.toml): 2 x 2.5 x 2 L on 32 x 40 x
/// 32 cells, 326 straight fibers (phi 0.10 at AR 16) of 17 points, centres uniform and
/// directions within 0.4 rad of x (overlaps allowed: the coupling does not see them), in
/// Couette flow at Re 0.1, dt 1e-4, implicit coupling with rotational coupling 0.5. Built from
/// its own random numbers (no Placement), so that every build sees the same fibers.
struct ImplicitCase {
    StaggeredGrid grid{32, 40, 32, 1.0 / 16.0};
    FiberSet fibers{326, points};
    NavierStokes fluid{grid, 0.1, 1e-4};
    FiberParams params;
    std::unique_ptr<ImmersedFibers> immersed;
    VectorField correction{grid}; ///< the scratch of builds that spread the increment into it

    ImplicitCase() {
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        const double ds = fibers.segment_length();
        const double margin = 1.5 * grid.dx() + 0.05;
        for (int f = 0; f < fibers.count(); ++f) {
            const double polar = 0.4 * std::sqrt(unit(rng));
            const double azimuth = 2.0 * std::numbers::pi * unit(rng);
            const Vec3 t{std::cos(polar), std::sin(polar) * std::cos(azimuth),
                         std::sin(polar) * std::sin(azimuth)};
            const double reach = 0.5 * std::abs(t.y) + margin;
            const Vec3 c{grid.lx() * unit(rng), reach + (grid.ly() - 2.0 * reach) * unit(rng),
                         grid.lz() * unit(rng)};
            for (int p = 0; p < points; ++p) {
                fibers.position.set(fibers.index(f, p), c + (p * ds - 0.5) * t);
            }
        }
        fibers.previous_position = fibers.position;
        params.points = points;
        immersed = std::make_unique<ImmersedFibers>(grid, fibers, params, 0.1, 1e-4,
                                                    CouplingScheme::implicit);
        immersed->initialize(fluid.velocity());
    }
};

/// The second half of the implicit coupling (ImmersedFibers::correct, which spreads the
/// increment straight into u*): the seconds spent adding it to u* outside correct() (none
/// here; a build that spreads it into a scratch field and adds that returns the add's time).
double correct_prediction(ImplicitCase& c) {
    c.immersed->correct(PredictionTarget(c.fluid.prediction(), c.fluid.prediction_storage()),
                        c.fluid.dt());
    return 0.0;
}

/// The implicit coupled step as coupled_step() (simulation/CoupledStep.hpp) takes it, timed
/// by parts.
void BM_ImplicitStep(benchmark::State& state) {
    omp_set_num_threads(static_cast<int>(state.range(0)));
    ImplicitCase c;
    ImmersedFibers& immersed = *c.immersed;
    NavierStokes& fluid = c.fluid;
    for (int s = 0; s < 3; ++s) { // the Euler step and a warm start, outside the timing
        immersed.spread_prediction_force(fluid.body_force());
        fluid.predict();
        correct_prediction(c);
        fluid.finish_step();
    }
    const CouplingTimers before = immersed.timers();
    double flow = 0.0, cpu = 0.0, add = 0.0;
    for (auto _ : state) {
        const double c0 = thread_cpu_seconds();
        immersed.spread_prediction_force(fluid.body_force());
        const double c1 = thread_cpu_seconds();
        const double t0 = omp_get_wtime();
        fluid.predict();
        const double t1 = omp_get_wtime();
        const double c2 = thread_cpu_seconds();
        add += correct_prediction(c);
        const double c3 = thread_cpu_seconds();
        const double t2 = omp_get_wtime();
        fluid.finish_step();
        flow += t1 - t0 + omp_get_wtime() - t2;
        cpu += c1 - c0 + c3 - c2;
    }
    const std::size_t n = c.fibers.total_points();
    set_counter(state, n);
    const CouplingTimers& t = immersed.timers();
    const double per = 1e9 / (static_cast<double>(state.iterations()) * static_cast<double>(n));
    const double spread = t.spreading - before.spreading + add;
    const double interp = t.interpolation - before.interpolation;
    const double solve = t.fiber_solve - before.fiber_solve;
    state.counters["spread_ns"] = spread * per;
    state.counters["interp_ns"] = interp * per;
    state.counters["solve_ns"] = solve * per;
    state.counters["stencil_ns"] = (t.stencils - before.stencils) * per;
    state.counters["coupling_ns"] = (spread + interp + solve) * per;
    state.counters["cpu_coupling_ns"] = cpu * per;
    state.counters["flow_ns"] = flow * per;
}

/// The implicit step's transfers one by one on the studies' case, 1 thread, each repeated on
/// data in cache (the step itself runs them between the flow's passes, which evict them):
/// part 0 the stencils at X^n (Spreader::locate, with the derivatives for the rotation),
/// 1 the spread of the forces into the body force, 2 the increment's spread into the
/// prediction, 3 the interpolation of the prediction with the rotation.
void BM_ImplicitTransfers(benchmark::State& state) {
    omp_set_num_threads(1);
    ImplicitCase c;
    c.fluid.predict();
    Spreader spreader(c.grid);
    spreader.locate(c.fibers.position, true);
    const std::size_t n = c.fibers.total_points();
    PointArrays force, velocity, rotation;
    force.resize(n);
    force.fill(1.0);
    const std::vector<double>& weight = c.immersed->point_weights();
    const PredictionTarget target(c.fluid.prediction(), c.fluid.prediction_storage());
    // cold: a 64 MB buffer written before each repetition (outside the timing) evicts the
    // grid and the stencils from every cache level, as the flow's passes do in the step.
    const bool cold = state.range(1) != 0;
    std::vector<double> evict(cold ? std::size_t{8} << 20 : 0);
    for (auto _ : state) {
        if (cold) {
            state.PauseTiming();
            for (std::size_t i = 0; i < evict.size(); ++i) {
                evict[i] += 1.0;
            }
            benchmark::DoNotOptimize(evict.data());
            state.ResumeTiming();
        }
        switch (state.range(0)) {
        case 0:
            spreader.locate(c.fibers.position, true);
            break;
        case 1:
            spreader.spread(force, weight, c.fluid.body_force());
            break;
        case 2:
            spreader.add(force, weight, 1e-12, target); // u* barely changes
            break;
        default:
            spreader.interpolate_with_rotation(c.fluid.prediction(), velocity, rotation);
        }
        benchmark::ClobberMemory();
    }
    set_counter(state, n);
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
BENCHMARK(BM_ImplicitTransfers)
    ->ArgNames({"part", "cold"})
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ImplicitStep)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(400)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
