#pragma once
// VisualSlamConfig: every threshold of VisualSlam (initialisation, tracking, keyframes,
// bundle adjustment, how much the filter's priors are trusted), with the defaults the
// tests and benchmarks use. Angles in radians, times in ns, distances in metres.

#include <Eigen/Core>

#include "geoposed/core/time.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"
#include "geoposed/slam/feature_tracker.hpp"
#include "geoposed/slam/geometry.hpp"
#include "geoposed/slam/keyframe_policy.hpp"
#include "geoposed/slam/loop_closer.hpp"

#include "geoposed/slam/vision_only_init.hpp"

namespace geoposed::slam {

struct VisualSlamConfig {
  FeatureTrackerConfig tracker;
  KeyframePolicyConfig keyframes;
  TriangulationConfig triangulation;
  BaOptions local_ba;
  BaOptions global_ba{.max_iterations = 20};
  /// Loop closure after each keyframe (descriptors, candidates, verification, merge;
  /// a global bundle adjustment when a loop closes).
  LoopCloserConfig loop;

  /// RANSAC thresholds in pixels (converted with the camera's focal length).
  double ransac_threshold_px = 2.0;
  int ransac_max_iterations = 200;
  std::uint64_t ransac_seed = 1;
  /// Image-measurement standard deviation [px] for bundle adjustment.
  double pixel_sigma = 1.0;

  // Initialisation.
  double init_min_parallax_rad = 2.5 * 3.14159265358979 / 180.0;  ///< median, rotation-compensated
  int init_min_features = 40;   ///< features common to both keyframes
  int init_min_points = 30;     ///< triangulated points for a map
  DurationNs init_max_span_ns = 3 * kNanosecondsPerSecond;  ///< older first keyframe: restart

  /// Without priors (no filter pose: a session without GNSS), start a vision-only map
  /// (VisionOnlyInitialiser: arbitrary scale, W from the first frame, gravity from the
  /// IMU attitude when given). Off: frames without a prior are not processed.
  bool vision_only_start = true;
  VisionOnlyInitConfig vision_only;

  // Tracking.
  int min_tracking_inliers = 15;  ///< fewer: the frame is lost
  int reset_after_lost = 10;      ///< this many lost frames in a row: a new map
  /// Gate against the prior: a pose whose position (orientation) differs from the
  /// prior's by more than gate_sigmas sigma plus the margin is rejected.
  double gate_sigmas = 5.0;
  double gate_margin_m = 0.5;
  double gate_margin_rad = 3.0 * 3.14159265358979 / 180.0;

  // Bundle adjustment.
  int local_window = 8;  ///< keyframes adjusted by local BA; older ones are fixed
  /// A GNSS fix anchors a keyframe when it is at most this far from the keyframe's time.
  DurationNs gnss_anchor_max_dt_ns = 50'000'000;
  /// GNSS error model of the anchors (docs/slam.md, "GNSS bias"). On: each anchored
  /// keyframe has a bias b_k, the fix is antenna + b_k + white noise, and consecutive
  /// biases are linked as a first-order Gauss-Markov process (correlation time
  /// gnss_bias_tau_s); the first bias of a map has the prior N(0, Sigma_b). The fix's
  /// covariance (GST or DOPs: the receiver's total error) is split into a white part,
  /// gnss_white_share^2 of it, and the bias's stationary part, the rest. Off: every fix
  /// is an independent anchor with its whole covariance.
  bool gnss_bias = true;
  double gnss_bias_tau_s = 40.0;  ///< the filter's gnss.error_correlation_s
  double gnss_white_share = 0.3;  ///< sigma of the white part / the fix's sigma
  /// The position part of the filter's absolute pose priors is time-correlated (the
  /// filter's position is made of the same GNSS fixes the anchors are, with the same
  /// slowly wandering error), so one per keyframe would count it many times over as
  /// independent. As the filter does with GNSS fixes (fusion's gnss.error_correlation_s),
  /// each keyframe's position prior after a map's first is de-weighted by
  /// max(1, pose_prior_position_correlation_s / dt), dt the time since the previous
  /// keyframe: about one prior's worth per correlation time. 0 (the default): no
  /// de-weighting; 40 s helped within one 30 s map but hurt across map resets
  /// (docs/BENCHMARKS.md, "GNSS bias in the bundle adjustment").
  double pose_prior_position_correlation_s = 0.0;
  /// The same for the orientation, split in W into yaw and tilt (correlated_prior.hpp):
  /// the filter's yaw error wanders slowly (gyro bias, the magnetometer's error), so each
  /// keyframe's prior repeats it; the anchors over the walked track are what else fixes
  /// the map's yaw. Every keyframe's orientation prior (the map's first included, as if
  /// its predecessor were keyframes.max_interval_ns earlier) has its yaw variance times
  /// max(1, pose_prior_yaw_correlation_s / dt) and its tilt variance times
  /// max(1, pose_prior_tilt_correlation_s / dt). 0: not de-weighted. Yaw 40 s (the
  /// filter's GNSS correlation time; 20, 80 and 300 s measured on the tuning seeds),
  /// tilt not de-weighted: nothing else in the adjustment holds the map's tilt
  /// (docs/BENCHMARKS.md, "SLAM orientation after the fusion changes").
  double pose_prior_yaw_correlation_s = 40.0;
  double pose_prior_tilt_correlation_s = 0.0;
  /// The orientation de-weighting in the local adjustments too. Off (the default): global
  /// adjustments only (finish, a loop, a reset), so the live poses and tracking are as
  /// without it; on, the map's yaw moves with the anchors window by window (on the
  /// tuning seeds: better final poses on 30 s, worse on 120 s with three map resets
  /// instead of one, docs/BENCHMARKS.md).
  bool pose_prior_orientation_deweighting_in_local_ba = false;
  /// Points whose reprojection error after BA exceeds this [px] lose that observation.
  double cull_error_px = 3.0;

  /// Uncertainty of a prior without a covariance (the filter's camera poses have none):
  /// standard deviations of position [m] and orientation [rad].
  double prior_sigma_m = 0.5;
  double prior_sigma_rad = 2.0 * 3.14159265358979 / 180.0;
  /// Relative-pose prior between consecutive keyframes (the filter's motion between
  /// them): sigma = floor + rate * dt.
  double relative_sigma_m_floor = 0.02;
  double relative_sigma_m_per_s = 0.10;
  double relative_sigma_rad_floor = 0.2 * 3.14159265358979 / 180.0;
  double relative_sigma_rad_per_s = 0.5 * 3.14159265358979 / 180.0;
};

}  // namespace geoposed::slam
