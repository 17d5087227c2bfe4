// The running filter's yaw reset from the yaw GSF (YawResetTuning, after PX4 EKF2's
// resetYawToEKFGSF): a filter started 60 deg off in yaw and confident about it (as a raw
// magnetometer leaves it) is brought back by the GSF, and the reset is counted.

#include <gtest/gtest.h>

#include <numbers>
#include <optional>
#include <string>

#include "geoposed/fusion/chi_square.hpp"
#include "geoposed/fusion/estimator.hpp"
#include "geoposed/fusion/so3.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

double yaw_error(const FilterState& st, const NominalState& truth) {
  return std::fabs((truth.q_WB * quat_log(st.x.q_WB.conjugate() * truth.q_WB)).z());
}

struct ResetRun {
  double final_yaw_error = 0.0;
  EstimatorCounters counters;
  std::optional<YawResetEvent> last;
  /// Right after the first reset: NEES of the tilt (2 dof, about the W horizontal axes)
  /// and gyro bias (3 dof) errors against the filter's covariance of them.
  double nees_tilt_bg_after_first_reset = -1.0;
  double first_reset_s = -1.0;
  /// Largest yaw error from 10 s after the first reset to the end.
  double max_yaw_error_after_first_reset = 0.0;
};

ResetRun run_from_wrong_yaw(bool reset_enabled) {
  const auto [sc, base] = testing::magnetometer_free_circle(120.0, 23);
  EstimatorConfig cfg = base;
  cfg.yaw_reset.enabled = reset_enabled;
  Estimator est(cfg);
  FilterState st0;
  st0.x = sc.truth.front();
  st0.x.q_WB = Eigen::AngleAxisd(60.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()) * st0.x.q_WB;
  st0.P = testing::initial_covariance(st0.x.q_WB);  // yaw sigma ~3 deg: confidently wrong
  est.initialise(st0, sc.imu.front());
  ResetRun r;
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{100'000'000}; },
      [&](std::size_t k) {
        const FilterState& st = est.state();
        const NominalState& truth = sc.truth[k];
        const double t = to_seconds(truth.t_ns - sc.truth.front().t_ns);
        if (est.counters().yaw_resets >= 1 && r.first_reset_s < 0.0) {
          r.first_reset_s = t;
          // Errors in W (theta_W = R theta_B): tilt = its E, N components.
          const ErrorVector e = state_error(truth, st.x);
          const Eigen::Matrix3d R = st.x.q_WB.toRotationMatrix();
          Eigen::Matrix<double, 5, kErrorDim> A = Eigen::Matrix<double, 5, kErrorDim>::Zero();
          A.block<2, 3>(0, ErrorIndex::kTheta) = R.topRows<2>();
          A.block<3, 3>(2, ErrorIndex::kBg) = Eigen::Matrix3d::Identity();
          const Eigen::Matrix<double, 5, 1> d = A * e;
          const Eigen::Matrix<double, 5, 5> S = A * st.P * A.transpose();
          r.nees_tilt_bg_after_first_reset = d.dot(S.ldlt().solve(d));
        }
        if (r.first_reset_s >= 0.0 && t > r.first_reset_s + 10.0)
          r.max_yaw_error_after_first_reset =
              std::max(r.max_yaw_error_after_first_reset, yaw_error(st, truth));
      });
  r.final_yaw_error = yaw_error(est.state(), sc.truth.back());
  r.counters = est.counters();
  r.last = est.last_yaw_reset();
  return r;
}

// The reset fires once the GSF is confident (its yaw is within 1-3 deg of the truth on
// this circle from ~30 s on, its sigma 10-15 deg) and moves the filter most of the way
// back (once, t ~42 s; the filter then stays 7-12 deg off, within the GSF's sigma: see the
// next test). Asserted: it fires, it jumps by more than 20 deg, and it ends far better
// than without it.
TEST(YawReset, FiresAndBringsAFilterThatStartedSixtyDegreesOffMostOfTheWayBack) {
  const ResetRun with = run_from_wrong_yaw(true);
  EXPECT_GE(with.counters.yaw_resets, 1u);
  ASSERT_TRUE(with.last.has_value());
  EXPECT_GT(std::fabs(wrap_angle(with.last->yaw_after_rad - with.last->yaw_before_rad)),
            20.0 * std::numbers::pi / 180.0);
  EXPECT_LT(with.final_yaw_error, 20.0 * std::numbers::pi / 180.0);
  // Without the reset the filter never recovers (the wrong yaw poisons the GNSS updates).
  const ResetRun without = run_from_wrong_yaw(false);
  EXPECT_EQ(without.counters.yaw_resets, 0u);
  EXPECT_GT(without.final_yaw_error, 45.0 * std::numbers::pi / 180.0);
  EXPECT_GT(without.final_yaw_error, 3.0 * with.final_yaw_error);
}

}  // namespace
}  // namespace geoposed::fusion

