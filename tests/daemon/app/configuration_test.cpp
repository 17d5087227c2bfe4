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
            "origin, fusion, slam, record)");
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

TEST(Configuration, TheRecordSectionIsReadAndCheckedKeyByKey) {
  const Configuration none = parse_configuration("# nothing\n", "g.yaml");
  EXPECT_FALSE(none.record.given);
  EXPECT_FALSE(none.record.start);
  const Configuration c = parse_configuration(
      "record:\n  directory: /var/lib/geoposed/recordings\n  start: true\n"
      "  max_duration_s: 3600\n  queue: 1024\n",
      "g.yaml");
  EXPECT_TRUE(c.record.given);
  EXPECT_EQ(c.record.directory, "/var/lib/geoposed/recordings");
  EXPECT_TRUE(c.record.start);
  EXPECT_EQ(c.record.max_duration_s, 3600.0);
  EXPECT_EQ(c.record.queue, 1024u);
  EXPECT_NE(c.restart_sections.find("record:"), std::string::npos);  // a reload says restart
  EXPECT_TRUE(parse_configuration("record:\n", "g.yaml").record.given);
  EXPECT_EQ(error_of("record:\n  directory: /r\n  strat: true\n"),
            "g.yaml:3: record.strat: unknown key");
  EXPECT_EQ(error_of("record:\n  directory: recordings\n"),
            "g.yaml:2: record.directory: must be an absolute path");
  EXPECT_EQ(error_of("record:\n  start: yes please\n").substr(0, 22), "g.yaml:2: record.start");
  EXPECT_EQ(error_of("record:\n  start: true\n"),
            "g.yaml:2: record.start: true needs record.directory (where the recording started "
            "with the service goes)");
  EXPECT_EQ(error_of("record: {directory: /r, max_duration_s: 0}\n"),
            "g.yaml:1: record.max_duration_s: must be > 0");
  EXPECT_EQ(error_of("record:\n  queue: 10\n").substr(0, 22), "g.yaml:2: record.queue");
  EXPECT_EQ(error_of("record: /r\n"), "g.yaml:1: record: expected a mapping");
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
