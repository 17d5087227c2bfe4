// `geoposed bench` as users call it: the real executable on a synthetic session and
// replay output, and batch mode against a stand-in `geoposed` (a shell script that
// plays simulate and replay by copying prepared directories).

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "geoposed/core/tum.hpp"
#include "png_check.hpp"
#include "run.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

namespace geoposed::bench {
namespace {

using geoposed::testing::read_file;
using geoposed::testing::run;
using geoposed::testing::TempDir;
using geoposed::testing::write_file;
using nlohmann::json;

// A session and a replay output: filter.tum = truth + (0.3, -0.4, 0) m, camera.tum exact
// camera truth, gnss.tum 1 m east of the antenna, with covariance and summary.
void write_case(const TempDir& dir) {
  testing::write_session(dir / "s", testing::circle_truth(60.0, 200.0));
  testing::write_replay_output(dir / "out", 60.0, 5, 1.0, Eigen::Vector3d(-1.0, 0, 0));
  std::vector<StampedPose> filter, cam;
  for (const StampedPose& p : testing::sample_poses(60.0, 20.0)) {
    filter.push_back({p.t_ns, {p.pose.q, p.pose.p - Eigen::Vector3d(0.3, -0.4, 0.0)}});
    cam.push_back({p.t_ns, p.pose * testing::T_B_C()});
  }
  write_tum(dir / "out/filter.tum", filter);  // replaces the noisy one: NEES now large
  write_tum(dir / "out/camera.tum", cam);
}

TEST(BenchCli, SingleRunJsonAndTable) {
  TempDir dir;
  write_case(dir);
  const auto r = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string(),
                      "--format", "json", "--json", (dir / "report.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j, json::parse(read_file(dir / "report.json")));
  EXPECT_EQ(j["schema"], "geoposed-bench-run");
  const json& f = j["trajectories"]["filter"];
  EXPECT_EQ(f["rows"], 1201);
  EXPECT_EQ(f["associated"], 1201);
  EXPECT_NEAR(f["ate"]["position_m"]["rmse"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(f["ate"]["position_m"]["max"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(f["ate"]["horizontal_m"]["rmse"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(f["ate"]["vertical_m"]["rmse"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(f["rotation_deg"]["angle"]["max"].get<double>(), 0.0, 1e-5);
  EXPECT_EQ(f["alignment"]["method"], "none");
  EXPECT_EQ(f["rpe"].size(), 3u);
  EXPECT_EQ(f["rpe"][2]["distance_m"], 100.0);
  EXPECT_NEAR(j["trajectories"]["camera"]["ate"]["position_m"]["max"].get<double>(), 0.0, 1e-9);
  const json& g = j["trajectories"]["gnss"];
  EXPECT_NEAR(g["ate"]["position_m"]["rmse"].get<double>(), 1.0, 1e-9);
  EXPECT_TRUE(g["rotation_deg"].is_null());
  EXPECT_EQ(j["absent"], json::array({"keyframes.tum"}));
  EXPECT_DOUBLE_EQ(j["runtime"]["real_time_factor"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["runtime"]["replay_summary"]["timings"]["fusion_s"].get<double>(), 0.5);
  // The 0.5 m offset against sub-metre sigmas: the position NEES is far from 3.
  EXPECT_EQ(j["nees"]["full"]["count"], 1201);
  EXPECT_GT(j["nees"]["position"]["mean"].get<double>(), 0.0);

  // posyaw absorbs the constant offset.
  const auto a = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string(),
                      "--format", "json", "--align", "posyaw", "--rpe-distances", "25"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const json ja = json::parse(a.out);
  EXPECT_LT(ja["trajectories"]["filter"]["ate"]["position_m"]["max"].get<double>(), 1e-6);
  const json& t = ja["trajectories"]["filter"]["alignment"]["translation_m"];
  EXPECT_NEAR(t[0].get<double>(), 0.3, 1e-6);
  EXPECT_NEAR(t[1].get<double>(), -0.4, 1e-6);
  EXPECT_EQ(ja["trajectories"]["filter"]["rpe"].size(), 1u);

  const auto table = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string()});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("filter"), std::string::npos);
  EXPECT_NE(table.out.find("0.500"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("absent: keyframes.tum"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("real-time factor 40.00"), std::string::npos) << table.out;
}

TEST(BenchCli, SingleRunMarkdownAndPlots) {
  TempDir dir;
  write_case(dir);
  const auto r = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string(),
                      "--json", (dir / "bench.json").string(), "--plots",
                      (dir / "plots").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = read_file(dir / "bench.md");
  EXPECT_NE(md.find("| filter | 1201 | 1201 | 0.5000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| gnss |"), std::string::npos) << md;
  EXPECT_NE(md.find("| position | 3 | 1201 |"), std::string::npos) << md;
  // The plot data: truth, each trajectory, the filter's sigmas and NEES.
  for (const char* csv : {"truth.csv", "filter.csv", "camera.csv", "gnss.csv", "filter_sigma.csv",
                          "nees.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "plots" / csv)) << csv;
  if (const std::string why = testing::matplotlib_missing(); !why.empty()) GTEST_SKIP() << why;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* png :
       {"top_view.png", "position_error.png", "orientation_error.png", "nees.png"})
    EXPECT_TRUE(testing::is_valid_png(dir / "plots" / png)) << png << "\n" << r.out;
}

TEST(BenchCli, ErrorsNameFileAndLine) {
  TempDir dir;
  write_case(dir);
  std::string text = read_file(dir / "out/filter_cov.csv");
  const std::size_t third = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);
  text.insert(third + 1, "123,4\n");  // a short row as line 4
  write_file(dir / "out/filter_cov.csv", text);
  const auto r = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("filter_cov.csv:4: expected 121 fields"), std::string::npos) << r.err;

  EXPECT_EQ(run({GEOPOSED_BINARY, "bench", (dir / "s").string()}).exit_code, 2);
  const auto bad = run({GEOPOSED_BINARY, "bench", (dir / "s").string(), (dir / "out").string(),
                        "--rpe-distances", "10,-5"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--rpe-distances"), std::string::npos) << bad.err;
  EXPECT_NE(run({GEOPOSED_BINARY, "bench", "a", "b", "--align", "sim4"}).exit_code, 0);
  EXPECT_EQ(run({GEOPOSED_BINARY, "bench", "--scenarios", "../etc", "--work", (dir / "w").string()})
                .exit_code,
            2);
  EXPECT_EQ(run({GEOPOSED_BINARY, "bench", "--scenarios", "walk", "--seeds", "3-1"}).exit_code, 2);
  const auto help = run({GEOPOSED_BINARY, "bench", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--scenarios"), std::string::npos);
}

// The stand-in executable: `simulate` copies TEMPLATE/<scenario>[-<profile>]-<seed>/session
// to --out (exit 7 for an unknown scenario), `replay` copies TEMPLATE/<name>/out to --out. Every
// call is appended to TEMPLATE/calls.log.
std::string fake_geoposed(const std::filesystem::path& templ) {
  const std::string t = templ.string();
  return "#!/bin/sh\n"
         "echo \"$*\" >> '" +
         t +
         "/calls.log'\n"
         "cmd=$1; shift\n"
         "case $cmd in\n"
         "simulate)\n"
         "  while [ $# -gt 0 ]; do case $1 in\n"
         "    --out) out=$2; shift 2;; --scenario) scn=$2; shift 2;; --seed) seed=$2; shift 2;;\n"
         "    --profile) scn=$scn-$2; shift 2;;\n"
         "    --duration) shift 2;; *) echo \"simulate: unknown option $1\" >&2; exit 64;; esac; "
         "done\n"
         "  [ -d '" +
         t +
         "'/$scn-$seed ] || { echo \"no scenario $scn\" >&2; exit 7; }\n"
         "  mkdir -p \"$out\" && cp -r '" +
         t +
         "'/$scn-$seed/session/. \"$out\"/ ;;\n"
         "replay)\n"
         "  session=$1; shift\n"
         "  while [ $# -gt 0 ]; do case $1 in\n"
         "    --out) out=$2; shift 2;; --no-slam) shift;; *) echo \"replay: unknown option $1\" "
         ">&2; exit 64;; esac; done\n"
         "  mkdir -p \"$out\" && cp -r '" +
         t +
         "'/$(basename \"$session\")/out/. \"$out\"/ ;;\n"
         "*) exit 65;;\n"
         "esac\n";
}

TEST(BenchCli, BatchRunsSimulateAndReplayAndAggregates) {
  TempDir dir;
  const auto templ = dir / "template";
  for (unsigned seed = 1; seed <= 4; ++seed) {
    for (const auto& [scn, scale] :
         {std::pair<std::string, double>{"walk", 1.0}, {"overconfident", 4.0}}) {
      const auto base = templ / (scn + "-" + std::to_string(seed));
      testing::write_session(base / "session", testing::circle_truth(20.0, 100.0));
      testing::write_replay_output(base / "out", 20.0, seed, scale,
                                   Eigen::Vector3d(0.1 * seed, 0, 0));
    }
  }
  const auto exe = dir / "fake-geoposed";
  write_file(exe, fake_geoposed(templ));
  ASSERT_EQ(chmod(exe.c_str(), 0755), 0);

  const auto r = run({GEOPOSED_BINARY, "bench", "--scenarios", "walk,overconfident", "--seeds",
                      "1-4", "--duration", "20", "--no-slam", "--work", (dir / "work").string(),
                      "--geoposed", exe.string(), "--format", "json", "--check", "--markdown",
                      (dir / "batch.md").string(), "--plots", (dir / "plots").string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;  // all runs ok, the overconfident targets fail
  const json j = json::parse(r.out);
  const std::string md = read_file(dir / "batch.md");
  EXPECT_NE(md.find("| walk | - | 4/4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| overconfident | - | 3 | yes |"), std::string::npos) << md;
  if (testing::matplotlib_missing().empty()) {
    EXPECT_TRUE(testing::is_valid_png(dir / "plots/seeds.png")) << r.err;
  }
  EXPECT_EQ(j["schema"], "geoposed-bench-batch");
  ASSERT_EQ(j["runs"].size(), 8u);
  for (const json& run : j["runs"]) EXPECT_TRUE(run["ok"].get<bool>()) << run["error"];
  EXPECT_EQ(j["runs"][0]["session"], (dir / "work/walk-1").string());

  // The children were called with the CLI contract's arguments.
  const std::string calls = read_file(templ / "calls.log");
  const std::string w = (dir / "work").string();
  EXPECT_NE(calls.find("simulate --out " + w + "/walk-1 --scenario walk --seed 1 --duration 20\n"),
            std::string::npos)
      << calls;
  EXPECT_NE(calls.find("replay " + w + "/overconfident-4 --out " + w +
                       "/overconfident-4/out --no-slam\n"),
            std::string::npos)
      << calls;

  ASSERT_EQ(j["scenarios"].size(), 2u);
  const json& walk = j["scenarios"][0];
  EXPECT_EQ(walk["scenario"], "walk");
  EXPECT_EQ(walk["runs_ok"], 4);
  EXPECT_NEAR(walk["mean_over_runs"]["gnss.ate.position.rmse_m"]["mean"].get<double>(), 0.25, 1e-6);
  EXPECT_EQ(walk["nees"]["full"]["runs"], 4);
  EXPECT_TRUE(walk["nees"]["full"]["in_band"].get<bool>());
  EXPECT_NEAR(walk["nees"]["full"]["band95"][0].get<double>(), 10.2, 0.1);  // chi2inv(.025, 60)/4
  EXPECT_EQ(walk["targets"][0]["name"], "nees_15dof_in_95_band");
  EXPECT_TRUE(walk["targets"][0]["pass"].get<bool>());
  const json& over = j["scenarios"][1];
  EXPECT_FALSE(over["targets"][0]["pass"].get<bool>());
  EXPECT_FALSE(over["targets"][1]["pass"].get<bool>());
  EXPECT_FALSE(j["all_targets_pass"].get<bool>());

  // A scenario whose simulate fails: recorded, the others still evaluated, exit 1.
  const auto f = run({GEOPOSED_BINARY, "bench", "--scenarios", "walk,nonexistent", "--seeds", "2",
                      "--work", (dir / "work2").string(), "--geoposed", exe.string()});
  EXPECT_EQ(f.exit_code, 1);
  EXPECT_NE(f.out.find("FAILED"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("exited with status 7"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("scenario walk: 1 of 1 runs ok"), std::string::npos) << f.out;
  EXPECT_NE(read_file(dir / "work2/nonexistent-2.log").find("no scenario nonexistent"),
            std::string::npos);
}

TEST(BenchCli, BatchWithProfilesReportsPerScenarioAndProfile) {
  TempDir dir;
  const auto templ = dir / "template";
  // "phone" runs track like the walk, "car" runs are overconfident; each session carries
  // its drawn device on the ground-truth side.
  for (unsigned seed = 21; seed <= 23; ++seed)
    for (const auto& [profile, scale] :
         {std::pair<std::string, double>{"phone", 1.0}, {"car", 4.0}}) {
      const auto base = templ / ("walk-" + profile + "-" + std::to_string(seed));
      testing::write_session(base / "session", testing::circle_truth(20.0, 100.0));
      write_file(base / "session/state_groundtruth_estimate0/device.json",
                 "{\"profile\": \"" + profile + "\", \"seed\": " + std::to_string(seed) + "}\n");
      testing::write_replay_output(base / "out", 20.0, seed, scale, Eigen::Vector3d(0.5, 0, 0));
    }
  const auto exe = dir / "fake-geoposed";
  write_file(exe, fake_geoposed(templ));
  ASSERT_EQ(chmod(exe.c_str(), 0755), 0);

  const auto r = run({GEOPOSED_BINARY, "bench", "--scenarios", "walk", "--profiles", "phone,car",
                      "--seeds", "21-23", "--no-slam", "--work", (dir / "work").string(),
                      "--geoposed", exe.string(), "--json", (dir / "b.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::string calls = read_file(templ / "calls.log");
  const std::string w = (dir / "work").string();
  EXPECT_NE(
      calls.find("simulate --out " + w + "/walk-car-22 --scenario walk --seed 22 --profile car\n"),
      std::string::npos)
      << calls;
  const json j = json::parse(read_file(dir / "b.json"));
  EXPECT_EQ(j["options"]["profiles"], json({"phone", "car"}));
  ASSERT_EQ(j["runs"].size(), 6u);
  for (const json& run : j["runs"]) {
    EXPECT_TRUE(run["ok"].get<bool>()) << run["error"];
    EXPECT_EQ(run["device"]["profile"], run["profile"]);
    EXPECT_EQ(run["device"]["seed"], run["seed"]);
  }
  ASSERT_EQ(j["scenarios"].size(), 2u);
  const json& phone = j["scenarios"][0];
  const json& car = j["scenarios"][1];
  EXPECT_EQ(phone["profile"], "phone");
  EXPECT_EQ(car["profile"], "car");
  EXPECT_EQ(phone["runs_ok"], 3);
  EXPECT_EQ(car["runs_ok"], 3);
  // Per profile, the filter's ATE over the GNSS-only ATE: mean and max of the three seeds.
  for (const json* s : {&phone, &car}) {
    double sum = 0, max = 0;
    for (const json& run : j["runs"]) {
      if (run["profile"] != (*s)["profile"]) continue;
      const json& t = run["report"]["trajectories"];
      const double ratio = t["filter"]["ate"]["position_m"]["rmse"].get<double>() /
                           t["gnss"]["ate"]["position_m"]["rmse"].get<double>();
      sum += ratio;
      max = std::max(max, ratio);
    }
    EXPECT_NEAR((*s)["filter_over_gnss_ate"]["mean"].get<double>(), sum / 3, 1e-9);
    EXPECT_NEAR((*s)["filter_over_gnss_ate"]["max"].get<double>(), max, 1e-9);
    EXPECT_EQ((*s)["filter_over_gnss_ate"]["runs"], 3);
  }
  EXPECT_TRUE(phone["targets"][0]["pass"].get<bool>());
  EXPECT_FALSE(car["targets"][0]["pass"].get<bool>());
  // The table ends with one summary line per scenario and profile.
  EXPECT_NE(r.out.find("scenario walk, profile car: 3 of 3 runs ok"), std::string::npos) << r.out;
  const std::size_t summary = r.out.find("\nsummary");
  ASSERT_NE(summary, std::string::npos) << r.out;
  EXPECT_NE(r.out.find("walk             phone      3/3", summary), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("walk             car        3/3", summary), std::string::npos) << r.out;

  // Unknown profiles are usage errors naming the known ones; nothing runs.
  const auto bad = run({GEOPOSED_BINARY, "bench", "--scenarios", "walk", "--profiles", "car,iphone",
                        "--work", (dir / "work3").string(), "--geoposed", exe.string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("iphone"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("raw-iio"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "work3"));
}

}  // namespace
}  // namespace geoposed::bench
