#include "geoposed/fusion/yaw_gsf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>
#include <algorithm>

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
    // (8 and 15 deg before the tilt integral and the yaw-rate bias state: a steady turn
    // is their worst case, the integral's turn gate lets part of the centripetal
    // acceleration in; measured 1.5-11 deg, sigma 12-18 deg.)
    EXPECT_LT(std::fabs(r.final_yaw_error), 12.0 * std::numbers::pi / 180.0);
    EXPECT_LT(r.final_sigma, 22.0 * std::numbers::pi / 180.0);
    // The reported sigma covers the error.
    EXPECT_LT(std::fabs(r.final_yaw_error), 3.0 * r.final_sigma);
  }
}

/// Tilt error of q_est against q_true [rad] (the angle between their "up" axes in B).
double tilt_error(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_true) {
  const Eigen::Vector3d u_est = q_est.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d u_true = q_true.conjugate() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(u_est.dot(u_true), -1.0, 1.0));
}

TEST(YawGsf, TheTiltIntegralRemovesAGyroBiasNormalToGravity) {
  // A raw gyro's bias (1 deg/s on two axes) and the device held still: the proportional
  // tilt loop alone holds the tilt b / k_p off (3.4 deg at 0.3/s), which the bank reads as
  // 0.6 m/s^2 of horizontal acceleration; the integral learns the bias instead.
  SensorSetup sensors = consumer_sensors();
  sensors.b_g0 = Eigen::Vector3d(0.015, -0.012, 0.0);
  sensors.bias_walk = false;
  Trajectory traj;
  traj.stationary = true;
  const Scenario sc = make_scenario(traj, sensors, 90.0, 5);
  const auto final_tilt_error = [&](const YawGsfConfig& cfg) {
    YawGsf gsf(cfg);
    gsf.set_tilt(sc.imu.front().a_B);
    for (const ImuSample& s : sc.imu) gsf.add_imu(s);
    return tilt_error(gsf.q_WB(), sc.truth.back().q_WB);
  };
  const double with = final_tilt_error(YawGsfConfig{});
  YawGsfConfig no_integral;
  no_integral.tilt_bias_gain_per_s2 = 0.0;
  const double without = final_tilt_error(no_integral);
  EXPECT_GT(without, 2.5 * std::numbers::pi / 180.0);
  EXPECT_LT(with, 0.3 * std::numbers::pi / 180.0);
}

