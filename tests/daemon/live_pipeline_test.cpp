// LivePipeline: what drivers offer reaches the fusion stage, a full queue
// drops (counted per kind) instead of waiting, stop() drains what is queued, and the
// fusion thread reports progress while idle (the watchdog's source).

#include "geoposed/pipeline/live.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace geoposed::pipeline {
namespace {

class NullSink : public PoseSink {
 public:
  void on_filter_pose(const PoseEstimate&, const fusion::FilterState&) override {}
  void on_camera_pose(const CameraFrame&, const PoseEstimate&) override {}
  void on_gnss_fix(const GnssFix&, const std::optional<Eigen::Vector3d>&) override {}
};

ImuSample imu_at(int k) {
  ImuSample s;
  s.t_ns = 1'000'000'000LL + k * 5'000'000LL;
  s.a_B = Eigen::Vector3d(0, 0, 9.81);
  return s;
}

LiveOptions options(NullSink& sink, std::size_t capacity) {
  LiveOptions o;
  o.stage.origin = Geodetic{47.07, 15.44, 350.0};
  o.queue_capacity = capacity;
  o.sinks = {&sink};
  return o;
}

TEST(LivePipeline, StopDrainsWhatIsQueued) {
  NullSink sink;
  LivePipeline live(options(sink, 1000));
  for (int k = 0; k < 100; ++k) EXPECT_TRUE(live.offer(imu_at(k)));
  MagSample m;
  m.t_ns = imu_at(50).t_ns;
  EXPECT_TRUE(live.offer(m));
  live.start();
  live.stop();
  const LiveStats s = live.stats();
  EXPECT_EQ(s.stage.imu_samples, 100u);
  EXPECT_EQ(s.stage.mag_samples, 1u);
  EXPECT_EQ(s.offered[LivePipeline::kImu], 100u);
  EXPECT_EQ(s.offered[LivePipeline::kMag], 1u);
  EXPECT_EQ(s.dropped[LivePipeline::kImu], 0u);
  EXPECT_EQ(s.queued, 0u);
  EXPECT_TRUE(s.origin_known);
}

TEST(LivePipeline, CameraFramesAreCountedAsTheirOwnKind) {
  NullSink sink;
  LivePipeline live(options(sink, 3));  // not started
  for (int k = 0; k < 4; ++k) live.offer(CameraFrame{imu_at(k).t_ns, static_cast<std::uint64_t>(k), {}});
  LiveStats s = live.stats();
  EXPECT_EQ(s.offered[LivePipeline::kCamera], 4u);
  EXPECT_EQ(s.dropped[LivePipeline::kCamera], 1u);
  EXPECT_EQ(s.offered[LivePipeline::kImu], 0u);
  live.start();
  live.stop();
  EXPECT_EQ(live.stats().stage.frames, 3u);
}

TEST(LivePipeline, AFullQueueDropsAndCountsPerKindInsteadOfWaiting) {
  NullSink sink;
  LivePipeline live(options(sink, 10));  // not started: nothing is taken out
  for (int k = 0; k < 15; ++k) live.offer(imu_at(k));
  EXPECT_FALSE(live.offer(NmeaSentence{0, "$GPGGA"}));
  LiveStats s = live.stats();
  EXPECT_EQ(s.offered[LivePipeline::kImu], 15u);
  EXPECT_EQ(s.dropped[LivePipeline::kImu], 5u);
  EXPECT_EQ(s.dropped[LivePipeline::kNmea], 1u);
  EXPECT_EQ(s.queued, 10u);
  live.start();
  live.stop();
  s = live.stats();
  EXPECT_EQ(s.stage.imu_samples, 10u);  // what the queue held
  EXPECT_EQ(s.stage.nmea_sentences, 0u);
}

TEST(LivePipeline, ReportsProgressWhileIdleAndAfterSamples) {
  NullSink sink;
  std::atomic<int> progress{0};
  LiveOptions o = options(sink, 100);
  o.idle_progress = std::chrono::milliseconds(5);
  o.on_progress = [&] { ++progress; };
  LivePipeline live(o);
  live.start();
  for (int i = 0; i < 2000 && progress < 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_GE(progress.load(), 3);  // no sample came, the thread still says it is alive
  const int before = progress;
  live.offer(imu_at(0));
  live.stop();
  EXPECT_GT(progress.load(), before);
  EXPECT_EQ(live.stats().stage.imu_samples, 1u);
}

}  // namespace
}  // namespace geoposed::pipeline
