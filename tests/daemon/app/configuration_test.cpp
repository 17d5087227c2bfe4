// The one loader (app::load_configuration): the file read once, each module handed its
// sections; top-level keys checked in one place; errors name file, line and key.

#include "geoposed/app/configuration.hpp"

#include <gtest/gtest.h>

#include "geoposed/core/error.hpp"
#include "temp_dir.hpp"

namespace geoposed::app {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_configuration(yaml, "g.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Configuration, TheExampleConfigurationGivesEveryModuleItsSections) {
  const Configuration c = load_configuration(GEOPOSED_EXAMPLE_CONFIG);
  EXPECT_EQ(c.service.publisher.socket_path, "/run/geoposed/geoposed.sock");
  EXPECT_EQ(c.service.publisher.socket_mode, 0660u);
  EXPECT_EQ(c.service.publisher.socket_group, "geoposed");
  EXPECT_EQ(c.service.publisher.gpsd_address, "");
  EXPECT_EQ(c.service.publisher.client_queue_frames, 512u);
  EXPECT_EQ(c.service.publisher.max_gpsd_clients, 256u);
  EXPECT_EQ(c.service.publisher.idle_timeout_s, 60.0);
  EXPECT_EQ(c.service.log_level, "info");
  EXPECT_TRUE(c.pipeline.devices.gnss0 || c.pipeline.devices.imu0);
  EXPECT_NE(c.restart_sections.find("devices:"), std::string::npos);
}

TEST(Configuration, SectionsGoToTheirModules) {
  const Configuration c = parse_configuration(
      "logging: {level: debug}\nservice: {socket: /tmp/a.sock}\n"
      "origin: {latitude_deg: 47, longitude_deg: 15, height_m: 300}\n"
      "fusion: {history_s: 2}\n",
      "g.yaml");
  EXPECT_EQ(c.service.log_level, "debug");
  EXPECT_TRUE(c.service.socket_given);
  EXPECT_EQ(c.service.publisher.socket_path, "/tmp/a.sock");
  ASSERT_TRUE(c.pipeline.origin);
  EXPECT_EQ(c.pipeline.origin->latitude_deg, 47);
  ASSERT_TRUE(c.pipeline.fusion.history_s);
  EXPECT_EQ(*c.pipeline.fusion.history_s, 2);
  // Only the restart sections are in restart_sections.
  EXPECT_EQ(c.restart_sections.find("logging"), std::string::npos);
  EXPECT_NE(c.restart_sections.find("origin:"), std::string::npos);
}

TEST(Configuration, AnEmptyFileHasTheDefaults) {
  const Configuration c = parse_configuration("# nothing\n", "g.yaml");
  EXPECT_FALSE(c.service.socket_given);
  EXPECT_EQ(c.service.log_level, "info");
  EXPECT_FALSE(c.pipeline.origin);
  EXPECT_TRUE(c.restart_sections.empty());
}

TEST(Configuration, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("servce:\n  socket: /x\n"),
            "g.yaml:1: servce: unknown key (top level: service, logging, devices, calibration, "
            "origin, fusion, slam)");
  EXPECT_EQ(error_of("service:\n  socket: /a\n  sokcet_mode: \"0660\"\n"),
            "g.yaml:3: service.sokcet_mode: unknown key");
  EXPECT_EQ(error_of("fusion:\n  history_s: -1\n"), "g.yaml:2: fusion.history_s: must be > 0");
  EXPECT_EQ(error_of("fusion:\n  history_s: .nan\n"),
            "g.yaml:2: fusion.history_s: must be a finite number, got '.nan'");
  EXPECT_EQ(error_of("logging:\n  level: 3\n  level: 4\n").substr(0, 7), "g.yaml:");
  EXPECT_EQ(error_of("[1, 2]\n"), "g.yaml:1: the document: expected a mapping");
  EXPECT_EQ(error_of("origin: {latitude_deg: 47, longitude_deg: 15}\n"),
            "g.yaml:1: origin.height_m: missing");
  EXPECT_NE(error_of("service: [\n").find("g.yaml:"), std::string::npos);
}

TEST(Configuration, AFileThatCannotBeReadIsNamed) {
  testing::TempDir dir;
  try {
    load_configuration(dir / "absent.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir / "absent.yaml");
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace geoposed::app
