#include "geoposed/core/yaml.hpp"

#include "geoposed/core/error.hpp"

namespace geoposed {

std::size_t yaml_line(const YAML::Node& node) {
  const int line = node.Mark().line;
  return line >= 0 ? static_cast<std::size_t>(line) + 1 : 0;
}

std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file) {
  if (!key.IsScalar()) {
    const std::string what = key.IsMap() ? "a mapping" : key.IsSequence() ? "a list" : "empty";
    const std::size_t line = yaml_line(key);
    const std::string message = "a key must be a name, this one is " + what;
    if (line) throw InputError(file, line, message);
    throw InputError(file, message);
  }
  return key.Scalar();
}

}  // namespace geoposed
