#include "geoposed/fusion/estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>

#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

using testing::feed;

struct RunResult {
  FilterState final;
  EstimatorCounters counters;
  std::vector<FilterState> states;  // state() after every IMU sample
};

RunResult run(const testing::Scenario& sc, const testing::SensorSetup& s,
              const std::function<DurationNs(std::size_t)>& delay, std::uint64_t seed = 1) {
  Estimator est(testing::config_for(s));
  const ErrorCovariance P0 = testing::initial_covariance(sc.truth.front().q_WB);
  est.initialise(testing::perturbed_start(sc.truth.front(), P0, seed), sc.imu.front());
  RunResult r;
  feed(est, sc, delay, [&](std::size_t) { r.states.push_back(est.state()); });
  r.final = est.state();
  r.counters = est.counters();
  return r;
}

void expect_bit_identical(const FilterState& a, const FilterState& b) {
  EXPECT_EQ(a.x.t_ns, b.x.t_ns);
  EXPECT_EQ(a.x.p_WB, b.x.p_WB);
  EXPECT_EQ(a.x.v_WB, b.x.v_WB);
  EXPECT_EQ(a.x.q_WB.coeffs(), b.x.q_WB.coeffs());
  EXPECT_EQ(a.x.b_g, b.x.b_g);
  EXPECT_EQ(a.x.b_a, b.x.b_a);
  EXPECT_EQ(a.P, b.P);
}

TEST(Estimator, LateAndOutOfOrderGnssGivesBitIdenticalResults) {
  testing::SensorSetup s;
  const auto sc = testing::make_scenario(testing::Trajectory{}, s, 20.0, 21);
  const RunResult in_order = run(sc, s, [](std::size_t) { return DurationNs{0}; });
  const RunResult late = run(sc, s, [](std::size_t) { return DurationNs{100'000'000}; });
  // Random latencies up to 450 ms: consecutive fixes (200 ms apart) arrive swapped.
  std::mt19937_64 rng(5);
  std::vector<DurationNs> d(sc.gnss.size());
  for (auto& x : d) x = static_cast<DurationNs>(rng() % 450'000'000);
  const RunResult shuffled = run(sc, s, [&](std::size_t i) { return d[i]; });
  expect_bit_identical(in_order.final, late.final);
  expect_bit_identical(in_order.final, shuffled.final);
  EXPECT_EQ(in_order.counters.gnss_position.accepted, late.counters.gnss_position.accepted);
  EXPECT_EQ(in_order.counters.gnss_position.accepted, shuffled.counters.gnss_position.accepted);
  EXPECT_EQ(in_order.counters.gnss_position.accepted, sc.gnss.size());
  EXPECT_EQ(in_order.counters.rewinds, 0u);
  EXPECT_EQ(late.counters.rewinds, sc.gnss.size());
  EXPECT_GT(late.counters.reprocessed_steps, 15u * sc.gnss.size());
}

TEST(Estimator, TwoRunsAreBitIdentical) {
  testing::SensorSetup s;
  const auto sc = testing::make_scenario(testing::Trajectory{}, s, 10.0, 3);
  const auto delay = [](std::size_t i) { return DurationNs(50'000'000 + 10'000'000 * (i % 7)); };
  const RunResult a = run(sc, s, delay), b = run(sc, s, delay);
  expect_bit_identical(a.final, b.final);
  for (std::size_t k = 0; k < a.states.size(); k += 97)
    expect_bit_identical(a.states[k], b.states[k]);
}

TEST(Estimator, GatesA50mOutlierAndCountsIt) {
  testing::SensorSetup s;
  auto sc = testing::make_scenario(testing::Trajectory{}, s, 30.0, 8);
  const RunResult clean = run(sc, s, [](std::size_t) { return DurationNs{100'000'000}; });
  sc.gnss[100].position.p_WA += Eigen::Vector3d(50.0, 0.0, 0.0);  // at t = 20 s
  const RunResult dirty = run(sc, s, [](std::size_t) { return DurationNs{100'000'000}; });
  EXPECT_EQ(dirty.counters.gnss_position.rejected_gate, 1u);
  EXPECT_EQ(clean.counters.gnss_position.rejected_gate, 0u);
  EXPECT_EQ(dirty.counters.gnss_position.accepted, sc.gnss.size() - 1);
  EXPECT_LT((dirty.final.x.p_WB - sc.truth.back().p_WB).norm(), 2.0);
  EXPECT_LT((dirty.final.x.p_WB - clean.final.x.p_WB).norm(), 0.5);
}

