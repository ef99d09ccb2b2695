// Speed of the flow step. Run with threads bound to cores, e.g.
//   OMP_PROC_BIND=true OMP_PLACES=cores ./build/release/bench/bench_fluid
// The last argument picks the FFTW planner: 0 FFTW_ESTIMATE (the default, deterministic
// plans), 1 FFTW_MEASURE (faster plans that may differ between runs).
// Counters:
//   BM_Triad:      bytes_per_second of a[i] = b[i] + s c[i] (STREAM convention: 24 bytes/element)
//   BM_FluidStep:  ns_per_cell (per step, full step), and of each part (convection = explicit
//                  right-hand sides, helmholtz = three CN solves, poisson, projection);
//                  x_stream = step time / time to stream every array the step touches once
//                  (read once, at this thread count's triad bandwidth); x_fft = step time /
//                  the FFT floor (below), fft_floor_ms that floor.
//   The FFT floor: the transforms alone that a flow step cannot do without, measured beside
//   the step on the same grid and threads: for each of its four solves (u, v, w and the
//   pressure) the solver's in-place 2-D r2c of every x-z plane and the c2r back, with the
//   solver's own plan (FFTW_ESTIMATE, no buffering) and its own loop over the planes.

#include "fluid/NavierStokes.hpp"
#include "fluid/SpectralKernels.hpp"

#include <fftw3.h>

#include <benchmark/benchmark.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <map>
#include <vector>

using namespace fibershear;

namespace {

/// Triad bandwidth in bytes/s with `threads` threads over arrays far larger than the caches.
double triad_bandwidth(int threads, int repeats, std::vector<double>& a, std::vector<double>& b,
                       std::vector<double>& c) {
    omp_set_num_threads(threads);
    const long n = static_cast<long>(a.size());
    double* pa = a.data();
    const double* pb = b.data();
    const double* pc = c.data();
    double best = 1e30;
    for (int r = 0; r < repeats; ++r) {
        const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; ++i) {
            pa[i] = pb[i] + 3.0 * pc[i];
        }
        best = std::min(best, omp_get_wtime() - t0);
    }
    benchmark::DoNotOptimize(pa[n / 2]);
    return 24.0 * static_cast<double>(n) / best;
}

constexpr long triad_elements = 1L << 23; // 64 MiB per array

/// The triad bandwidth per thread count, measured once and kept.
double cached_triad(int threads) {
    static std::map<int, double> cache;
    auto it = cache.find(threads);
    if (it != cache.end()) {
        return it->second;
    }
    std::vector<double> a(triad_elements, 1.0), b(triad_elements, 2.0), c(triad_elements, 0.5);
    const double bw = triad_bandwidth(threads, 10, a, b, c);
    cache[threads] = bw;
    return bw;
}

/// Seconds per flow step of the FFT floor (see the file comment) on nx x ny x nz cells with
/// `threads` threads, best of `repeats`, measured once per grid and kept.
double fft_floor(int nx, int ny, int nz, int threads) {
    static std::map<std::array<int, 4>, double> cache;
    const std::array<int, 4> key{nx, ny, nz, threads};
    if (auto it = cache.find(key); it != cache.end()) {
        return it->second;
    }
    init_fftw_threads();
    omp_set_num_threads(threads);
    const int row = 2 * (nx / 2 + 1);
    const std::size_t plane = static_cast<std::size_t>(row) * static_cast<std::size_t>(nz);
    // The four solves' planes: u, w and p at the ny cell centres, v at the ny - 1 inner faces.
    const int planes = 4 * ny - 1;
    FftwBuffer buffer = make_fftw_buffer(plane * static_cast<std::size_t>(planes));
    for (std::size_t q = 0; q < plane * static_cast<std::size_t>(planes); ++q) {
        buffer.get()[q] = std::sin(0.001 * static_cast<double>(q));
    }
    const int n[2] = {nz, nx};
    const int real_embed[2] = {nz, row};
    const int complex_embed[2] = {nz, row / 2};
    double* real = buffer.get();
    auto* complex = reinterpret_cast<fftw_complex*>(real);
    fftw_plan_with_nthreads(1);
    fftw_plan forward = fftw_plan_many_dft_r2c(
        2, n, 1, real, real_embed, 1, static_cast<int>(plane), complex, complex_embed, 1,
        static_cast<int>(plane / 2), FFTW_ESTIMATE | FFTW_NO_BUFFERING);
    fftw_plan backward = fftw_plan_many_dft_c2r(
        2, n, 1, complex, complex_embed, 1, static_cast<int>(plane / 2), real, real_embed, 1,
        static_cast<int>(plane), FFTW_ESTIMATE | FFTW_NO_BUFFERING);
    double best = 1e30;
    for (int r = 0; r < 10; ++r) {
        const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static)
        for (int p = 0; p < planes; ++p) {
            double* x = real + static_cast<std::size_t>(p) * plane;
            fftw_execute_dft_r2c(forward, x, reinterpret_cast<fftw_complex*>(x));
        }
#pragma omp parallel for schedule(static)
        for (int p = 0; p < planes; ++p) {
            double* x = real + static_cast<std::size_t>(p) * plane;
            fftw_execute_dft_c2r(backward, reinterpret_cast<fftw_complex*>(x), x);
        }
        best = std::min(best, omp_get_wtime() - t0);
    }
    benchmark::DoNotOptimize(real[plane / 2]);
    fftw_destroy_plan(forward);
    fftw_destroy_plan(backward);
    cache[key] = best;
    return best;
}

