#pragma once
// What every YAML loader of geoposed (session.yaml, sensor.yaml, the service's
// configuration, Kalibr files, simulator scenarios) needs from a node before it reads
// it, so that no yaml-cpp exception reaches a user: the line a node is on, and the
// text of a mapping key. YAML allows a key to be a mapping or a list (`{a: 1}: x`);
// none of our files has such keys, so one is an InputError naming the file and line.
// (Issue 15 merges the four loaders' remaining helpers into one; these are its start.)

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace geoposed {

/// The 1-based line of `node` in its file, 0 when yaml-cpp does not know it.
std::size_t yaml_line(const YAML::Node& node);

/// The text of mapping key `key` (the `first` of a map entry). Throws InputError
/// naming `file` and the key's line when the key is not a plain scalar.
std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file);

}  // namespace geoposed