TEST(Estimator, RecoversFromAPersistentJumpByForcingAfterRepeatedRejections) {
  // A receiver whose position jumps 40 m and stays there (e.g. a datum change): after
  // gnss_force_after_rejections gated fixes the filter takes the next one ungated.
  testing::SensorSetup s;
  auto sc = testing::make_scenario(testing::Trajectory{}, s, 30.0, 9);
  for (std::size_t i = 75; i < sc.gnss.size(); ++i) sc.gnss[i].position.p_WA.x() += 40.0;
  const RunResult r = run(sc, s, [](std::size_t) { return DurationNs{0}; });
  EXPECT_GE(r.counters.gnss_position.rejected_gate, 10u);
  EXPECT_GE(r.counters.gnss_position.forced, 1u);
  const Eigen::Vector3d p_shifted = sc.truth.back().p_WB + Eigen::Vector3d(40.0, 0, 0);
  EXPECT_LT((r.final.x.p_WB - p_shifted).norm(), 3.0);
}

TEST(Estimator, DropsAndCountsBadImuSamplesWithoutChangingTheResult) {
  testing::SensorSetup s;
  const auto sc = testing::make_scenario(testing::Trajectory{}, s, 5.0, 4);
  const RunResult clean = run(sc, s, [](std::size_t) { return DurationNs{0}; });
  Estimator est(testing::config_for(s));
  est.initialise(testing::perturbed_start(sc.truth.front(),
                                          testing::initial_covariance(sc.truth.front().q_WB), 1),
                 sc.imu.front());
  std::size_t injected = 0;
  feed(
      est, sc, [](std::size_t) { return DurationNs{0}; },
      [&](std::size_t k) {
        if (k % 100 != 50) return;
        ImuSample bad = sc.imu[k];
        bad.t_ns += 1;  // just after the good one, so that only its values are wrong
        switch (injected++ % 5) {
          case 0:
            bad.w_B.x() = std::numeric_limits<double>::quiet_NaN();
            break;
          case 1:
            bad.a_B.z() = 1e6;
            break;
          case 2:
            bad.w_B.y() = std::numeric_limits<double>::infinity();
            break;
          case 3:
            bad.t_ns = sc.imu[k].t_ns - 3'000'000;
            break;  // back in time
          case 4:
            bad.t_ns = sc.imu[k].t_ns;
            break;  // duplicate time
        }
        est.add_imu(bad);
      });
  const EstimatorCounters& c = est.counters();
  EXPECT_EQ(injected, 10u);  // two of each kind
  EXPECT_EQ(c.imu_dropped_non_finite, 4u);
  EXPECT_EQ(c.imu_dropped_absurd, 2u);
  EXPECT_EQ(c.imu_dropped_time, 4u);
  expect_bit_identical(est.state(), clean.final);
}

TEST(Estimator, InitialisesFromRestAndHoldsStillWithZupts) {
  testing::Trajectory still;
  still.stationary = true;
  still.yaw0 = -1.0;
  testing::SensorSetup s;
  s.b_g0 = Eigen::Vector3d(0.002, -0.001, 0.003);
  const auto sc = testing::make_scenario(still, s, 30.0, 12);
  // Default (yaw-only) magnetometer update: without it roll/pitch drift at rest.
  Estimator est(testing::config_for(s));
  EXPECT_FALSE(est.initialised());
  feed(
      est, sc, [](std::size_t) { return DurationNs{80'000'000}; }, [](std::size_t) {});
  ASSERT_TRUE(est.initialised());
  EXPECT_STREQ(est.init_method(), "static-mag");
  const FilterState& st = est.state();
  const NominalState& truth = sc.truth.back();
  EXPECT_LT(st.x.v_WB.norm(), 0.01);
  const Eigen::Vector3d e_W = truth.q_WB * quat_log(st.x.q_WB.conjugate() * truth.q_WB);
  EXPECT_LT(e_W.head<2>().norm(), 2e-3);
  EXPECT_LT(std::fabs(e_W.z()), 0.03);
  // The zero-rate update has found the gyro bias.
  EXPECT_LT((st.x.b_g - truth.b_g).norm(), 5e-4);
  EXPECT_GT(est.counters().zupt.accepted, 200u);
  EXPECT_GT(est.counters().zero_rate.accepted, 200u);
  EXPECT_GT(est.counters().mag_heading.accepted, 100u);
  // The IMU core's covariance is PD (the GNSS vertical error state is off here: the
  // synthetic receiver is white, config_for, so its variance stays 0).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kCoreDim, kCoreDim>> es(
      st.P.topLeftCorner<kCoreDim, kCoreDim>());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  const PoseEstimate pe = est.pose_estimate();
  EXPECT_TRUE(pe.initialised);
  ASSERT_TRUE(pe.covariance);
  const Eigen::Matrix<double, 6, 6> P6 = st.P.topLeftCorner<6, 6>();
  EXPECT_EQ(*pe.covariance, P6);
}

