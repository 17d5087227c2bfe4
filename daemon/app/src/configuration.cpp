#include "geoposed/app/configuration.hpp"

#include "geoposed/core/yaml.hpp"

namespace geoposed::app {
namespace {

Configuration read(const YamlDoc& doc) {
  const YamlSections sections = doc.sections(configuration_sections());
  Configuration c;
  c.service = service::read_service_config(doc, sections);
  c.pipeline = pipeline::read_pipeline_config(doc, sections);
  c.record = recorder::read_record_config(doc, sections);
  std::vector<std::string> restart = pipeline::pipeline_sections();
  restart.push_back("record");
  for (const std::string& name : restart)
    if (const auto it = sections.find(name); it != sections.end())
      c.restart_sections += name + ": " + YAML::Dump(it->second) + "\n";
  return c;
}

}  // namespace

const std::vector<std::string>& configuration_sections() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v = service::service_sections();
    const auto& p = pipeline::pipeline_sections();
    v.insert(v.end(), p.begin(), p.end());
    const auto& r = recorder::record_sections();
    v.insert(v.end(), r.begin(), r.end());
    return v;
  }();
  return names;
}

Configuration load_configuration(const std::filesystem::path& file) {
  return read(YamlDoc::load(file));
}

Configuration parse_configuration(const std::string& yaml, const std::filesystem::path& file) {
  return read(YamlDoc::parse(yaml, file));
}

}  // namespace geoposed::app
