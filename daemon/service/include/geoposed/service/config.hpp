#pragma once
// The `service:` and `logging:` sections of the geoposed configuration file (see
// systemd/geoposed.yaml). Other top-level sections belong to the pipeline and are
// left alone here. Unknown keys and bad values are errors naming the key and line.

#include <filesystem>
#include <string>

#include "geoposed/service/publisher.hpp"

namespace geoposed::service {

struct ServiceConfig {
  PublisherConfig publisher;
  std::string log_level = "info";
  bool socket_given = false;  ///< the file sets service.socket (replay serves only then)
  bool gpsd_given = false;    ///< the file sets a non-empty service.gpsd
};

/// Reads FILE. Throws InputError("FILE:LINE: service.KEY: ...") on a bad key or value.
ServiceConfig load_service_config(const std::filesystem::path& file);
/// The same from YAML text (`file` only names it in errors).
ServiceConfig parse_service_config(const std::string& yaml, const std::filesystem::path& file);

}  // namespace geoposed::service
