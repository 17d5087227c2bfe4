#pragma once
// PublishingSink: the pipeline's outputs to the pose service (socket clients, gpsd
// endpoint), plus systemd progress notifications. Called on the fusion thread; the
// publisher never blocks it (see docs/service.md).
//
// With SLAM it is a SlamSink too (called on the SLAM thread): CAMERA_POSE messages of
// source SLAM for the frames SLAM tracked, beside the filter's camera poses, and
// KEYFRAME messages with rising revisions.
//
// Invariant: the body poses it publishes have strictly increasing times.

#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/slam_stage.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed {

class PublishingSink : public pipeline::PoseSink, public pipeline::SlamSink {
 public:
  PublishingSink(service::Publisher& publisher, service::Notifier& notifier,
                 std::optional<Geodetic> origin)
      : publisher_(publisher), notifier_(notifier), origin_known_(origin.has_value()) {
    if (origin) publisher_.set_origin(*origin);
  }

  /// The POSE stream is live: its times strictly increase. A body pose at or before the
  /// newest one already sent (the pose at a GNSS fix, produced when the fix completes,
  /// after poses at later camera or IMU times) is a re-estimate of the past: it goes to
  /// filter.tum, not to clients, who would see the pose jump back in time.
  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState&) override {
    notifier_.watchdog();  // progress of the estimator thread, not a timer
    if (last_body_t_ && body.t_ns <= *last_body_t_) return;
    last_body_t_ = body.t_ns;
    publisher_.publish(body);
  }
  /// Before initialisation: position and velocity only (Pose.validity), on the same
  /// strictly increasing POSE stream.
  void on_position_estimate(const PoseEstimate& body) override {
    notifier_.watchdog();
    if (last_body_t_ && body.t_ns <= *last_body_t_) return;
    last_body_t_ = body.t_ns;
    publisher_.publish(body);
  }
  void on_camera_pose(const CameraFrame&, const PoseEstimate& camera) override {
    publisher_.publish(camera);
  }
  void on_slam_frame(const CameraFrame&, const PoseEstimate&,
                     const std::optional<PoseEstimate>& slam_camera) override {
    // A vision-only SLAM pose (no GNSS yet: initialised = false) is not in W: not sent.
    if (slam_camera && slam_camera->initialised) publisher_.publish(*slam_camera);
  }
  void on_keyframe(const PoseEstimate& keyframe) override { publisher_.publish(keyframe); }
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>&) override {
    if (!origin_known_ && fix.has_position()) {
      publisher_.set_origin(fix.position);  // the pipeline's rule: the first valid fix
      origin_known_ = true;
    }
    publisher_.publish(fix);
  }

 private:
  service::Publisher& publisher_;
  service::Notifier& notifier_;
  bool origin_known_;
  std::optional<TimestampNs> last_body_t_;
};

}  // namespace geoposed
