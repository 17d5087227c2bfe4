// The IMU model: the noise-free readings integrate back to the ground truth; the noise
// and bias random walk have the Kalibr discrete-time statistics.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "geoposed/core/session_reader.hpp"
#include "geoposed/simulate/imu_model.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"
#include "test_scenarios.hpp"

namespace geoposed::simulate {
namespace {

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// Noise-free, bias-free IMU at 200 Hz, written to a session and read back; integrating it
// from the true state at t = 2 s (when the walker starts) follows the truth for 10 s.
TEST(ImuModel, NoiseFreeReadingsIntegrateToTheGroundTruth) {
  Scenario s = testing::smoke_with(R"(
imu0: {update_rate: 200, gyroscope_noise_density: 0, gyroscope_random_walk: 0,
       accelerometer_noise_density: 0, accelerometer_random_walk: 0,
       initial_gyro_bias: [0, 0, 0], initial_accel_bias: [0, 0, 0]}
)");
  SimulateOptions o;
  o.duration_s = 12.5;
  o.camera = false;
  Simulator sim(s, o);
  geoposed::testing::TempDir dir;
  sim.write(dir.path());

  SessionReader reader(open_session(dir.path()));
  std::vector<ImuSample> imu;
  std::vector<GroundTruthState> truth;
  while (auto sample = reader.next()) {
    if (auto* m = std::get_if<ImuSample>(&*sample)) imu.push_back(*m);
    if (auto* g = std::get_if<GroundTruthState>(&*sample)) truth.push_back(*g);
  }
  ASSERT_EQ(imu.size(), truth.size());
  ASSERT_GT(imu.size(), 2400u);
  const std::size_t k0 = 400;        // t = 2 s
  const std::size_t k1 = k0 + 2000;  // + 10 s
  Eigen::Matrix3d R = truth[k0].q_WB.toRotationMatrix();
  Eigen::Vector3d v = *truth[k0].v_WB, p = truth[k0].p_WB;
  const Eigen::Vector3d g(0, 0, -s.imu0.gravity_mps2);
  double max_dp = 0, max_dth = 0, path = 0;
  for (std::size_t k = k0; k < k1; ++k) {
    const double dt = to_seconds(imu[k + 1].t_ns - imu[k].t_ns);
    // Trapezoidal rule on rotation, velocity and position (second order).
    const Eigen::Matrix3d R1 = R * exp_so3(0.5 * (imu[k].w_B + imu[k + 1].w_B) * dt);
    const Eigen::Vector3d a0 = R * imu[k].a_B + g, a1 = R1 * imu[k + 1].a_B + g;
    p += v * dt + (2 * a0 + a1) * dt * dt / 6.0;
    v += 0.5 * (a0 + a1) * dt;
    R = R1;
    path += (truth[k + 1].p_WB - truth[k].p_WB).norm();
    max_dp = std::max(max_dp, (p - truth[k + 1].p_WB).norm());
    const Eigen::AngleAxisd e(truth[k + 1].q_WB.toRotationMatrix().transpose() * R);
    max_dth = std::max(max_dth, std::abs(e.angle()));
  }
  EXPECT_GT(path, 8.0);      // it really moved
  EXPECT_LT(max_dp, 0.03);   // centimetres over 10 s
  EXPECT_LT(max_dth, 2e-4);  // rad
}

TEST(ImuModel, AtRestTheAccelerometerReadsGravityInTheBodyFrame) {
  TrajectoryState s;  // at rest, level, identity
  const ImuSample m = ideal_imu(0, s, 9.81);
  EXPECT_NEAR(m.a_B.z(), 9.81, 1e-12);
  EXPECT_NEAR(m.a_B.head<2>().norm(), 0.0, 1e-12);
}

TEST(ImuModel, NoiseAndRandomWalkFollowTheKalibrDiscretisation) {
  ImuConfig c;
  c.noise = {400.0, 2e-3, 1e-3, 4e-2, 2e-2, {}, {}};
  c.initial_gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.03);
  c.initial_accel_bias = Eigen::Vector3d(0.1, 0.2, -0.3);
  ImuModel imu(c, 42);
  const TrajectoryState rest;
  const int n = 40000;
  double sum_w = 0, sum_w2 = 0, sum_db2 = 0;
  Eigen::Vector3d prev_bg = *c.initial_gyro_bias;
  GroundTruthState gt;
  for (int k = 0; k < n; ++k) {
    const ImuSample m = imu.measure(k * 2'500'000LL, rest, gt);
    if (k == 0) {
      EXPECT_TRUE(gt.b_g->isApprox(*c.initial_gyro_bias));
      EXPECT_TRUE(gt.b_a->isApprox(*c.initial_accel_bias));
    }
    const double e = m.w_B.x() - gt.b_g->x();  // the white noise
    sum_w += e;
    sum_w2 += e * e;
    if (k > 0) sum_db2 += std::pow(gt.b_g->x() - prev_bg.x(), 2);
    prev_bg = *gt.b_g;
  }
  const double sigma_w = std::sqrt(sum_w2 / n - std::pow(sum_w / n, 2));
  EXPECT_NEAR(sigma_w, 2e-3 * std::sqrt(400.0), 0.02 * 2e-3 * std::sqrt(400.0));
  const double sigma_b = std::sqrt(sum_db2 / (n - 1));
  EXPECT_NEAR(sigma_b, 1e-3 / std::sqrt(400.0), 0.02 * 1e-3 / std::sqrt(400.0));
}

}  // namespace
}  // namespace geoposed::simulate
