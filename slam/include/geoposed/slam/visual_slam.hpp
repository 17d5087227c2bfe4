#pragma once
// VisualSlam: keyframe monocular SLAM anchored to GNSS (issue 12), as one plain,
// deterministic object. The daemon feeds it camera frames, each with the fused filter's
// camera pose at the frame's exposure time as a prior, and GNSS fixes; it returns the
// refined camera pose of each frame and the keyframes it refined.
//
//   frame -> FeatureTracker -> (no map) initialise: 5-point RANSAC between two keyframes
//                                       with parallax, triangulate; scale and placement from
//                                       the fused poses (the map is metric and in W at once)
//                           -> (map)    track: P3P RANSAC against map points, refined, the
//                                       fused pose as prior; keyframe policy
//            new keyframe  -> triangulate new points; local bundle adjustment over a
//                             sliding window (reprojection + GNSS anchors + IMU-track
//                             relative poses); cull points
//   finish()               -> global bundle adjustment over all keyframes
//
// No threads, no I/O: the same inputs in the same order give the same outputs. The
// daemon decides which thread runs it (and, live, drops frames when it falls behind).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/time.hpp"

namespace geoposed::slam {

struct VisualSlamConfig;  // visual_slam_config.hpp

/// One camera frame for SLAM.
struct SlamFrame {
  TimestampNs t_ns = 0;      ///< exposure time on the IMU clock (t_cam + timeshift)
  std::uint64_t sequence = 0;
  cv::Mat image;             ///< 8-bit grey or BGR; empty when the image could not be read
  /// The filter's camera pose T_W_C at t_ns with covariance (PoseFrame::kCamera), when the
  /// filter is initialised.
  std::optional<PoseEstimate> prior;
};

enum class TrackingState { kNotInitialised, kTracking, kLost };

/// A keyframe pose that (re)appeared: publish it with its revision.
struct KeyframeUpdate {
  std::uint64_t keyframe_id = 0;
  std::uint32_t revision = 0;  ///< rises each time the keyframe is re-estimated
  TimestampNs t_ns = 0;
  Pose T_W_C;
};

struct SlamFrameResult {
  TimestampNs t_ns = 0;
  TrackingState state = TrackingState::kNotInitialised;
  /// The refined camera pose (PoseSource::kSlam) when tracking; nullopt otherwise.
  std::optional<PoseEstimate> camera;
  bool keyframe = false;                 ///< this frame became a keyframe
  std::vector<KeyframeUpdate> keyframes; ///< keyframes refined while processing this frame
};

}  // namespace geoposed::slam
