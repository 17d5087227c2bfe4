#pragma once
// Refiner: the offline, non-causal bundle adjustment of a whole session (issue 13,
// `geoposed refine`): the bundle-adjusted reference trajectory of the camera.
//
// Unlike VisualSlam (causal, keyframes, sliding windows, map resets) it sees the whole
// session before it decides anything:
//
//   add_frame (every frame, in time order) -> FeatureTracker; ORB descriptors at the
//                                             features of every loop_stride-th frame
//   add_gnss                                -> the fixes (antenna in W, covariance)
//   solve()  -> 1. every feature track triangulated with the filter's camera poses
//               2. loops: descriptor frames near in position (the filter's/GNSS's, with
//                  their covariance) and direction, >= min_age apart, not connected,
//                  matched by ORB, verified by P3P RANSAC: the matched tracks are merged
//               3. registration: each frame's tracked points to P3P RANSAC; a frame with
//                  enough inliers (and a pose near its prior) is registered
//               4. ONE bundle adjustment over all registered frames and points:
//                  reprojection (Huber), GNSS anchors with the lever arm and the fix's
//                  covariance (Cauchy; with the Gauss-Markov bias chain by default), the
//                  filter's relative motion between consecutive registered frames, the
//                  filter's absolute poses de-weighted for their time correlation
//                  (correlated_prior.hpp), and the merged loop tracks
//               5. Ceres' covariance of the registered frames' poses (every
//                  covariance_stride-th)
//
// A plain deterministic object: no threads, no I/O; the same frames and fixes in the
// same order give bit-identical results. Frames without a usable image, or with too
// few inliers, are not registered (and are not in the result). Memory: the features'
// ids and bearings of every frame (about 200 per frame), no images.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"
#include "geoposed/slam/feature_tracker.hpp"
#include "geoposed/slam/geometry.hpp"
#include "geoposed/slam/keyframe_descriptors.hpp"
#include "geoposed/slam/visual_slam.hpp"

namespace geoposed::slam {

constexpr double kRefinerDeg = 3.14159265358979323846 / 180.0;

/// Loop detection of the refiner (as LoopCloser's tests, over frames instead of keyframes).
struct RefinerLoopConfig {
  bool enabled = true;
  int stride_frames = 10;  ///< every this many frames gets descriptors (a loop frame)
  DurationNs min_age_ns = 20 * kNanosecondsPerSecond;
  double search_radius_m = 4.0;  ///< + search_sigmas sqrt(tr P_a + tr P_b) of the priors
  double search_sigmas = 3.0;
  double max_axis_angle_rad = 30.0 * kRefinerDeg;
  int max_candidates = 3;  ///< nearest candidates tried per loop frame
  int max_hamming = 64;
  double ratio = 0.8;
  int min_matches = 20;
  int min_inliers = 20;
  double max_correction_rad = 10.0 * kRefinerDeg;  ///< verified pose vs the prior
};

struct RefinerConfig {
  FeatureTrackerConfig tracker;
  /// Rounds of triangulation, registration and adjustment (>= 1). The first triangulates
  /// with the filter's poses, whose relative motion is off by decimetres over a second,
  /// so with loose thresholds; each later one re-triangulates every track with the
  /// adjusted poses, with the tight ones. Loops are detected in the last round.
  int rounds = 2;
  /// Triangulation of each track (max_error_rad is set from the pixel thresholds below).
  TriangulationConfig triangulation{.min_parallax_rad = 1.0 * kRefinerDeg,
                                    .max_error_rad = 4.0 / 500.0,
                                    .max_depth_m = 200.0};
  double initial_triangulation_error_px = 15.0;  ///< first round, in every view
  double triangulation_error_px = 4.0;           ///< later rounds
  int min_track_views = 2;            ///< shorter tracks are not triangulated
  int max_triangulation_views = 12;   ///< evenly spaced views of a long track
  /// Registration: P3P RANSAC of a frame's tracked points (first round, later rounds).
  double initial_registration_threshold_px = 8.0;
  double registration_threshold_px = 3.0;
  int min_registration_inliers = 10;
  int ransac_max_iterations = 200;
  std::uint64_t ransac_seed = 1;
  /// A registered pose must be within gate_sigmas of the prior plus the margin.
  double gate_sigmas = 5.0;
  double gate_margin_m = 1.0;
  double gate_margin_rad = 5.0 * kRefinerDeg;
  RefinerLoopConfig loop;

  double pixel_sigma = 1.0;  ///< image noise [px]
  /// Frames that could not be registered stay in the adjustment, held by their priors
  /// only (not in the result): the filter's motion frame by frame carries the track
  /// across a gap in the images (a corner that loses every track). Off (the default;
  /// on it was no better on the tuning seeds 1 and 4, docs/refine.md): the registered
  /// frames only, one relative prior over the whole gap.
  bool chain_unregistered_frames = false;
  BaOptions ba{.max_iterations = 50, .dense_schur_max_keyframes = 40};
  /// Covariance of every covariance_stride-th registered frame (0: none).
  int covariance_stride = 1;

