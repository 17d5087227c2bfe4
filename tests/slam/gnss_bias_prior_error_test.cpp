// GnssBiasPriorError: zero at the prior's mean, whitened by its covariance, Jacobian vs
// central differences.

#include "geoposed/slam/residuals/gnss_bias_prior_error.hpp"

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <memory>

#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using testing::as_block;

Eigen::Matrix3d covariance() {
  Eigen::Matrix3d cov;
  cov << 2.0, 0.4, 0.0, 0.4, 1.5, 0.1, 0.0, 0.1, 5.0;
  return cov;
}

TEST(GnssBiasPriorError, ZeroAtTheMeanAndWhitened) {
  const Eigen::Vector3d mean(0.5, -0.2, 1.0);
  const Eigen::Matrix3d S = *sqrt_information<3>(covariance());
  const GnssBiasPriorError error(mean, S);
  Eigen::Vector3d r;
  ASSERT_TRUE(error(mean.data(), r.data()));
  EXPECT_LT(r.norm(), 1e-12);
  const Eigen::Vector3d e(1.0, 2.0, -3.0);
  const Eigen::Vector3d b = mean + e;
  ASSERT_TRUE(error(b.data(), r.data()));
  EXPECT_NEAR(r.squaredNorm(), e.dot(covariance().inverse() * e), 1e-9);
  EXPECT_LT((r - S * e).norm(), 1e-12);
}

TEST(GnssBiasPriorError, JacobianMatchesCentralDifferences) {
  std::unique_ptr<ceres::CostFunction> f(GnssBiasPriorError::create(
      Eigen::Vector3d(0.1, 0.2, 0.3), *sqrt_information<3>(covariance())));
  ASSERT_EQ(f->num_residuals(), 3);
  const auto check =
      testing::check_jacobians(*f, {as_block(Eigen::Vector3d(-1.0, 0.5, 2.0))}, {nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 0.4);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

}  // namespace
}  // namespace geoposed::slam::residuals
