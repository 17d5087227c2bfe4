// `geoposed session info` as outside tools call it: the real executable, its JSON and
// its exit status.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "euroc_fixture.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using testing::run;

TEST(SessionInfoCli, ReportsExactCountsForEurocFolder) {
  testing::TempDir dir;
  testing::write_euroc_fixture(dir.path());
  const auto r = run({GEOPOSED_BINARY, "session", "info", dir.path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["format"], "euroc");
  EXPECT_TRUE(j["origin"].is_null());
  const json& imu = j["streams"]["imu0"];
  EXPECT_EQ(imu["samples"], 8);
  EXPECT_EQ(imu["skipped"], 2);
  EXPECT_EQ(imu["skipped_by_reason"]["not a number"], 1);
  EXPECT_EQ(imu["skipped_by_reason"]["timestamp decreases"], 1);
  EXPECT_EQ(imu["first_ns"], 1403636579758555392LL);
  EXPECT_EQ(imu["last_ns"], 1403636579758555392LL + 8 * 5000000LL);
  EXPECT_EQ(j["streams"]["cam0"]["samples"], 3);
  EXPECT_EQ(j["streams"]["state_groundtruth_estimate0"]["samples"], 4);
  EXPECT_FALSE(j["streams"].contains("gnss0"));
  EXPECT_EQ(j["calibration"]["cam0"]["distortion_model"], "radtan");
  EXPECT_EQ(j["calibration"]["imu0"]["update_rate"], 200.0);
  ASSERT_EQ(j["skipped_rows"].size(), 2u);
  EXPECT_EQ(j["skipped_rows"][0]["line"], 6);
  // The skipped rows are also named on stderr, file:line first.
  EXPECT_NE(r.err.find("imu0/data.csv:6: skipped"), std::string::npos) << r.err;
}

TEST(SessionInfoCli, UnusableSessionExitsNonZeroNamingTheProblem) {
  testing::TempDir dir;
  testing::write_file(dir / "session.yaml", "format: geoposed-session\nversion: 1\n");
  testing::write_file(dir / "cam0/data.csv", "#timestamp [ns],filename\n1,1.png\n");
  const auto r = run({GEOPOSED_BINARY, "session", "info", dir.path().string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("session.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cam0: missing"), std::string::npos) << r.err;
}

TEST(SessionInfoCli, MissingArgumentAndHelp) {
  EXPECT_NE(run({GEOPOSED_BINARY, "session", "info"}).exit_code, 0);
  const auto help = run({GEOPOSED_BINARY, "session", "info", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("DIR"), std::string::npos);
}

}  // namespace
}  // namespace geoposed
