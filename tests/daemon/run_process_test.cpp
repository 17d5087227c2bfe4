// `geoposed run --config FILE` as a real process on fake devices: gnss0 is a pty the
// test writes a simulated session's NMEA into, imu0 and mag0 are fake IIO devices (a
// sysfs tree in a TempDir, FIFOs as the character devices) the test writes that
// session's IMU and magnetometer records into, in real time, stamped on
// CLOCK_MONOTONIC. geoposectl receives GNSS fixes and fused poses; SIGHUP changes the
// log level (seen in stderr); SIGTERM exits 0 and removes the socket.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "child.hpp"
#include "socket_wait.hpp"
#include "geoposed/core/session.hpp"
#include "live_rig.hpp"
#include "notify_listener.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using namespace geoposed::testing;
namespace fs = std::filesystem;

class RunProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(rig_.prepare(8, error)) << error;
  }
  LiveRig rig_;
};

/// Plays the rig's devices on a thread for as long as it lives (stopped and joined at the
/// end of the test, whichever way it ends).
class PlayingRig {
 public:
  explicit PlayingRig(LiveRig& rig) : rig_(rig), player_([&rig] { rig.play(); }) {}
  ~PlayingRig() {
    rig_.stop();
    player_.join();
  }
  PlayingRig(const PlayingRig&) = delete;
  PlayingRig& operator=(const PlayingRig&) = delete;

 private:
  LiveRig& rig_;
  std::thread player_;
};