  /// Priors without a covariance: these sigmas.
  double prior_sigma_m = 0.5;
  double prior_sigma_rad = 2.0 * kRefinerDeg;
  /// Relative motion between consecutive registered frames (the filter's): sigma =
  /// floor + rate dt. VisualSlam's 10 cm/s, chained over ten frames a second, held the
  /// map to the filter's motion (whose 1 s displacement is off by 0.1-0.6 m, docs/slam.md)
  /// and gave the tuning seeds a 5 % scale error; 30 cm/s lets vision shape the track.
  double relative_sigma_m_floor = 0.02;
  double relative_sigma_m_per_s = 0.30;
  double relative_sigma_rad_floor = 0.2 * kRefinerDeg;
  double relative_sigma_rad_per_s = 0.5 * kRefinerDeg;
  /// The filter's absolute pose priors: each counted as dt / tau of an independent look
  /// (correlated_prior.hpp), dt the time since the previous registered frame (1 s for
  /// the first). Position and yaw 40 s (the filter's GNSS correlation time); tilt not
  /// de-weighted (nothing else holds the tilt). With a prior on every frame (10-20 Hz)
  /// this is what keeps 1000 filter poses from outweighing the fixes.
  double pose_prior_position_correlation_s = 40.0;
  double pose_prior_yaw_correlation_s = 40.0;
  double pose_prior_tilt_correlation_s = 0.0;

  /// GNSS anchors: the nearest registered frame within this of the fix.
  DurationNs gnss_anchor_max_dt_ns = 50'000'000;
  /// GNSS bias chain (VisualSlamConfig::gnss_bias; docs/slam.md, "GNSS bias").
  bool gnss_bias = true;
  double gnss_bias_tau_s = 40.0;
  double gnss_white_share = 0.3;
};

/// One frame for the refiner.
struct RefineFrameInput {
  TimestampNs t_ns = 0;  ///< exposure on the session (IMU) clock
  std::uint64_t sequence = 0;
  cv::Mat image;         ///< empty when unreadable: not usable (a gap in the tracks)
  PoseEstimate prior;    ///< the filter's camera pose T_W_C at t_ns (initialised)
};

/// A registered frame after the adjustment.
struct RefinedFrame {
  TimestampNs t_ns = 0;
  std::uint64_t sequence = 0;
  Pose T_W_C;
  int inliers = 0;  ///< observations kept after the adjustment
  /// Covariance of [dp (W), dtheta (C)], when computed (covariance_stride).
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;
};

/// Wall time per part [s] (informational; not part of the results).
struct RefineTimings {
  double tracking_s = 0, triangulation_s = 0, loops_s = 0, registration_s = 0, ba_s = 0;
};

struct RefineStats {
  std::size_t frames = 0, frames_usable = 0, frames_registered = 0;
  std::size_t tracks = 0, tracks_triangulated = 0;
  std::size_t tracks_short = 0;  ///< fewer than min_track_views
  /// Tracks not triangulated, by TriangulationStatus name ("low parallax", ...).
  std::map<std::string, std::size_t> tracks_rejected;
  std::size_t registration_rejected_inliers = 0, registration_rejected_gate = 0;
  std::size_t loop_frames = 0, loop_candidates_tried = 0, loop_verified = 0,
              loop_tracks_merged = 0;
  std::size_t points = 0, observations = 0, observation_outliers = 0;
  std::size_t gnss_fixes = 0, gnss_anchors = 0;
  std::size_t relative_priors = 0, pose_priors = 0;
  double reprojection_rms_px = 0, reprojection_rms_px_all = 0;
  /// |antenna(T_W_C) - fix| over the anchors, horizontal and vertical RMS [m]; and the
  /// white part (after the estimated bias), when the bias chain is on.
  double gnss_residual_rms_h_m = 0, gnss_residual_rms_v_m = 0;
  double gnss_white_residual_rms_h_m = 0, gnss_white_residual_rms_v_m = 0;
  /// The same before the adjustment (the filter's poses).
  double gnss_prior_residual_rms_h_m = 0, gnss_prior_residual_rms_v_m = 0;
  BaReport ba;  ///< without the covariances (in the frames)
  std::size_t covariance_frames = 0;
  std::string covariance_error;
  RefineTimings timings;
};

struct RefineResult {
  std::vector<RefinedFrame> frames;      ///< registered, by time
  std::vector<Eigen::Vector3d> points;   ///< adjusted points with >= 2 inlier views
  RefineStats stats;
};

class Refiner {
 public:
  /// `camera`: cam0 (its T_cam_imu is T_C_B); `p_imu_antenna`: the GNSS lever arm in B.
  /// Throws std::invalid_argument when the camera is unusable.
  Refiner(const CameraCalibration& camera, const Eigen::Vector3d& p_imu_antenna,
          RefinerConfig config = {});

  /// Frames in time order, each with the filter's pose (prior.initialised).
  void add_frame(const RefineFrameInput& frame);
  void add_gnss(const SlamGnssFix& fix);
  std::size_t frames() const { return frames_.size(); }

  /// Steps 1-5 of the top of this file; `on_stage` (optional) is told each step's name.
  RefineResult solve(const std::function<void(const std::string&)>& on_stage = {});

 private:
  struct FrameData {
    TimestampNs t_ns = 0;
    std::uint64_t sequence = 0;
    Pose prior;
    Eigen::Matrix<double, 6, 6> prior_covariance;
    std::vector<std::uint64_t> ids;
    std::vector<Eigen::Vector3d> bearings;
    DescriptorMap descriptors;
    bool usable = false;
  };

  RefinerConfig config_;
  FeatureTracker tracker_;
  Eigen::Vector3d p_C_antenna_;
  double focal_px_;
  std::vector<FrameData> frames_;
  std::vector<SlamGnssFix> gnss_;
  std::optional<Pose> last_prior_;
  double tracking_s_ = 0;
};

}  // namespace geoposed::slam
