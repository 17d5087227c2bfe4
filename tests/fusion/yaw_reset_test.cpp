// The running filter's yaw reset from the yaw GSF (YawResetTuning, after PX4 EKF2's
// resetYawToEKFGSF): a filter started 60 deg off in yaw and confident about it (as a raw
// magnetometer leaves it) is brought back by the GSF, and the reset is counted.

#include <gtest/gtest.h>

#include <numbers>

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
  testing::feed(
      est, sc, [](std::size_t) { return DurationNs{100'000'000}; }, [](std::size_t) {});
  ResetRun r;
  r.final_yaw_error = yaw_error(est.state(), sc.truth.back());
  r.counters = est.counters();
  r.last = est.last_yaw_reset();
  return r;
}

// The reset fires once the GSF is confident (its yaw is within 1-3 deg of the truth on
// this circle from ~30 s on, its sigma 10-15 deg) and moves the filter most of the way
// back. Open: the filter does not stay at the GSF's yaw: after the first reset (t ~45 s)
// it settles ~30 deg off, a second reset at ~105 s brings it to 11-14 deg at the end;
// issue 11's "within 6 deg" is not met here (docs/BENCHMARKS.md). Asserted: it fires, it
// jumps by more than 20 deg, and it ends far better than without it.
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
