#include "geoposed/fusion/yaw_gsf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

using testing::make_scenario;
using testing::Scenario;
using testing::SensorSetup;
using testing::Trajectory;

/// Yaw of the rotation R_est R_true^T about W up [rad].
double yaw_error(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_true) {
  const Eigen::Matrix3d E = (q_est * q_true.conjugate()).toRotationMatrix();
  return std::atan2(E(1, 0), E(0, 0));
}

struct GsfRun {
  double final_yaw_error = 0.0;
  double final_sigma = 0.0;
  double sigma_at_start = 0.0;
};

/// Feeds the bank with a scenario's IMU and GNSS velocities in time order.
GsfRun run_gsf(const Scenario& sc, const YawGsfConfig& cfg = {}) {
  YawGsf gsf(cfg);
  gsf.set_tilt(sc.imu.front().a_B);
  std::size_t g = 0;
  GsfRun r;
  for (std::size_t i = 0; i < sc.imu.size(); ++i) {
    gsf.add_imu(sc.imu[i]);
    while (g < sc.gnss.size() && sc.gnss[g].t_ns <= sc.imu[i].t_ns) {
      const GnssMeasurement& m = sc.gnss[g++];
      if (!m.velocity) continue;
      gsf.add_velocity(m.t_ns, m.velocity->v_WA.head<2>(), m.velocity->cov_W.topLeftCorner<2, 2>());
      if (gsf.updates() == 1) r.sigma_at_start = gsf.yaw_sigma();
    }
  }
  r.final_yaw_error = yaw_error(gsf.q_WB(), sc.truth.back().q_WB);
  r.final_sigma = gsf.yaw_sigma();
  return r;
}

SensorSetup consumer_sensors() {
  SensorSetup s;
  s.gnss_rate_hz = 1.0;
  s.gnss_vel_sigma = 0.1;
  return s;
}

TEST(YawGsf, ConvergesOnACircleWhateverTheMounting) {
  // The body's yaw relative to the direction of travel is unknown to the filter: try
  // several, including the device held sideways and backwards.
  for (double yaw0 : {0.3, 1.6, -2.5, 3.0}) {
    Trajectory traj;
    traj.yaw0 = yaw0;
    traj.radius_m = 8.0;
    traj.omega = 0.2;  // 1.6 m/s, 0.32 m/s^2 centripetal
    const Scenario sc = make_scenario(traj, consumer_sensors(), 90.0, 7);
    const GsfRun r = run_gsf(sc);
    SCOPED_TRACE(yaw0);
    EXPECT_GT(r.sigma_at_start, 1.0);  // starts knowing nothing
    EXPECT_LT(std::fabs(r.final_yaw_error), 8.0 * std::numbers::pi / 180.0);
    EXPECT_LT(r.final_sigma, 15.0 * std::numbers::pi / 180.0);
    // The reported sigma covers the error.
    EXPECT_LT(std::fabs(r.final_yaw_error), 3.0 * r.final_sigma);
  }
}

TEST(YawGsf, StaysUncertainWithoutAcceleration) {
  // At rest yaw is unobservable from velocity: the bank must not pretend otherwise.
  Trajectory traj;
  traj.stationary = true;
  const Scenario sc = make_scenario(traj, consumer_sensors(), 30.0, 3);
  const GsfRun r = run_gsf(sc);
  EXPECT_GT(r.final_sigma, 0.5);
}

TEST(YawGsf, WeightsStayNormalised) {
  Trajectory traj;
  const Scenario sc = make_scenario(traj, consumer_sensors(), 20.0, 5);
  YawGsf gsf;
  gsf.set_tilt(sc.imu.front().a_B);
  std::size_t g = 0;
  for (const ImuSample& s : sc.imu) {
    gsf.add_imu(s);
    while (g < sc.gnss.size() && sc.gnss[g].t_ns <= s.t_ns) {
      const GnssMeasurement& m = sc.gnss[g++];
      if (m.velocity)
        gsf.add_velocity(m.t_ns, m.velocity->v_WA.head<2>(),
                         m.velocity->cov_W.topLeftCorner<2, 2>());
      double sum = 0.0;
      for (double w : gsf.weights()) {
        EXPECT_GE(w, 0.0);
        sum += w;
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
    }
  }
  // Garbage is ignored rather than poisoning the bank.
  gsf.add_velocity(sc.imu.back().t_ns, Eigen::Vector2d(NAN, 0.0), Eigen::Matrix2d::Identity());
  EXPECT_TRUE(std::isfinite(gsf.yaw()));
}

}  // namespace
}  // namespace geoposed::fusion
