// `geoposed simulate` end to end: every scenario reads back with `geoposed session info`
// with the expected counts.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "run.hpp"
#include "temp_dir.hpp"

namespace {
using geoposed::testing::run;
using nlohmann::json;

TEST(SimulateCli, ListNamesTheScenarios) {
  const auto r = run({GEOPOSED_BINARY, "simulate", "--list"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"smoke", "square-walk", "street-drive", "rtk-survey", "canyon-outage"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST(SimulateCli, BadOptionsFailWithAMessage) {
  geoposed::testing::TempDir dir;
  auto r = run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(), "--scenario", "nope"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nope"), std::string::npos);
  r = run({GEOPOSED_BINARY, "simulate", "--scenario", "smoke"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos);
  r = run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(), "--duration", "-1"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--duration"), std::string::npos);
}

TEST(SimulateCli, ProfilesAreListedAndDrawnDevicesWrittenToTheGroundTruthSide) {
  const auto list = run({GEOPOSED_BINARY, "simulate", "--list-profiles"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  for (const char* name : {"raw-iio", "phone", "car", "random"})
    EXPECT_NE(list.out.find(name), std::string::npos) << name;
  geoposed::testing::TempDir dir;
  const auto bad =
      run({GEOPOSED_BINARY, "simulate", "--out", (dir / "b").string(), "--profile", "iphone"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--profile"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("raw-iio"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b"));

  const std::string out = (dir / "s").string();
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", out, "--scenario", "street-drive",
                        "--profile", "car", "--seed", "23", "--duration", "20", "--no-camera"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const json written = json::parse(sim.out);
  EXPECT_EQ(written["device"]["profile"], "car");
  const json device =
      json::parse(geoposed::testing::read_file(dir / "s/state_groundtruth_estimate0/device.json"));
  EXPECT_EQ(device, written["device"]);
  EXPECT_GE(device["mag0"]["hard_iron_norm_uT"].get<double>(), 20.0 * std::sqrt(3.0));
  const auto info = run({GEOPOSED_BINARY, "session", "info", out});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_EQ(j["streams"]["gnss0"]["skipped"], 0);
  EXPECT_DOUBLE_EQ(j["calibration"]["imu0"]["gyroscope_noise_density"].get<double>(),
                   device["imu0"]["datasheet_gyroscope_noise_density"].get<double>());
}

void expect_counts(const std::string& scenario, const std::vector<std::string>& extra,
                   double duration) {
  SCOPED_TRACE(scenario);
  geoposed::testing::TempDir dir;
  const std::string out = (dir / "session").string();
  std::vector<std::string> args = {GEOPOSED_BINARY, "simulate", "--out", out,
                                   "--scenario",    scenario};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto sim = run(args);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const json written = json::parse(sim.out);
  const auto info = run({GEOPOSED_BINARY, "session", "info", out});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  const json& st = j["streams"];
  const double imu_rate = j["calibration"]["imu0"]["update_rate"];
  EXPECT_EQ(st["imu0"]["samples"], std::floor(duration * imu_rate + 1e-9) + 1);
  EXPECT_EQ(st["imu0"]["samples"], written["imu0"]);
  EXPECT_EQ(st["state_groundtruth_estimate0"]["samples"], written["imu0"]);
  EXPECT_EQ(st["mag0"]["samples"], written["mag0"]);
  EXPECT_EQ(st["gnss0"]["samples"], written["gnss0_lines"]);
  EXPECT_EQ(st["pps0"]["samples"], written["pps0"]);
  EXPECT_NEAR(st["pps0"]["samples"].get<double>(), duration, 1.0);
  for (const char* s : {"imu0", "mag0", "gnss0", "pps0", "state_groundtruth_estimate0"})
    EXPECT_EQ(st[s]["skipped"], 0) << s;
  if (written["cam0"] > 0) {
    const double cam_rate = j["calibration"]["cam0"]["rate_hz"];
    EXPECT_NEAR(st["cam0"]["samples"].get<double>(), duration * cam_rate, 1.0);
    EXPECT_EQ(st["cam0"]["samples"], written["cam0"]);
    EXPECT_EQ(st["cam0"]["skipped"], 0);
  } else {
    EXPECT_FALSE(st.contains("cam0"));
  }
  EXPECT_NEAR(j["origin"]["latitude_deg"].get<double>(), 47.0707, 1e-3);
  EXPECT_TRUE(j["calibration"]["mag0"].contains("declination_deg"));
}

TEST(SimulateCli, SmokeReadsBackWithTheExpectedCounts) { expect_counts("smoke", {}, 15.0); }

TEST(SimulateCli, EveryScenarioReadsBackWithTheExpectedCounts) {
  for (const char* s : {"square-walk", "street-drive", "rtk-survey", "canyon-outage"}) {
    expect_counts(s, {"--duration", "1.5"}, 1.5);
    expect_counts(s, {"--duration", "30", "--no-camera", "--seed", "9"}, 30.0);
  }
}

}  // namespace
