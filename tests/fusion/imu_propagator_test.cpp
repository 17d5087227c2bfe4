#include "geoposed/fusion/imu_propagator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

using testing::SensorSetup;
using testing::Trajectory;

TEST(ImuPropagator, NoiseFreeImuReproducesTheAnalyticTrajectory) {
  Trajectory traj;
  SensorSetup s;
  s.imu_noise = false;
  s.bias_walk = false;
  s.b_g0 = Eigen::Vector3d(0.01, -0.02, 0.015);  // known constant biases, given to the state
  s.b_a0 = Eigen::Vector3d(0.1, -0.05, 0.2);
  const testing::Scenario sc = testing::make_scenario(traj, s, 60.0, 1);
  const ImuPropagator prop(s.noise, s.gravity);
  NominalState x = sc.truth.front();
  for (std::size_t k = 1; k < sc.imu.size(); ++k)
    prop.propagate_nominal(x, sc.imu[k - 1], sc.imu[k]);
  const NominalState& truth = sc.truth.back();
  EXPECT_EQ(x.t_ns, truth.t_ns);
  // 60 s of pure dead reckoning at 200 Hz: errors are integration errors only.
  EXPECT_LT((x.p_WB - truth.p_WB).norm(), 0.05);
  EXPECT_LT((x.v_WB - truth.v_WB).norm(), 2e-3);
  EXPECT_LT(quat_log(truth.q_WB.conjugate() * x.q_WB).norm(), 1e-5);
  // First-order integration (no midpoint rate, no end-point acceleration) would be much
  // worse; this checks the scheme, not just "it moves".
  NominalState e = sc.truth.front();
  for (std::size_t k = 1; k < sc.imu.size(); ++k) {
    const double dt = to_seconds(sc.imu[k].t_ns - sc.imu[k - 1].t_ns);
    const Eigen::Vector3d a = e.q_WB * (sc.imu[k - 1].a_B - e.b_a) + prop.g_W();
    e.p_WB += e.v_WB * dt;
    e.v_WB += a * dt;
    e.q_WB = (e.q_WB * quat_exp((sc.imu[k - 1].w_B - e.b_g) * dt)).normalized();
  }
  EXPECT_GT((e.p_WB - truth.p_WB).norm(), 10.0 * (x.p_WB - truth.p_WB).norm());
}

TEST(ImuPropagator, TransitionIsTheJacobianOfTheNominalStep) {
  const ImuPropagator prop(ImuNoiseDensities{}, kStandardGravity);
  const NominalState x0 = testing::generic_state();
  ImuSample s0, s1;
  s0.t_ns = x0.t_ns;
  s1.t_ns = x0.t_ns + 5'000'000;
  s0.w_B = Eigen::Vector3d(0.5, -0.3, 1.2);
  s1.w_B = Eigen::Vector3d(0.6, -0.2, 1.0);
  s0.a_B = Eigen::Vector3d(1.0, 2.0, 9.0);
  s1.a_B = Eigen::Vector3d(1.5, 1.0, 10.0);
  ErrorCovariance Phi, Qd;
  prop.transition(x0, s0, s1, Phi, Qd);
  NominalState x1 = x0;
  prop.propagate_nominal(x1, s0, s1);
  const double eps = 1e-6;
  for (int i = 0; i < kErrorDim; ++i) {
    ErrorVector d = ErrorVector::Zero();
    d(i) = eps;
    NominalState xp = x0, xm = x0;
    inject_error(xp, d);
    inject_error(xm, -d);
    prop.propagate_nominal(xp, s0, s1);
    prop.propagate_nominal(xm, s0, s1);
    const ErrorVector col = (state_error(xp, x1) - state_error(xm, x1)) / (2 * eps);
    EXPECT_LT((col - Phi.col(i)).norm(), 1e-7) << "column " << i;
  }
}

