#pragma once
// SlamStage: visual SLAM in the pipeline. Fed what FusionStage reports (each camera frame
// with the filter's camera pose T_W_C, and GNSS fixes), it loads the frame's image and
// runs slam::VisualSlam, then reports each frame's SLAM pose (or none) and each keyframe
// pose (re)estimate to a SlamSink.
//
// The image comes with the frame (SlamFrameInput::image: live, the camera driver's decoded
// grey image) or, without one, is loaded from the session's file (replay). Images that are
// missing, unreadable or of another size than cam0's calibration are skipped: counted by reason and named in a warning (the first few per reason), never an
// error; SLAM sees an empty image (a gap). A plain single-threaded object: the replay runs
// it on its own thread behind a BoundedQueue<SlamInput> (push: nothing dropped) or, with
// --sequential, on the fusion thread; the live pipeline on its own thread behind a queue
// that drops frames when SLAM is behind (LivePipeline). The same inputs in the same order
// give the same outputs. The SLAM headers (and OpenCV: cv::Mat is only declared) stay out
// of this header.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/pose.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/samples.hpp"

namespace cv {
class Mat;
}

namespace geoposed::pipeline {

/// A frame's image in memory (shared, never modified: the recorder may hold the same one).
using FrameImagePtr = std::shared_ptr<const cv::Mat>;

/// A camera frame and the filter's camera pose at its exposure (PoseSink::on_camera_pose).
/// Without a filter pose (PoseSink::on_unposed_frame) `camera` has only t_ns (the
/// exposure on the session clock) and initialised = false: SLAM then runs vision-only.
/// `image`: the decoded image (live: 8-bit grey from the camera driver); null: SLAM loads
/// frame.image_path (replay). Either way it is checked against cam0's size.
struct SlamFrameInput {
  CameraFrame frame;
  PoseEstimate camera;
  FrameImagePtr image;
};
/// A GNSS fix with a position: the antenna in W and its covariance [m^2] when known.
struct SlamGnssInput {
  TimestampNs t_ns = 0;
  Eigen::Vector3d p_W_antenna = Eigen::Vector3d::Zero();
  std::optional<Eigen::Matrix3d> cov_W;
};
/// An IMU sample while the filter has no pose (PoseSink::on_unposed_imu): SLAM's own
/// attitude for a vision-only start (gravity, frame-to-frame rotation).
using SlamImuInput = ImuSample;
using SlamInput = std::variant<SlamFrameInput, SlamGnssInput, SlamImuInput>;

/// Receives SlamStage's outputs, in order, on the thread that runs the stage.
class SlamSink {
 public:
  virtual ~SlamSink() = default;
  /// Every frame given to the stage: the filter's camera pose and, when SLAM tracked
  /// the frame, its own (PoseSource::kSlam). `filter_camera.initialised` is false when
  /// the filter had no pose for the frame; SLAM's pose is then vision-only (its own
  /// frame and scale, not geo-registered: SlamStageStats::frames_vision_only).
  virtual void on_slam_frame(const CameraFrame& frame, const PoseEstimate& filter_camera,
                             const std::optional<PoseEstimate>& slam_camera) = 0;
  /// A keyframe pose T_W_C (PoseSource::kKeyframe, PoseFrame::kCamera) with its id and a
  /// revision that rises each time the keyframe is re-estimated.
  virtual void on_keyframe(const PoseEstimate& keyframe) = 0;
};

struct SlamStageTimings {
  double image_load_s = 0;
  double front_end_s = 0;
  double tracking_s = 0;
  double local_ba_s = 0;
  double global_ba_s = 0;
  double loop_closure_s = 0;
};

/// What the stage did, for summary.json's "slam".
struct SlamStageStats {
  std::uint64_t frames = 0;
  std::uint64_t frames_tracked = 0;  ///< with a SLAM pose (camera.tum from SLAM)
  std::uint64_t frames_filter = 0;   ///< without (camera.tum from the filter)
  std::uint64_t keyframes = 0;
  std::uint64_t map_points = 0;      ///< all maps, after finish()
  std::uint64_t maps = 0;
  std::uint64_t tracking_losses = 0;
  std::uint64_t recoveries = 0;
  std::uint64_t map_resets = 0;
  std::uint64_t gate_rejections = 0;
  std::uint64_t loop_candidates_tried = 0;
  std::uint64_t loop_verified = 0;
  std::uint64_t loop_closures = 0;
  std::uint64_t gnss_fixes = 0;
  std::uint64_t frames_without_prior = 0;  ///< frames the filter had no pose for
  std::uint64_t frames_vision_only = 0;    ///< SLAM poses in a vision-only map's frame
  std::uint64_t frames_rotation_only = 0;  ///< of those, before a map (centre held)
  std::uint64_t vision_only_maps = 0;
  std::map<std::string, std::uint64_t> images_skipped;  ///< missing, unreadable, wrong_size
  SlamStageTimings timings;
};

/// SLAM's state now, for the service's status (cheap: counters and the current map's size).
/// `frames_dropped` and `inputs_dropped` are the feeding pipeline's (SlamStage::status()
/// leaves them 0): frames, and GNSS fixes or IMU samples, not given to SLAM because its
/// queue was full (live only: replay's queue waits).
struct SlamStageStatus {
  std::string state;  ///< "initialising", "tracking", "lost"; "failed" (live: SLAM threw)
  std::uint64_t frames = 0, frames_tracked = 0, keyframes = 0, map_points = 0, maps = 0,
                tracking_losses = 0, images_skipped = 0;
  std::uint64_t frames_dropped = 0, inputs_dropped = 0;
};

class SlamStage {
 public:
  /// Throws std::invalid_argument when the calibration has no usable cam0 (say why).
  /// `vision_only_start`: frames without a filter pose start a vision-only map (a session
  /// without GNSS); false: they are only counted (SLAM waits for the filter's priors, so
  /// camera.tum never mixes a vision-only frame with W).
  SlamStage(const SessionCalibration& calibration, SlamSink& sink,
            std::function<void(const std::string&)> warn = {}, bool vision_only_start = false);
  ~SlamStage();
  SlamStage(const SlamStage&) = delete;
  SlamStage& operator=(const SlamStage&) = delete;

  void process(const SlamInput& input);
  /// End of input: the global bundle adjustment; its keyframe updates go to the sink.
  void finish();

  SlamStageStats stats() const;
  /// The state for a status report (on the thread that runs the stage).
  SlamStageStatus status() const;
  /// The final keyframe poses T_W_C of every map, by time (after finish()).
  std::vector<StampedPose> keyframes() const;
  /// The map points p_W of every map.
  std::vector<Eigen::Vector3d> map_points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoposed::pipeline
