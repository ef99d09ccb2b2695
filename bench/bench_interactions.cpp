// Neighbour search and pair forces: ns per segment per step at 1e3, 1e4 and 1e5 fibers
// (phi = 0.15, AR 16, 17 points, nearly flow-aligned fibers on a jittered lattice), on 1 and
// 2 threads; BM_PairForces: the pair loop alone (skinned list, no rebuild). Run: build/<dir>/bench/bench_interactions --benchmark_counters_tabular=true
#include "core/Parameters.hpp"
#include "fibers/FiberSet.hpp"
#include "interactions/CellList.hpp"
#include "interactions/Interactions.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>

using namespace fibershear;

namespace {

struct Setup {
    std::array<double, 3> box{};
    FiberSet fibers;
    Parameters params;
};

/// n fibers along x on a lattice in (y, z) with spacing a such that phi = 0.15, rows 1.1 L
/// apart in x; directions jittered by 0.15 rad, positions by 0.15 a (some contacts and many
/// lubricated pairs, as in a sheared dense suspension).
std::unique_ptr<Setup> make_setup(int n) {
    auto s = std::make_unique<Setup>();
    const double d = 1.0 / 16.0;
    const double phi = 0.15;
    const double pitch_x = 1.1;
    const double a = std::sqrt(0.25 * std::numbers::pi * d * d / (pitch_x * phi));
    // Box with Lx = Lz = 2 Ly holding at least n lattice sites.
    const double volume = n * 0.25 * std::numbers::pi * d * d / phi;
    const double ly = std::cbrt(volume / 4.0);
    const int nx = std::max(1, static_cast<int>(std::round(2.0 * ly / pitch_x)));
    const int ny = std::max(1, static_cast<int>(std::floor((ly - 0.2) / a)));
    const int nz = (n + nx * ny - 1) / (nx * ny);
    s->box = {nx * pitch_x, ly, nz * a};
    s->fibers = FiberSet(n, 17);
    s->params.walls.cutoff = 0.15;
    std::mt19937_64 rng(5);
    std::normal_distribution<double> jitter(0.0, 1.0);
    const double ds = s->fibers.segment_length();
    int f = 0;
    for (int k = 0; k < nz && f < n; ++k) {
        for (int j = 0; j < ny && f < n; ++j) {
            for (int i = 0; i < nx && f < n; ++i, ++f) {
                const Vec3 c{(i + 0.5) * pitch_x, 0.1 + (j + 0.5) * a + 0.15 * a * jitter(rng),
                             (k + 0.5) * a + 0.15 * a * jitter(rng)};
                Vec3 p{1.0, 0.15 * jitter(rng), 0.15 * jitter(rng)};
                p = p / norm(p);
                for (int q = 0; q < 17; ++q) {
                    const std::size_t idx = s->fibers.index(f, q);
                    s->fibers.position.set(idx, c + (q * ds - 0.5) * p);
                    s->fibers.velocity.set(idx, {c.y - 0.5 * ly, 0.0, 0.0});
                }
            }
        }
    }
    return s;
}

Setup& cached(int n) {
    static std::unique_ptr<Setup> cache[3];
    const int slot = n <= 1000 ? 0 : (n <= 10000 ? 1 : 2);
    if (!cache[slot]) {
        cache[slot] = make_setup(n);
    }
    return *cache[slot];
}

void BM_NeighbourSearch(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Setup& s = cached(n);
    CellList cells(s.box, 1.25 / 16.0, 3);
    for (auto _ : state) {
        cells.build(s.fibers);
        benchmark::DoNotOptimize(cells.pairs().data());
    }
    const double segments = 16.0 * n;
    state.counters["ns_per_segment"] = benchmark::Counter(
        segments * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
    state.counters["candidates_per_segment"] = static_cast<double>(cells.pairs().size()) / segments;
}

void BM_InteractionStep(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Setup& s = cached(n);
    Interactions inter(s.params, s.box);
    inter.compute(s.fibers, 1e-4); // warm: buffers sized, springs present
    for (auto _ : state) {
        s.fibers.interaction_force.fill(0.0);
        inter.compute(s.fibers, 1e-4);
        benchmark::DoNotOptimize(s.fibers.interaction_force.x.data());
    }
    const double segments = 16.0 * n;
    const auto diag = inter.diagnostics();
    state.counters["ns_per_segment"] = benchmark::Counter(
        segments * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
    state.counters["pairs_per_fiber"] = static_cast<double>(diag.pairs) / n;
    state.counters["contacts_per_fiber"] = diag.contacts_per_fiber;
}

/// Pair forces and walls alone: a skinned list that never needs a rebuild (fibers at rest).
void BM_PairForces(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    Setup& s = cached(n);
    Interactions inter(s.params, s.box, 1.0 / 32.0);
    inter.compute(s.fibers, 1e-4);
    for (auto _ : state) {
        s.fibers.interaction_force.fill(0.0);
        inter.compute(s.fibers, 1e-4);
        benchmark::DoNotOptimize(s.fibers.interaction_force.x.data());
    }
    state.counters["ns_per_segment"] = benchmark::Counter(
        16.0 * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
    state.counters["candidates_per_segment"] =
        static_cast<double>(inter.cell_list().pairs().size()) / (16.0 * n);
}

} // namespace

BENCHMARK(BM_PairForces)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_NeighbourSearch)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_InteractionStep)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
