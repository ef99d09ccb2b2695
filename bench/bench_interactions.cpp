// Neighbour search and pair forces: ns per segment per step at 1e3, 1e4 and 1e5 fibers
// (phi = 0.15, AR 16, 17 points, nearly flow-aligned fibers on a jittered lattice), on 1 and
// 2 threads, wall clock.
// - BM_InteractionRun: what a run does. The run's skin (run_skin_diameters d), the fibers
//   advected by the shear u = gamma_dot (y - Ly/2) each step (dt = 1e-4, the wall speed of
//   the box), so the list is rebuilt at the rate of a run (counter rebuilds_per_step), and
//   contacts and springs live.
// - BM_PairForces: the steady step alone (skinned list, fibers at rest, never rebuilt).
// - BM_NeighbourSearch: one cell-list build; BM_InteractionStep: compute() rebuilding every
//   step (skin 0), i.e. the cost of a step that rebuilds.
// - BM_InteractionRunIsotropic: BM_InteractionRun on the studies' own box and state kind: 1565
//   fibers at phi 0.15, AR 16, isotropic (fibers.placement = random, orientation_spread pi/2)
//   between walls 8 L apart (2 x 8 x 2 L), placed with gaps down to 1e-3 d so that the
//   growth's closest pairs lie inside the roughness height: a few contacts per fiber, as in a
//   sheared dense run, where the lattice above has almost none.
// Run: build/<dir>/bench/bench_interactions --benchmark_counters_tabular=true
#include "core/Parameters.hpp"
#include "fibers/FiberSet.hpp"
#include "fibers/Placement.hpp"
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
    CellList cells(s.box, interaction_range(s.params.fibers), 3);
    for (auto _ : state) {
        cells.build(s.fibers);
        benchmark::DoNotOptimize(cells.pairs().data());
    }
    const double segments = 16.0 * n;
    state.counters["ns_per_segment"] =
        benchmark::Counter(segments * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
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
    state.counters["ns_per_segment"] =
        benchmark::Counter(segments * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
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
    state.counters["ns_per_segment"] =
        benchmark::Counter(16.0 * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
    state.counters["candidates_per_segment"] =
        static_cast<double>(inter.cell_list().pairs().size()) / (16.0 * n);
}

/// The isotropic state of BM_InteractionRunIsotropic, placed once.
const Setup& isotropic() {
    static std::unique_ptr<Setup> cache;
    if (!cache) {
        cache = std::make_unique<Setup>();
        DomainParams domain;
        domain.size = {2.0, 8.0, 2.0};
        domain.cells = {32, 128, 32};
        FiberParams f;
        f.volume_fraction = 0.15;
        f.aspect_ratio = 16.0;
        f.points = 17;
        f.placement = FiberPlacement::random;
        f.orientation_spread = 0.5 * std::numbers::pi;
        f.seed = 1;
        cache->box = domain.size;
        cache->fibers = place_fibers(f, domain, 1e-3).fibers;
        cache->params.walls.cutoff = 0.15;
    }
    return *cache;
}

/// A run: the run's skin, every point advected by the shear u = (y - Ly/2) (gamma_dot = 1) for
/// dt = 1e-4 per step (outside the timing), the same number of steps for every build so that
/// old and new code see the same configurations. Starts from a copy of `base`.
void interaction_run(benchmark::State& state, const Setup& base) {
    const int n = base.fibers.count();
    FiberSet fibers = base.fibers;
    const double dt = 1e-4;
    const double ly = base.box[1];
    Interactions inter(base.params, base.box, run_skin_diameters / 16.0); // a run's skin at AR 16
    inter.compute(fibers, dt);
    long rebuilds = 0;
    long steps = 0;
    for (auto _ : state) {
        state.PauseTiming();
        const std::size_t total = fibers.total_points();
        for (std::size_t p = 0; p < total; ++p) {
            const double u = fibers.position.y[p] - 0.5 * ly;
            fibers.velocity.x[p] = u;
            fibers.position.x[p] += u * dt;
        }
        fibers.interaction_force.fill(0.0);
        state.ResumeTiming();
        inter.compute(fibers, dt);
        benchmark::DoNotOptimize(fibers.interaction_force.x.data());
        rebuilds += inter.rebuilt() ? 1 : 0;
        ++steps;
    }
    state.counters["ns_per_segment"] =
        benchmark::Counter(16.0 * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
    state.counters["rebuilds_per_step"] =
        static_cast<double>(rebuilds) / static_cast<double>(steps);
    state.counters["list_pairs_per_segment"] =
        static_cast<double>(inter.neighbour_pair_count()) / (16.0 * n);
    state.counters["contacts_per_fiber"] = inter.diagnostics().contacts_per_fiber;
}

void BM_InteractionRun(benchmark::State& state) {
    omp_set_num_threads(static_cast<int>(state.range(1)));
    interaction_run(state, cached(static_cast<int>(state.range(0))));
}

void BM_InteractionRunIsotropic(benchmark::State& state) {
    omp_set_num_threads(static_cast<int>(state.range(0)));
    interaction_run(state, isotropic());
}

} // namespace

BENCHMARK(BM_InteractionRun)
    ->Args({1000, 1})
    ->Args({1000, 2})
    ->Iterations(600)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_InteractionRun)
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Iterations(250)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_InteractionRun)
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Iterations(80)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_InteractionRunIsotropic)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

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
