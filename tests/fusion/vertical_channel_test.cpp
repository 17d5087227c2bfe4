// The vertical channel (issue 11): an accelerometer bias along the vertical and a GNSS
// height whose error is mostly a slow Gauss-Markov process, as consumer receivers give.
// Before the receiver's vertical error was a state, the filter de-weighted every fix by
// the correlation time (40 s at 1 Hz: sigma x 6.3), the vertical accelerometer bias was
// left to a height reference it barely heard, and the height drifted by tens of metres
// while the GNSS stayed within a few (issue 11: "climbing at 83 m/min").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "geoposed/fusion/estimator.hpp"
#include "geoposed/fusion/gnss_position_update.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

struct VerticalRun {
  double rms_filter_m = 0, rms_gnss_m = 0;  ///< vertical position error after the warm-up
  double max_vz_error_mps = 0;               ///< the worst vertical velocity error after it
  double bias_error_end = 0;                 ///< |b_a,z true - estimated| at the end
  double mean_nees_z = 0;                    ///< vertical position error^2 / its variance
  double mean_nees_c = 0;                    ///< receiver-error state error^2 / its variance
};

constexpr double kWarmupS = 40.0;

// A walk round a circle (20 m radius, 1.4 m/s, 1 m of slow height change), GNSS at 1 Hz
// with 1.5 m horizontal and 3 m reported vertical sigma of which 2.5 m is a Gauss-Markov
// error with tau = 100 s, no climb rate (RMC/VTG), accelerometer bias 0.1 m/s^2 along
// the body's z (the device is held level to within 5 deg). Measured (seeds 1-4): vertical
// RMS 1.75 / 1.98 / 2.42 / 2.00 m against GNSS 2.32 / 2.62 / 2.68 / 2.65 m and the
// de-weighting model's 2.45 / 1.45 / 2.66 / 2.50 m; b_a,z within 0.006 m/s^2 at 300 s;
// mean NEES z 0.47-0.90, c 0.56-1.14. (On simulated device sessions the difference is
// larger: docs/BENCHMARKS.md, "Vertical channel".)
testing::SensorSetup walk_sensors() {
  testing::SensorSetup s;
  s.gnss_rate_hz = 1.0;
  s.gnss_sigma_h = 1.5;
  s.gnss_sigma_v = 3.0;
  s.gnss_gm_v_m = 2.5;
  s.gnss_gm_tau_s = 100.0;
  s.gnss_vel_sigma = 0.3;
  s.gnss_climb = false;
  s.b_a0 = Eigen::Vector3d(0.03, -0.02, 0.1);
  return s;
}

testing::Trajectory walk() {
  testing::Trajectory t;
  t.radius_m = 20.0;
  t.omega = 0.07;
  t.z_amp_m = 1.0;
  t.z_omega = 0.05;
  return t;
}

VerticalRun run(const EstimatorConfig& config, std::uint64_t seed, double duration_s = 300.0) {
  const testing::SensorSetup s = walk_sensors();
  const testing::Scenario sc = testing::make_scenario(walk(), s, duration_s, seed);
  Estimator est(config);
  ErrorCovariance P0 = testing::initial_covariance(sc.truth.front().q_WB);
  // The default prior of the accelerometer bias (InitialSigmas::accel_bias): 0.1 is 2 sigma.
  P0.block<3, 3>(ErrorIndex::kBa, ErrorIndex::kBa) = Eigen::Matrix3d::Identity() * 0.05 * 0.05;
  P0(ErrorIndex::kP + 2, ErrorIndex::kP + 2) = 9.0;
  est.initialise(testing::perturbed_start(sc.truth.front(), P0, seed), sc.imu.front());
  VerticalRun r;
  double sum_f = 0, sum_nees = 0, sum_nees_c = 0;
  int n_f = 0, n_c = 0;
  std::size_t next_fix = 0;
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{150'000'000}; },
      [&](std::size_t k) {
        const double t = to_seconds(sc.imu[k].t_ns - sc.imu.front().t_ns);
        if (t < kWarmupS || k % 20 != 0) return;
        const FilterState& st = est.state();
        const NominalState& x = sc.truth[k];
        const double ez = x.p_WB.z() - st.x.p_WB.z();
        sum_f += ez * ez;
        sum_nees += ez * ez / st.P(ErrorIndex::kP + 2, ErrorIndex::kP + 2);
        ++n_f;
        r.max_vz_error_mps = std::max(r.max_vz_error_mps, std::fabs(x.v_WB.z() - st.x.v_WB.z()));
        // The receiver's error at the latest fix the filter has seen (150 ms late).
        while (next_fix + 1 < sc.gnss.size() &&
               sc.gnss[next_fix + 1].t_ns + 150'000'000 <= sc.imu[k].t_ns)
          ++next_fix;
        const double Pcc = st.P(ErrorIndex::kGnssBiasU, ErrorIndex::kGnssBiasU);
        if (Pcc > 0) {
          const double ec = sc.gnss_gm_v[next_fix] - st.x.c_gnss_U;
          sum_nees_c += ec * ec / Pcc;
          ++n_c;
        }
      },
      /*use_mag=*/true);
  double sum_g = 0;
  int n_g = 0;
  for (std::size_t i = 0; i < sc.gnss.size(); ++i) {
    const double t = to_seconds(sc.gnss[i].t_ns - sc.imu.front().t_ns);
    if (t < kWarmupS) continue;
    const std::size_t k = std::min(sc.truth.size() - 1,
                                   static_cast<std::size_t>(std::llround(t * s.imu_rate_hz)));
    const NominalState& x = sc.truth[k];
    const double ez = sc.gnss[i].position.p_WA.z() - (x.p_WB + x.q_WB * s.p_BA).z();
    sum_g += ez * ez;
    ++n_g;
  }
  r.rms_filter_m = std::sqrt(sum_f / n_f);
  r.rms_gnss_m = std::sqrt(sum_g / n_g);
  r.mean_nees_z = sum_nees / n_f;
  r.mean_nees_c = n_c ? sum_nees_c / n_c : 0.0;
  const FilterState& end = est.state();
  r.bias_error_end = std::fabs(sc.truth.back().b_a.z() - end.x.b_a.z());
  return r;
}

