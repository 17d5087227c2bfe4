// correlated_prior.hpp: the de-weighting factor, the covariance's position / tilt / yaw
// scaling (split in W through q_WC, positive definite kept), and its effect in a bundle
// adjustment: pose priors that all share one yaw error (a correlated error, as the
// filter's is) hold the map to that error as independent priors, and let exact GNSS
// anchors turn it back once de-weighted.

#include "geoposed/slam/correlated_prior.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "ba_scene.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"

namespace geoposed::slam {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
constexpr double kDeg = std::numbers::pi / 180.0;

Matrix6d some_covariance() {
  Matrix6d A = Matrix6d::Identity();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) A(i, j) += 0.3 * std::sin(1.0 + 3 * i + 2 * j);
  return 1e-2 * A * A.transpose();
}

Eigen::Quaterniond some_camera() {
  return testing::looking_north() * Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -1, 0.2).normalized()));
}

TEST(CorrelationFactor, OneLookPerCorrelationTime) {
  EXPECT_DOUBLE_EQ(correlation_factor(40.0, 0.5), 80.0);
  EXPECT_DOUBLE_EQ(correlation_factor(40.0, 40.0), 1.0);
  EXPECT_DOUBLE_EQ(correlation_factor(40.0, 100.0), 1.0);  // further apart: independent
  EXPECT_DOUBLE_EQ(correlation_factor(0.0, 0.5), 1.0);     // off
  EXPECT_THROW(correlation_factor(40.0, 0.0), std::invalid_argument);
  EXPECT_THROW(correlation_factor(40.0, std::nan("")), std::invalid_argument);
}

TEST(DeweightedPriorCovariance, FactorsOfOneLeaveItBitForBit) {
  const Matrix6d c = some_covariance();
  EXPECT_EQ(deweighted_prior_covariance(c, some_camera(), {}), c);
}

TEST(DeweightedPriorCovariance, ScalesPositionTiltAndYawInW) {
  const Matrix6d c = some_covariance();
  const Eigen::Quaterniond q_WC = some_camera();
  const PriorDeweighting f{.position = 4.0, .tilt = 9.0, .yaw = 25.0};
  const Matrix6d out = deweighted_prior_covariance(c, q_WC, f);

  // Position block times f.position.
  const Eigen::Matrix3d pos = out.topLeftCorner<3, 3>();
  EXPECT_TRUE(pos.isApprox(4.0 * c.topLeftCorner<3, 3>(), 1e-12));
  // The orientation error carried to W: x, y (tilt) times f.tilt, z (yaw) times f.yaw,
  // the tilt-yaw cross terms times sqrt(f.tilt f.yaw).
  const Eigen::Matrix3d R = q_WC.toRotationMatrix();
  const Eigen::Matrix3d in_W = R * c.bottomRightCorner<3, 3>() * R.transpose();
  const Eigen::Matrix3d out_W = R * out.bottomRightCorner<3, 3>() * R.transpose();
  const Eigen::Vector3d s(3.0, 3.0, 5.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(out_W(i, j), s(i) * s(j) * in_W(i, j), 1e-12) << i << j;
  // Position-orientation cross terms: sqrt(f.position) times the W scaling.
  const Eigen::Matrix3d cross_W = c.topRightCorner<3, 3>() * R.transpose();
  const Eigen::Matrix3d out_cross_W = out.topRightCorner<3, 3>() * R.transpose();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(out_cross_W(i, j), 2.0 * s(j) * cross_W(i, j), 1e-12);
  // Still a covariance.
  EXPECT_TRUE(out.isApprox(out.transpose(), 0.0));
  const Eigen::SelfAdjointEigenSolver<Matrix6d> es(out);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(DeweightedPriorCovariance, RejectsFactorsBelowOne) {
  EXPECT_THROW(deweighted_prior_covariance(some_covariance(), some_camera(), {.yaw = 0.5}),
               std::invalid_argument);
  EXPECT_THROW(deweighted_prior_covariance(some_covariance(), some_camera(), {.tilt = std::nan("")}),
               std::invalid_argument);
}

/// The mean yaw (about W's z) of the keyframes' rotation errors R_est R_true^T, degrees.
double map_yaw_deg(const BaProblem& estimate, const BaProblem& truth) {
  double sum = 0;
  for (std::size_t k = 0; k < truth.keyframes.size(); ++k) {
    const Eigen::Quaterniond e = estimate.keyframes[k].T_W_C.q * truth.keyframes[k].T_W_C.q.conjugate();
    sum += 2.0 * std::atan2(e.z(), e.w()) / kDeg;
  }
  return sum / static_cast<double>(truth.keyframes.size());
}

/// The scene's truth; the map and the priors (0.3 m, 0.5 deg) rotated by 1.5 deg of yaw
/// about the first keyframe (the error every prior shares); exact anchors (0.1 m) at
/// every keyframe; the priors' covariances de-weighted by f (1: as independent).
double map_yaw_after_ba(double yaw_factor) {
  const BaProblem truth = testing::make_scene(20, 400);
  BaProblem problem = truth;
  const Eigen::Quaterniond q_err(Eigen::AngleAxisd(1.5 * kDeg, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d c = truth.keyframes.front().T_W_C.p;
  for (auto& kf : problem.keyframes) {
    kf.T_W_C.q = (q_err * kf.T_W_C.q).normalized();
    kf.T_W_C.p = c + q_err * (kf.T_W_C.p - c);
  }
  for (auto& p : problem.points) p.p_W = c + q_err * (p.p_W - c);
  Matrix6d cov = Matrix6d::Zero();
  cov.diagonal() << Eigen::Vector3d::Constant(0.09), Eigen::Vector3d::Constant(std::pow(0.5 * kDeg, 2));
  for (std::size_t k = 0; k < problem.keyframes.size(); ++k) {
    const BaKeyframe& kf = problem.keyframes[k];
    problem.pose_priors.push_back(BaPosePrior{
        .keyframe_id = kf.id,
        .T_W_C = kf.T_W_C,
        .covariance = deweighted_prior_covariance(cov, kf.T_W_C.q, {.yaw = yaw_factor})});
    problem.gnss_anchors.push_back(BaGnssAnchor{.keyframe_id = kf.id,
                                                .p_W_antenna = truth.keyframes[k].T_W_C.p,
                                                .cov_W = 0.01 * Eigen::Matrix3d::Identity(),
                                                .bias_id = std::nullopt});
  }
  BaOptions options;
  options.max_iterations = 100;
  bundle_adjust(problem, options);
  return map_yaw_deg(problem, truth);
}

TEST(DeweightedPriorCovariance, ACorrelatedYawErrorInThePriorsGivesWayToTheAnchors) {
  const double independent = map_yaw_after_ba(1.0);
  const double deweighted = map_yaw_after_ba(correlation_factor(40.0, 1.0));  // 1 s apart
  // As independent, twenty 0.5 deg priors outweigh the anchors: most of the 1.5 deg stays.
  EXPECT_GT(std::abs(independent), 0.9);
  // De-weighted, about one prior's worth is left against the anchors.
  EXPECT_LT(std::abs(deweighted), 0.5 * std::abs(independent));
  EXPECT_LT(std::abs(deweighted), 0.5);
}

}  // namespace
}  // namespace geoposed::slam
