// The one status provider of run and replay: StatusReporter turns a PipelineStatus into
// the StatusReport clients get; replay keeps a StatusBoard up to date as run's
// LivePipeline::stats() is, so `geoposectl status` during a replay shows its real state.

#include <gtest/gtest.h>

#include "geoposed/app/status_reporter.hpp"
#include "geoposed/pipeline/replay.hpp"
#include "geoposed/pipeline/status.hpp"
#include "geoposed/simulate/scenario.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"

namespace geoposed::app {
namespace {

using namespace std::chrono_literals;

TEST(StatusReporter, StateLineAndPerSensorRatesFromThePipelineStatus) {
  const StatusReporter::Clock::time_point t0{};
  StatusReporter reporter(
      {{"imu0", pipeline::kImuSample, {}},
       {"gnss0", pipeline::kNmeaSample,
        [](const pipeline::PipelineStatus& s) { return s.nmea_rejected; }}},
      t0);
  pipeline::PipelineStatus s;
  service::StatusReport r = reporter.report(s, t0 + 1s);
  EXPECT_EQ(r.state, "waiting for a GNSS fix, 0 fixes");
  EXPECT_FALSE(r.filter_initialised);

  s.origin_known = true;
  s.stage.gnss_fixes_with_position = 3;
  s.offered[pipeline::kImuSample] = 400;
  s.dropped[pipeline::kImuSample] = 2;
  s.offered[pipeline::kNmeaSample] = 30;
  s.nmea_rejected = 1;
  r = reporter.report(s, t0 + 3s);
  EXPECT_EQ(r.state, "initialising the filter, 3 fixes");
  ASSERT_EQ(r.sensors.size(), 2u);
  EXPECT_EQ(r.sensors[0].name, "imu0");
  EXPECT_DOUBLE_EQ(r.sensors[0].rate_hz, 200.0);  // 400 samples in the 2 s since the last
  EXPECT_EQ(r.sensors[0].samples, 400u);
  EXPECT_EQ(r.sensors[0].dropped, 2u);
  EXPECT_EQ(r.sensors[1].errors, 1u);
  EXPECT_DOUBLE_EQ(r.sensors[1].rate_hz, 15.0);

  s.filter_initialised = true;
  s.offered[pipeline::kImuSample] = 600;
  r = reporter.report(s, t0 + 4s);
  EXPECT_EQ(r.state, "tracking, 3 fixes");
  EXPECT_TRUE(r.filter_initialised);
  EXPECT_DOUBLE_EQ(r.sensors[0].rate_hz, 200.0);
  EXPECT_EQ(StatusReporter::summary(r), "tracking, 3 fixes, imu0 200 Hz (2 dropped), gnss0 0 Hz");
}

// Live SLAM (LivePipeline::stats): its state and counters, with the frames its queue
// dropped, reach the report and the one-line summary.
TEST(StatusReporter, SlamStateAndItsDroppedFramesAreReported) {
  const StatusReporter::Clock::time_point t0{};
  StatusReporter reporter({}, t0);
  pipeline::PipelineStatus s;
  EXPECT_FALSE(reporter.report(s, t0 + 1s).slam);  // no SLAM: no section
  pipeline::SlamStageStatus slam;
  slam.state = "tracking";
  slam.frames = 90;
  slam.frames_tracked = 85;
  slam.frames_dropped = 7;
  slam.keyframes = 12;
  slam.map_points = 640;
  slam.maps = 1;
  slam.tracking_losses = 2;
  slam.images_skipped = 1;
  s.slam = slam;
  const service::StatusReport r = reporter.report(s, t0 + 2s);
  ASSERT_TRUE(r.slam);
  EXPECT_EQ(r.slam->state, "tracking");
  EXPECT_EQ(r.slam->frames, 90u);
  EXPECT_EQ(r.slam->frames_tracked, 85u);
  EXPECT_EQ(r.slam->frames_dropped, 7u);
  EXPECT_EQ(r.slam->keyframes, 12u);
  EXPECT_EQ(r.slam->map_points, 640u);
  EXPECT_EQ(r.slam->maps, 1u);
  EXPECT_EQ(r.slam->tracking_losses, 2u);
  EXPECT_EQ(r.slam->images_skipped, 1u);
  EXPECT_EQ(StatusReporter::summary(r),
            "waiting for a GNSS fix, 0 fixes, SLAM tracking, 12 keyframes (7 frames dropped)");
}

TEST(StatusReporter, ACameraShowsItsRateDropsAndReconnects) {
  const StatusReporter::Clock::time_point t0{};
  std::uint64_t device_drops = 0, reconnects = 0;
  StatusReporter reporter({{"cam0", pipeline::kCameraSample,
                            [&](const pipeline::PipelineStatus&) { return reconnects; },
                            [&](const pipeline::PipelineStatus&) { return device_drops; }}},
                          t0);
  pipeline::PipelineStatus s;
  s.offered[pipeline::kCameraSample] = 60;
  s.dropped[pipeline::kCameraSample] = 1;
  device_drops = 2;
  reconnects = 1;
  const service::StatusReport r = reporter.report(s, t0 + 2s);
  ASSERT_EQ(r.sensors.size(), 1u);
  EXPECT_EQ(r.sensors[0].name, "cam0");
  EXPECT_DOUBLE_EQ(r.sensors[0].rate_hz, 30.0);
  EXPECT_EQ(r.sensors[0].dropped, 3u);  // the queue's and the camera's own
  EXPECT_EQ(r.sensors[0].errors, 1u);
}

TEST(ReplayStatus, TheBoardFollowsTheReplayAsLiveStatsFollowRun) {
  testing::TempDir dir;
  simulate::SimulateOptions sim_options;
  sim_options.seed = 3;
  sim_options.duration_s = 8.0;
  sim_options.camera = false;
  simulate::Simulator sim(simulate::find_scenario("smoke"), sim_options);
  const simulate::SimulationResult written = sim.write(dir / "s");
  pipeline::StatusBoard board;
  EXPECT_FALSE(board.snapshot().filter_initialised);
  pipeline::ReplayOptions o;
  o.session = dir / "s";
  o.slam = false;
  o.status = &board;
  const pipeline::ReplayResult result = pipeline::run_replay(o);
  const pipeline::PipelineStatus s = board.snapshot();
  EXPECT_TRUE(s.origin_known);
  EXPECT_TRUE(s.filter_initialised);
  EXPECT_EQ(s.stage.imu_samples, result.stats.imu_samples);
  EXPECT_EQ(s.stage.gnss_fixes_with_position, result.stats.gnss_fixes_with_position);
  EXPECT_EQ(s.offered[pipeline::kImuSample], written.imu_samples);
  EXPECT_EQ(s.offered[pipeline::kNmeaSample], written.nmea_lines);
  EXPECT_GT(s.stage.gnss_fixes_with_position, 0u);

  StatusReporter reporter(replay_sensors(true, true, true, false), {});
  const service::StatusReport r = reporter.report(s, StatusReporter::Clock::time_point{} + 1s);
  EXPECT_TRUE(r.filter_initialised);
  EXPECT_EQ(r.state.substr(0, 8), "tracking");
  ASSERT_EQ(r.sensors.size(), 3u);
  EXPECT_EQ(r.sensors[0].name, "gnss0");
  EXPECT_EQ(r.sensors[1].name, "imu0");
  EXPECT_EQ(r.sensors[1].samples, written.imu_samples);
}

}  // namespace
}  // namespace geoposed::app
