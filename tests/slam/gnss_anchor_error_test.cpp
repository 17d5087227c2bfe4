// GnssAnchorError: zero at the truth, whitened by cov_W, Jacobians vs central differences.

#include "geoposed/slam/residuals/gnss_anchor_error.hpp"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <memory>

#include "geoposed/core/pose.hpp"
#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using testing::as_block;

Pose camera() {
  Pose T_W_C;
  T_W_C.q = Eigen::Quaterniond(Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.5, 0.1, 0.8).normalized()));
  T_W_C.p = Eigen::Vector3d(12.0, -3.0, 1.5);
  return T_W_C;
}

const Eigen::Vector3d kLeverC(0.12, -0.35, 0.05);

Eigen::Matrix3d correlated_covariance() {
  Eigen::Matrix3d cov;
  cov << 0.04, 0.01, -0.005, 0.01, 0.09, 0.002, -0.005, 0.002, 0.25;
  return cov;
}

TEST(GnssAnchorError, ZeroAtTheTruth) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d fix = T_W_C * kLeverC;
  const GnssAnchorError error(fix, kLeverC, *sqrt_information<3>(correlated_covariance()));
  Eigen::Vector3d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), r.data()));
  EXPECT_LT(r.norm(), 1e-12);
}

TEST(GnssAnchorError, IsWhitenedByTheFixCovariance) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d e(0.3, -0.2, 0.7);  // predicted antenna - fix
  const Eigen::Vector3d fix = T_W_C * kLeverC - e;
  const Eigen::Matrix3d cov = correlated_covariance();
  const Eigen::Matrix3d S = *sqrt_information<3>(cov);
  const GnssAnchorError error(fix, kLeverC, S);
  Eigen::Vector3d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), r.data()));
  EXPECT_LT((r - S * e).norm(), 1e-9);
  EXPECT_NEAR(r.squaredNorm(), e.dot(cov.inverse() * e), 1e-9);
  // Diagonal covariance: each axis in its own sigmas.
  const Eigen::Vector3d sigma(0.5, 2.0, 0.1);
  const GnssAnchorError diagonal(
      fix, kLeverC, *sqrt_information<3>(sigma.cwiseAbs2().asDiagonal().toDenseMatrix()));
  ASSERT_TRUE(diagonal(T_W_C.q.coeffs().data(), T_W_C.p.data(), r.data()));
  EXPECT_LT((r - e.cwiseQuotient(sigma)).norm(), 1e-9);
}

TEST(GnssAnchorError, JacobiansMatchCentralDifferences) {
  const Pose T_W_C = camera();
  std::unique_ptr<ceres::CostFunction> f(GnssAnchorError::create(
      Eigen::Vector3d(11.0, -2.5, 2.0), kLeverC, *sqrt_information<3>(correlated_covariance())));
  ASSERT_EQ(f->num_residuals(), 3);
  ceres::EigenQuaternionManifold quaternion;
  const auto check =
      testing::check_jacobians(*f, {as_block(T_W_C.q), as_block(T_W_C.p)}, {&quaternion, nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 1.0);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

}  // namespace
}  // namespace geoposed::slam::residuals