/// The estimator with the defaults for the receiver's error model (not the scenario's
/// true fraction and tau: 0.8 and 60 s against 0.83 and 100 s).
EstimatorConfig default_model() {
  EstimatorConfig c = testing::config_for(walk_sensors());
  const GnssTuning d;
  c.gnss.error_correlation_s = 0.0;  // the horizontal errors are white here
  c.gnss.vertical_bias_fraction = d.vertical_bias_fraction;
  c.gnss.vertical_bias_tau_s = d.vertical_bias_tau_s;
  return c;
}

/// The model before the state: every axis de-weighted by the correlation time.
EstimatorConfig deweighting_model() {
  EstimatorConfig c = default_model();
  c.gnss.error_correlation_s = GnssTuning{}.error_correlation_s;
  c.gnss.vertical_bias_fraction = 0.0;
  return c;
}

TEST(VerticalChannel, BiasedAccelerometerAndGaussMarkovGnssHeightStayBounded) {
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const VerticalRun now = run(default_model(), seed);
    const VerticalRun before = run(deweighting_model(), seed);
    std::printf(
        "seed %d: vertical RMS filter %.2f m (de-weighting: %.2f m), GNSS %.2f m; max vz error "
        "%.2f m/s (%.2f); b_a,z error at the end %.3f (%.3f) m/s^2; mean NEES z %.2f, c %.2f\n",
        static_cast<int>(seed), now.rms_filter_m, before.rms_filter_m, now.rms_gnss_m,
        now.max_vz_error_mps, before.max_vz_error_mps, now.bias_error_end, before.bias_error_end,
        now.mean_nees_z, now.mean_nees_c);
    // Vertical no worse than the GNSS alone, and than the de-weighted filter (with a
    // margin: on this clean synthetic IMU the old model is not far off on every seed).
    EXPECT_LE(now.rms_filter_m, now.rms_gnss_m) << seed;
    EXPECT_LT(now.rms_filter_m, 1.5 * before.rms_filter_m) << seed;
    // No walker climbing: the vertical velocity stays within walking noise.
    EXPECT_LT(now.max_vz_error_mps, 0.3) << seed;
    // The vertical accelerometer bias is estimated (0.1 m/s^2 to within 0.02).
    EXPECT_LT(now.bias_error_end, 0.02) << seed;
    // Consistent: the vertical position and the receiver-error state are neither
    // overconfident nor useless (1 dof, one run's time average: a wide band).
    EXPECT_GT(now.mean_nees_z, 0.1) << seed;
    EXPECT_LT(now.mean_nees_z, 3.0) << seed;
    EXPECT_GT(now.mean_nees_c, 0.1) << seed;
    EXPECT_LT(now.mean_nees_c, 3.0) << seed;
  }
}

}  // namespace
}  // namespace geoposed::fusion

namespace geoposed::fusion {
namespace {

// The initialiser takes the position from a fix: its height error holds that fix's c_U.
// A second fix with the same c_U (the GM error has not moved) then adds only its white
// part: the height variance must come out as f^2 sv^2 + (1 - f^2) sv^2 / 2 (one shared
// error counted once), not sv^2 / 2 (two independent fixes), which is what seeding c_U
// uncorrelated with the height gave (the overconfidence in the first seconds).
TEST(VerticalChannel, TheInitialFixsErrorIsCountedOnce) {
  const GnssErrorSplit split{0.0, 0.8, 60.0};
  const double sv = 3.0, f = split.vertical_bias_fraction;
  GnssPositionMeasurement z;
  z.cov_W = Eigen::Vector3d(1.0, 1.0, sv * sv).asDiagonal();
  FilterState st;
  st.P = testing::initial_covariance(Eigen::Quaterniond::Identity());
  st.P.block<3, 3>(ErrorIndex::kP, ErrorIndex::kP) = z.cov_W;  // p_WB from the fix
  seed_vertical_bias(st, vertical_bias_sigma(z, split));
  constexpr int u = ErrorIndex::kP + 2, c = ErrorIndex::kGnssBiasU;
  EXPECT_NEAR(st.P(c, c), f * f * sv * sv, 1e-12);
  EXPECT_NEAR(st.P(u, c), -f * f * sv * sv, 1e-12);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<ErrorCovariance>(st.P).eigenvalues().minCoeff(), -1e-12);

  propagate_vertical_bias(st, 0.0, vertical_bias_sigma(z, split), split.vertical_bias_tau_s);
  const GnssPositionMeasurement w = white_part(z, 0.0, split);
  const UpdateOutcome o =
      ekf_update(st.x, st.P, linearize_gnss_position(st.x, Eigen::Vector3d::Zero(), w), 0.0);
  ASSERT_EQ(o.status, UpdateStatus::kAccepted);
  EXPECT_NEAR(st.P(u, u), f * f * sv * sv + (1 - f * f) * sv * sv / 2, 1e-6);
}

}  // namespace
}  // namespace geoposed::fusion
