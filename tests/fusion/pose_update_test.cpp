#include "geoposed/fusion/pose_update.hpp"

#include <gtest/gtest.h>

#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

PoseMeasurement measurement_of(const NominalState& truth) {
  PoseMeasurement z;
  z.T_B_S.q = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 1, 0).normalized()));
  z.T_B_S.p = Eigen::Vector3d(0.05, -0.1, 0.02);
  Pose T_W_B;
  T_W_B.q = truth.q_WB;
  T_W_B.p = truth.p_WB;
  z.T_W_S = T_W_B * z.T_B_S;
  z.cov = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
  return z;
}

TEST(PoseUpdate, JacobianMatchesFiniteDifferences) {
  const NominalState x = testing::generic_state();
  NominalState truth = x;
  ErrorVector d = ErrorVector::Zero();
  d.head<6>() << 0.3, -0.2, 0.1, 0.2, -0.1, 0.3;  // a visibly different pose
  inject_error(truth, d);
  const PoseMeasurement z = measurement_of(truth);
  const Linearization<6> lin = linearize_pose(x, z);
  const auto H = testing::numerical_jacobian<6>(
      x, [&](const NominalState& s) { return linearize_pose(s, z).r; });
  EXPECT_LT((H - lin.H).norm(), 1e-7);
  const Linearization<3> pos = linearize_pose_position(x, z);
  EXPECT_EQ(pos.H, lin.H.topRows<3>());
  const Linearization<3> rot = linearize_pose_orientation(x, z);
  EXPECT_EQ(rot.H, lin.H.bottomRows<3>());
  EXPECT_EQ(rot.r, lin.r.tail<3>());
  const auto H_rot = testing::numerical_jacobian<3>(
      x, [&](const NominalState& s) { return linearize_pose_orientation(s, z).r; });
  EXPECT_LT((H_rot - rot.H).norm(), 1e-7);
}

TEST(PoseUpdate, OrientationOnlyTakesItsCovarianceBlockAndLeavesAnUncorrelatedPosition) {
  NominalState truth = testing::generic_state();
  NominalState x = truth;
  ErrorVector d = ErrorVector::Zero();
  d.head<6>() << 0.5, -0.3, 0.2, 0.02, -0.03, 0.05;
  inject_error(x, d);
  ErrorCovariance P = ErrorCovariance::Identity() * 1e-4;
  P.topLeftCorner<6, 6>() = Eigen::Matrix<double, 6, 6>::Identity() * 1.0;
  PoseMeasurement z = measurement_of(truth);
  z.has_position = false;
  z.cov.topLeftCorner<3, 3>() *= 1e6;  // must not be used
  const Linearization<3> rot = linearize_pose_orientation(x, z);
  const Eigen::Matrix3d R_rot = z.cov.bottomRightCorner<3, 3>();
  EXPECT_EQ(rot.R, R_rot);
  const Eigen::Vector3d p_before = x.p_WB;
  ASSERT_TRUE(ekf_update(x, P, rot, 0.0).accepted());
  const ErrorVector e = state_error(truth, x);
  EXPECT_LT(e.segment<3>(3).norm(), 0.002);  // the orientation error is gone
  EXPECT_LT((x.p_WB - p_before).norm(), 1e-9);  // P has no position-attitude correlation
}

TEST(PoseUpdate, RecoversTheBodyPoseFromACameraPose) {
  NominalState truth = testing::generic_state();
  NominalState x = truth;
  ErrorVector d = ErrorVector::Zero();
  d.head<6>() << 0.5, -0.3, 0.2, 0.02, -0.03, 0.05;
  inject_error(x, d);
  ErrorCovariance P = ErrorCovariance::Identity() * 1e-4;
  P.topLeftCorner<6, 6>() = Eigen::Matrix<double, 6, 6>::Identity() * 1.0;
  const PoseMeasurement z = measurement_of(truth);
  ASSERT_TRUE(ekf_update(x, P, linearize_pose(x, z), 0.0).accepted());
  const ErrorVector e = state_error(truth, x);
  EXPECT_LT(e.head<3>().norm(), 0.02);
  EXPECT_LT(e.segment<3>(3).norm(), 0.002);
}

}  // namespace
}  // namespace geoposed::fusion
