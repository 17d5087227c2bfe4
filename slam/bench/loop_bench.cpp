// Google Benchmark of loop closure (figures: docs/BENCHMARKS.md): on the tests' synthetic
// loop (tests/slam/loop_scene.hpp: 76 keyframes round a square, ~40 features each), the
// per-keyframe cost of LoopCloser::detect for the keyframe that closes the loop
// (candidates, descriptor matching, P3P RANSAC verification), for a keyframe with no
// candidate (what most keyframes cost), and ORB descriptors at 200 features of a 640x480
// frame.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "geoposed/slam/keyframe_descriptors.hpp"
#include "geoposed/slam/loop_closer.hpp"
#include "loop_scene.hpp"

namespace {

using namespace geoposed::slam;

void BM_LoopDetectAndVerify(benchmark::State& state) {
  const testing::LoopScene scene = testing::make_loop_scene();
  const std::uint64_t cur = scene.map.keyframes().rbegin()->first;
  RansacConfig ransac;
  bool found = false;
  for (auto _ : state) {
    LoopCloser closer;
    const auto loop = closer.detect(scene.map, cur, ransac);
    found = loop.has_value();
    benchmark::DoNotOptimize(loop);
  }
  if (!found) state.SkipWithError("no loop found");
}
BENCHMARK(BM_LoopDetectAndVerify)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_LoopDetectNoCandidate(benchmark::State& state) {
  const testing::LoopScene scene = testing::make_loop_scene();
  RansacConfig ransac;
  for (auto _ : state) {
    LoopCloser closer;
    benchmark::DoNotOptimize(closer.detect(scene.map, 32, ransac));
  }
}
BENCHMARK(BM_LoopDetectNoCandidate)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

void BM_OrbDescriptors200Features640x480(benchmark::State& state) {
  cv::Mat img(480, 640, CV_8U);
  cv::RNG rng(1);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  std::vector<Feature> features;
  for (int i = 0; i < 200; ++i) {
    Feature f;
    f.id = static_cast<std::uint64_t>(i + 1);
    f.pixel = Eigen::Vector2d(20 + (i % 20) * 30.0, 20 + (i / 20) * 45.0);
    f.bearing = Eigen::Vector3d::UnitZ();
    features.push_back(f);
  }
  for (auto _ : state) benchmark::DoNotOptimize(compute_descriptors(img, features));
}
BENCHMARK(BM_OrbDescriptors200Features640x480)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
