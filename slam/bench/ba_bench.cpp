// Local bundle adjustment per call: K keyframes x N points of the synthetic scene
// (tests/slam/ba_scene.hpp; noise-free observations, every point in view of several
// keyframes), the first two keyframes fixed, poses and points perturbed (1 deg, 10 cm),
// default BaOptions (10 iterations, Huber) with DENSE_SCHUR (third argument 0) or
// SPARSE_SCHUR (1). Figures: docs/BENCHMARKS.md.

#include <benchmark/benchmark.h>

#include "ba_scene.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"

namespace {

using namespace geoposed::slam;

void BM_LocalBundleAdjust(benchmark::State& state) {
  const int keyframes = static_cast<int>(state.range(0));
  const int points = static_cast<int>(state.range(1));
  BaProblem start = testing::make_scene(keyframes, points);
  start.keyframes[0].fixed = true;
  start.keyframes[1].fixed = true;
  testing::perturb(start, 0.0175, 0.1, 0.1);
  BaOptions options;
  options.dense_schur_max_keyframes = state.range(2) == 0 ? 1000000 : 0;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    BaProblem problem = start;
    state.ResumeTiming();
    const BaReport report = bundle_adjust(problem, options);
    iterations = report.iterations;
    benchmark::DoNotOptimize(problem.points.data());
  }
  state.counters["observations"] = static_cast<double>(start.observations.size());
  state.counters["lm_iterations"] = iterations;
}
BENCHMARK(BM_LocalBundleAdjust)
    ->ArgNames({"keyframes", "points", "sparse"})
    ->Args({8, 300, 0})
    ->Args({8, 300, 1})
    ->Args({30, 1000, 0})
    ->Args({30, 1000, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
