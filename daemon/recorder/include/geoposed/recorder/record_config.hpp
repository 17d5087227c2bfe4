#pragma once
// RecordConfig: the `record:` section of the geoposed configuration (docs/recording.md,
// "While the service runs"): where `geoposed run` puts the recordings that
// `geoposectl record start` asks for, whether one starts with the service, and how long
// one may last. Read by app::load_configuration through read_record_config; unknown keys
// and bad values are errors naming the file, line and key (core's YamlDoc).
//
// Invariants (after reading): `directory` is empty or absolute; `start` implies a
// `directory`; `max_duration_s`, when set, is > 0; `queue` is in [64, 1048576].

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/yaml.hpp"

namespace geoposed::recorder {

struct RecordConfig {
  bool given = false;     ///< the file has a `record:` section
  std::string directory;  ///< record.directory: new recordings go under it; empty: none
  bool start = false;     ///< record.start: one starts with the service
  std::optional<double> max_duration_s;  ///< record.max_duration_s: then it stops by itself
  std::size_t queue = 8192;  ///< record.queue: samples waiting for the disk (then dropped)
};

/// The top-level sections read_record_config reads ("record").
const std::vector<std::string>& record_sections();

/// Reads the `record:` section of `doc` (absent: the defaults, given = false). Throws
/// InputError("FILE:LINE: record.KEY: ...") on a bad key or value.
RecordConfig read_record_config(const YamlDoc& doc, const YamlSections& sections);

}  // namespace geoposed::recorder
