#include "geoposed/recorder/record_config.hpp"

#include <yaml-cpp/yaml.h>

namespace geoposed::recorder {
namespace {

/// Far above any walk; low enough to stay a meaningful number of seconds (~115 days).
constexpr double kMaxDurationS = 1e7;

}  // namespace

const std::vector<std::string>& record_sections() {
  static const std::vector<std::string> names = {"record"};
  return names;
}

RecordConfig read_record_config(const YamlDoc& d, const YamlSections& sections) {
  RecordConfig c;
  const auto it = sections.find("record");
  if (it == sections.end()) return c;
  c.given = true;
  const YAML::Node& r = it->second;
  if (r.IsNull()) return c;
  YAML::Node start_node;
  d.each(r, "record", {"directory", "start", "max_duration_s", "queue"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string name = "record." + key;
           if (key == "directory") {
             c.directory = d.string(v, name);
             if (c.directory.empty() || c.directory.front() != '/')
               d.fail(v, name, "must be an absolute path");
           } else if (key == "start") {
             c.start = d.boolean(v, name);
             start_node = v;
           } else if (key == "max_duration_s") {
             const double s = d.number(v, name, 0.0, kMaxDurationS);
             if (!(s > 0)) d.fail(v, name, "must be > 0");
             c.max_duration_s = s;
           } else if (key == "queue") {
             c.queue = static_cast<std::size_t>(d.whole(v, name, 64, 1 << 20));
           }
         });
  if (c.start && c.directory.empty())
    d.fail(start_node, "record.start",
           "true needs record.directory (where the recording started with the service goes)");
  return c;
}

}  // namespace geoposed::recorder
