#include "geoposed/fusion/gnss_position_update.hpp"

#include <gtest/gtest.h>
#include <numbers>

#include "geoposed/fusion/chi_square.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

TEST(GnssPositionUpdate, JacobianMatchesFiniteDifferences) {
  const NominalState x = testing::generic_state();
  const Eigen::Vector3d p_BA(0.3, -0.5, 1.1);
  GnssPositionMeasurement z;
  z.p_WA = Eigen::Vector3d(11.0, -3.0, 2.5);
  const Linearization<3> lin = linearize_gnss_position(x, p_BA, z);
  const auto H = testing::numerical_jacobian<3>(
      x, [&](const NominalState& s) { return linearize_gnss_position(s, p_BA, z).r; });
  EXPECT_LT((H - lin.H).norm(), 1e-8);
  EXPECT_LT((lin.r - (z.p_WA - x.p_WB - x.q_WB * p_BA)).norm(), 1e-12);
  const Linearization<2> h2 = linearize_gnss_position_horizontal(x, p_BA, z);
  EXPECT_EQ(h2.H, lin.H.topRows<2>());
}

TEST(GnssPositionUpdate, CorrectsTheBodyPositionThroughTheLeverArm) {
  // Body at the origin, yawed 90 deg; antenna 1 m along body x, i.e. at (0, 1, 0) in W.
  // The estimate is 2 m off in East. A precise fix of the true antenna must move the
  // body to the origin, not to the antenna.
  NominalState x;
  x.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  x.p_WB = Eigen::Vector3d(2.0, 0.0, 0.0);
  const Eigen::Vector3d p_BA(1.0, 0.0, 0.0);
  ErrorCovariance P = ErrorCovariance::Identity() * 1e-6;
  P.block<3, 3>(ErrorIndex::kP, ErrorIndex::kP) = Eigen::Matrix3d::Identity() * 25.0;
  GnssPositionMeasurement z;
  z.p_WA = Eigen::Vector3d(0.0, 1.0, 0.0);
  z.cov_W = Eigen::Matrix3d::Identity() * 1e-4;
  const UpdateOutcome out = ekf_update(x, P, linearize_gnss_position(x, p_BA, z), 0.0);
  ASSERT_TRUE(out.accepted());
  EXPECT_LT(x.p_WB.norm(), 1e-3);
  EXPECT_LT(P(0, 0), 2e-4);
  // Velocity, not observed and uncorrelated, is unchanged.
  EXPECT_EQ(x.v_WB, Eigen::Vector3d::Zero());
}

TEST(GnssPositionUpdate, GateRejectsA50mOutlier) {
  NominalState x = testing::generic_state();
  ErrorCovariance P = ErrorCovariance::Identity() * 0.01;
  P.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * 4.0;
  GnssPositionMeasurement z;
  z.p_WA = predict_antenna_position(x, Eigen::Vector3d::Zero()) + Eigen::Vector3d(50.0, 0, 0);
  z.cov_W = Eigen::Matrix3d::Identity() * 9.0;
  const double gate = chi_square_quantile(0.999, 3);
  const UpdateOutcome out =
      ekf_update(x, P, linearize_gnss_position(x, Eigen::Vector3d::Zero(), z), gate);
  EXPECT_EQ(out.status, UpdateStatus::kRejectedGate);
  z.p_WA -= Eigen::Vector3d(48.0, 0, 0);  // 2 m: well inside
  EXPECT_TRUE(
      ekf_update(x, P, linearize_gnss_position(x, Eigen::Vector3d::Zero(), z), gate).accepted());
}

}  // namespace
}  // namespace geoposed::fusion
