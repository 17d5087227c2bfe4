#pragma once
// A published pose estimate: what the fusion and SLAM stages hand to the publishers.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>

#include "geoposed/core/time.hpp"

namespace geoposed {

/// Which frame an estimate is the pose of.
enum class PoseFrame : int { kBody = 0, kCamera = 1 };

/// Which stage produced an estimate.
enum class PoseSource : int {
  kFilter = 0,    ///< the real-time error-state EKF (IMU + GNSS + magnetometer)
  kKeyframe = 1,  ///< a bundle-adjusted keyframe pose (may be revised later)
  kGnss = 2,      ///< a raw GNSS fix (antenna position, no orientation)
  kSlam = 3,      ///< a visual SLAM camera pose of one frame (tracked against the map)
};

/// The pose T_W_X of frame X in the world frame W (ENU at the session origin), with
/// its uncertainty. Covariance order: [position (3), orientation (3)], orientation
/// error as a rotation vector in X: q_WX_true = q_WX * Exp(dtheta).
struct PoseEstimate {
  TimestampNs t_ns = 0;
  PoseFrame frame = PoseFrame::kBody;
  PoseSource source = PoseSource::kFilter;
  Eigen::Vector3d p_WX = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WX = Eigen::Quaterniond::Identity();
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;
  std::optional<Eigen::Vector3d> v_WX;  ///< velocity in W [m/s]
  std::uint64_t keyframe_id = 0;        ///< for kKeyframe
  std::uint32_t revision = 0;           ///< for kKeyframe: bumped when re-estimated
  bool initialised = false;             ///< the filter has a full (yaw-observed) state
  /// Which parts are valid (issue 11, "no silent gaps"): the position always; the
  /// velocity when v_WX is set; the orientation when this is true. Before the filter is
  /// initialised it reports the body's position and velocity from GNSS alone, with
  /// orientation_valid false: then q_WX is the identity and the covariance's orientation
  /// rows and columns are zero (meaningless); its position block is valid.
  bool orientation_valid = true;
  /// Covariance of v_WX in W [m^2/s^2], when known.
  std::optional<Eigen::Matrix3d> v_covariance;
};

}  // namespace geoposed
