#include "geoposed/fusion/initializer.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <numbers>

#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

TEST(Initializer, AttitudeHelpersInvertTheSensorModels) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d f_B = q.conjugate() * Eigen::Vector3d(0, 0, 9.8);
  const Eigen::Quaterniond q_rp = attitude_from_gravity(f_B, 0.0);
  EXPECT_LT((q_rp.conjugate() * Eigen::Vector3d::UnitZ() - f_B.normalized()).norm(), 1e-12);
  testing::SensorSetup s;
  const Eigen::Vector3d m_B = q.conjugate() * testing::field_W(s);
  const double yaw = yaw_from_magnetometer(q_rp, m_B, s.declination_rad);
  const Eigen::Quaterniond q_full(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * q_rp);
  EXPECT_LT(quat_log(q.conjugate() * q_full).norm(), 1e-12);
  // Course: body x along a velocity heading 30 deg east of north.
  const Eigen::Vector3d fwd_W = q * Eigen::Vector3d::UnitX();
  const double course = std::atan2(fwd_W.x(), fwd_W.y());
  EXPECT_NEAR(wrap_angle(yaw_from_course(q_rp, Eigen::Vector3d::UnitX(), course) - 1.1), 0.0,
              1e-12);
}

/// Feeds `sc` sample by sample (GNSS and magnetometer up to each IMU time) until the
/// initialiser succeeds. Returns the state and the index of the IMU sample it is at;
/// `det_ever_stationary` says whether `det` (the ZUPT detector) ever said "at rest".
struct InitRun {
  std::optional<FilterState> state;
  std::size_t imu_index = 0;
  bool det_ever_stationary = false;
};
InitRun run_until_initialised(Initializer& init, const testing::Scenario& sc,
                              const testing::SensorSetup& s) {
  InitRun r;
  StationaryDetector det;  // the ZUPT detector's defaults
  std::size_t gi = 0, mi = 0;
  for (; r.imu_index < sc.imu.size(); ++r.imu_index) {
    const ImuSample& imu = sc.imu[r.imu_index];
    while (gi < sc.gnss.size() && sc.gnss[gi].t_ns <= imu.t_ns) init.add_gnss(sc.gnss[gi++]);
    while (mi < sc.mag.size() && sc.mag[mi].t_ns <= imu.t_ns)
      init.add_mag(sc.mag[mi++], s.declination_rad);
    r.det_ever_stationary |= det.add(imu);
    if ((r.state = init.try_initialise(imu, det))) break;
  }
  return r;
}

