// ConfigReloader (what `geoposed run` does on SIGHUP): a broken file keeps the running
// configuration and says why; a good one applies what can change at run time and names
// what needs a restart, without taking it in.

#include "geoposed/app/reload.hpp"

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace geoposed::app {
namespace {

using testing::TempDir;
using testing::write_file;

const char* kGood =
    "logging: {level: info}\n"
    "service: {socket: /tmp/a.sock, client_queue: 64}\n"
    "devices: {gnss0: /dev/ttyACM0}\n";

TEST(ConfigReloader, ABrokenFileKeepsTheRunningConfigurationAndSaysWhy) {
  TempDir dir;
  const auto file = dir / "geoposed.yaml";
  write_file(file, kGood);
  ConfigReloader reloader(file, load_configuration(file), false, false);
  for (const char* broken : {"logging: {level: debug}\nservice: {client_queue: 1e12}\n",
                             "logging: {level: debug}\nservice: [\n", "level: debug\n"}) {
    write_file(file, broken);
    const ReloadResult r = reloader.reload();
    EXPECT_FALSE(r.loaded) << broken;
    EXPECT_NE(r.error.find(file.string() + ":"), std::string::npos) << r.error;
    EXPECT_TRUE(r.applied.empty());
    EXPECT_EQ(reloader.running().service.log_level, "info");
    EXPECT_EQ(reloader.running().service.publisher.client_queue_frames, 64u);
  }
  // The named line and key of the first case.
  write_file(file, "logging: {level: debug}\nservice:\n  client_queue: 1e12\n");
  EXPECT_NE(reloader.reload().error.find("geoposed.yaml:3: service.client_queue"),
            std::string::npos);
  std::filesystem::remove(file);
  const ReloadResult gone = reloader.reload();
  EXPECT_FALSE(gone.loaded);
  EXPECT_NE(gone.error.find("cannot read"), std::string::npos) << gone.error;
  EXPECT_EQ(reloader.running().service.log_level, "info");
}

TEST(ConfigReloader, AppliesRuntimeValuesAndOnlyReportsTheRest) {
  TempDir dir;
  const auto file = dir / "geoposed.yaml";
  write_file(file, kGood);
  ConfigReloader reloader(file, load_configuration(file), false, false);
  write_file(file,
             "logging: {level: debug}\n"
             "service: {socket: /tmp/b.sock, client_queue: 128}\n"
             "devices: {gnss0: /dev/ttyUSB0}\n");
  const ReloadResult r = reloader.reload();
  ASSERT_TRUE(r.loaded) << r.error;
  EXPECT_TRUE(r.log_level_changed);
  EXPECT_EQ(join_or_nothing(r.applied), "logging.level info -> debug, service.client_queue");
  EXPECT_EQ(join_or_nothing(r.needs_restart),
            "service.socket, devices/calibration/origin/fusion/slam/record");
  const Configuration& now = reloader.running();
  EXPECT_EQ(now.service.log_level, "debug");
  EXPECT_EQ(now.service.publisher.client_queue_frames, 128u);
  EXPECT_EQ(now.service.publisher.socket_path, "/tmp/a.sock");  // as it runs
  EXPECT_EQ(now.pipeline.devices.gnss0->device, "/dev/ttyACM0");
  // Compared against what runs: the same file again applies nothing new, and still
  // names what has not been restarted.
  const ReloadResult again = reloader.reload();
  EXPECT_TRUE(again.applied.empty());
  EXPECT_EQ(join_or_nothing(again.needs_restart),
            "service.socket, devices/calibration/origin/fusion/slam/record");
}

TEST(ConfigReloader, AnOverriddenSocketNeedsNoRestart) {
  TempDir dir;
  const auto file = dir / "geoposed.yaml";
  write_file(file, kGood);
  ConfigReloader reloader(file, load_configuration(file), true, true);
  write_file(file,
             "logging: {level: info}\nservice: {socket: /tmp/b.sock, client_queue: 64, "
             "gpsd: 127.0.0.1:2947}\ndevices: {gnss0: /dev/ttyACM0}\n");
  const ReloadResult r = reloader.reload();
  ASSERT_TRUE(r.loaded) << r.error;
  EXPECT_TRUE(r.needs_restart.empty()) << join_or_nothing(r.needs_restart);
}

}  // namespace
}  // namespace geoposed::app