TEST(Estimator, StateAtReturnsHistoryStatesAndInterpolatesBetweenThem) {
  testing::SensorSetup s;
  const auto sc = testing::make_scenario(testing::Trajectory{}, s, 10.0, 6);
  Estimator est(testing::config_for(s));
  est.initialise(testing::perturbed_start(sc.truth.front(),
                                          testing::initial_covariance(sc.truth.front().q_WB), 1),
                 sc.imu.front());
  std::vector<FilterState> states;
  feed(
      est, sc, [](std::size_t) { return DurationNs{0}; },
      [&](std::size_t) { states.push_back(est.state()); });
  const std::size_t k = states.size() - 100;  // 0.5 s ago
  const auto at = est.state_at(states[k].x.t_ns);
  ASSERT_TRUE(at);
  expect_bit_identical(*at, states[k]);
  // Half-way between two samples: between them, and the covariance in between.
  const TimestampNs mid = states[k].x.t_ns + 2'500'000;
  const auto m = est.state_at(mid);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->x.t_ns, mid);
  const Eigen::Vector3d a = states[k].x.p_WB, b = states[k + 1].x.p_WB;
  EXPECT_LT((m->x.p_WB - 0.5 * (a + b)).norm(), 1e-3 * (b - a).norm() + 1e-9);
  // Extrapolation only a little past the latest sample; nothing before the history.
  EXPECT_TRUE(est.state_at(states.back().x.t_ns + 50'000'000));
  EXPECT_FALSE(est.state_at(states.back().x.t_ns + 500'000'000));
  EXPECT_FALSE(est.state_at(states.front().x.t_ns));
  // A fix older than the history is refused and counted.
  GnssMeasurement old = sc.gnss.front();
  est.add_gnss(old);
  EXPECT_EQ(est.counters().measurements_too_old, 1u);
}

TEST(Estimator, LatePoseUpdateFromSlamIsAppliedAtItsTime) {
  // No GNSS: dead reckoning drifts; a camera pose 300 ms late pins the position.
  testing::SensorSetup s;
  s.gnss_rate_hz = 0.0;
  const auto sc = testing::make_scenario(testing::Trajectory{}, s, 12.0, 15);
  Estimator est(testing::config_for(s));
  est.initialise(testing::perturbed_start(sc.truth.front(),
                                          testing::initial_covariance(sc.truth.front().q_WB), 2),
                 sc.imu.front());
  Pose T_B_C;
  T_B_C.q = Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()));
  T_B_C.p = Eigen::Vector3d(0.05, 0.0, 0.02);
  feed(
      est, sc, [](std::size_t) { return DurationNs{0}; },
      [&](std::size_t k) {
        // Every 0.5 s, deliver the camera pose of 300 ms ago.
        if (k % 100 != 0 || k < 60) return;
        const NominalState& truth = sc.truth[k - 60];
        PoseMeasurement z;
        z.t_ns = truth.t_ns;
        z.T_B_S = T_B_C;
        Pose T_W_B;
        T_W_B.q = truth.q_WB;
        T_W_B.p = truth.p_WB;
        z.T_W_S = T_W_B * T_B_C;
        z.cov = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
        est.add_pose(z);
      });
  EXPECT_GT(est.counters().pose.accepted, 20u);
  EXPECT_EQ(est.counters().pose.rejected_gate, 0u);
  EXPECT_LT((est.state().x.p_WB - sc.truth.back().p_WB).norm(), 0.1);
}

}  // namespace
}  // namespace geoposed::fusion

