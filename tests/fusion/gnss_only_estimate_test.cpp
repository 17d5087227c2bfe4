// No silent gaps (issue 11): before the filter is initialised, the estimator still gives
// what GNSS determines, the body's position and velocity with their covariance.

#include "geoposed/fusion/gnss_only_estimate.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "geoposed/fusion/estimator.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

TEST(GnssOnlyEstimate, PositionAndVelocityWithCovarianceNoOrientation) {
  GnssMeasurement m;
  m.t_ns = 7'000'000'000;
  m.position.p_WA = Eigen::Vector3d(3.0, -4.0, 1.5);
  m.position.cov_W = Eigen::Vector3d(1.0, 2.0, 9.0).asDiagonal();
  GnssVelocityMeasurement v;
  v.v_WA = Eigen::Vector3d(1.2, 0.4, 0.7);
  v.cov_W = Eigen::Matrix3d::Identity() * 0.09;
  v.horizontal_only = true;  // no climb: vertical assumed 0 with 0.5 m/s
  m.velocity = v;
  const Eigen::Vector3d p_BA(0.0, 0.3, 0.4);  // 0.5 m lever arm, orientation unknown
  const PoseEstimate e = gnss_only_estimate(m, p_BA);
  EXPECT_EQ(e.t_ns, m.t_ns);
  EXPECT_FALSE(e.orientation_valid);
  EXPECT_FALSE(e.initialised);
  EXPECT_EQ(e.p_WX, m.position.p_WA);
  ASSERT_TRUE(e.covariance);
  EXPECT_NEAR((*e.covariance)(0, 0), 1.0 + 0.25, 1e-12);
  EXPECT_NEAR((*e.covariance)(2, 2), 9.0 + 0.25, 1e-12);
  EXPECT_TRUE((e.covariance->bottomRightCorner<3, 3>().isZero(0.0)));
  ASSERT_TRUE(e.v_WX && e.v_covariance);
  EXPECT_EQ(*e.v_WX, Eigen::Vector3d(1.2, 0.4, 0.0));
  EXPECT_NEAR((*e.v_covariance)(2, 2), 0.25, 1e-12);
  EXPECT_NEAR((*e.v_covariance)(0, 0), 0.09, 1e-12);

  // A 2D fix's height is known to 10 m at best; without velocity none is reported.
  m.position.horizontal_only = true;
  m.velocity.reset();
  const PoseEstimate e2 = gnss_only_estimate(m, p_BA);
  EXPECT_GE((*e2.covariance)(2, 2), 100.0);
  EXPECT_FALSE(e2.v_WX);
}

// A straight street at walking speed with the magnetometer off: yaw is unobservable, the
// filter does not initialise, yet from the first fix on there is a position (and
// velocity) estimate at every fix, consistent with the truth, and no orientation.
TEST(GnssOnlyEstimate, StraightStreetWithoutMagnetometerHasAPositionFromTheFirstFix) {
  testing::Trajectory street;
  street.radius_m = 1e5;  // a circle this large is straight: 1.4 m/s, 0.0005 deg/s
  street.omega = 1.4 / street.radius_m;
  street.z_amp_m = 0.0;
  testing::SensorSetup s;
  s.gnss_rate_hz = 1.0;
  s.gnss_sigma_h = 1.5;
  s.gnss_sigma_v = 3.0;
  s.gnss_vel_sigma = 0.2;
  s.gnss_climb = false;
  const testing::Scenario sc = testing::make_scenario(street, s, 60.0, 11);
  EstimatorConfig config = testing::config_for(s);
  config.mag.enabled = false;
  Estimator est(config);
  EXPECT_FALSE(est.position_estimate());  // nothing before the first fix
  std::size_t fixes_seen = 0, checked = 0;
  double worst_nees = 0.0;
  for (std::size_t k = 0, gi = 0; k < sc.imu.size(); ++k) {
    est.add_imu(sc.imu[k]);
    while (gi < sc.gnss.size() && sc.gnss[gi].t_ns <= sc.imu[k].t_ns) {
      est.add_gnss(sc.gnss[gi++]);
      ++fixes_seen;
    }
    const auto e = est.position_estimate();
    if (fixes_seen == 0) {
      EXPECT_FALSE(e);
      continue;
    }
    ASSERT_FALSE(est.initialised()) << "yaw should be unobservable on a straight street";
    ASSERT_TRUE(e) << "no position estimate after fix " << fixes_seen;
    EXPECT_EQ(e->t_ns, sc.gnss[fixes_seen - 1].t_ns);  // the latest fix's
    EXPECT_FALSE(e->orientation_valid);
    ASSERT_TRUE(e->covariance && e->v_WX && e->v_covariance);
    // Consistent with the truth at the fix time (position 3 dof).
    const std::size_t kt = static_cast<std::size_t>(
        std::llround(to_seconds(e->t_ns - sc.imu.front().t_ns) * s.imu_rate_hz));
    const Eigen::Vector3d err = sc.truth[kt].p_WB - e->p_WX;
    const double nees = err.dot(e->covariance->topLeftCorner<3, 3>().ldlt().solve(err));
    worst_nees = std::max(worst_nees, nees);
    const Eigen::Vector3d verr = sc.truth[kt].v_WB - *e->v_WX;
    EXPECT_LT(verr.dot(e->v_covariance->ldlt().solve(verr)), 25.0);
    ++checked;
  }
  EXPECT_GE(fixes_seen, 59u);
  EXPECT_GT(checked, 11'000u);
  EXPECT_LT(worst_nees, 25.0);  // chi2(3) 0.9999 is 21.1; 59 fixes
  // The full pose says it is not initialised (nothing of it is valid).
  EXPECT_FALSE(est.pose_estimate().initialised);
}

}  // namespace
}  // namespace geoposed::fusion
