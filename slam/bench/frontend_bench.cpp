// Per-frame cost of the visual front end: FeatureTracker::track (grey conversion, pyramid,
// KLT forward and backward, grid detection, bearings) over a session's frames in order,
// with the default configuration (200 features). Each iteration is one frame, timed on
// its own (manual time), so the counters give the mean, p99 and max per frame, in wall
// time and in process CPU time (cpu_*: what a loaded shared machine does not inflate).
//
// Frames: the real EuRoC clip of the shared data folder (752x480) and, when
// GEOPOSED_BENCH_SESSION names a session directory (e.g. one written by
// `geoposed simulate --out /tmp/smoke --scenario smoke --seed 1`, 640x480), its frames.
// Figures: docs/BENCHMARKS.md.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <variant>
#include <vector>

#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/slam/feature_tracker.hpp"

namespace {

using namespace geoposed;

struct Frames {
  CameraCalibration cam0;
  std::vector<TimestampNs> t_ns;
  std::vector<cv::Mat> images;
};

/// The session's frames decoded (at most `max_frames`), or none when it is absent.
Frames read_frames(const std::filesystem::path& dir, std::size_t max_frames = 300) {
  Frames out;
  if (!std::filesystem::exists(dir)) return out;
  const SessionLayout layout = open_session(dir);
  if (!layout.metadata.calibration.cam0) return out;
  out.cam0 = *layout.metadata.calibration.cam0;
  SessionReader::Options options;
  options.include_ground_truth = false;
  SessionReader reader(layout, options);
  while (auto sample = reader.next())
    if (const auto* frame = std::get_if<CameraFrame>(&*sample)) {
      out.t_ns.push_back(frame->t_ns);
      out.images.push_back(load_image(*frame));
      if (out.images.size() >= max_frames) break;
    }
  return out;
}

/// CPU time of the whole process (all threads, OpenCV's included) [s].
double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void track_frames(benchmark::State& state, const Frames& frames) {
  if (frames.images.empty()) {
    state.SkipWithError("no frames (see the comment at the top of frontend_bench.cpp)");
    return;
  }
  slam::FeatureTracker tracker{slam::CameraModel(frames.cam0)};
  std::vector<double> ms, cpu_ms;
  std::size_t i = 0;
  std::size_t features = 0;
  for (auto _ : state) {
    if (i == frames.images.size()) {  // wrap round: the first frame is not a continuation
      i = 0;
      tracker.reset();
    }
    const double cpu_start = process_cpu_s();
    const auto start = std::chrono::steady_clock::now();
    const auto tracked = tracker.track(frames.t_ns[i], frames.images[i]);
    const auto stop = std::chrono::steady_clock::now();
    cpu_ms.push_back((process_cpu_s() - cpu_start) * 1e3);
    benchmark::DoNotOptimize(tracked.features.data());
    features += tracked.features.size();
    const double seconds = std::chrono::duration<double>(stop - start).count();
    state.SetIterationTime(seconds);
    ms.push_back(seconds * 1e3);
    ++i;
  }
  const auto summarise = [&](std::vector<double>& v, const std::string& name) {
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (const double x : v) sum += x;
    state.counters[name + "mean_ms"] = sum / double(v.size());
    state.counters[name + "p99_ms"] = v[std::min(v.size() - 1, v.size() * 99 / 100)];
    state.counters[name + "max_ms"] = v.back();
  };
  summarise(ms, "");
  summarise(cpu_ms, "cpu_");
  state.counters["features"] = double(features) / double(ms.size());
}

void BM_TrackEuroc752x480(benchmark::State& state) {
  static const Frames frames =
      read_frames(std::filesystem::path(GEOPOSED_SHARED_DATA_DIR) / "euroc-v1_01-micro");
  track_frames(state, frames);
}
BENCHMARK(BM_TrackEuroc752x480)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(950);

void BM_TrackRendered640x480(benchmark::State& state) {
  static const Frames frames = [] {
    const char* dir = std::getenv("GEOPOSED_BENCH_SESSION");
    return dir ? read_frames(dir) : Frames{};
  }();
  track_frames(state, frames);
}
BENCHMARK(BM_TrackRendered640x480)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1500);

}  // namespace

BENCHMARK_MAIN();
