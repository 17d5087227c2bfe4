// PosePriorError: zero at the truth, whitened [dp (W), dtheta (C)] in PoseEstimate's
// convention, Jacobians vs central differences (also at the truth, where Log is at its
// singular-looking branch); whitening.hpp's checks of the covariance.

#include "geoposed/slam/residuals/pose_prior_error.hpp"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using testing::as_block;

Pose prior_pose() {
  Pose T;
  T.q = Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d(-0.3, 0.9, 0.2).normalized()));
  T.p = Eigen::Vector3d(-7.0, 3.0, 0.4);
  return T;
}

Matrix6d covariance() {
  Matrix6d A = Matrix6d::Identity();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) A(i, j) += 0.2 * std::cos(2.0 + 5 * i + j);
  }
  return 1e-2 * A * A.transpose();
}

Vector6d evaluate(const PosePriorError& error, const Pose& T_W_C) {
  Vector6d r;
  EXPECT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), r.data()));
  return r;
}

TEST(PosePriorError, ZeroAtTheTruth) {
  const PosePriorError error(prior_pose(), *sqrt_information<6>(covariance()));
  EXPECT_LT(evaluate(error, prior_pose()).norm(), 1e-12);
  Pose flipped = prior_pose();  // -q is the same rotation
  flipped.q.coeffs() = -flipped.q.coeffs();
  EXPECT_LT(evaluate(error, flipped).norm(), 1e-12);
}

TEST(PosePriorError, IsTheWhitenedErrorInPoseEstimateConvention) {
  const Eigen::Vector3d dp(0.2, -0.1, 0.05), dtheta(-0.04, 0.02, 0.07);
  Pose estimate = prior_pose();  // p = p_prior + dp, q = q_prior * Exp(dtheta)
  estimate.p += dp;
  estimate.q =
      estimate.q * Eigen::Quaterniond(Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()));
  Vector6d e;
  e << dp, dtheta;
  const Matrix6d S = *sqrt_information<6>(covariance());
  const Vector6d r = evaluate(PosePriorError(prior_pose(), S), estimate);
  EXPECT_LT((r - S * e).norm(), 1e-9 * (S * e).norm());
  EXPECT_NEAR(r.squaredNorm(), e.dot(covariance().inverse() * e), 1e-8 * r.squaredNorm());
  Vector6d sigma;
  sigma << 1.0, 2.0, 0.5, 0.1, 0.05, 0.2;
  const Vector6d r_diagonal = evaluate(
      PosePriorError(prior_pose(), *sqrt_information<6>(Matrix6d(sigma.cwiseAbs2().asDiagonal()))),
      estimate);
  EXPECT_LT((r_diagonal - e.cwiseQuotient(sigma)).norm(), 1e-9);
}

TEST(PosePriorError, JacobiansMatchCentralDifferences) {
  std::unique_ptr<ceres::CostFunction> f(
      PosePriorError::create(prior_pose(), *sqrt_information<6>(covariance())));
  ASSERT_EQ(f->num_residuals(), 6);
  ceres::EigenQuaternionManifold quaternion;
  Pose away = prior_pose();
  away.q =
      away.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized()));
  away.p += Eigen::Vector3d(1, -2, 0.5);
  for (const Pose& at : {away, prior_pose()}) {
    const auto check =
        testing::check_jacobians(*f, {as_block(at.q), as_block(at.p)}, {&quaternion, nullptr});
    ASSERT_TRUE(check.evaluated);
    EXPECT_GT(check.max_abs_jacobian, 1.0);
    EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
  }
}

TEST(Whitening, SquareRootInformationInvertsTheCovariance) {
  const Matrix6d S = *sqrt_information<6>(covariance());
  EXPECT_LT((S.transpose() * S - covariance().inverse()).norm(),
            1e-9 * covariance().inverse().norm());
}

TEST(Whitening, RejectsCovariancesThatAreNotSymmetricPositiveDefinite) {
  Eigen::Matrix3d singular = Eigen::Matrix3d::Identity();
  singular(2, 2) = 0;
  Eigen::Matrix3d negative = Eigen::Matrix3d::Identity();
  negative(1, 1) = -1;
  Eigen::Matrix3d asymmetric = Eigen::Matrix3d::Identity();
  asymmetric(0, 1) = 0.5;
  Eigen::Matrix3d not_finite = Eigen::Matrix3d::Identity();
  not_finite(0, 0) = std::numeric_limits<double>::quiet_NaN();
  for (const auto& bad :
       {singular, negative, asymmetric, not_finite, Eigen::Matrix3d::Zero().eval()}) {
    EXPECT_FALSE(sqrt_information<3>(bad).has_value()) << bad;
  }
  EXPECT_TRUE(sqrt_information<3>(Eigen::Matrix3d::Identity() * 1e-8).has_value());
}

}  // namespace
}  // namespace geoposed::slam::residuals
