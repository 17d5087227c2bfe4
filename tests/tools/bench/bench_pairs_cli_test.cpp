// `geoposed bench --estimate A.tum --reference B.tum` as users call it: the real
// executable on hand-made TUM files: the contract's JSON fields, the Markdown beside the
// JSON, bad input named by file and line with exit status 1, and --plots.

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "png_check.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed::bench {
namespace {

using geoposed::testing::read_file;
using geoposed::testing::run;
using geoposed::testing::TempDir;
using geoposed::testing::write_file;
using nlohmann::json;

std::string fmt(double t, double x, double y, double qz, double qw) {
  char line[160];
  std::snprintf(line, sizeof line, "%.9f %.9f %.9f 0 0 0 %.12f %.12f\n", t, x, y, qz, qw);
  return line;
}

// Reference along x at 10 Hz, 1 m/s; the estimate 0.3 m off in y, stamped 2 ms late,
// yawed by 6 deg.
void write_pair(const TempDir& dir) {
  std::string ref = "# timestamp tx ty tz qx qy qz qw\n", est = ref;
  const double qz = std::sin(3.0 * M_PI / 180.0), qw = std::cos(3.0 * M_PI / 180.0);
  for (int k = 0; k < 50; ++k) {
    ref += fmt(k * 0.1, k * 0.1, 0.0, 0.0, 1.0);
    est += fmt(k * 0.1 + 0.002, k * 0.1, 0.3, qz, qw);
  }
  write_file(dir / "ref.tum", ref);
  write_file(dir / "est.tum", est);
}

TEST(BenchPairsCli, JsonHasTheContractsFieldsAndMarkdownBesideIt) {
  TempDir dir;
  write_pair(dir);
  const auto r = run({GEOPOSED_BINARY, "bench", "--estimate", (dir / "est.tum").string(),
                      "--reference", (dir / "ref.tum").string(), "--rpe-distances", "1",
                      "--json", (dir / "bench.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(read_file(dir / "bench.json"));
  EXPECT_EQ(j["schema"], "geoposed-bench-pairs");
  EXPECT_EQ(j["matched"], 50);
  EXPECT_NEAR(j["ate"]["rmse_m"].get<double>(), 0.3, 1e-9);
  EXPECT_NEAR(j["rotation"]["rmse_deg"].get<double>(), 6.0, 1e-6);
  EXPECT_EQ(j["alignment"]["method"], "none");
  // Path 4.9 m at 0.1 m a step: indices 10, 20, 30, 40 reach 1 m: 3 pairs. Each
  // estimate step is 1 m along its yawed x: E's translation is |Rz(-6deg)(1,0,0) - (1,0,0)|.
  ASSERT_EQ(j["rpe"].size(), 1u);
  EXPECT_EQ(j["rpe"][0]["pairs"], 3);
  const double rpe = 2.0 * std::sin(3.0 * M_PI / 180.0);
  EXPECT_NEAR(j["rpe"][0]["translation"]["rmse_m"].get<double>(), rpe, 1e-6 * rpe);
  EXPECT_NEAR(j["rpe"][0]["rotation"]["rmse_deg"].get<double>(), 0.0, 1e-6);
  const std::string md = read_file(dir / "bench.md");
  EXPECT_NE(md.find("| metric | n | rmse | mean | median | std | min | max |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| APE translation [m] | 50 | 0.3000 |"), std::string::npos) << md;
  EXPECT_NE(r.out.find("APE [m]"), std::string::npos) << r.out;

  // se3 takes the constant offset out; the association window can be closed.
  const auto a = run({GEOPOSED_BINARY, "bench", "--estimate", (dir / "est.tum").string(),
                      "--reference", (dir / "ref.tum").string(), "--align", "se3", "--format",
                      "json", "--markdown", (dir / "other.md").string()});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const json ja = json::parse(a.out);
  EXPECT_LT(ja["ate"]["rmse_m"].get<double>(), 1e-9);
  EXPECT_TRUE(std::filesystem::exists(dir / "other.md"));
  const auto none = run({GEOPOSED_BINARY, "bench", "--estimate", (dir / "est.tum").string(),
                         "--reference", (dir / "ref.tum").string(), "--max-diff", "0.001"});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("est.tum: no timestamp within 0.001000000 s"), std::string::npos)
      << none.err;
}

TEST(BenchPairsCli, BadInputNamesFileAndLine) {
  TempDir dir;
  write_pair(dir);
  const std::string ref = (dir / "ref.tum").string(), bad = (dir / "bad.tum").string();
  auto bench_bad = [&](const std::string& text, bool as_reference = false) {
    write_file(dir / "bad.tum", text);
    return run({GEOPOSED_BINARY, "bench", "--estimate", as_reference ? ref : bad, "--reference",
                as_reference ? bad : ref});
  };
  const std::string ok1 = "0.0 0 0 0 0 0 0 1\n", ok2 = "0.1 0.1 0 0 0 0 0 1\n";
  struct Case {
    std::string text, expected;
  };
  for (const Case& c : std::vector<Case>{
           {ok1 + "0.1 nan 0 0 0 0 0 1\n", bad + ":2: tx is nan, not finite"},
           {ok1 + ok2 + "0.05 0 0 0 0 0 0 1\n", bad + ":3: timestamp 0.05 goes back"},
           {ok1 + ok2 + "0.1 0 0 0 0 0 0 1\n", bad + ":3: timestamp 0.1 repeats"},
           {ok1 + "0.1 0 0 0 0 0 1\n", bad + ":2: expected 8 fields"},
           {"", bad + ": no poses"},
           {"5.0 0 0 0 0 0 0 1\n6.0 0 0 0 0 0 0 1\n", "no timestamp within 0.010000000 s"},
       }) {
    for (const bool as_reference : {false, true}) {
      const auto r = bench_bad(c.text, as_reference);
      EXPECT_EQ(r.exit_code, 1) << c.expected;
      EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
      EXPECT_TRUE(r.out.empty()) << r.out;
    }
  }
  EXPECT_EQ(run({GEOPOSED_BINARY, "bench", "--estimate", ref}).exit_code, 2);
  EXPECT_EQ(run({GEOPOSED_BINARY, "bench", "--estimate", ref, "--reference", ref, "--align",
                 "sim4"})
                .exit_code,
            2);
  const auto missing = run({GEOPOSED_BINARY, "bench", "--estimate", (dir / "nope.tum").string(),
                            "--reference", ref});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.tum: cannot open"), std::string::npos) << missing.err;
}

TEST(BenchPairsCli, PlotsArePngsAndTheReportComesOutWithoutMatplotlib) {
  TempDir dir;
  write_pair(dir);
  const std::vector<std::string> args = {GEOPOSED_BINARY, "bench", "--estimate",
                                         (dir / "est.tum").string(), "--reference",
                                         (dir / "ref.tum").string(), "--json",
                                         (dir / "bench.json").string(), "--plots",
                                         (dir / "plots").string()};
  // Without an interpreter: no plots, said on stderr, the numeric report complete.
  ASSERT_EQ(setenv("GEOPOSED_PYTHON", (dir / "no-python3").c_str(), 1), 0);
  const auto r = run(args);
  unsetenv("GEOPOSED_PYTHON");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no plots: " + (dir / "no-python3").string() + " is not there"),
            std::string::npos)
      << r.err;
  EXPECT_NO_THROW(json::parse(read_file(dir / "bench.json")));
  EXPECT_TRUE(std::filesystem::exists(dir / "bench.md"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/estimate.csv"));

  if (const std::string why = testing::matplotlib_missing(); !why.empty()) GTEST_SKIP() << why;
  const auto p = run(args);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_TRUE(p.err.empty()) << p.err;
  for (const char* png : {"top_view.png", "position_error.png", "orientation_error.png"})
    EXPECT_TRUE(testing::is_valid_png(dir / "plots" / png)) << png;
  EXPECT_FALSE(testing::is_valid_png(dir / "plots/plot.json"));
}

}  // namespace
}  // namespace geoposed::bench
