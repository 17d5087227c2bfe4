// The recorder's writer-thread cost (what `geoposed record` spends per sample on the
// 2-core target): one IMU row (formatting into the stream's buffer, flushes amortised),
// one 640x480 grey frame (PNG encode, .tmp write, rename, its row), and one flush with
// syncfs. Files go to a temporary directory (the machine's /tmp filesystem).

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "geoposed/recorder/session_recorder.hpp"
#include "temp_dir.hpp"

namespace geoposed::recorder {
namespace {

SessionRecorderConfig config() {
  SessionRecorderConfig c;
  c.metadata.origin = Geodetic{47.0707, 15.4395, 353.8};
  c.metadata.calibration.imu0 = ImuNoiseModel{200, 1.7e-4, 2e-5, 2e-3, 3e-4, {}, {}};
  CameraCalibration cam;
  cam.fu = cam.fv = 500, cam.pu = 320, cam.pv = 240, cam.width = 640, cam.height = 480;
  c.metadata.calibration.cam0 = cam;
  return c;
}

/// A textured 640x480 scene (gradients, a periodic pattern and sensor-like noise).
cv::Mat scene(int seed) {
  cv::Mat m(480, 640, CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x / 3 + y / 2 + ((x / 16 + y / 16) % 2) * 60) & 0xff);
  cv::Mat noise(m.size(), CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  return m + noise;
}

void BM_ImuRow(benchmark::State& state) {
  testing::TempDir dir;
  SessionRecorder r(dir.path(), config());
  TimestampNs t = 1'000'000'000;
  for (auto _ : state) {
    r.record(ImuSample{t, {0.0123, -0.0045, 0.1234567}, {0.12, -0.34, 9.80665}}, t);
    t += 5'000'000;  // 200 Hz: a flush (no sync) every 100 rows
  }
}
BENCHMARK(BM_ImuRow);

void BM_Frame640x480(benchmark::State& state) {
  testing::TempDir dir;
  SessionRecorder r(dir.path(), config());
  const cv::Mat image = scene(1);
  TimestampNs t = 1'000'000'000;
  for (auto _ : state) {
    r.record(CameraFrame{t, 0, {}}, image, t);
    t += 50'000'000;
  }
}
BENCHMARK(BM_Frame640x480)->Unit(benchmark::kMillisecond);

void BM_FlushWithSyncfs(benchmark::State& state) {
  testing::TempDir dir;
  SessionRecorderConfig c = config();
  c.sync = true;
  c.flush_period_ns = 1'000'000'000;
  SessionRecorder r(dir.path(), c);
  TimestampNs now = 0, t = 1'000'000'000;
  for (auto _ : state) {
    state.PauseTiming();
    for (int i = 0; i < 100; ++i) r.record(ImuSample{t++, Eigen::Vector3d::Zero(), {0, 0, 9.81}}, now);  // not due
    state.ResumeTiming();
    now += 1'000'000'000;
    r.tick(now);  // the 100 rows flushed and the filesystem synced
  }
}
BENCHMARK(BM_FlushWithSyncfs)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace geoposed::recorder

BENCHMARK_MAIN();
