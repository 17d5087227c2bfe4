// ReprojectionError: zero at the truth, in sigmas, Jacobians vs central differences.

#include "geoposed/slam/residuals/reprojection_error.hpp"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <memory>

#include "geoposed/core/pose.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using testing::as_block;

Pose camera() {
  Pose T_W_C;
  T_W_C.q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, -1.0, 0.3).normalized()));
  T_W_C.p = Eigen::Vector3d(1.0, -2.0, 0.5);
  return T_W_C;
}

const Eigen::Vector3d kPointC(0.7, -0.4, 6.0);  // in front of the camera

TEST(ReprojectionError, ZeroAtTheTruth) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d p_W = T_W_C * kPointC;
  const ReprojectionError error(kPointC.head<2>() / kPointC.z(), 1.0 / 500.0);
  Eigen::Vector2d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), p_W.data(), r.data()));
  EXPECT_LT(r.norm(), 1e-12);
}

TEST(ReprojectionError, IsTheImageErrorInSigmas) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d p_W = T_W_C * kPointC;
  const Eigen::Vector2d observed = kPointC.head<2>() / kPointC.z() + Eigen::Vector2d(0.01, -0.003);
  const double sigma = 0.002;
  const ReprojectionError error(observed, sigma);
  Eigen::Vector2d r;
  ASSERT_TRUE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), p_W.data(), r.data()));
  const Eigen::Vector3d p_C = T_W_C.inverse() * p_W;  // independently, through Pose
  const Eigen::Vector2d expected = (p_C.head<2>() / p_C.z() - observed) / sigma;
  EXPECT_NEAR(r.x(), expected.x(), 1e-9);
  EXPECT_NEAR(r.y(), expected.y(), 1e-9);
  EXPECT_NEAR(r.x(), -5.0, 1e-9);
  EXPECT_NEAR(r.y(), 1.5, 1e-9);
}

TEST(ReprojectionError, JacobiansMatchCentralDifferences) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d p_W = T_W_C * kPointC + Eigen::Vector3d(0.3, -0.2, 0.1);
  std::unique_ptr<ceres::CostFunction> f(
      ReprojectionError::create(Eigen::Vector2d(0.1, -0.05), 0.002));
  ASSERT_EQ(f->num_residuals(), 2);
  ceres::EigenQuaternionManifold quaternion;
  const auto check = testing::check_jacobians(
      *f, {as_block(T_W_C.q), as_block(T_W_C.p), as_block(p_W)}, {&quaternion, nullptr, nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 1.0);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

TEST(ReprojectionError, PointBehindTheCameraHasNoResidual) {
  const Pose T_W_C = camera();
  const Eigen::Vector3d p_W = T_W_C * Eigen::Vector3d(0.1, 0.2, -3.0);
  const ReprojectionError error(Eigen::Vector2d::Zero(), 0.002);
  Eigen::Vector2d r;
  EXPECT_FALSE(error(T_W_C.q.coeffs().data(), T_W_C.p.data(), p_W.data(), r.data()));
}

}  // namespace
}  // namespace geoposed::slam::residuals
