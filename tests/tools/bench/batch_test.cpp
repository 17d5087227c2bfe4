// Batch pieces that need no child process: seed lists and per-scenario aggregation.

#include <gtest/gtest.h>

#include "geoposed/bench/batch.hpp"
#include "geoposed/fusion/chi_square.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

namespace geoposed::bench {
namespace {

TEST(Seeds, RangesAndLists) {
  EXPECT_EQ(parse_seeds("3"), (std::vector<std::uint64_t>{3}));
  EXPECT_EQ(parse_seeds("1-4"), (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(parse_seeds("7,1-2,9"), (std::vector<std::uint64_t>{7, 1, 2, 9}));
  EXPECT_EQ(parse_seeds("1-20").size(), 20u);
  for (const char* bad : {"", "a", "1-", "-3", "5-2", "1,,2", "1.5", "0-999999999"})
    EXPECT_THROW(parse_seeds(bad), std::invalid_argument) << bad;
}

// A run record whose report is evaluated from synthetic files.
RunRecord run_of(const std::string& scenario, unsigned seed, double scale, double gnss_offset,
                 const geoposed::testing::TempDir& dir) {
  RunRecord r;
  r.scenario = scenario;
  r.seed = seed;
  r.session = dir / (scenario + "-" + std::to_string(seed));
  r.result_dir = r.session / "out";
  testing::write_session(r.session, testing::circle_truth(20.0, 100.0));
  testing::write_replay_output(r.result_dir, 20.0, seed, scale, Eigen::Vector3d(gnss_offset, 0, 0));
  r.report = evaluate_run(r.session, r.result_dir, EvaluateOptions{});
  r.ok = true;
  return r;
}

TEST(Aggregate, MeansBandsAndTargets) {
  geoposed::testing::TempDir dir;
  std::vector<RunRecord> runs;
  for (unsigned s = 1; s <= 3; ++s) runs.push_back(run_of("walk", s, 1.0, 0.2 * s, dir));
  runs.push_back(run_of("over", 1, 4.0, 0.0, dir));
  RunRecord failed;
  failed.scenario = "walk";
  failed.seed = 9;
  failed.error = "simulate exited with status 1";
  runs.push_back(failed);

  Thresholds th;
  th.max_ate_m = 10.0;     // filter errors are ~0.5 m: passes
  th.max_tilt_deg = 1e-3;  // fails
  const ScenarioAggregate a = aggregate_scenario("walk", runs, th);
  EXPECT_EQ(a.runs, 4u);
  EXPECT_EQ(a.runs_ok, 3u);
  auto mean_of = [&](const std::string& name) {
    for (const MeanMetric& m : a.means)
      if (m.name == name) return m;
    ADD_FAILURE() << "no " << name;
    return MeanMetric{};
  };
  EXPECT_NEAR(mean_of("gnss.ate.position.rmse_m").mean, 0.4, 1e-6);  // (0.2 + 0.4 + 0.6) / 3
  EXPECT_EQ(mean_of("gnss.ate.position.rmse_m").runs, 3u);
  double filter_sum = 0;
  for (int i = 0; i < 3; ++i) filter_sum += runs[i].report->trajectory("filter")->ate.position.rmse;
  EXPECT_NEAR(mean_of("filter.ate.position.rmse_m").mean, filter_sum / 3, 1e-12);
  EXPECT_DOUBLE_EQ(mean_of("runtime.real_time_factor").mean, 40.0);

  ASSERT_EQ(a.nees.size(), 4u);
  const AverageNees& full = a.nees[3];
  EXPECT_EQ(a.nees_names[3], "full");
  EXPECT_EQ(full.runs, 3u);
  double sum = 0;
  for (int i = 0; i < 3; ++i) sum += runs[i].report->nees->full.mean;
  EXPECT_NEAR(full.anees, sum / 3, 1e-12);
  EXPECT_NEAR(full.band.lower, fusion::chi_square_quantile(0.025, 45) / 3, 1e-12);
  EXPECT_TRUE(full.in_band);
  EXPECT_EQ(full.common_steps, 401u);  // every run has the same filter times
  EXPECT_GT(full.fraction_steps_in_band, 0.85);

  ASSERT_EQ(a.targets.size(), 4u);
  EXPECT_EQ(a.targets[0].name, "nees_15dof_in_95_band");
  EXPECT_TRUE(a.targets[0].pass);
  EXPECT_EQ(a.targets[1].name, "position_coverage95");
  EXPECT_EQ(a.coverage_rows, 3u * 401u);
  EXPECT_NEAR(a.coverage95, 0.95, 0.03);
  EXPECT_EQ(a.targets[2].name, "filter_ate");
  EXPECT_TRUE(a.targets[2].pass);
  EXPECT_EQ(a.targets[3].name, "filter_tilt");
  EXPECT_FALSE(a.targets[3].pass);

  const ScenarioAggregate o = aggregate_scenario("over", runs, Thresholds{});
  EXPECT_EQ(o.runs, 1u);
  EXPECT_FALSE(o.nees[3].in_band);
  EXPECT_FALSE(o.targets[0].pass);
  EXPECT_FALSE(o.targets[1].pass);  // coverage ~0.42

  BatchReport b;
  b.runs = runs;
  b.scenarios = {a, o};
  EXPECT_FALSE(b.all_runs_ok());
  EXPECT_FALSE(b.all_targets_pass());
}

TEST(Aggregate, NoNeesDataMeansTargetsNotEvaluated) {
  RunRecord r;
  r.scenario = "x";
  r.ok = true;
  r.report = RunReport{};
  const ScenarioAggregate a = aggregate_scenario("x", {r}, Thresholds{});
  ASSERT_EQ(a.targets.size(), 2u);
  EXPECT_FALSE(a.targets[0].evaluated);
  EXPECT_FALSE(a.targets[1].evaluated);
  BatchReport b;
  b.runs = {r};
  b.scenarios = {a};
  EXPECT_TRUE(b.all_targets_pass());  // nothing evaluated fails
}

}  // namespace
}  // namespace geoposed::bench