TEST(YawGsf, AVelocityAfterAnOutageRestartsTheVelocitiesNotTheYaw) {
  // A converged bank, then 25 s without GNSS velocity while the IMU (accelerometer bias
  // 0.1 m/s^2) goes on: the models' velocities drift by metres per second. The first
  // velocity after the outage is that drift, not evidence for a yaw: the step it makes in
  // the bank's yaw.
  SensorSetup sensors = consumer_sensors();
  sensors.b_a0 = Eigen::Vector3d(0.1, -0.08, 0.0);
  sensors.bias_walk = false;
  Trajectory traj;
  traj.radius_m = 8.0;
  traj.omega = 0.2;
  const Scenario sc = make_scenario(traj, sensors, 90.0, 11);
  const auto yaw_change_over_outage = [&](const YawGsfConfig& cfg, int* restarts) {
    YawGsf gsf(cfg);
    gsf.set_tilt(sc.imu.front().a_B);
    const TimestampNs t0 = sc.imu.front().t_ns;
    const auto in_outage = [&](TimestampNs t) {
      const double s = to_seconds(t - t0);
      return s > 50.0 && s < 75.0;
    };
    std::size_t g = 0;
    double before = 0.0, after = 0.0;
    bool have_before = false, have_after = false;
    for (std::size_t i = 0; i < sc.imu.size(); ++i) {
      gsf.add_imu(sc.imu[i]);
      while (g < sc.gnss.size() && sc.gnss[g].t_ns <= sc.imu[i].t_ns) {
        const GnssMeasurement& m = sc.gnss[g++];
        if (!m.velocity || in_outage(m.t_ns)) continue;
        const bool first_after = !have_after && to_seconds(m.t_ns - t0) >= 75.0;
        if (first_after) {
          before = yaw_error(gsf.q_WB(), sc.truth[i].q_WB);
          have_before = true;
        }
        gsf.add_velocity(m.t_ns, m.velocity->v_WA.head<2>(), m.velocity->cov_W.topLeftCorner<2, 2>());
        if (first_after) {
          after = yaw_error(gsf.q_WB(), sc.truth[i].q_WB);
          have_after = true;
        }
      }
    }
    *restarts = gsf.velocity_restarts();
    EXPECT_TRUE(have_before && have_after);
    return std::fabs(wrap_angle(after - before));
  };
  int restarts = 0, no_restarts = 0;
  const double with = yaw_change_over_outage(YawGsfConfig{}, &restarts);
  YawGsfConfig off;
  off.max_velocity_gap_s = 0.0;
  const double without = yaw_change_over_outage(off, &no_restarts);
  RecordProperty("yaw_step_with_deg", std::to_string(with * 180.0 / std::numbers::pi));
  RecordProperty("yaw_step_without_deg", std::to_string(without * 180.0 / std::numbers::pi));
  EXPECT_EQ(restarts, 1);
  EXPECT_EQ(no_restarts, 0);
  EXPECT_LT(with, 0.1 * std::numbers::pi / 180.0);  // velocities restarted, yaw untouched
  EXPECT_GT(without, 1.0 * std::numbers::pi / 180.0);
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

namespace geoposed::fusion {
namespace {

/// A car pulling away from rest on a straight road (issue 11's easiest GSF case): at rest
/// for rest_s, then accel_mps2 East-North-east until speed_mps, then cruising. The device
/// is mounted at yaw_offset_rad from the direction of travel with a small roll/pitch;
/// its IMU has constant biases (the `car` profile's ranges: gyro up to 0.02 rad/s, accel
/// up to 0.15 m/s^2), GNSS velocity at 5 Hz with 0.1 m/s noise, delivered latency_s late.
struct CarRun {
  std::vector<double> yaw_error, sigma;  ///< at each GNSS update
  double final_error = 0.0, final_sigma = 0.0;
};

CarRun run_car(double yaw_offset_rad, bool feed_bias, std::uint64_t seed, double latency_s = 0.2,
               bool biased_imu = true, const YawGsfConfig& config = {}) {
  constexpr double kRate = 200.0, kRest = 4.0, kAccel = 2.0, kSpeed = 12.0, kDuration = 25.0;
  const double course = 0.4;  // of the road, counter-clockwise from East
  const Eigen::Vector3d b_g = biased_imu ? Eigen::Vector3d(0.015, -0.012, 0.01) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d b_a = biased_imu ? Eigen::Vector3d(0.12, -0.08, 0.1) : Eigen::Vector3d::Zero();
  const Eigen::Quaterniond q_WB = (Eigen::AngleAxisd(course + yaw_offset_rad, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX()))
                                      .normalized();
  const Eigen::Vector3d dir(std::cos(course), std::sin(course), 0.0);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto speed = [&](double t) { return std::clamp((t - kRest) * kAccel, 0.0, kSpeed); };
  YawGsf gsf(config);
  if (feed_bias) gsf.set_bias(b_g, b_a);  // what the running filter has learned
  const TimestampNs t0 = 1'000'000'000;
  std::vector<std::pair<TimestampNs, Eigen::Vector2d>> in_flight;
  CarRun r;
  const int n = static_cast<int>(kDuration * kRate);
  for (int i = 0; i <= n; ++i) {
    const double t = i / kRate;
    const double a = (t > kRest && speed(t) < kSpeed) ? kAccel : 0.0;
    ImuSample s;
    s.t_ns = t0 + from_seconds(t);
    s.w_B = b_g + 0.003 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    s.a_B = q_WB.conjugate() * (a * dir + kStandardGravity * Eigen::Vector3d::UnitZ()) + b_a +
            0.05 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    if (i == 0) gsf.set_tilt(feed_bias ? Eigen::Vector3d(s.a_B - b_a) : s.a_B);
    gsf.add_imu(s);
    if (i % 40 == 0)
      in_flight.emplace_back(s.t_ns, (speed(t) * dir).head<2>() +
                                         0.1 * Eigen::Vector2d(n01(rng), n01(rng)));
    while (!in_flight.empty() && in_flight.front().first + from_seconds(latency_s) <= s.t_ns) {
      gsf.add_velocity(in_flight.front().first, in_flight.front().second,
                       0.01 * Eigen::Matrix2d::Identity());
      in_flight.erase(in_flight.begin());
      if (gsf.updates() > 0) {
        r.yaw_error.push_back(yaw_error(gsf.q_WB(), q_WB));
        r.sigma.push_back(gsf.yaw_sigma());
      }
    }
  }
  r.final_error = yaw_error(gsf.q_WB(), q_WB);
  r.final_sigma = gsf.yaw_sigma();
  return r;
}

// Issue 11: on the car profiles the bank converged 40-120 deg off while claiming 6-11 deg.
// Its tilt, corrected towards the specific force at full gain while the car accelerates,
// went 5-10 deg off, and an unremoved gyro bias holds it b/gain off even at rest. With
// the filter's biases and the tilt de-weighted under GNSS acceleration: whatever the
// mounting, within 5 deg at the end, and whenever the bank claims less than 15 deg (the
// initialiser's threshold) its error is within 3 sigma.
TEST(YawGsf, ACarPullingAwayWithBiasesAndLatencyAlignsWhereItClaims) {
  for (double offset : {0.0, 1.2, -2.0, 3.0}) {
    SCOPED_TRACE(offset);
    const CarRun r = run_car(offset, /*feed_bias=*/true, 3);
    EXPECT_LT(std::fabs(r.final_error), 5.0 * std::numbers::pi / 180.0);
    EXPECT_LT(r.final_sigma, 15.0 * std::numbers::pi / 180.0);
    for (std::size_t k = 0; k < r.sigma.size(); ++k) {
      if (r.sigma[k] < 0.26) {
        EXPECT_LT(std::fabs(r.yaw_error[k]), 3.0 * r.sigma[k]) << "update " << k;
      }
    }
  }
}

TEST(YawGsf, BiasesSetAreRemovedFromTheSamples) {
  // A bank given the IMU's biases behaves as one fed bias-free samples (to rounding; the
  // tilt de-weighting, which needs a bias given, off in both).
  YawGsfConfig c;
  c.tilt_accel_limit_mps2 = 0.0;
  const CarRun with = run_car(1.2, /*feed_bias=*/true, 5, 0.2, true, c);
  const CarRun clean = run_car(1.2, /*feed_bias=*/false, 5, 0.2, /*biased_imu=*/false, c);
  ASSERT_EQ(with.yaw_error.size(), clean.yaw_error.size());
  EXPECT_NEAR(with.final_error, clean.final_error, 1e-6);
  EXPECT_NEAR(with.final_sigma, clean.final_sigma, 1e-6);
}

}  // namespace
}  // namespace geoposed::fusion
