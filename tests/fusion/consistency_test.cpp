// Statistical consistency of the estimator on the synthetic scenario: Monte-Carlo NEES
// against the chi-square band, and honest covariance through a GNSS outage.

#include <gtest/gtest.h>

#include <cstdio>

#include "geoposed/fusion/chi_square.hpp"
#include "geoposed/fusion/estimator.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

/// NEES of the IMU core (15 dof): the synthetic receiver has no vertical error state to
/// compare c_U with (its errors are white).
double nees(const FilterState& st, const NominalState& truth) {
  const Eigen::Matrix<double, kCoreDim, 1> e = state_error(truth, st.x).head<kCoreDim>();
  return e.dot(st.P.topLeftCorner<kCoreDim, kCoreDim>().ldlt().solve(e));
}

double nees_position(const FilterState& st, const NominalState& truth) {
  const Eigen::Vector3d e = truth.p_WB - st.x.p_WB;
  return e.dot(st.P.topLeftCorner<3, 3>().ldlt().solve(e));
}

// 20 seeds x 60 s at 200 Hz with GNSS position + velocity at 5 Hz (delivered 100 ms late)
// and the magnetometer at 20 Hz. Average NEES (15 dof) at checkpoints every second must
// lie in the two-sided 95% band of chi2(20 * 15) / 20 at >= 80% of the checkpoints, and
// its time average must be close to 15.
TEST(Consistency, MonteCarloNeesLiesInTheChiSquareBand) {
  constexpr int kSeeds = 20;
  constexpr double kDuration = 60.0;
  testing::SensorSetup s;
  const int checkpoints = static_cast<int>(kDuration) - 1;
  std::vector<double> sum(checkpoints, 0.0);
  std::uint64_t gated = 0, fixes = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const auto sc = testing::make_scenario(testing::Trajectory{}, s, kDuration, 1000 + seed);
    // The full (not yaw-only) magnetometer update: the projected gain is slightly
    // overconfident (ANEES ~17.7 here, see docs/fusion.md).
    EstimatorConfig cfg = testing::config_for(s);
    cfg.mag.yaw_only = false;
    Estimator est(cfg);
    const ErrorCovariance P0 = testing::initial_covariance(sc.truth.front().q_WB);
    est.initialise(testing::perturbed_start(sc.truth.front(), P0, 77 + seed), sc.imu.front());
    testing::feed(
        est, sc, [](std::size_t) { return DurationNs{100'000'000}; },
        [&](std::size_t k) {
          if (k % 200 == 0 && k / 200 >= 1 && static_cast<int>(k / 200) <= checkpoints) {
            sum[k / 200 - 1] += nees(est.state(), sc.truth[k]);
          }
        });
    gated += est.counters().gnss_position.rejected_gate;
    fixes += sc.gnss.size();
  }
  // A 99.9% gate rejects ~0.1% of correct fixes.
  EXPECT_LE(gated, fixes / 200) << gated << " of " << fixes;
  const double lo = chi_square_quantile(0.025, kSeeds * kCoreDim) / kSeeds;
  const double hi = chi_square_quantile(0.975, kSeeds * kCoreDim) / kSeeds;
  int inside = 0;
  double mean = 0.0;
  for (int i = 0; i < checkpoints; ++i) {
    const double anees = sum[i] / kSeeds;
    mean += anees / checkpoints;
    inside += (anees >= lo && anees <= hi) ? 1 : 0;
  }
  std::printf("ANEES over %d checkpoints: mean %.2f, %d inside [%.2f, %.2f]\n", checkpoints, mean,
              inside, lo, hi);
  EXPECT_GE(inside, static_cast<int>(0.8 * checkpoints));
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
}

// 30 s without GNSS (magnetometer still on): the position covariance grows and keeps
// covering the true error.
TEST(Consistency, DeadReckoningThroughA30sOutageHasHonestCovariance) {
  testing::SensorSetup s;
  constexpr int kSeeds = 8;
  int covered = 0, total = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    auto sc = testing::make_scenario(testing::Trajectory{}, s, 60.0, 500 + seed);
    const TimestampNs t0 = sc.imu.front().t_ns;
    const TimestampNs out_from = t0 + 20'000'000'000, out_to = t0 + 50'000'000'000;
    std::erase_if(sc.gnss,
                  [&](const GnssMeasurement& g) { return g.t_ns > out_from && g.t_ns < out_to; });
    // The full (not yaw-only) magnetometer update: the projected gain is slightly
    // overconfident (ANEES ~17.7 here, see docs/fusion.md).
    EstimatorConfig cfg = testing::config_for(s);
    cfg.mag.yaw_only = false;
    Estimator est(cfg);
    est.initialise(testing::perturbed_start(
                       sc.truth.front(), testing::initial_covariance(sc.truth.front().q_WB), seed),
                   sc.imu.front());
    double var_start = 0.0, var_prev = 0.0;
    bool grew = true;
    testing::feed(
        est, sc, [](std::size_t) { return DurationNs{0}; },
        [&](std::size_t k) {
          const TimestampNs t = sc.imu[k].t_ns;
          if (t <= out_from || t >= out_to || k % 200 != 0) return;
          const double var = est.state().P.topLeftCorner<2, 2>().trace();
          if (var_start == 0.0) var_start = var;
          grew = grew && var >= var_prev;
          var_prev = var;
          ++total;
          covered += nees_position(est.state(), sc.truth[k]) < chi_square_quantile(0.99, 3) ? 1 : 0;
        });
    EXPECT_TRUE(grew) << seed;
    EXPECT_GT(var_prev, 4.0 * var_start) << seed;
    // After the outage GNSS is accepted again (no divergence, no gating lock-out).
    EXPECT_LT((est.state().x.p_WB - sc.truth.back().p_WB).norm(), 3.0) << seed;
    EXPECT_EQ(est.counters().gnss_position.forced, 0u) << seed;
  }
  std::printf("outage: %d of %d checkpoints covered at 99%%\n", covered, total);
  EXPECT_GE(covered, static_cast<int>(0.95 * total));
}

}  // namespace
}  // namespace geoposed::fusion
