// The service: and logging: sections of the configuration: values, and errors naming
// key and line. (The whole file, through the one loader: tests/daemon/app/.)

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "geoposed/core/error.hpp"
#include "geoposed/core/yaml.hpp"
#include "geoposed/service/config.hpp"

namespace geoposed::service {
namespace {

/// A file with the service's sections only, read as the loader hands them over.
ServiceConfig parse_service_config(const std::string& yaml, const std::filesystem::path& file) {
  const YamlDoc doc = YamlDoc::parse(yaml, file);
  return read_service_config(doc, doc.sections(service_sections()));
}

TEST(ServiceConfig, ValuesAreTaken) {
  const auto c = parse_service_config(
      "service:\n  socket: /tmp/x.sock\n  socket_mode: \"0600\"\n  gpsd: 127.0.0.1:2947\n"
      "  max_clients: 64\n",
      "g.yaml");
  EXPECT_EQ(c.publisher.socket_path, "/tmp/x.sock");
  EXPECT_EQ(c.publisher.socket_mode, 0600u);
  EXPECT_EQ(c.publisher.gpsd_address, "127.0.0.1:2947");
  EXPECT_EQ(c.publisher.max_clients, 64u);
}

std::string error_of(const std::string& yaml) {
  try {
    parse_service_config(yaml, "g.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Found by tests/fuzz (config): a key that is a mapping threw yaml-cpp's BadConversion.
TEST(ServiceConfig, AKeyThatIsNotANameIsAnErrorNamingItsLine) {
  EXPECT_NE(error_of("service:\n  socket: /a\n  {a: 1}: 2\n").find("g.yaml:3: a key must be a name"),
            std::string::npos);
  EXPECT_NE(error_of("logging:\n  [level]: debug\n").find("g.yaml:2: a key must be a name"),
            std::string::npos);
}

TEST(ServiceConfig, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("service:\n  socket: /a\n  sokcet_mode: \"0660\"\n"),
            "g.yaml:3: service.sokcet_mode: unknown key");
  EXPECT_NE(error_of("service:\n  socket_mode: \"0999\"\n").find("g.yaml:2: service.socket_mode"),
            std::string::npos);
  EXPECT_NE(error_of("service:\n\n  max_clients: many\n").find("g.yaml:3: service.max_clients"),
            std::string::npos);
  EXPECT_NE(error_of("service:\n  socket: relative.sock\n")
                .find("g.yaml:2: service.socket: must be an absolute"),
            std::string::npos);
  EXPECT_NE(error_of("service:\n  gpsd: localhost\n").find("g.yaml:2: service.gpsd"),
            std::string::npos);
  EXPECT_NE(error_of("logging:\n  level: loud\n").find("g.yaml:2: logging.level"),
            std::string::npos);
  EXPECT_NE(error_of("service: [\n").find("g.yaml:"), std::string::npos);
}

TEST(ServiceConfig, NumbersOutsideTheirBoundsAreErrorsNamingTheKey) {
  EXPECT_EQ(error_of("service:\n  client_queue: 1e12\n"),
            "g.yaml:2: service.client_queue: 1e12 is out of range (expected 2 to 65536)");
  const std::vector<std::string> out_of_range = {
      "client_queue: 65537", "client_queue: 1",        "client_queue: 2.5",
      "max_clients: 4097",   "max_clients: 0",         "max_gpsd_clients: 1e9",
      "gpsd_rate_hz: 10001", "gpsd_rate_hz: .inf",     "gpsd_rate_hz: .nan",
      "gpsd_rate_hz: 0",     "status_period_s: 1e300", "status_period_s: .nan",
      "idle_timeout_s: -1",  "idle_timeout_s: 1e9"};
  for (const std::string& bad : out_of_range) {
    const std::string key = bad.substr(0, bad.find(':'));
    EXPECT_NE(error_of("service:\n  socket: /a\n  " + bad + "\n").find("g.yaml:3: service." + key),
              std::string::npos)
        << bad;
  }
}

TEST(ServiceConfig, LimitsAtTheirBoundsAreTaken) {
  const auto c = parse_service_config(
      "service:\n  client_queue: 65536\n  max_clients: 4096\n  max_gpsd_clients: 8\n"
      "  gpsd_rate_hz: 10000\n  idle_timeout_s: 0\n  status_period_s: 3600\n",
      "g.yaml");
  EXPECT_EQ(c.publisher.client_queue_frames, 65536u);
  EXPECT_EQ(c.publisher.max_clients, 4096u);
  EXPECT_EQ(c.publisher.max_gpsd_clients, 8u);
  EXPECT_EQ(c.publisher.gpsd_rate_hz, 10000.0);
  EXPECT_EQ(c.publisher.idle_timeout_s, 0.0);
  EXPECT_EQ(c.publisher.status_period_s, 3600.0);
}

}  // namespace
}  // namespace geoposed::service
