// Issue 5's accuracy and consistency targets, checked on the simulator with the real
// binaries: `geoposed bench` simulates 20 seeds of a scenario (no images), replays them
// with --no-slam and evaluates them against the ground truth. Each target is asserted on
// the seeds the defaults were tuned on (1-20) and on held-out seeds (21-40) that no tuning
// has looked at. About 40 s per batch on 2 cores. Figures and commands:
// docs/BENCHMARKS.md ("Accuracy").

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;

json run_batch(const testing::TempDir& dir, const std::string& scenario, const std::string& seeds,
               std::vector<std::string> extra, int expected_exit) {
  std::vector<std::string> argv = {
      GEOPOSED_BINARY, "bench",  "--scenarios",       scenario,   "--seeds", seeds, "--no-camera",
      "--no-slam",     "--work", dir.path().string(), "--format", "json"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const auto r = testing::run(argv);
  EXPECT_EQ(r.exit_code, expected_exit) << r.err << r.out.substr(0, 2000);
  return json::parse(r.out);
}

double ate(const json& run, const char* trajectory) {
  return run["report"]["trajectories"][trajectory]["ate"]["position_m"]["rmse"].get<double>();
}

void square_walk_targets(const std::string& seeds) {
  testing::TempDir dir;
  // --check: exit 3 unless the ANEES (15 dof) is in the 95% band over the 20 runs, 95% of
  // the rows have their position error inside the 95% ellipsoid, and the mean tilt and
  // yaw errors are below 0.5 and 3 deg. (Rows at 10 Hz: --no-camera implies --pose-rate
  // 10, so the rows between fixes count, not only the states just after one.)
  const json j = run_batch(dir, "square-walk", seeds,
                           {"--max-tilt-deg", "0.5", "--max-yaw-deg", "3", "--check"}, 0);
  ASSERT_EQ(j["runs"].size(), 20u);
  for (const json& run : j["runs"]) {
    ASSERT_TRUE(run["ok"].get<bool>()) << run["error"];
    const auto& rot = run["report"]["trajectories"]["filter"]["rotation_deg"];
    SCOPED_TRACE(run["seed"].get<int>());
    // Every seed, not only the mean: the fused position beats GNSS alone.
    EXPECT_LT(ate(run, "filter"), ate(run, "gnss"));
    EXPECT_LT(rot["tilt"]["rmse"].get<double>(), 0.5);
    EXPECT_LT(rot["yaw"]["rmse"].get<double>(), 3.0);
  }
  for (const json& t : j["scenarios"][0]["targets"])
    EXPECT_TRUE(t["pass"].get<bool>()) << t["name"] << ": " << t["value"];
}

void canyon_outage_targets(const std::string& seeds) {
  // A street canyon with multipath and a 30 s outage. --check: the ANEES (15 dof) in its
  // band and 95% of the rows (10 Hz, the outage included) inside their 95% ellipsoid.
  testing::TempDir dir;
  const json j = run_batch(dir, "canyon-outage", seeds, {"--check"}, 0);
  ASSERT_EQ(j["runs"].size(), 20u);
  for (const json& run : j["runs"]) {
    ASSERT_TRUE(run["ok"].get<bool>()) << run["error"];
    SCOPED_TRACE(run["seed"].get<int>());
    // No divergence: below GNSS alone, and never far off even at the end of the outage.
    EXPECT_LT(ate(run, "filter"), ate(run, "gnss"));
    EXPECT_LT(run["report"]["trajectories"]["filter"]["ate"]["position_m"]["max"].get<double>(),
              50.0);
  }
  for (const json& t : j["scenarios"][0]["targets"])
    EXPECT_TRUE(t["pass"].get<bool>()) << t["name"] << ": " << t["value"];
}

TEST(FusionTargets, SquareWalkTuningSeeds) { square_walk_targets("1-20"); }
TEST(FusionTargets, SquareWalkHeldOutSeeds) { square_walk_targets("21-40"); }
TEST(FusionTargets, CanyonOutageTuningSeeds) { canyon_outage_targets("1-20"); }
// Held out: the 15-dof ANEES is 17.49 against the band's upper end 17.49 (2026-12-18),
// inside by 0.003: a model change that makes the canyon's covariance more optimistic
// fails here, as it should (issue 15: fix the model, not this assertion).
TEST(FusionTargets, CanyonOutageHeldOutSeeds) { canyon_outage_targets("21-40"); }

// The yaw reset's magnetometer veto (YawResetTuning::heading_confirms_streak), on the one
// tuning run where it decides (square-walk, `car` profile, seed 17): the GSF, whose own
// gyro bias about up is off, drifts 25+ deg from a filter that a converged hard-iron
// calibration's accepted headings hold, and without the veto it reset the filter onto its
// wrong yaw (yaw RMS 13.5 deg, 1 reset; with it 8.0 deg, none). docs/BENCHMARKS.md,
// "Issue 11, session 13".
TEST(FusionTargets, AcceptedHeadingsKeepAWrongGsfFromResettingTheYaw) {
  testing::TempDir dir;
  const json j = run_batch(dir, "square-walk", "17", {"--profiles", "car"}, 0);
  ASSERT_EQ(j["runs"].size(), 1u);
  const json& run = j["runs"][0];
  ASSERT_TRUE(run["ok"].get<bool>()) << run["error"];
  const json summary =
      json::parse(testing::read_file(dir / "square-walk-car-17/out/summary.json"));
  const json& c = summary["filter_counters"];
  EXPECT_GT(c["mag_heading"]["accepted"].get<int>(), 100);
  EXPECT_EQ(c["yaw_resets"].get<int>(), 0);
  EXPECT_LT(run["report"]["trajectories"]["filter"]["rotation_deg"]["yaw"]["rmse"].get<double>(),
            10.0);
}

}  // namespace
}  // namespace geoposed