TEST_F(RunProcess, LiveDevicesToClientsReloadAndCleanStop) {
  write_file(rig_.dir() / "geoposed.yaml", rig_.config("info"));
  testing::NotifyListener notify(rig_.dir() / "notify.sock");
  ASSERT_TRUE(notify.ok());
  Child server({GEOPOSED_BINARY, "run", "--config", (rig_.dir() / "geoposed.yaml").string()},
               {"NOTIFY_SOCKET=" + (rig_.dir() / "notify.sock").string()});
  ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server.err();  // generous: loaded CI
  const PlayingRig playing(rig_);

  Child client({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "watch", "--json", "--gnss"});
  int fixes = 0, poses = 0, imu_rate_steps = 0;
  std::int64_t last_pose_t = 0;
  const SessionLayout layout = open_session(rig_.session());
  const Geodetic origin = *layout.metadata.origin;
  while (fixes < 3 || poses < 50) {
    const auto line = client.read_line(10000);
    ASSERT_TRUE(line) << "no more output from geoposectl; fixes " << fixes << ", poses " << poses
                      << "\nserver stderr:\n"
                      << server.err();
    const json j = json::parse(*line);
    // Everything is near the origin (the smoke walk is within 40 m of it).
    EXPECT_NEAR(j["latitude_deg"].get<double>(), origin.latitude_deg, 1e-3) << *line;
    EXPECT_NEAR(j["longitude_deg"].get<double>(), origin.longitude_deg, 1e-3) << *line;
    if (j["source"] == "gnss") {
      ++fixes;
    } else if (j["source"] == "filter" && !j["initialised"].get<bool>()) {
      // Before initialisation: the GNSS position and velocity alone (issue 11, no silent
      // gaps), never after an initialised pose.
      EXPECT_EQ(poses, 0) << *line;
      EXPECT_TRUE(j["valid"]["position"].get<bool>()) << *line;
      EXPECT_FALSE(j["valid"]["orientation"].get<bool>()) << *line;
    } else if (j["source"] == "filter") {
      EXPECT_EQ(j["frame"], "body");
      EXPECT_TRUE(j["valid"]["orientation"].get<bool>()) << *line;
      EXPECT_GT(j["t_ns"].get<std::int64_t>(), last_pose_t);  // in order
      // At the IMU rate: one pose per 5 ms IMU sample (the samples' own stamps).
      if (last_pose_t &&
          std::llabs(j["t_ns"].get<std::int64_t>() - last_pose_t - 5'000'000) < 500'000)
        ++imu_rate_steps;
      last_pose_t = j["t_ns"].get<std::int64_t>();
      // Stamped on this host's monotonic clock, as the samples were: recent.
      EXPECT_LT(std::llabs(monotonic_now_ns() - last_pose_t), 3'000'000'000LL);
      ++poses;
    }
  }

  EXPECT_GE(imu_rate_steps, 40) << "body poses are not at the IMU rate";

  // The service manager was told: ready, a status line naming the sensors, watchdog
  // beats (from the fusion thread's progress).
  EXPECT_GE(notify.find("READY=1"), 0) << notify.all();
  EXPECT_GE(notify.find("WATCHDOG=1"), 0) << notify.all();
  EXPECT_GE(notify.find("STATUS=tracking"), 0) << notify.all();
  EXPECT_NE(notify.all().find("imu0 "), std::string::npos) << notify.all();
  // ... and so is a client asking for the status: per-sensor rates.
  const auto status = run({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "status", "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const json st = json::parse(status.out);
  EXPECT_TRUE(st["filter_initialised"].get<bool>()) << status.out;
  for (const char* sensor : {"gnss0", "imu0", "mag0"}) {
    ASSERT_TRUE(st["sensors"].contains(sensor)) << status.out;
    EXPECT_GT(st["sensors"][sensor]["rate_hz"].get<double>(), 0) << status.out;
  }
  // rate_hz is samples per second of the host clock between two status reports: what the
  // rig delivers under this machine's load, not a property to assert. The IMU rate itself
  // is the samples' stamps (imu_rate_steps above); the count covers every pose seen.
  EXPECT_GE(st["sensors"]["imu0"]["samples"].get<std::uint64_t>(),
            static_cast<std::uint64_t>(poses))
      << status.out;

  // SIGHUP: logging.level info -> debug is applied (and logged), status lines at debug
  // level appear from then on.
  EXPECT_EQ(server.err().find("status:"), std::string::npos) << "debug output at level info";
  write_file(rig_.dir() / "geoposed.yaml", rig_.config("debug"));
  ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
  bool reloaded = false, debug_seen = false;
  for (int i = 0; i < 100 && !(reloaded && debug_seen); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::string& err = server.err();
    const auto at = err.find("reload: applied: logging.level info -> debug");
    reloaded = at != std::string::npos;
    debug_seen = reloaded && err.find("status:", at) != std::string::npos;
  }
  EXPECT_TRUE(reloaded) << server.err();
  EXPECT_TRUE(debug_seen) << server.err();
  const int reloading = notify.find("RELOADING=1");
  EXPECT_GE(reloading, 0) << notify.all();
  EXPECT_GT(notify.find("READY=1", reloading), reloading) << notify.all();

  // SIGHUP with a broken file (issue 16): the running configuration is kept, the error
  // is logged naming the file, line and key, and the service goes on serving.
  write_file(rig_.dir() / "geoposed.yaml", rig_.config("debug") + "servce: {socket: /x}\n");
  ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
  bool kept = false;
  for (int i = 0; i < 500 && !kept; ++i) {  // up to 10 s
    kept = server.err().find("servce: unknown key") != std::string::npos &&
           server.err().find("keeping the running configuration") != std::string::npos;
    if (!kept) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(kept) << server.err();
  EXPECT_NE(server.err().find("geoposed.yaml:"), std::string::npos) << server.err();
  const auto after = run({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "status", "--json"});
  ASSERT_EQ(after.exit_code, 0) << after.err << server.err();
  EXPECT_TRUE(json::parse(after.out)["filter_initialised"].get<bool>()) << after.out;
  EXPECT_EQ(server.wait_exit(0), -1) << "stopped by a broken reload: " << server.err();

  // SIGTERM: exit 0, socket removed.
  client.stop(SIGTERM);
  EXPECT_EQ(server.stop(SIGTERM), 0) << server.err();
  EXPECT_FALSE(fs::exists(rig_.socket())) << "socket not removed";
  EXPECT_NE(server.err().find("SIGTERM: stopping"), std::string::npos) << server.err();
  EXPECT_GE(notify.find("STOPPING=1"), 0) << notify.all();
  EXPECT_NE(server.err().find("stopped:"), std::string::npos) << server.err();
  if (std::getenv("GEOPOSED_TEST_VERBOSE")) std::cerr << server.err();
}

TEST_F(RunProcess, SigusrIsIgnoredAndSigquitStopsWithTheCleanup) {
  // Signals that used to kill the service without its cleanup (socket left behind).
  write_file(rig_.dir() / "geoposed.yaml", rig_.config("info"));
  Child server({GEOPOSED_BINARY, "run", "--config", (rig_.dir() / "geoposed.yaml").string()});
  ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server.err();
  const PlayingRig playing(rig_);
  for (const auto& [sig, name] : {std::pair{SIGUSR1, "SIGUSR1"}, std::pair{SIGUSR2, "SIGUSR2"}}) {
    ASSERT_EQ(::kill(server.pid(), sig), 0);
    const std::string logged = std::string(name) + ": ignored";
    bool seen = false;
    for (int i = 0; i < 500 && !seen; ++i) {  // up to 10 s
      seen = server.err().find(logged) != std::string::npos;
      if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_TRUE(seen) << server.err();
  }
  EXPECT_EQ(server.wait_exit(0), -1) << "killed by SIGUSR1/SIGUSR2: " << server.err();
  EXPECT_EQ(server.stop(SIGQUIT), 0) << server.err();
  EXPECT_FALSE(fs::exists(rig_.socket())) << "socket not removed";
  EXPECT_NE(server.err().find("SIGQUIT: stopping"), std::string::npos) << server.err();
  EXPECT_NE(server.err().find("stopped:"), std::string::npos) << server.err();
}

// Issue 11: `geoposed run` with systemd's StateDirectory= ($STATE_DIRECTORY) holding a
// stored calibration of another magnetometer: the service logs it naming the file,
// ignores it, runs, and its status says why it learns from scratch.
TEST_F(RunProcess, AForeignStoredCalibrationIsNamedIgnoredAndShownInTheStatus) {
  std::string config = rig_.config("info");
  const std::string fusion = "fusion: {magnetometer: {max_rate_hz: 2}}";
  ASSERT_NE(config.find(fusion), std::string::npos);
  config.replace(config.find(fusion), fusion.size(),
                 "fusion: {magnetometer: {max_rate_hz: 2, calibrate: true}}");
  write_file(rig_.dir() / "geoposed.yaml", config);
  const fs::path file = rig_.dir() / "state" / "mag-calibration.json";
  fs::create_directories(file.parent_path());
  const std::string foreign =
      R"({"format": "geoposed.mag_calibration", "version": 1, "device": "mag0 iio:device9",
      "saved_unix_ns": 1, "hard_iron_uT": [1, 2, 3], "hard_iron_cov_uT2": [1,0,0, 0,1,0, 0,0,1],
      "field_norm_uT": 48, "field_inclination_rad": 1.1, "residual_rms_uT": 1, "samples": 50,
      "observable_axes": 2, "field_determined": false, "converged": true})";
  write_file(file, foreign);
  Child server({GEOPOSED_BINARY, "run", "--config", (rig_.dir() / "geoposed.yaml").string()},
               {"STATE_DIRECTORY=" + file.parent_path().string()});
  ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server.err();
  const PlayingRig playing(rig_);
  json calibration;
  for (int i = 0; i < 500 && calibration.is_null(); ++i) {  // up to ~10 s of status requests
    const auto r = run({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "status", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json st = json::parse(r.out);
    if (st.contains("mag_calibration"))
      calibration = st["mag_calibration"];
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(calibration.is_null()) << server.err();
  EXPECT_EQ(calibration["source"], "learned");
  EXPECT_EQ(calibration["file"], file.string());
  const std::string why = calibration.value("load_error", "");
  EXPECT_NE(why.find(file.string() + ": device: saved for 'mag0 iio:device9'"), std::string::npos)
      << why;
  EXPECT_NE(server.err().find("stored magnetometer calibration ignored: " + file.string()),
            std::string::npos)
      << server.err();
  const auto human = run({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "status"});
  EXPECT_NE(human.out.find("magnetometer calibration: "), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("stored one ignored: "), std::string::npos) << human.out;
  EXPECT_EQ(server.stop(SIGTERM), 0) << server.err();
  // The foreign calibration is never saved over with an unconverged fit: the file is left
  // as it was, unless this run's own fit converged (a slow machine plays more of the rig's
  // turns) and was saved for this device, which is what the service is for.
  const std::string after = read_file(file);
  if (after != foreign) {
    const json saved = json::parse(after);
    EXPECT_TRUE(saved.value("converged", false)) << after;
    EXPECT_NE(saved.value("device", ""), "mag0 iio:device9") << after;
  }
}

// A configured camera that is not there (unplugged at start) does not stop the service:
// the driver retries with backoff, the other devices are served, the status shows cam0.
// Calibrated, the camera gets SLAM's thread: the status has SLAM's section (no frame yet).
// (A process test with frames would need a V4L2 device: the fake camera is the driver's
// injected syscall layer, in-process only; tests/daemon/live_slam_test.cpp feeds frames.)
TEST_F(RunProcess, AMissingCameraIsRetriedWhileTheServiceRuns) {
  std::string config = rig_.config("info");
  const fs::path camera = rig_.dir() / "dev" / "video-unplugged";
  ASSERT_NE(config.find("devices:\n"), std::string::npos);
  config.replace(config.find("devices:\n"), 9, "devices:\n  cam0: " + camera.string() + "\n");
  ASSERT_NE(config.find("calibration:\n"), std::string::npos);
  config.replace(config.find("calibration:\n"), 13,
                 "calibration:\n  cam0: {camera_model: pinhole, intrinsics: [400, 400, 320, 240], "
                 "distortion_model: radtan, distortion_coeffs: [0, 0, 0, 0], resolution: [640, "
                 "480], T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\n");
  write_file(rig_.dir() / "geoposed.yaml", config);
  Child server({GEOPOSED_BINARY, "run", "--config", (rig_.dir() / "geoposed.yaml").string()});
  ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server.err();
  const PlayingRig playing(rig_);
  json st;
  for (int i = 0; i < 500; ++i) {  // up to ~10 s of status requests, until the IMU has a rate
    const auto r = run({GEOPOSECTL_BINARY, "--socket", rig_.socket(), "status", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    st = json::parse(r.out);
    if (st["sensors"].contains("imu0") && st["sensors"]["imu0"]["rate_hz"].get<double>() > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(st["sensors"].contains("cam0")) << st.dump();
  EXPECT_EQ(st["sensors"]["cam0"]["samples"], 0) << st.dump();
  EXPECT_GT(st["sensors"]["imu0"]["rate_hz"].get<double>(), 0) << st.dump();
  EXPECT_NE(server.err().find("cam0: cannot open: " + camera.string() +
                              ": No such file or directory; retrying"),
            std::string::npos)
      << server.err();
  ASSERT_TRUE(st.contains("slam")) << st.dump();
  EXPECT_EQ(st["slam"]["state"], "initialising") << st.dump();
  EXPECT_EQ(st["slam"]["frames"], 0) << st.dump();
  EXPECT_EQ(st["slam"]["frames_dropped"], 0) << st.dump();
  EXPECT_NE(server.err().find("SLAM on cam0 (at most 8 frames waiting; feedback off)"),
            std::string::npos)
      << server.err();
  EXPECT_EQ(server.stop(SIGTERM), 0) << server.err();
}

TEST(RunCli, ConfigurationErrorsAreNamed) {
  TempDir dir_;
  write_file(dir_ / "geoposed.yaml", "devices:\n  cam0: {device: /dev/video0, format: RGB3}\n");
  auto r = run({GEOPOSED_BINARY, "run", "--config", (dir_ / "geoposed.yaml").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("geoposed.yaml:2: devices.cam0.format: 'RGB3' is not GREY, YUYV or MJPEG"),
            std::string::npos)
      << r.err;
  write_file(dir_ / "geoposed.yaml", "logging: {level: info}\n");
  r = run({GEOPOSED_BINARY, "run", "--config", (dir_ / "geoposed.yaml").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no devices"), std::string::npos) << r.err;
  r = run({GEOPOSED_BINARY, "run"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--config"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace geoposed
