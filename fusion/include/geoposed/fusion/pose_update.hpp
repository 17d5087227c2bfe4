#pragma once
// Generic pose / position update of a sensor frame S rigidly attached to B (T_B_S), as
// the SLAM back end delivers it (late: at the time the image was taken).
//
// Position:     h = p_WB + R_WB p_BS,            H_p = I, H_theta = -R_WB [p_BS]x
// Orientation:  q_WS = q_WB q_BS, r_theta = Log(q_WS_est^-1 q_WS_meas) (error in S),
//               H_theta = Jr^-1(-r_theta) R_SB
// The covariance is [position (W), orientation (S)], as PoseEstimate::covariance.
// Either part may be left out: position only (has_orientation = false: the first 3 rows
// and columns of cov) or orientation only (has_position = false: the last 3), e.g. the
// SLAM map's attitude without its GNSS-anchored position (docs/slam.md, "Feedback").

#include "geoposed/core/pose.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/fusion/ekf_update.hpp"

namespace geoposed::fusion {

struct PoseMeasurement {
  TimestampNs t_ns = 0;
  Pose T_W_S;                   ///< measured pose of S in W
  Pose T_B_S;                   ///< extrinsics (identity: S = B)
  bool has_orientation = true;  ///< false: position-only update (first 3 rows of cov)
  bool has_position = true;     ///< false: orientation-only update (last 3 rows of cov)
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Identity();
};

/// 6-dof pose residual [p (W), theta (S)].
Linearization<6> linearize_pose(const NominalState& x, const PoseMeasurement& z);
/// Position of S only.
Linearization<3> linearize_pose_position(const NominalState& x, const PoseMeasurement& z);
/// Orientation of S only [theta (S)].
Linearization<3> linearize_pose_orientation(const NominalState& x, const PoseMeasurement& z);

}  // namespace geoposed::fusion
