#pragma once
// When a tracked frame becomes a keyframe, and the parallax measure it (and the map's
// initialisation) uses. Pure functions: no state.

#include <Eigen/Core>
#include <cstdint>
#include <map>

#include "geoposed/core/time.hpp"

namespace geoposed::slam {

struct KeyframePolicyConfig {
  /// A new keyframe when the frame tracks fewer map points than this fraction of what
  /// the last keyframe tracked ...
  double min_tracked_ratio = 0.6;
  /// ... or its median rotation-compensated parallax to the last keyframe exceeds this ...
  double max_parallax_rad = 4.0 * 3.14159265358979 / 180.0;
  /// ... or this long after the last keyframe.
  DurationNs max_interval_ns = kNanosecondsPerSecond;
  /// Never sooner than this after the last keyframe.
  DurationNs min_interval_ns = 100'000'000;
};

/// What the policy looks at for one tracked frame.
struct KeyframeCandidate {
  int tracked_points = 0;        ///< map points tracked (inliers) in this frame
  int last_keyframe_points = 0;  ///< map points the last keyframe had
  DurationNs since_last_keyframe_ns = 0;
  double median_parallax_rad = 0;
};

bool is_new_keyframe(const KeyframeCandidate& candidate, const KeyframePolicyConfig& config);

/// Median angle [rad] between the bearings of features seen in both a and b (same id),
/// after removing the rotation: angle(f_a, R_a_b * f_b). 0 and `common` = 0 when none.
double median_parallax_rad(const std::map<std::uint64_t, Eigen::Vector3d>& bearings_a,
                           const std::map<std::uint64_t, Eigen::Vector3d>& bearings_b,
                           const Eigen::Matrix3d& R_a_b, int* common = nullptr);

}  // namespace geoposed::slam
