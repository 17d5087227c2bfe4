#pragma once
// The geoposed configuration file (systemd/geoposed.yaml), read once: the one loader.
//
// load_configuration reads and parses the file a single time (core's YamlDoc), checks
// its top-level keys against the sections the modules read, and hands each module its
// sections: service::read_service_config gets `service:` and `logging:`,
// pipeline::read_pipeline_config gets `devices:`, `calibration:`, `origin:` and
// `fusion:`, recorder::read_record_config `record:`. Any other top-level key is an error naming it and its line, as is every bad
// value inside a section ("geoposed.yaml:12: KEY: what is wrong"). `geoposed run`,
// `geoposed replay --config` and SIGHUP reloads all read the file through it.

#include <filesystem>
#include <string>
#include <vector>

#include "geoposed/pipeline/pipeline_config.hpp"
#include "geoposed/recorder/record_config.hpp"
#include "geoposed/service/config.hpp"

namespace geoposed::app {

struct Configuration {
  service::ServiceConfig service;
  pipeline::PipelineConfig pipeline;
  recorder::RecordConfig record;  ///< `record:` (geoposed run's recordings)
  /// The sections that take effect only at a restart (devices, calibration, origin,
  /// fusion, slam, record) as YAML text, to tell whether a reload changed them.
  std::string restart_sections;
};

/// Every top-level section of the file, in the order the documentation lists them.
const std::vector<std::string>& configuration_sections();

/// Reads FILE once. Throws InputError naming the file (and line, key) when it cannot be
/// read or a key or value is bad, or a Kalibr file it names is.
Configuration load_configuration(const std::filesystem::path& file);
/// The same from YAML text; `file` names it in errors and anchors relative Kalibr paths.
Configuration parse_configuration(const std::string& yaml, const std::filesystem::path& file);

}  // namespace geoposed::app