namespace geoposed::fusion {
namespace {

TEST(Estimator, WithoutMagnetometerYawComesFromTheGsfWhateverTheMounting) {
  // The device is held at a yaw unrelated to its direction of travel, and there is no
  // magnetometer: the yaw Gaussian-sum filter must find the yaw from IMU + GNSS velocity,
  // where the old course-based initialisation would be off by the mounting angle.
  const auto [sc, cfg] = testing::magnetometer_free_circle(120.0, 21);
  Estimator est(cfg);
  feed(
      est, sc, [](std::size_t) { return DurationNs{100'000'000}; }, [](std::size_t) {});
  ASSERT_TRUE(est.initialised());
  EXPECT_STREQ(est.init_method(), "moving-gsf");
  const FilterState& st = est.state();
  const NominalState& truth = sc.truth.back();
  const Eigen::Vector3d e_W = truth.q_WB * quat_log(st.x.q_WB.conjugate() * truth.q_WB);
  EXPECT_LT(std::fabs(e_W.z()), 6.0 * std::numbers::pi / 180.0);  // measured: 4.9 deg
  EXPECT_LT(e_W.head<2>().norm(), 0.5 * std::numbers::pi / 180.0);
  // The reported yaw sigma covers the error.
  const Eigen::Matrix3d P_th = st.P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta);
  const Eigen::Matrix3d P_W =
      st.x.q_WB.toRotationMatrix() * P_th * st.x.q_WB.toRotationMatrix().transpose();
  EXPECT_LT(std::fabs(e_W.z()), 3.0 * std::sqrt(P_W(2, 2)));
}

}  // namespace
}  // namespace geoposed::fusion

namespace geoposed::fusion {
namespace {

struct SmoothDrive {
  std::uint64_t zupts = 0;
  double final_speed_error = 0.0;  ///< |v_est| - |v_true| at the end [m/s]
};

// A car cruising on a smooth road looks at rest to the IMU (|f| = g, no rotation, no
// vibration). With a receiver that sends no velocity (GGA only) and a filter whose
// velocity is wrong (here: started at rest while the car does 8 m/s), ZUPTs must not
// lock that velocity in: the displacement between fixes says the car moves.
SmoothDrive smooth_drive(double displacement_min_s) {
  testing::Trajectory traj;  // a circle of 2 km at 8 m/s: 0.03 m/s^2, 0.004 rad/s
  traj.radius_m = 2000.0;
  traj.omega = 0.004;
  traj.z_amp_m = 0.0;
  traj.roll_amp = traj.pitch_amp = 0.0;
  testing::SensorSetup s;
  s.gnss_rate_hz = 1.0;
  const auto full = testing::make_scenario(traj, s, 63.0, 41);
  EstimatorConfig cfg = testing::config_for(s);
  cfg.zupt.displacement_min_s = displacement_min_s;
  cfg.zupt.displacement_max_s = std::max(cfg.zupt.displacement_max_s, displacement_min_s);
  Estimator est(cfg);
  // The receiver's first 3 s of fixes (GGA only: no velocity) come before the filter
  // starts, as they do for a service started in a moving car; then the filter starts
  // with a velocity that is wrong (at rest) and honest about it (3 m/s).
  const TimestampNs t_start = full.truth.front().t_ns + 3'000'000'000;
  testing::Scenario sc;
  for (std::size_t k = 0; k < full.imu.size(); ++k)
    if (full.imu[k].t_ns >= t_start) {
      sc.imu.push_back(full.imu[k]);
      sc.truth.push_back(full.truth[k]);
    }
  for (const GnssMeasurement& f : full.gnss) {
    const GnssMeasurement g{f.t_ns, f.position, std::nullopt, f.magnetic_variation_rad, f.quality};
    if (g.t_ns < t_start)
      est.add_gnss(g);
    else
      sc.gnss.push_back(g);
  }
  FilterState st0;
  st0.x = sc.truth.front();
  st0.x.v_WB.setZero();
  st0.P = testing::initial_covariance(st0.x.q_WB);
  st0.P.block<3, 3>(ErrorIndex::kV, ErrorIndex::kV) = Eigen::Matrix3d::Identity() * 9.0;
  est.initialise(st0, sc.imu.front());
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{50'000'000}; }, [](std::size_t) {},
      /*use_mag=*/false);
  SmoothDrive r;
  r.zupts = est.counters().zupt.accepted;
  r.final_speed_error = est.state().x.v_WB.norm() - sc.truth.back().v_WB.norm();
  return r;
}

TEST(Estimator, ACarCruisingWithoutGnssVelocityGetsNoZuptFromTheDisplacement) {
  const SmoothDrive vetoed = smooth_drive(ZuptTuning{}.displacement_min_s);
  EXPECT_EQ(vetoed.zupts, 0u);
  EXPECT_LT(std::fabs(vetoed.final_speed_error), 0.5);
  // Without the displacement (min baseline beyond the run) the filter's own speed
  // decides: it starts at rest, the ZUPTs keep it there, the fixes cannot pull it out.
  const SmoothDrive open = smooth_drive(1e6);
  EXPECT_GT(open.zupts, 100u);
  EXPECT_GT(std::fabs(open.final_speed_error), 4.0);
}

}  // namespace
}  // namespace geoposed::fusion
