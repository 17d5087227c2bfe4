#include "geoposed/core/yaml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "geoposed/core/error.hpp"

namespace geoposed {
namespace fs = std::filesystem;

std::size_t yaml_line(const YAML::Node& node) {
  const int line = node.Mark().line;
  return line >= 0 ? static_cast<std::size_t>(line) + 1 : 0;
}

std::string yaml_key(const YAML::Node& key, const fs::path& file) {
  if (!key.IsScalar()) {
    const std::string what = key.IsMap() ? "a mapping" : key.IsSequence() ? "a list" : "empty";
    const std::size_t line = yaml_line(key);
    const std::string message = "a key must be a name, this one is " + what;
    if (line) throw InputError(file, line, message);
    throw InputError(file, message);
  }
  return key.Scalar();
}

std::string yaml_join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

YamlDoc YamlDoc::parse(const std::string& text, const fs::path& file) {
  std::string t = text;
  if (t.rfind("%YAML:", 0) == 0) t.insert(0, "#");  // OpenCV-written files
  try {
    return YamlDoc(file, YAML::Load(t));
  } catch (const YAML::Exception& e) {
    throw InputError(file, static_cast<std::size_t>(std::max(0, e.mark.line)) + 1, e.msg);
  }
}

YamlDoc YamlDoc::load(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot read the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), file);
}

void YamlDoc::fail(const YAML::Node& at, const std::string& message) const {
  const std::size_t line = yaml_line(at);
  if (line) throw InputError(file_, line, message);
  throw InputError(file_, message);
}

void YamlDoc::fail(const YAML::Node& at, const std::string& key, const std::string& message) const {
  fail(at, key.empty() ? message : key + ": " + message);
}

void YamlDoc::mapping(const YAML::Node& n, const std::string& key) const {
  if (!n.IsMap()) fail(n, key.empty() ? "the document" : key, "expected a mapping");
}

YAML::Node YamlDoc::require(const YAML::Node& parent, const std::string& path,
                            const std::string& name) const {
  mapping(parent, path);
  const YAML::Node n = parent[name];
  if (!n) fail(parent, yaml_join(path, name), "missing");
  return n;
}

void YamlDoc::check_keys(const YAML::Node& map, const std::string& path,
                         const std::set<std::string>& known, UnknownKeys policy,
                         std::vector<std::string>* notes) const {
  mapping(map, path);
  for (const auto& kv : map) {
    const std::string key = yaml_key(kv.first, file_);
    if (known.count(key)) continue;
    switch (policy) {
      case UnknownKeys::kError:
        fail(kv.first, yaml_join(path, key), "unknown key");
      case UnknownKeys::kNote:
        if (notes)
          notes->push_back(file_.string() + ": unknown key '" + yaml_join(path, key) +
                           "' ignored");
        break;
      case UnknownKeys::kIgnore:
        break;
    }
  }
}

void YamlDoc::each(const YAML::Node& map, const std::string& path,
                   const std::set<std::string>& known,
                   const std::function<void(const std::string&, const YAML::Node&)>& handle,
                   UnknownKeys policy) const {
  check_keys(map, path, known, policy);
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();  // checked above
    if (known.count(key)) handle(key, kv.second);
  }
}

YamlSections YamlDoc::sections(const std::vector<std::string>& known) const {
  YamlSections out;
  if (empty()) return out;
  mapping(root_, "");
  for (const auto& kv : root_) {
    const std::string key = yaml_key(kv.first, file_);
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(kv.first, key, "unknown key (top level: " + list + ")");
    }
    out[key] = kv.second;
  }
  return out;
}

void YamlDoc::scalar(const YAML::Node& n, const std::string& key, const char* what) const {
  if (!n.IsScalar()) fail(n, key, std::string("expected ") + what);
}

std::string YamlDoc::string(const YAML::Node& n, const std::string& key) const {
  scalar(n, key, "a single value");
  return n.Scalar();
}

bool YamlDoc::boolean(const YAML::Node& n, const std::string& key) const {
  scalar(n, key, "true or false");
  bool b = false;
  if (!YAML::convert<bool>::decode(n, b))
    fail(n, key, "expected true or false, got '" + n.Scalar() + "'");
  return b;
}

double YamlDoc::number(const YAML::Node& n, const std::string& key) const {
  scalar(n, key, "a number");
  double x = 0;
  if (!YAML::convert<double>::decode(n, x))
    fail(n, key, "expected a number, got '" + n.Scalar() + "'");
  if (!std::isfinite(x)) fail(n, key, "must be a finite number, got '" + n.Scalar() + "'");
  return x;
}

double YamlDoc::number(const YAML::Node& n, const std::string& key, double lo, double hi) const {
  const double x = number(n, key);
  if (x < lo || x > hi)
    fail(n, key, fmt::format("{} is out of range (expected {} to {})", n.Scalar(), lo, hi));
  return x;
}

double YamlDoc::positive(const YAML::Node& n, const std::string& key) const {
  const double x = number(n, key);
  if (!(x > 0)) fail(n, key, "must be > 0");
  return x;
}

double YamlDoc::non_negative(const YAML::Node& n, const std::string& key) const {
  const double x = number(n, key);
  if (!(x >= 0)) fail(n, key, "must be >= 0");
  return x;
}

std::int64_t YamlDoc::whole(const YAML::Node& n, const std::string& key, std::int64_t lo,
                            std::int64_t hi) const {
  const double x = number(n, key, static_cast<double>(lo), static_cast<double>(hi));
  if (x != std::floor(x)) fail(n, key, "'" + n.Scalar() + "' is not a whole number");
  return static_cast<std::int64_t>(x);
}

std::vector<double> YamlDoc::numbers(const YAML::Node& n, const std::string& key,
                                     std::size_t expected) const {
  const std::string list =
      expected ? "a list of " + std::to_string(expected) + " numbers" : "a list of numbers";
  if (!n.IsSequence()) fail(n, key, "expected " + list);
  std::vector<double> v;
  for (const auto& item : n) v.push_back(number(item, key));
  if (expected != 0 && v.size() != expected)
    fail(n, key, "expected " + list + ", got " + std::to_string(v.size()));
  return v;
}

}  // namespace geoposed