void BM_Triad(benchmark::State& state) {
    const int threads = static_cast<int>(state.range(0));
    std::vector<double> a(triad_elements, 1.0), b(triad_elements, 2.0), c(triad_elements, 0.5);
    double bw = 0.0;
    for (auto _ : state) {
        bw = triad_bandwidth(threads, 1, a, b, c);
    }
    state.counters["bytes_per_second"] = bw;
    state.counters["threads"] = threads;
}

void BM_FluidStep(benchmark::State& state) {
    const int nx = static_cast<int>(state.range(0));
    const int ny = static_cast<int>(state.range(1));
    const int nz = static_cast<int>(state.range(2));
    const int threads = static_cast<int>(state.range(3));
    const bool measure = state.range(4) != 0;
    const double bandwidth = cached_triad(threads);
    const double floor = fft_floor(nx, ny, nz, threads);
    omp_set_num_threads(threads);
    // The paper's box: 5 x 8 x 5 L on 80 x 128 x 80 cells, dx = 1/16; Re = 0.1, dt = 1e-4.
    const StaggeredGrid grid(nx, ny, nz, 5.0 / nx);
    NavierStokes ns(grid, 0.1, 1e-4, measure ? FFTW_MEASURE : FFTW_ESTIMATE);
    ns.set_couette();
    // A perturbation, so that no part sees only zeros.
    VectorField& u = ns.velocity();
    for (int k = 0; k < nz; ++k)
        for (int j = 1; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                u.y(i, j, k) = 0.01 * std::sin(0.3 * i + 0.2 * j + 0.1 * k);
            }
    ns.reset_history();
    ns.step(); // the Euler step, outside the timing
    ns.reset_timers();
    long steps = 0;
    const double t0 = omp_get_wtime();
    for (auto _ : state) {
        ns.step();
        ++steps;
    }
    const double elapsed = omp_get_wtime() - t0;
    const double cells = static_cast<double>(grid.cell_count());
    const double per = 1e9 / (cells * static_cast<double>(steps));
    state.counters["ns_per_cell"] = elapsed * per;
    const FluidTimers& t = ns.timers();
    state.counters["convection_ns_per_cell"] = t.convection * per;
    state.counters["helmholtz_ns_per_cell"] = t.helmholtz * per;
    state.counters["poisson_ns_per_cell"] = t.poisson * per;
    state.counters["projection_ns_per_cell"] = t.projection * per;
    // Arrays the step touches: velocity, pressure, body force (7 fields with ghosts), the
    // three convection histories, four plane buffers, three factorisations (read per solve).
    const double field = static_cast<double>(u.x.size());
    const double plane = static_cast<double>(grid.cell_count());
    const double bytes = 8.0 * (7.0 * field + 3.0 * plane + 4.0 * plane + 3.0 * plane);
    state.counters["x_stream"] = (elapsed / static_cast<double>(steps)) / (bytes / bandwidth);
    state.counters["x_fft"] = (elapsed / static_cast<double>(steps)) / floor;
    state.counters["fft_floor_ms"] = floor * 1e3;
    state.counters["triad_GBps"] = bandwidth * 1e-9;
    state.counters["threads"] = threads;
    state.counters["fftw_measure"] = measure ? 1 : 0;
}

} // namespace

BENCHMARK(BM_Triad)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FluidStep)
    ->Args({32, 40, 32, 1, 0})
    ->Args({40, 64, 40, 1, 0})
    ->Args({40, 64, 40, 2, 0})
    ->Args({80, 128, 80, 1, 0})
    ->Args({80, 128, 80, 2, 0})
    ->Args({80, 128, 80, 1, 1})
    ->Args({80, 128, 80, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

BENCHMARK_MAIN();
