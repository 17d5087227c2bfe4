// RelativePoseError: zero at the truth, whitened [dp (Ca), dtheta (Cb)], Jacobians vs
// central differences.

#include "geoposed/slam/residuals/relative_pose_error.hpp"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <memory>

#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using testing::as_block;

Pose pose(double angle, Eigen::Vector3d axis, Eigen::Vector3d p) {
  Pose T;
  T.q = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
  T.p = p;
  return T;
}

Matrix6d correlated_covariance() {
  Matrix6d A = Matrix6d::Identity();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) A(i, j) += 0.1 * std::sin(1.0 + i * 6 + j);
  }
  return 1e-3 * A * A.transpose();
}

Vector6d evaluate(const RelativePoseError& error, const Pose& T_W_Ca, const Pose& T_W_Cb) {
  Vector6d r;
  EXPECT_TRUE(error(T_W_Ca.q.coeffs().data(), T_W_Ca.p.data(), T_W_Cb.q.coeffs().data(),
                    T_W_Cb.p.data(), r.data()));
  return r;
}

TEST(RelativePoseError, ZeroAtTheTruth) {
  const Pose T_W_Ca = pose(0.7, {1, 2, 3}, {4, -1, 2});
  const Pose T_W_Cb = pose(-1.2, {0, 1, -1}, {5, 0.5, 1});
  const RelativePoseError error(T_W_Ca.inverse() * T_W_Cb,
                                *sqrt_information<6>(correlated_covariance()));
  EXPECT_LT(evaluate(error, T_W_Ca, T_W_Cb).norm(), 1e-9);
}

TEST(RelativePoseError, IsTheWhitenedErrorInItsConvention) {
  const Pose T_W_Ca = pose(0.7, {1, 2, 3}, {4, -1, 2});
  const Pose T_W_Cb = pose(-1.2, {0, 1, -1}, {5, 0.5, 1});
  const Pose T_Ca_Cb = T_W_Ca.inverse() * T_W_Cb;
  // The measurement is the truth moved by -[dp, dtheta]: T_true = T_meas "+" [dp, dtheta].
  const Eigen::Vector3d dp(0.05, -0.02, 0.1), dtheta(0.01, 0.03, -0.02);
  Pose measured;
  measured.p = T_Ca_Cb.p - dp;
  measured.q =
      T_Ca_Cb.q *
      Eigen::Quaterniond(Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized())).conjugate();
  Vector6d e;
  e << dp, dtheta;
  const Matrix6d cov = correlated_covariance();
  const Matrix6d S = *sqrt_information<6>(cov);
  const Vector6d r = evaluate(RelativePoseError(measured, S), T_W_Ca, T_W_Cb);
  EXPECT_LT((r - S * e).norm(), 1e-8 * (S * e).norm());
  EXPECT_NEAR(r.squaredNorm(), e.dot(cov.inverse() * e), 1e-8 * r.squaredNorm());
  // Diagonal: each component in its own sigmas.
  Vector6d sigma;
  sigma << 0.1, 0.2, 0.3, 0.01, 0.02, 0.03;
  const Matrix6d diagonal = sigma.cwiseAbs2().asDiagonal();
  const Vector6d r_diagonal =
      evaluate(RelativePoseError(measured, *sqrt_information<6>(diagonal)), T_W_Ca, T_W_Cb);
  EXPECT_LT((r_diagonal - e.cwiseQuotient(sigma)).norm(), 1e-8);
}

TEST(RelativePoseError, JacobiansMatchCentralDifferences) {
  const Pose T_W_Ca = pose(0.7, {1, 2, 3}, {4, -1, 2});
  const Pose T_W_Cb = pose(-1.2, {0, 1, -1}, {5, 0.5, 1});
  const Pose measured = pose(0.3, {1, 0, 0}, {0.5, 0.2, -0.4});  // far from the estimate
  std::unique_ptr<ceres::CostFunction> f(
      RelativePoseError::create(measured, *sqrt_information<6>(correlated_covariance())));
  ASSERT_EQ(f->num_residuals(), 6);
  ceres::EigenQuaternionManifold quaternion;
  const auto check = testing::check_jacobians(
      *f, {as_block(T_W_Ca.q), as_block(T_W_Ca.p), as_block(T_W_Cb.q), as_block(T_W_Cb.p)},
      {&quaternion, nullptr, &quaternion, nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 1.0);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

}  // namespace
}  // namespace geoposed::slam::residuals
