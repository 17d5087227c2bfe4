#include "geoposed/service/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <set>

#include "geoposed/core/yaml.hpp"

namespace geoposed::service {
namespace {

// Upper bounds of the numeric service keys: far above any use, low enough that the
// values stay meaningful (queue memory, descriptors, periods in nanoseconds).
constexpr std::size_t kMaxClientQueue = 65536;
constexpr std::size_t kMaxClients = 4096;
constexpr double kMaxRateHz = 10000.0;
constexpr double kMaxStatusPeriodS = 3600.0;
constexpr double kMaxIdleTimeoutS = 86400.0;

/// A rate bound [Hz]: > 0, at most kMaxRateHz.
double get_rate(const YamlDoc& d, const YAML::Node& n, const std::string& key) {
  const double hz = d.number(n, key);
  if (!(hz > 0 && hz <= kMaxRateHz))
    d.fail(n, key,
           fmt::format("{} is out of range (expected > 0 and at most {} Hz)", n.Scalar(),
                       kMaxRateHz));
  return hz;
}

void read_service(const YamlDoc& d, const YAML::Node& s, ServiceConfig& c) {
  auto& p = c.publisher;
  d.each(s, "service",
         {"socket", "socket_mode", "socket_group", "gpsd", "gpsd_rate_hz", "client_queue",
          "max_clients", "max_gpsd_clients", "status_period_s", "idle_timeout_s",
          "state_directory"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string name = "service." + key;
           if (key == "socket") {
             p.socket_path = d.string(v, name);
             if (p.socket_path.empty() || p.socket_path.front() != '/')
               d.fail(v, name, "must be an absolute path");
             c.socket_given = true;
           } else if (key == "socket_mode") {
             const std::string m = d.string(v, name);
             std::size_t used = 0;
             unsigned long mode = 0;
             try {
               mode = std::stoul(m, &used, 8);
             } catch (const std::exception&) {
               used = 0;
             }
             if (used != m.size() || m.empty() || mode > 0777)
               d.fail(v, name, "'" + m + "' is not an octal mode such as \"0660\"");
             p.socket_mode = static_cast<unsigned>(mode);
           } else if (key == "socket_group") {
             p.socket_group = d.string(v, name);
           } else if (key == "gpsd") {
             p.gpsd_address = v.IsNull() ? std::string() : d.string(v, name);
             if (!p.gpsd_address.empty() && p.gpsd_address.front() != '/' &&
                 p.gpsd_address.find(':') == std::string::npos)
               d.fail(v, name, "'" + p.gpsd_address + "' is not HOST:PORT or an absolute path");
             c.gpsd_given = !p.gpsd_address.empty();
           } else if (key == "gpsd_rate_hz") {
             p.gpsd_rate_hz = get_rate(d, v, name);
           } else if (key == "client_queue") {
             p.client_queue_frames = static_cast<std::size_t>(d.whole(v, name, 2, kMaxClientQueue));
           } else if (key == "max_clients") {
             p.max_clients = static_cast<std::size_t>(d.whole(v, name, 1, kMaxClients));
           } else if (key == "max_gpsd_clients") {
             p.max_gpsd_clients = static_cast<std::size_t>(d.whole(v, name, 1, kMaxClients));
           } else if (key == "status_period_s") {
             p.status_period_s = d.number(v, name, 0.0, kMaxStatusPeriodS);
             if (!(p.status_period_s > 0)) d.fail(v, name, "must be > 0");
           } else if (key == "state_directory") {
             c.state_directory = d.string(v, name);
             if (c.state_directory.empty() || c.state_directory.front() != '/')
               d.fail(v, name, "must be an absolute path");
           } else if (key == "idle_timeout_s") {
             p.idle_timeout_s = d.number(v, name, 0.0, kMaxIdleTimeoutS);
           }
         });
}

void read_logging(const YamlDoc& d, const YAML::Node& l, ServiceConfig& c) {
  d.each(l, "logging", {"level"}, [&](const std::string&, const YAML::Node& v) {
    c.log_level = d.string(v, "logging.level");
    static const std::set<std::string> levels = {"trace", "debug",    "info", "warn",
                                                 "error", "critical", "off"};
    if (!levels.count(c.log_level))
      d.fail(v, "logging.level",
             "'" + c.log_level + "' is not one of trace, debug, info, warn, error, critical, off");
  });
}

}  // namespace

const std::vector<std::string>& service_sections() {
  static const std::vector<std::string> names = {"service", "logging"};
  return names;
}

ServiceConfig read_service_config(const YamlDoc& doc, const YamlSections& sections) {
  ServiceConfig c;
  if (const auto it = sections.find("service"); it != sections.end() && !it->second.IsNull())
    read_service(doc, it->second, c);
  if (const auto it = sections.find("logging"); it != sections.end() && !it->second.IsNull())
    read_logging(doc, it->second, c);
  return c;
}

}  // namespace geoposed::service
