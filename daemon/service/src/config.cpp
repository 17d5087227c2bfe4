#include "geoposed/service/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "geoposed/core/error.hpp"
#include "geoposed/core/yaml.hpp"

namespace geoposed::service {
namespace {

std::size_t line_of(const YAML::Node& n) { return static_cast<std::size_t>(n.Mark().line + 1); }

// Upper bounds of the numeric service keys: far above any use, low enough that the
// values stay meaningful (queue memory, descriptors, periods in nanoseconds).
constexpr std::size_t kMaxClientQueue = 65536;
constexpr std::size_t kMaxClients = 4096;
constexpr double kMaxRateHz = 10000.0;
constexpr double kMaxStatusPeriodS = 3600.0;
constexpr double kMaxIdleTimeoutS = 86400.0;

template <typename T>
T get(const YAML::Node& n, const std::string& key, const std::filesystem::path& file) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(file, line_of(n), key + ": '" + n.Scalar() + "' is not a valid value");
  }
}

/// A number in [lo, hi] (finite).
double get_number(const YAML::Node& n, const std::string& key, const std::filesystem::path& file,
                  double lo, double hi) {
  const double x = get<double>(n, key, file);
  if (!std::isfinite(x) || x < lo || x > hi)
    throw InputError(
        file, line_of(n),
        fmt::format("{}: {} is out of range (expected {} to {})", key, n.Scalar(), lo, hi));
  return x;
}

/// A count in [lo, hi]: a whole number (written as 512, or 5e2).
std::size_t get_count(const YAML::Node& n, const std::string& key,
                      const std::filesystem::path& file, std::size_t lo, std::size_t hi) {
  const double x = get_number(n, key, file, static_cast<double>(lo), static_cast<double>(hi));
  if (x != std::floor(x))
    throw InputError(file, line_of(n), key + ": '" + n.Scalar() + "' is not a whole number");
  return static_cast<std::size_t>(x);
}

/// A rate bound [Hz]: > 0, at most kMaxRateHz.
double get_rate(const YAML::Node& n, const std::string& key, const std::filesystem::path& file) {
  const double hz = get<double>(n, key, file);
  if (!(hz > 0 && hz <= kMaxRateHz))
    throw InputError(file, line_of(n),
                     fmt::format("{}: {} is out of range (expected > 0 and at most {} Hz)", key,
                                 n.Scalar(), kMaxRateHz));
  return hz;
}

}  // namespace

ServiceConfig parse_service_config(const std::string& yaml, const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw InputError(file, static_cast<std::size_t>(e.mark.line + 1), e.msg);
  }
  ServiceConfig c;
  if (!root || root.IsNull()) return c;
  if (!root.IsMap()) throw InputError(file, line_of(root), "the configuration must be a mapping");
  if (const YAML::Node s = root["service"]) {
    if (!s.IsMap()) throw InputError(file, line_of(s), "service: must be a mapping");
    auto& p = c.publisher;
    for (const auto& kv : s) {
      const std::string key = yaml_key(kv.first, file);
      const std::string name = "service." + key;
      const YAML::Node& v = kv.second;
      if (key == "socket") {
        p.socket_path = get<std::string>(v, name, file);
        if (p.socket_path.empty() || p.socket_path.front() != '/')
          throw InputError(file, line_of(v), name + ": must be an absolute path");
        c.socket_given = true;
      } else if (key == "socket_mode") {
        const std::string m = get<std::string>(v, name, file);
        std::size_t used = 0;
        unsigned long mode = 0;
        try {
          mode = std::stoul(m, &used, 8);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != m.size() || m.empty() || mode > 0777)
          throw InputError(file, line_of(v),
                           name + ": '" + m + "' is not an octal mode such as \"0660\"");
        p.socket_mode = static_cast<unsigned>(mode);
      } else if (key == "socket_group") {
        p.socket_group = get<std::string>(v, name, file);
      } else if (key == "gpsd") {
        p.gpsd_address = v.IsNull() ? std::string() : get<std::string>(v, name, file);
        if (!p.gpsd_address.empty() && p.gpsd_address.front() != '/' &&
            p.gpsd_address.find(':') == std::string::npos)
          throw InputError(
              file, line_of(v),
              name + ": '" + p.gpsd_address + "' is not HOST:PORT or an absolute path");
        c.gpsd_given = !p.gpsd_address.empty();
      } else if (key == "gpsd_rate_hz") {
        p.gpsd_rate_hz = get_rate(v, name, file);
      } else if (key == "client_queue") {
        p.client_queue_frames = get_count(v, name, file, 2, kMaxClientQueue);
      } else if (key == "max_clients") {
        p.max_clients = get_count(v, name, file, 1, kMaxClients);
      } else if (key == "max_gpsd_clients") {
        p.max_gpsd_clients = get_count(v, name, file, 1, kMaxClients);
      } else if (key == "status_period_s") {
        p.status_period_s = get_number(v, name, file, 0.0, kMaxStatusPeriodS);
        if (!(p.status_period_s > 0)) throw InputError(file, line_of(v), name + ": must be > 0");
      } else if (key == "idle_timeout_s") {
        p.idle_timeout_s = get_number(v, name, file, 0.0, kMaxIdleTimeoutS);
      } else {
        throw InputError(file, line_of(kv.first), "unknown key " + name);
      }
    }
  }
  if (const YAML::Node l = root["logging"]) {
    if (!l.IsMap()) throw InputError(file, line_of(l), "logging: must be a mapping");
    for (const auto& kv : l) {
      const std::string key = yaml_key(kv.first, file);
      if (key != "level") throw InputError(file, line_of(kv.first), "unknown key logging." + key);
      c.log_level = get<std::string>(kv.second, "logging.level", file);
      static const std::set<std::string> levels = {"trace", "debug",    "info", "warn",
                                                   "error", "critical", "off"};
      if (!levels.count(c.log_level))
        throw InputError(
            file, line_of(kv.second),
            "logging.level: '" + c.log_level + "' is not one of trace, debug, info, warn, error");
    }
  }
  return c;
}

ServiceConfig load_service_config(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot read the configuration file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_service_config(ss.str(), file);
}

}  // namespace geoposed::service