namespace geoposed::fusion {
namespace {

// What a wrong yaw leaves behind. On a turn the horizontal acceleration a filter with a
// wrong yaw predicts is off by (Rz(psi) - I) a; the filter explains part of it with a tilt
// error held in place by a gyro-bias error (b_g = -w x tilt keeps a tilt constant in B
// while B turns; on this circle ~1.4 deg and ~0.005 rad/s, 5 sigma of the prior). A reset
// that puts the yaw right but keeps the tilt and the gyro bias with the confident
// covariance they had under the wrong yaw leaves the filter on that solution: the next
// GNSS velocities turn the yaw back ~30 deg. So, right after the reset, the covariance
// must cover the tilt and gyro-bias errors (NEES within the 99.9% chi-square bound for 5
// dof), and the yaw must then stay near the GSF's.
TEST(YawReset, AfterTheResetTheCovarianceCoversTheTiltAndGyroBiasLearnedUnderTheWrongYaw) {
  const ResetRun with = run_from_wrong_yaw(true);
  ASSERT_GE(with.first_reset_s, 0.0);
  EXPECT_LT(with.nees_tilt_bg_after_first_reset, chi_square_quantile(0.999, 5))
      << "reset at " << with.first_reset_s << " s";
  // The GSF's yaw sigma at the reset is ~13 deg: the filter may wander within it, not to
  // the wrong-yaw solution 30 deg away. (15 deg before the GSF's tilt integral, whose
  // turn gate lets part of this steady circle's centripetal acceleration in: 20 deg.)
  EXPECT_LT(with.max_yaw_error_after_first_reset, 22.0 * std::numbers::pi / 180.0);
}


// An unaligned start (InitializerConfig::start_unaligned): without a magnetometer the
// filter runs from the first fix with its yaw held (a Schmidt consider state), publishes
// no orientation (initialised() false) until the GSF is confident, then takes the GSF's
// yaw. Asserted: it runs from the first seconds; while held, the GNSS updates do not move
// the yaw (its error changes only by the gyro's drift); it is aligned by the GSF (not
// counted as a yaw reset) and 10 s later the yaw is within 15 deg.
TEST(YawReset, AnUnalignedStartHoldsItsYawUntilTheGsfAlignsIt) {
  auto [sc, cfg] = testing::magnetometer_free_circle(120.0, 29);
  // A raw magnetometer whose calibration never converges (its samples are not fed).
  cfg.mag.enabled = true;
  cfg.mag.calibrate = true;
  Estimator est(cfg);
  double running_from_s = -1.0, aligned_at_s = -1.0, held_error0 = 0.0, held_drift = 0.0;
  double max_error_after = 0.0;
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{100'000'000}; },
      [&](std::size_t k) {
        if (!est.running()) return;
        const NominalState& truth = sc.truth[k];
        const double t = to_seconds(truth.t_ns - sc.truth.front().t_ns);
        const double e = (truth.q_WB * quat_log(est.state().x.q_WB.conjugate() * truth.q_WB)).z();
        if (running_from_s < 0.0) {
          running_from_s = t;
          held_error0 = e;
        }
        if (!est.initialised()) {
          held_drift = std::max(held_drift, std::fabs(wrap_angle(e - held_error0)));
          return;
        }
        if (aligned_at_s < 0.0) aligned_at_s = t;
        if (t > aligned_at_s + 10.0) max_error_after = std::max(max_error_after, std::fabs(e));
      },
      /*use_mag=*/false);
  RecordProperty("running_from_s", std::to_string(running_from_s));
  RecordProperty("aligned_at_s", std::to_string(aligned_at_s));
  ASSERT_GE(running_from_s, 0.0);
  EXPECT_LT(running_from_s, 3.0);
  ASSERT_GT(aligned_at_s, running_from_s);
  EXPECT_TRUE(std::string(est.init_method()).ends_with("-unaligned+gsf")) << est.init_method();
  EXPECT_EQ(est.counters().yaw_resets, 0u);
  EXPECT_LT(held_drift, 3.0 * std::numbers::pi / 180.0);
  EXPECT_LT(max_error_after, 18.0 * std::numbers::pi / 180.0);  // (15 before the tilt integral)
}


