// Why a live run and the replay of its recording can differ (docs/recording.md, "Live
// versus replay"): the live fusion thread takes samples in arrival order, the replay in
// time order. The fusion stage's pose at an IMU sample is causal (the state after every
// sample given so far), so a magnetometer sample handed over after an IMU sample with a
// later stamp is missing from the pose published at that IMU sample; the estimator then
// applies it at its own time (a rewind), and every later pose is as if it had come in
// time, bit for bit: the magnetometer's calibration fit and heading measurement take the
// attitude at the sample's own time, not the newest (before session 11 they took the
// newest, and in this test 4 of the 24 late samples changed every later pose, 2800 to
// 5055 of them). Checked on a simulated session: each such swap changes at most that one
// pose, and some swaps do.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <vector>

#include "geoposed/core/session_reader.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

struct PosesByTime : pipeline::PoseSink {
  std::map<TimestampNs, PoseEstimate> poses;
  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState&) override {
    poses[body.t_ns] = body;
  }
  void on_camera_pose(const CameraFrame&, const PoseEstimate&) override {}
  void on_gnss_fix(const GnssFix&, const std::optional<Eigen::Vector3d>&) override {}
};

std::map<TimestampNs, PoseEstimate> run_stage(const SessionMetadata& m,
                                              const std::vector<Sample>& samples) {
  pipeline::FusionStageConfig c;
  c.calibration = m.calibration;
  c.origin = m.origin;
  c.pose_at_imu = true;  // as `geoposed run`
  PosesByTime sink;
  pipeline::FusionStage stage(c, sink);
  for (const Sample& s : samples) stage.process(s);
  stage.finish();
  return sink.poses;
}

bool same(const PoseEstimate& a, const PoseEstimate& b) {
  return a.p_WX == b.p_WX && a.q_WX.coeffs() == b.q_WX.coeffs();
}

TEST(ArrivalOrder, AMagnetometerSampleBehindALaterImuSampleChangesOnlyThatPose) {
  testing::TempDir dir;
  simulate::SimulateOptions so;
  so.seed = 3;
  so.duration_s = 30.0;
  so.camera = false;
  simulate::Simulator(simulate::find_scenario("smoke"), so).write(dir / "s");
  const SessionLayout layout = open_session(dir / "s");
  std::vector<Sample> samples;
  {
    SessionReader reader(layout);
    while (auto s = reader.next()) samples.push_back(*s);
  }
  const auto in_order = run_stage(layout.metadata, samples);
  ASSERT_GT(in_order.size(), 1000u);
  const TimestampNs initialised = in_order.begin()->first;

  // Magnetometer samples followed by an IMU sample, after the filter is initialised.
  std::vector<std::size_t> swaps;
  for (std::size_t i = 0; i + 1 < samples.size(); ++i)
    if (std::holds_alternative<MagSample>(samples[i]) &&
        std::holds_alternative<ImuSample>(samples[i + 1]) &&
        timestamp_of(samples[i]) > initialised + 2'000'000'000)
      swaps.push_back(i);
  ASSERT_GT(swaps.size(), 100u);
  int changed = 0;
  double worst_changed_m = 0, worst_changed_deg = 0;
  for (std::size_t k = 0; k < 24; ++k) {
    const std::size_t i = swaps[k * (swaps.size() - 1) / 23];
    std::vector<Sample> arrived = samples;
    std::swap(arrived[i], arrived[i + 1]);  // the magnetometer sample arrives late
    const TimestampNs t_imu = timestamp_of(samples[i + 1]);
    const auto live = run_stage(layout.metadata, arrived);
    ASSERT_EQ(live.size(), in_order.size());
    std::set<TimestampNs> differ;
    double worst_m = 0, worst_deg = 0;
    for (const auto& [t, p] : in_order)
      if (!same(p, live.at(t))) {
        differ.insert(t);
        worst_m = std::max(worst_m, (p.p_WX - live.at(t).p_WX).norm());
        worst_deg = std::max(worst_deg, p.q_WX.angularDistance(live.at(t).q_WX) * 180.0 / M_PI);
      }
    if (!differ.empty()) worst_changed_m = std::max(worst_changed_m, worst_m);
    if (!differ.empty()) worst_changed_deg = std::max(worst_changed_deg, worst_deg);
    EXPECT_TRUE(differ.empty() || (differ.size() == 1 && *differ.begin() == t_imu))
        << "swap at " << timestamp_of(samples[i]) << ": " << differ.size()
        << " poses differ, the first at " << (differ.empty() ? 0 : *differ.begin())
        << " (the IMU sample at " << t_imu << ")";
    changed += !differ.empty();
  }
  // Those the estimator used (it decimates the magnetometer: fusion.magnetometer.max_rate_hz).
  EXPECT_GT(changed, 0);
  std::cerr << "arrival order: " << changed << " of 24 late magnetometer samples changed the "
            << "pose at the IMU sample they came behind (worst " << worst_changed_m * 1e3 << " mm, "
            << worst_changed_deg << " deg), and nothing after it\n";
}

}  // namespace
}  // namespace geoposed
