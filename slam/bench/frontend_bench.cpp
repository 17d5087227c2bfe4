// Per-frame cost of the visual front end: FeatureTracker::track (grey conversion, pyramid,
// KLT forward and backward, grid detection, bearings) over a session's frames in order,
// with the default configuration (200 features). Each iteration is one frame, timed on
// its own (manual time), so the counters give the mean, p99 and max per frame.
//
// Frames: the real EuRoC clip of the shared data folder (752x480) and, when
// GEOPOSED_BENCH_SESSION names a session directory (e.g. one written by
// `geoposed simulate --out /tmp/smoke --scenario smoke --seed 1`, 640x480), its frames.
// Figures: docs/BENCHMARKS.md.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core/mat.hpp>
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

void track_frames(benchmark::State& state, const Frames& frames) {
  if (frames.images.empty()) {
    state.SkipWithError("no frames (see the comment at the top of frontend_bench.cpp)");
    return;
  }
  slam::FeatureTracker tracker{slam::CameraModel(frames.cam0)};
  std::vector<double> ms;
  std::size_t i = 0;
  std::size_t features = 0;
  for (auto _ : state) {
    if (i == frames.images.size()) {  // wrap round: the first frame is not a continuation
      i = 0;
      tracker.reset();
    }
    const auto start = std::chrono::steady_clock::now();
    const auto tracked = tracker.track(frames.t_ns[i], frames.images[i]);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(tracked.features.data());
    features += tracked.features.size();
    const double seconds = std::chrono::duration<double>(stop - start).count();
    state.SetIterationTime(seconds);
    ms.push_back(seconds * 1e3);
    ++i;
  }
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (const double v : ms) sum += v;
  state.counters["mean_ms"] = sum / double(ms.size());
  state.counters["p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  state.counters["max_ms"] = ms.back();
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
BENCHMARK(BM_TrackRendered640x480)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1500);

}  // namespace

BENCHMARK_MAIN();
