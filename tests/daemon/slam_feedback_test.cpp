// FeedbackSchedule (SLAM results back to the filter in sensor time) and the feedback
// measurement: ordering, waiting in replay, dropping late results live, the end of input.

#include "geoposed/pipeline/slam_feedback.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <numbers>
#include <thread>

namespace geoposed::pipeline {
namespace {

constexpr DurationNs kMs = 1'000'000;

fusion::PoseMeasurement at(TimestampNs t) {
  fusion::PoseMeasurement m;
  m.t_ns = t;
  return m;
}

TEST(FeedbackSchedule, ReplayHandsOverInFrameOrderOnlyOnceDue) {
  FeedbackSchedule s(500 * kMs, FeedbackSchedule::Policy::kWait);
  s.expect(1000 * kMs);
  s.expect(1050 * kMs);
  s.expect(1100 * kMs);
  s.post(1000 * kMs, at(1000 * kMs));
  s.post(1050 * kMs, std::nullopt);  // not tracked
  s.post(1100 * kMs, std::nullopt, true);  // tracked, not fed (period)
  std::vector<fusion::PoseMeasurement> out;
  s.take_due(1500 * kMs, out);  // t_k + D == t: not yet (strictly after)
  EXPECT_TRUE(out.empty());
  s.take_due(1500 * kMs + 1, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_ns, 1000 * kMs);
  s.take_due(2000 * kMs, out);
  EXPECT_EQ(out.size(), 1u);  // the second frame had no SLAM pose
  const FeedbackCounters c = s.counters();
  EXPECT_EQ(c.frames, 3u);
  EXPECT_EQ(c.measurements, 1u);
  EXPECT_EQ(c.no_slam_pose, 1u);
  EXPECT_EQ(c.skipped_period, 1u);
  EXPECT_EQ(c.late, 0u);
}

TEST(FeedbackSchedule, ReplayWaitsForSlamWhenAResultIsDue) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kWait);
  s.expect(0);
  std::promise<void> taking;
  auto fusion = std::async(std::launch::async, [&] {
    std::vector<fusion::PoseMeasurement> out;
    taking.set_value();
    s.take_due(200 * kMs, out);  // blocks until SLAM posts frame 0
    return out;
  });
  taking.get_future().wait();
  // The fusion side cannot have finished: nothing was posted (it would return empty).
  EXPECT_EQ(fusion.wait_for(std::chrono::milliseconds(0)), std::future_status::timeout);
  s.post(0, at(0));
  ASSERT_EQ(fusion.wait_for(std::chrono::seconds(30)), std::future_status::ready);
  const auto out = fusion.get();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(s.counters().late, 0u);
}

TEST(FeedbackSchedule, CloseEndsTheWait) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kWait);
  s.expect(0);
  auto fusion = std::async(std::launch::async, [&] {
    std::vector<fusion::PoseMeasurement> out;
    s.take_due(200 * kMs, out);
    return out.size();
  });
  s.close();  // SLAM failed
  ASSERT_EQ(fusion.wait_for(std::chrono::seconds(30)), std::future_status::ready);
  EXPECT_EQ(fusion.get(), 0u);
  s.post(0, at(0));  // ignored after close
}

TEST(FeedbackSchedule, LiveTakesResultsAtOnceAndDropsLateOnes) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kDropLate);
  std::vector<fusion::PoseMeasurement> out;
  s.expect(0);
  s.expect(50 * kMs);
  s.post(0, at(0));
  s.take_due(10 * kMs, out);  // not due, but there: applied when it arrives
  ASSERT_EQ(out.size(), 1u);
  s.take_due(151 * kMs, out);  // frame 50 ms is due and SLAM has not posted it: dropped
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(s.counters().late, 1u);
  s.post(50 * kMs, at(50 * kMs));  // arrives after all: discarded, not applied
  s.expect(200 * kMs);
  s.post(200 * kMs, at(200 * kMs));
  s.take_due(201 * kMs, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].t_ns, 200 * kMs);
  EXPECT_EQ(s.counters().measurements, 2u);
}