TEST(Initializer, FromRestGetsRollPitchWithinNoiseAndYawFromTheMagnetometer) {
  testing::Trajectory still;
  still.stationary = true;
  still.roll_amp = 0.1;
  still.pitch_amp = -0.15;
  still.yaw0 = 2.0;
  testing::SensorSetup s;
  s.b_a0.setZero();
  const auto sc = testing::make_scenario(still, s, 2.0, 11);
  InitializerConfig cfg;
  cfg.p_BA = s.p_BA;
  Initializer init(cfg);
  const InitRun run = run_until_initialised(init, sc, s);
  const std::optional<FilterState>& st = run.state;
  ASSERT_TRUE(st);
  EXPECT_STREQ(init.method(), "static-mag");
  const NominalState& truth = sc.truth.front();
  const Eigen::Vector3d e = quat_log(st->x.q_WB.conjugate() * truth.q_WB);
  const Eigen::Vector3d e_W = truth.q_WB * e;
  // Roll/pitch: mean of ~100 samples of 0.028 m/s^2 noise -> ~3e-4 rad.
  EXPECT_LT(e_W.head<2>().norm(), 2e-3);
  // Yaw: one magnetometer sample, 0.5 uT over a 21 uT horizontal field.
  EXPECT_LT(std::fabs(e_W.z()), 0.1);
  EXPECT_LT((st->x.p_WB - truth.p_WB).norm(), 10.0);
  EXPECT_EQ(st->x.v_WB, Eigen::Vector3d::Zero());
  // The covariance covers the errors and is a covariance.
  const Eigen::Matrix3d Pt = st->P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta);
  EXPECT_LT(e.dot(Pt.inverse() * e), 16.27);
  // (The IMU core's: the GNSS vertical error state gets its variance at the filter's
  // first fix, gnss_position_update.hpp.)
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kCoreDim, kCoreDim>> es(
      st->P.topLeftCorner<kCoreDim, kCoreDim>());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(Initializer, AHandHeldStillStartsFromRestDespiteTremor) {
  // A tablet held still: no translation, but roll/pitch tremor of 0.3 deg at ~1 Hz. The
  // ZUPT detector's gyro limit rejects that; the initialiser's "held still" detector
  // does not, and gravity from its 1 s mean gives roll/pitch to within the tremor.
  testing::Trajectory hand;
  hand.radius_m = 0.0;
  hand.omega = 0.0;
  hand.z_amp_m = 0.0;
  hand.roll_amp = 0.3 * std::numbers::pi / 180.0;
  hand.roll_omega = 2 * std::numbers::pi * 1.1;
  hand.pitch_amp = 0.3 * std::numbers::pi / 180.0;
  hand.pitch_omega = 2 * std::numbers::pi * 0.7;
  hand.yaw0 = 1.0;
  testing::SensorSetup s;
  s.b_a0.setZero();
  const auto sc = testing::make_scenario(hand, s, 4.0, 12);
  InitializerConfig cfg;
  cfg.p_BA = s.p_BA;
  Initializer init(cfg);
  const InitRun run = run_until_initialised(init, sc, s);
  const std::optional<FilterState>& st = run.state;
  ASSERT_TRUE(st) << "no initialisation in 4 s";
  EXPECT_FALSE(run.det_ever_stationary) << "the tremor should defeat the ZUPT detector";
  EXPECT_STREQ(init.method(), "static-mag");
  EXPECT_EQ(st->x.v_WB, Eigen::Vector3d::Zero());
  const NominalState& truth = sc.truth[run.imu_index];
  ASSERT_EQ(truth.t_ns, st->x.t_ns);
  const Eigen::Vector3d e_W = truth.q_WB * quat_log(st->x.q_WB.conjugate() * truth.q_WB);
  EXPECT_LT(e_W.head<2>().norm(), 0.6 * std::numbers::pi / 180.0);  // within twice the tremor
  const Eigen::Matrix3d Pt = st->P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta);
  EXPECT_LT(e_W.head<2>().norm(), 3.0 * std::sqrt(Pt(0, 0)));
}

TEST(Initializer, WhileMovingTakesYawFromTheGnssCourse) {
  testing::Trajectory traj;
  traj.roll_amp = traj.pitch_amp = 0.0;
  traj.z_amp_m = 0.0;
  traj.yaw0 = std::numbers::pi / 2;  // body x along the velocity of the circle
  testing::SensorSetup s;
  s.imu_noise = false;
  s.gnss_vel_sigma = 0.0;
  const auto sc = testing::make_scenario(traj, s, 3.0, 5);
  InitializerConfig cfg;
  cfg.use_magnetometer = false;
  cfg.assume_forward = true;  // the course gives yaw only when told the mounting
  cfg.p_BA = s.p_BA;
  Initializer init(cfg);
  StationaryDetector det;
  std::optional<FilterState> st;
  std::size_t gi = 0;
  TimestampNs t_init = 0;
  for (const ImuSample& imu : sc.imu) {
    while (gi < sc.gnss.size() && sc.gnss[gi].t_ns <= imu.t_ns) {
      GnssMeasurement g = sc.gnss[gi++];
      GnssVelocityMeasurement v;
      v.t_ns = g.t_ns;
      v.v_WA = sc.truth[(g.t_ns - sc.imu.front().t_ns) / 5'000'000].v_WB;
      g.velocity = v;
      init.add_gnss(g);
    }
    det.add(imu);
    if ((st = init.try_initialise(imu, det))) {
      t_init = imu.t_ns;
      break;
    }
  }
  ASSERT_TRUE(st);
  EXPECT_STREQ(init.method(), "moving-course");
  const NominalState& truth = sc.truth[(t_init - sc.imu.front().t_ns) / 5'000'000];
  const Eigen::Vector3d e_W = truth.q_WB * quat_log(st->x.q_WB.conjugate() * truth.q_WB);
  EXPECT_LT(std::fabs(e_W.z()), 0.02);
  // Centripetal acceleration 0.2 m/s^2 tilts the gravity estimate by ~1.2 deg.
  EXPECT_LT(e_W.head<2>().norm(), 0.03);
  EXPECT_LT((st->x.v_WB - truth.v_WB).norm(), 0.05);
}

}  // namespace
}  // namespace geoposed::fusion
