// `geoposed replay --config FILE`: the service's configuration file applied to a
// replay. session.yaml's calibration and origin win; the file fills in what the session
// lacks; its service.socket applies unless --socket is given.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using testing::read_file;
using testing::run;
using testing::write_file;

class ReplayConfigCli : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const auto r = run({GEOPOSED_BINARY, "simulate", "--out", (*dir_ / "s").string(), "--scenario",
                        "smoke", "--seed", "5", "--duration", "8", "--no-camera"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string session() { return (*dir_ / "s").string(); }
  static testing::TempDir* dir_;
};
testing::TempDir* ReplayConfigCli::dir_ = nullptr;

/// A configuration whose calibration differs from the session's in every value.
const char* kConfig = R"(logging: {level: warn}
calibration:
  imu0:
    update_rate: 100
    gyroscope_noise_density: 1.0e-2
    gyroscope_random_walk: 1.0e-3
    accelerometer_noise_density: 1.0e-1
    accelerometer_random_walk: 1.0e-2
  gnss0: {p_imu_antenna: [1.0, 2.0, 3.0]}
origin: {latitude_deg: 47.0712, longitude_deg: 15.4391, height_m: 360.5}
fusion: {}
)";

/// The session without its origin (session.yaml minus the origin block, and without the
/// ground truth, which needs one).
std::string session_without_origin(const testing::TempDir& dir) {
  const std::filesystem::path copy = dir / "no-origin";
  std::filesystem::copy(ReplayConfigCli::session(), copy, std::filesystem::copy_options::recursive);
  std::filesystem::remove_all(copy / "state_groundtruth_estimate0");
  std::istringstream in(read_file(copy / "session.yaml"));
  std::string out, line;
  bool in_origin = false;
  while (std::getline(in, line)) {
    if (line.rfind("origin:", 0) == 0) {
      in_origin = true;
      continue;
    }
    if (in_origin && !line.empty() && line[0] == ' ') continue;
    in_origin = false;
    out += line + "\n";
  }
  write_file(copy / "session.yaml", out);
  return copy.string();
}

TEST_F(ReplayConfigCli, SessionCalibrationAndOriginWin) {
  testing::TempDir dir;
  write_file(dir / "geoposed.yaml", kConfig);
  auto plain =
      run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--out", (dir / "plain").string()});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  auto with = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--out",
                   (dir / "with").string(), "--config", (dir / "geoposed.yaml").string()});
  ASSERT_EQ(with.exit_code, 0) << with.err;
  // The session gives every block and its origin: the configuration changes nothing.
  for (const char* f : {"filter.tum", "filter_cov.csv", "filter_state.csv", "gnss.tum"})
    EXPECT_EQ(read_file(dir / "plain" / f), read_file(dir / "with" / f)) << f;
  const json s = json::parse(read_file(dir / "with" / "summary.json"));
  EXPECT_EQ(s["origin_source"], "session");
}

TEST_F(ReplayConfigCli, FusionSectionTunesTheFilter) {
  testing::TempDir dir;
  write_file(dir / "geoposed.yaml", "fusion:\n  magnetometer: {enabled: false}\n");
  auto plain = run({GEOPOSED_BINARY, "replay", session(), "--no-slam"});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  auto tuned = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
                    (dir / "geoposed.yaml").string()});
  ASSERT_EQ(tuned.exit_code, 0) << tuned.err;
  const json a = json::parse(plain.out), b = json::parse(tuned.out);
  EXPECT_GT(a["filter_counters"]["mag_heading"]["accepted"].get<int>(), 0);
  EXPECT_EQ(b["filter_counters"]["mag_heading"]["accepted"].get<int>(), 0);
  EXPECT_EQ(b["filter_counters"]["mag_heading"]["rejected_gate"].get<int>(), 0);
}

TEST_F(ReplayConfigCli, ConfigOriginAppliesWhenTheSessionHasNone) {
  testing::TempDir dir;
  write_file(dir / "geoposed.yaml", kConfig);
  const std::string s = session_without_origin(dir);
  auto r = run({GEOPOSED_BINARY, "replay", s, "--no-slam"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["origin_source"], "first_gnss_fix");
  r = run(
      {GEOPOSED_BINARY, "replay", s, "--no-slam", "--config", (dir / "geoposed.yaml").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary["origin_source"], "config");
  EXPECT_EQ(summary["origin"]["latitude_deg"].get<double>(), 47.0712);
  EXPECT_EQ(summary["origin"]["longitude_deg"].get<double>(), 15.4391);
  EXPECT_EQ(summary["origin"]["height_m"].get<double>(), 360.5);
  EXPECT_TRUE(summary["filter_initialised"].get<bool>());
}

TEST_F(ReplayConfigCli, ServiceSocketFromTheFileUnlessTheCommandLineGivesOne) {
  testing::TempDir dir;
  // A socket path that cannot be created: the file's socket is used, and fails, named.
  write_file(dir / "geoposed.yaml",
             "service:\n  socket: /proc/geoposed-test/no/g.sock\n" + std::string(kConfig));
  auto r = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
                (dir / "geoposed.yaml").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/proc/geoposed-test/no"), std::string::npos) << r.err;
  // --socket wins over the file.
  const std::string sock = (dir / "g.sock").string();
  r = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
           (dir / "geoposed.yaml").string(), "--socket", sock});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(std::filesystem::exists(sock)) << "socket not removed at the end";
}

TEST_F(ReplayConfigCli, BadConfigurationIsNamedWithItsLine) {
  testing::TempDir dir;
  write_file(dir / "geoposed.yaml", "devices:\n  imu0: iio:device0\ncalibraton: {}\n");
  auto r = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
                (dir / "geoposed.yaml").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("geoposed.yaml:3: calibraton: unknown key"), std::string::npos) << r.err;
  write_file(dir / "geoposed.yaml", "service:\n  socket_mode: 999\n");
  r = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
           (dir / "geoposed.yaml").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("geoposed.yaml:2"), std::string::npos) << r.err;
  r = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--config",
           (dir / "missing.yaml").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace geoposed
