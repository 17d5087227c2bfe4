#pragma once
// The `service:` and `logging:` sections of the geoposed configuration file (see
// systemd/geoposed.yaml). The file is read once, by app::load_configuration
// (daemon/app), which hands each module its sections. Unknown keys and bad values are
// errors naming the file, line and key (core/yaml.hpp's YamlDoc).

#include <filesystem>
#include <string>
#include <vector>

#include "geoposed/core/yaml.hpp"

#include "geoposed/service/publisher.hpp"

namespace geoposed::service {

struct ServiceConfig {
  PublisherConfig publisher;
  std::string log_level = "info";
  /// service.state_directory: where the service keeps state across restarts (the
  /// magnetometer calibration) when $STATE_DIRECTORY (systemd's StateDirectory=) is not
  /// set; empty: nothing is kept.
  std::string state_directory;
  bool socket_given = false;  ///< the file sets service.socket (replay serves only then)
  bool gpsd_given = false;    ///< the file sets a non-empty service.gpsd
};

/// The top-level sections read_service_config reads.
const std::vector<std::string>& service_sections();

/// Reads the `service:` and `logging:` sections of `doc` (split by YamlDoc::sections;
/// absent ones keep their defaults). Throws InputError("FILE:LINE: service.KEY: ...") on
/// a bad key or value.
ServiceConfig read_service_config(const YamlDoc& doc, const YamlSections& sections);

}  // namespace geoposed::service