// Live: a frame SLAM's queue dropped is withdrawn; the next posts stay in order, and it is
// neither waited for, nor late, nor counted as handed to SLAM.
TEST(FeedbackSchedule, AWithdrawnFrameIsForgotten) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kDropLate);
  std::vector<fusion::PoseMeasurement> out;
  s.expect(0);
  s.expect(50 * kMs);
  EXPECT_FALSE(s.withdraw(0));  // not the newest
  EXPECT_TRUE(s.withdraw(50 * kMs));
  EXPECT_FALSE(s.withdraw(50 * kMs));  // gone
  s.expect(60 * kMs);
  s.post(0, at(0));
  s.post(60 * kMs, at(60 * kMs));  // next after 0: the withdrawn frame is not expected
  s.take_due(500 * kMs, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].t_ns, 60 * kMs);
  const FeedbackCounters c = s.counters();
  EXPECT_EQ(c.frames, 2u);
  EXPECT_EQ(c.late, 0u);
  EXPECT_EQ(c.measurements, 2u);
  // A posted frame cannot be withdrawn.
  s.expect(600 * kMs);
  s.post(600 * kMs, at(600 * kMs));
  EXPECT_FALSE(s.withdraw(600 * kMs));
}

TEST(FeedbackSchedule, PostsOutOfOrderAreAnError) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kWait);
  s.expect(0);
  s.expect(50 * kMs);
  EXPECT_THROW(s.post(50 * kMs, std::nullopt), std::logic_error);
  EXPECT_THROW(
      {
        FeedbackSchedule t(100 * kMs, FeedbackSchedule::Policy::kWait);
        t.post(0, std::nullopt);
      },
      std::logic_error);
}

TEST(FeedbackSchedule, FinishCountsWhatWasNeverDueAndIgnoresLaterPosts) {
  FeedbackSchedule s(100 * kMs, FeedbackSchedule::Policy::kWait);
  s.expect(0);
  s.expect(50 * kMs);
  s.post(0, at(0));
  s.finish();
  s.post(50 * kMs, at(50 * kMs));  // the SLAM thread still draining: ignored
  std::vector<fusion::PoseMeasurement> out;
  s.take_due(1000 * kMs, out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.counters().pending_at_end, 2u);
}

TEST(FeedbackMeasurement, OrientationModeLeavesThePositionOutBothAddTheFilterCovariance) {
  SlamFeedbackConfig c;
  c.orientation_sigma_rad = 0.01;
  c.position_sigma_m = 0.1;
  Pose T_B_C;
  T_B_C.p = Eigen::Vector3d(0.1, 0, 0);
  PoseEstimate filter;
  filter.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 4.0;
  PoseEstimate slam;
  slam.t_ns = 123;
  slam.p_WX = Eigen::Vector3d(1, 2, 3);
  slam.q_WX = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const fusion::PoseMeasurement o = feedback_measurement(c, T_B_C, filter, slam);
  EXPECT_EQ(o.t_ns, 123);
  EXPECT_FALSE(o.has_position);
  EXPECT_TRUE(o.has_orientation);
  EXPECT_EQ(o.T_B_S.p, T_B_C.p);
  EXPECT_EQ(o.T_W_S.p, slam.p_WX);
  EXPECT_DOUBLE_EQ(o.cov(3, 3), 1e-4 + 4.0);  // prior_share 1: the filter's own added
  c.mode = SlamFeedbackMode::kPose;
  c.prior_share = 0.5;
  const fusion::PoseMeasurement p = feedback_measurement(c, T_B_C, filter, slam);
  EXPECT_TRUE(p.has_position);
  EXPECT_DOUBLE_EQ(p.cov(0, 0), 0.01 + 2.0);
  EXPECT_DOUBLE_EQ(p.cov(5, 5), 1e-4 + 2.0);
  EXPECT_DOUBLE_EQ(p.cov(0, 5), 0.0);
}

}  // namespace
}  // namespace geoposed::pipeline
