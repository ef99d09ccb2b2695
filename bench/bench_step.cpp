// Speed of the whole Model step (fluid + fibers + interactions + coupling) at the seed paper's
// size and at half its size. Run with threads bound to cores and the machine quiet, e.g.
//   OMP_PROC_BIND=true OMP_PLACES=cores ./build/release/bench/bench_step
// Arguments: scale (0: the paper's 5 x 8 x 5 L box on 80 x 128 x 80 cells, about 9.8e3 fibers
// at phi 0.15, AR 16, 17 points; 1: half size, 2.5 x 4 x 2.5 L on 40 x 64 x 40, about 1.2e3
// fibers), threads, scheme (0: coupling.scheme = "implicit", 1: "explicit", 2: the flow alone
// on the same grid, no fibers). One run of the binary measures all three, so that the ratio
// of the whole step to the flow step comes from the same conditions.
// Counters (per step unless stated):
//   s_per_strain        wall seconds per unit strain (dt = 1e-4: 1e4 steps)
//   cpu_s_per_strain    process CPU seconds (all threads) per unit strain: on a loaded machine
//                       the one-thread value is the work itself; with more threads it also
//                       counts the OpenMP threads' spin-waiting
//   ns_per_cell         step time / fluid cells
//   ns_per_point        step time / fiber points
//   share_<part>        fraction of the step in each part of Model::timings(); share_other is
//                       the rest (loop overhead, neighbour-list checks outside the timers)
//   fibers, points, cells, threads
// The model is built once per scale (placement and FFTW plans take seconds at full size) and
// stepped on: every measurement starts from a state a few steps into the run.

#include "io/Config.hpp"
#include "simulation/Model.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

using namespace fibershear;

namespace {

std::string case_text(int scale, int scheme) {
    // The paper's set-up (examples/studies/full/base.toml) at phi = 0.15.
    const bool full = scale == 0;
    std::string text = "[flow]\nreynolds = 0.1\n[domain]\n";
    text += full ? "size = [5.0, 8.0, 5.0]\ncells = [80, 128, 80]\n"
                 : "size = [2.5, 4.0, 2.5]\ncells = [40, 64, 40]\n";
    text += "[time]\ndt = 1e-4\nstrain = 1.0\n"
            "[fibers]\naspect_ratio = 16\npoints = 17\n"
            "bending_rigidity = 0.07\nseed = 1\n";
    text += scheme == 2 ? "volume_fraction = 0.0\n" : "volume_fraction = 0.15\n";
    text += "[contact]\nshear_rate = 10\nroughness = 0.05\nfriction = \"load-dependent\"\n"
            "stiffness = 100\n";
    text +=
        scheme == 1 ? "[coupling]\nscheme = \"explicit\"\n" : "[coupling]\nscheme = \"implicit\"\n";
    return text;
}

/// One model per scale and scheme, built on first use and kept for every thread count.
Model& model_for(int scale, int scheme) {
    static std::map<int, std::unique_ptr<Model>> models;
    const int key = 10 * scale + scheme;
    auto it = models.find(key);
    if (it == models.end()) {
        auto model = std::make_unique<Model>(parse_config(case_text(scale, scheme)));
        // The first (Euler) steps and the first neighbour-list build, outside every timing.
        for (int s = 0; s < 3; ++s) {
            model->step();
        }
        it = models.emplace(key, std::move(model)).first;
    }
    return *it->second;
}

double process_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// "fluid: helmholtz" -> "share_fluid_helmholtz"
std::string counter_name(const std::string& part) {
    std::string name = "share_";
    for (char c : part) {
        if (c == ' ' || c == ':') {
            if (name.back() != '_') {
                name += '_';
            }
        } else {
            name += c;
        }
    }
    return name;
}

void BM_ModelStep(benchmark::State& state) {
    const int scale = static_cast<int>(state.range(0));
    const int threads = static_cast<int>(state.range(1));
    omp_set_num_threads(threads);
    Model& model = model_for(scale, static_cast<int>(state.range(2)));
    model.step(); // a step at this thread count before the timing (thread pool warm)
    const auto before = model.timings();
    long steps = 0;
    const double cpu0 = process_cpu_seconds();
    const double t0 = omp_get_wtime();
    for (auto _ : state) {
        model.step();
        ++steps;
    }
    const double per_step = (omp_get_wtime() - t0) / static_cast<double>(steps);
    const double cpu_per_step = (process_cpu_seconds() - cpu0) / static_cast<double>(steps);
    const auto after = model.timings();

    const double cells = static_cast<double>(model.grid().cell_count());
    const long fibers = model.fiber_count();
    const double points = static_cast<double>(fibers) * model.parameters().fibers.points;
    state.counters["s_per_strain"] = per_step / model.parameters().time.dt;
    state.counters["cpu_s_per_strain"] = cpu_per_step / model.parameters().time.dt;
    state.counters["ns_per_cell"] = 1e9 * per_step / cells;
    state.counters["ns_per_point"] = points > 0.0 ? 1e9 * per_step / points : 0.0;
    double timed = 0.0;
    for (std::size_t i = 0; i < after.size(); ++i) {
        const double seconds = after[i].second - before[i].second;
        timed += seconds;
        state.counters[counter_name(after[i].first)] =
            seconds / (per_step * static_cast<double>(steps));
    }
    state.counters["share_other"] = 1.0 - timed / (per_step * static_cast<double>(steps));
    state.counters["fibers"] = static_cast<double>(fibers);
    state.counters["points"] = points;
    state.counters["cells"] = cells;
    state.counters["threads"] = threads;
}

} // namespace

// Few iterations: a full-size step takes a large fraction of a second on one core.
BENCHMARK(BM_ModelStep)
    ->ArgNames({"scale", "threads", "scheme"})
    ->ArgsProduct({{1}, {1, 2}, {0, 1, 2}})
    ->Iterations(40)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ModelStep)
    ->ArgNames({"scale", "threads", "scheme"})
    ->ArgsProduct({{0}, {1, 2}, {0, 1, 2}})
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