TEST(ImuPropagator, BlockwiseCovarianceEqualsDensePhiPPhiTPlusQ) {
  ImuNoiseDensities noise;
  noise.gyro_noise = 1e-3;
  noise.accel_noise = 1e-2;
  noise.gyro_random_walk = 1e-4;
  noise.accel_random_walk = 1e-3;
  const ImuPropagator prop(noise, kStandardGravity);
  const NominalState x0 = testing::generic_state();
  ImuSample s0, s1;
  s0.t_ns = x0.t_ns;
  s1.t_ns = x0.t_ns + 10'000'000;
  s0.w_B = Eigen::Vector3d(0.5, -0.3, 1.2);
  s1.w_B = Eigen::Vector3d(0.6, -0.2, 1.0);
  s0.a_B = Eigen::Vector3d(1.0, 2.0, 9.0);
  s1.a_B = Eigen::Vector3d(1.5, 1.0, 10.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  ErrorCovariance A;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) A(i, j) = n(rng);
  ErrorCovariance P = A * A.transpose() * 0.01;
  ErrorCovariance Phi, Qd;
  prop.transition(x0, s0, s1, Phi, Qd);
  const ErrorCovariance expect = Phi * P * Phi.transpose() + Qd;
  NominalState x = x0;
  prop.propagate(x, P, s0, s1);
  EXPECT_LT((P - expect).norm(), 1e-12 * expect.norm());
  EXPECT_EQ((P - P.transpose()).norm(), 0.0);
  // Qd itself is a covariance of the IMU core; the states after it (the GNSS vertical
  // error) get no IMU noise (their Gauss-Markov noise is added at the fixes).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kCoreDim, kCoreDim>> es(
      Qd.topLeftCorner<kCoreDim, kCoreDim>());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_TRUE((Qd.bottomRows<kErrorDim - kCoreDim>().isZero(0.0)));
}

TEST(ImuPropagator, CovarianceGrowsAsTheNoiseDensitiesSayAndStaysPd) {
  // At rest and level the yaw error is decoupled from gravity: its variance is exactly
  // sigma_g^2 T + sigma_bg^2 T^3 / 3 (+ the initial one), the continuous-time result.
  const ImuNoiseDensities noise;
  const ImuPropagator prop(noise, kStandardGravity);
  NominalState x;
  ErrorCovariance P = ErrorCovariance::Identity() * 1e-6;
  ImuSample s;
  s.a_B = Eigen::Vector3d(0, 0, kStandardGravity);
  const double T = 60.0;
  const int n = 200 * 60;
  for (int k = 0; k < n; ++k) {
    ImuSample s1 = s;
    s1.t_ns = s.t_ns + 5'000'000;
    prop.propagate(x, P, s, s1);
    s = s1;
    if (k % 1000 == 0) {
      Eigen::SelfAdjointEigenSolver<ErrorCovariance> es(P);
      ASSERT_GT(es.eigenvalues().minCoeff(), 0.0) << k;
      ASSERT_EQ((P - P.transpose()).norm(), 0.0);
    }
  }
  const double sg2 = noise.gyro_noise * noise.gyro_noise;
  const double sbg2 = noise.gyro_random_walk * noise.gyro_random_walk;
  const double expect_yaw = 1e-6 + sg2 * T + sbg2 * T * T * T / 3.0 + 1e-6 * T * T;
  EXPECT_NEAR(P(ErrorIndex::kTheta + 2, ErrorIndex::kTheta + 2), expect_yaw, 1e-3 * expect_yaw);
  // The accelerometer bias variance grows linearly.
  const double sba2 = noise.accel_random_walk * noise.accel_random_walk;
  EXPECT_NEAR(P(ErrorIndex::kBa, ErrorIndex::kBa), 1e-6 + sba2 * T, 1e-9);
  // Nothing is at rest for the filter: position variance grows without bound.
  EXPECT_GT(P(0, 0), 100.0);
}

TEST(ImuPropagator, InterpolatesSamplesLinearly) {
  ImuSample a, b;
  a.t_ns = 100;
  b.t_ns = 200;
  a.w_B = Eigen::Vector3d(1, 2, 3);
  b.w_B = Eigen::Vector3d(3, 2, 1);
  a.a_B = Eigen::Vector3d(0, 0, 10);
  b.a_B = Eigen::Vector3d(0, 0, 20);
  const ImuSample m = interpolate(a, b, 125);
  EXPECT_EQ(m.t_ns, 125);
  EXPECT_NEAR(m.w_B.x(), 1.5, 1e-15);
  EXPECT_NEAR(m.a_B.z(), 12.5, 1e-15);
}

}  // namespace
}  // namespace geoposed::fusion
