#pragma once
// The pipeline's links between the fusion stage and SLAM, shared by replay and the live
// pipeline (private to daemon/pipeline): SlamFeed (fusion outputs -> SlamInputs),
// SlamFanout (SLAM outputs -> several sinks), FeedbackPoster (SLAM frame results ->
// FeedbackSchedule, for the filter).

#include <functional>
#include <optional>
#include <vector>

#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/slam_feedback.hpp"
#include "geoposed/pipeline/slam_stage.hpp"

namespace geoposed::pipeline {

/// Hands SLAM's outputs to several sinks, in order.
class SlamFanout : public SlamSink {
 public:
  std::vector<SlamSink*> sinks;
  void on_slam_frame(const CameraFrame& f, const PoseEstimate& filter_camera,
                     const std::optional<PoseEstimate>& slam_camera) override {
    for (SlamSink* s : sinks) s->on_slam_frame(f, filter_camera, slam_camera);
  }
  void on_keyframe(const PoseEstimate& kf) override {
    for (SlamSink* s : sinks) s->on_keyframe(kf);
  }
};

/// SLAM's frame results as feedback measurements for the filter (FeedbackSchedule::post).
class FeedbackPoster : public SlamSink {
 public:
  FeedbackPoster(FeedbackSchedule& schedule, SlamFeedbackConfig config, Pose T_B_C)
      : schedule_(schedule), config_(config), T_B_C_(T_B_C) {}
  void on_slam_frame(const CameraFrame&, const PoseEstimate& filter_camera,
                     const std::optional<PoseEstimate>& slam_camera) override {
    if (!filter_camera.initialised) return;  // not expected (SlamFeed): a vision-only pose
    std::optional<fusion::PoseMeasurement> m;
    bool skipped = false;
    if (slam_camera) {
      skipped = last_fed_ && slam_camera->t_ns - *last_fed_ < config_.period_ns;
      if (!skipped) {
        m = feedback_measurement(config_, T_B_C_, filter_camera, *slam_camera);
        last_fed_ = slam_camera->t_ns;
      }
    }
    schedule_.post(filter_camera.t_ns, std::move(m), skipped);
  }
  void on_keyframe(const PoseEstimate&) override {}

 private:
  FeedbackSchedule& schedule_;
  SlamFeedbackConfig config_;
  Pose T_B_C_;
  std::optional<TimestampNs> last_fed_;
};

/// The fusion stage's outputs that SLAM uses (camera frames with the filter's camera
/// pose and its covariance, GNSS fixes with a position), handed on as SlamInputs in
/// production order.
/// `image`: the decoded image of the sample being processed (live: set by the pipeline
/// around FusionStage::process of a frame; replay: null, SLAM loads the file).
class SlamFeed : public PoseSink {
 public:
  explicit SlamFeed(std::function<void(SlamInput)> deliver) : deliver_(std::move(deliver)) {}
  FrameImagePtr image;
  void on_filter_pose(const PoseEstimate&, const fusion::FilterState&) override {}
  void on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) override {
    deliver_(SlamFrameInput{frame, camera, image});
  }
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W) override {
    if (p_W) deliver_(SlamGnssInput{fix.t_ns, *p_W, fix.cov_enu});
  }
  void on_unposed_frame(const CameraFrame& frame, TimestampNs t_imu) override {
    PoseEstimate none;  // initialised = false: no filter pose
    none.t_ns = t_imu;
    none.frame = PoseFrame::kCamera;
    deliver_(SlamFrameInput{frame, none, image});
  }
  void on_unposed_imu(const ImuSample& imu) override { deliver_(imu); }

 private:
  std::function<void(SlamInput)> deliver_;
};

}  // namespace geoposed::pipeline
