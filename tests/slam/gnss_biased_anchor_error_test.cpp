// GnssBiasedAnchorError: zero at the truth (antenna + bias = fix), whitened by the white
// covariance, the bias enters with identity, Jacobians vs central differences.

#include "geoposed/slam/residuals/gnss_biased_anchor_error.hpp"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <memory>

#include "geoposed/core/pose.hpp"
#include "geoposed/slam/residuals/gnss_anchor_error.hpp"
#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using testing::as_block;

Pose camera() {
  Pose T_W_C;
  T_W_C.q = Eigen::Quaterniond(Eigen::AngleAxisd(-1.3, Eigen::Vector3d(0.2, -0.7, 0.4).normalized()));
  T_W_C.p = Eigen::Vector3d(-4.0, 20.0, 1.7);
  return T_W_C;
}

const Eigen::Vector3d kLeverC(0.0, -0.08, 0.02);
const Eigen::Vector3d kBias(1.2, -0.8, 2.1);

Eigen::Matrix3d white_covariance() {
  Eigen::Matrix3d cov;
  cov << 0.25, 0.03, 0.01, 0.03, 0.16, -0.02, 0.01, -0.02, 0.64;
  return cov;
}

TEST(GnssBiasedAnchorError, ZeroWhenTheFixIsTheAntennaPlusTheBias) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d fix = T_W_C * kLeverC + kBias;
  const GnssBiasedAnchorError error(fix, kLeverC, *sqrt_information<3>(white_covariance()));
  Eigen::Vector3d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), kBias.data(), r.data()));
  EXPECT_LT(r.norm(), 1e-12);
  // Without the bias the same fix is off by exactly the bias.
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), zero.data(), r.data()));
  EXPECT_LT((r - *sqrt_information<3>(white_covariance()) * (-kBias)).norm(), 1e-9);
}

TEST(GnssBiasedAnchorError, IsWhitenedByTheWhiteCovarianceAndEqualsTheUnbiasedAnchorAtZeroBias) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d e(0.4, 0.1, -0.9);  // predicted antenna + bias - fix
  const Eigen::Vector3d fix = T_W_C * kLeverC + kBias - e;
  const Eigen::Matrix3d cov = white_covariance();
  const Eigen::Matrix3d S = *sqrt_information<3>(cov);
  const GnssBiasedAnchorError error(fix, kLeverC, S);
  Eigen::Vector3d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), kBias.data(), r.data()));
  EXPECT_NEAR(r.squaredNorm(), e.dot(cov.inverse() * e), 1e-9);

  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const GnssAnchorError unbiased(fix, kLeverC, S);
  Eigen::Vector3d r_biased, r_unbiased;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), zero.data(), r_biased.data()));
  ASSERT_TRUE(unbiased(T_W_C.q.coeffs().data(), T_W_C.p.data(), r_unbiased.data()));
  EXPECT_LT((r_biased - r_unbiased).norm(), 1e-12);
}

TEST(GnssBiasedAnchorError, JacobiansMatchCentralDifferences) {
  const Pose T_W_C = camera();
  std::unique_ptr<ceres::CostFunction> f(GnssBiasedAnchorError::create(
      Eigen::Vector3d(-3.0, 21.0, 3.0), kLeverC, *sqrt_information<3>(white_covariance())));
  ASSERT_EQ(f->num_residuals(), 3);
  ASSERT_EQ(f->parameter_block_sizes(), (std::vector<int>{4, 3, 3}));
  ceres::EigenQuaternionManifold quaternion;
  const auto check = testing::check_jacobians(
      *f, {as_block(T_W_C.q), as_block(T_W_C.p), as_block(kBias)}, {&quaternion, nullptr, nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 1.0);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

}  // namespace
}  // namespace geoposed::slam::residuals