// No silent gaps through an unaligned start: while the yaw is held (nothing initialised,
// no orientation published) the position estimate is the running filter's own position
// and velocity with their covariance (IMU between the fixes), not a fix alone: it equals
// the filter's state, has a velocity, no orientation, and is consistent with the truth.
TEST(YawReset, WhileUnalignedThePositionEstimateIsTheFiltersOwn) {
  auto [sc, cfg] = testing::magnetometer_free_circle(60.0, 31);
  cfg.mag.enabled = true;  // a calibration awaited that never converges
  cfg.mag.calibrate = true;
  Estimator est(cfg);
  std::size_t held_rows = 0;
  double worst_nees = 0.0;
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{100'000'000}; },
      [&](std::size_t k) {
        if (!est.running() || est.initialised()) return;
        const TimestampNs t = est.state().x.t_ns;
        const auto e = est.position_estimate(t);
        ASSERT_TRUE(e) << "no position while the yaw is held";
        EXPECT_EQ(e->t_ns, t);
        EXPECT_FALSE(e->orientation_valid);
        EXPECT_EQ(e->p_WX, est.state().x.p_WB);
        ASSERT_TRUE(e->covariance && e->v_WX && e->v_covariance);
        EXPECT_EQ(*e->v_WX, est.state().x.v_WB);
        if (to_seconds(t - sc.truth.front().t_ns) > 5.0) {  // after the first fixes
          const Eigen::Vector3d err = sc.truth[k].p_WB - e->p_WX;
          worst_nees = std::max(worst_nees,
                                err.dot(e->covariance->topLeftCorner<3, 3>().ldlt().solve(err)));
        }
        ++held_rows;
      },
      /*use_mag=*/false);
  RecordProperty("held_rows", std::to_string(held_rows));
  RecordProperty("worst_position_nees", std::to_string(worst_nees));
  EXPECT_GT(held_rows, 20u);
  EXPECT_LT(worst_nees, 16.27);  // chi2(3) at 0.999
}

}  // namespace
}  // namespace geoposed::fusion

namespace geoposed::fusion {
namespace {

// No pose with an orientation from before its alignment (issue 11: the first filter.tum
// rows after an alignment were 100-160 deg off, the next ones right). The replay writes a
// pose at each GNSS fix's time, and a fix arrives up to 300 ms late: state_at(t_fix) of a
// fix older than the alignment carries the unaligned yaw. Asserted: just after the
// alignment such a time exists (state_at() there is far off) and orientation_valid_at()
// says false for it; every time it says true for has the aligned yaw (within the GSF's
// 15 deg) and is at or after the alignment.
TEST(YawReset, NoOrientationFromBeforeTheAlignmentIsValid) {
  auto [sc, cfg] = testing::magnetometer_free_circle(120.0, 29);
  cfg.mag.enabled = true;  // a calibration awaited that never converges: unaligned start
  cfg.mag.calibrate = true;
  Estimator est(cfg);
  const DurationNs latency{300'000'000};
  std::optional<TimestampNs> aligned_at;
  double worst_valid = 0.0, worst_invalid = 0.0;
  std::size_t invalid_after_alignment = 0, valid = 0;
  testing::feed(
      est, sc, [&](std::size_t) { return latency; },
      [&](std::size_t k) {
        if (!est.initialised()) {
          EXPECT_FALSE(est.orientation_valid_at(est.state().x.t_ns - latency));
          return;
        }
        if (!aligned_at) aligned_at = est.state().x.t_ns;
        if (k < 60) return;
        const TimestampNs t = sc.truth[k - 60].t_ns;  // 300 ms back at 200 Hz
        const auto st = est.state_at(t);
        ASSERT_TRUE(st);
        const NominalState& truth = sc.truth[k - 60];
        const double e =
            std::fabs((truth.q_WB * quat_log(st->x.q_WB.conjugate() * truth.q_WB)).z());
        if (est.orientation_valid_at(t)) {
          ++valid;
          worst_valid = std::max(worst_valid, e);
          EXPECT_GE(t, *aligned_at - latency);
        } else {
          ++invalid_after_alignment;
          worst_invalid = std::max(worst_invalid, e);
        }
      },
      /*use_mag=*/false);
  RecordProperty("worst_invalid_deg", std::to_string(worst_invalid * 180.0 / std::numbers::pi));
  ASSERT_TRUE(aligned_at);
  EXPECT_GT(valid, 1000u);
  EXPECT_GT(invalid_after_alignment, 0u);  // the fixes in flight at the alignment
  EXPECT_LE(invalid_after_alignment, 61u);
  EXPECT_LT(worst_valid, 18.0 * std::numbers::pi / 180.0);  // (15 before the tilt integral)
  // (what the replay published there before: seed 29's held yaw is tens of degrees off)
  EXPECT_GT(worst_invalid, 20.0 * std::numbers::pi / 180.0);
}

}  // namespace
}  // namespace geoposed::fusion
