#include "geoposed/fusion/pose_update.hpp"

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

Linearization<3> linearize_pose_position(const NominalState& x, const PoseMeasurement& z) {
  Linearization<3> lin;
  const Eigen::Matrix3d R = x.q_WB.toRotationMatrix();
  lin.r = z.T_W_S.p - (x.p_WB + R * z.T_B_S.p);
  lin.H.block<3, 3>(0, ErrorIndex::kP).setIdentity();
  lin.H.block<3, 3>(0, ErrorIndex::kTheta) = -R * skew(z.T_B_S.p);
  lin.R = z.cov.topLeftCorner<3, 3>();
  return lin;
}

Linearization<3> linearize_pose_orientation(const NominalState& x, const PoseMeasurement& z) {
  Linearization<3> lin;
  const Eigen::Quaterniond q_WS_est = x.q_WB * z.T_B_S.q;
  lin.r = quat_log(q_WS_est.conjugate() * z.T_W_S.q);
  const Eigen::Matrix3d R_SB = z.T_B_S.q.toRotationMatrix().transpose();
  lin.H.block<3, 3>(0, ErrorIndex::kTheta) = so3_right_jacobian_inverse(-lin.r) * R_SB;
  lin.R = z.cov.bottomRightCorner<3, 3>();
  return lin;
}

Linearization<6> linearize_pose(const NominalState& x, const PoseMeasurement& z) {
  const Linearization<3> pos = linearize_pose_position(x, z);
  const Linearization<3> rot = linearize_pose_orientation(x, z);
  Linearization<6> lin;
  lin.r << pos.r, rot.r;
  lin.H.topRows<3>() = pos.H;
  lin.H.bottomRows<3>() = rot.H;
  lin.R = z.cov;
  return lin;
}

}  // namespace geoposed::fusion
