#pragma once
// YamlDoc: the one validation helper of every YAML loader of geoposed (session.yaml,
// EuRoC sensor.yaml, the service's configuration, Kalibr files, simulator scenarios).
//
// A YamlDoc is one parsed document and the file it came from. Its readers check a node
// before they convert it, so no yaml-cpp exception reaches a user, and every error is an
// InputError that reads
//
//     FILE:LINE: KEY: what is wrong          e.g. "geoposed.yaml:12: fusion.history_s: must be > 0"
//
// KEY is the dotted path of the value ("calibration.cam0.intrinsics"). The readers check
// the shape (mapping, list, single value), the type ("expected a number, got 'fast'"),
// that numbers are finite (YAML's .nan and .inf are refused everywhere), ranges, whole
// numbers, required keys and unknown keys (an error, a note or ignored: the caller says
// which). YAML allows a key to be a mapping or a list (`{a: 1}: x`); none of our files
// has such keys, so one is an error naming its line.
//
// Invariant: a YamlDoc's root is a parsed document (possibly null: an empty file).

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace geoposed {

/// The 1-based line of `node` in its file, 0 when yaml-cpp does not know it.
std::size_t yaml_line(const YAML::Node& node);

/// The text of mapping key `key` (the `first` of a map entry). Throws InputError
/// naming `file` and the key's line when the key is not a plain scalar.
std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file);

/// "a.b" from "a" and "b"; "b" when `path` is empty.
std::string yaml_join(const std::string& path, const std::string& key);

/// What a reader does with a key it does not know.
enum class UnknownKeys {
  kError,   ///< our own files: a typo must not be silently ignored
  kNote,    ///< session.yaml: recorded as a note ("FILE: unknown key 'k' ignored")
  kIgnore,  ///< other tools' files (Kalibr): their extra keys are theirs
};

/// The top-level sections of a document, by name (a missing section is absent).
using YamlSections = std::map<std::string, YAML::Node>;

class YamlDoc {
 public:
  /// Reads `file`. Throws InputError("FILE: cannot read the file") or one naming the
  /// line of a syntax error. OpenCV-written files start with "%YAML:1.0", which is not
  /// YAML 1.2; that line is read as a comment, so line numbers stay true.
  static YamlDoc load(const std::filesystem::path& file);
  /// The same from text; `file` names it in errors.
  static YamlDoc parse(const std::string& text, const std::filesystem::path& file);

  const YAML::Node& root() const { return root_; }
  const std::filesystem::path& file() const { return file_; }
  /// An empty document (no content, or only comments).
  bool empty() const { return !root_ || root_.IsNull(); }

  // ---- errors: InputError("FILE:LINE: [KEY: ]message"), LINE from `at` ----
  [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const;
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& message) const;

  // ---- shape ----
  /// `n` must be a mapping ("KEY: expected a mapping").
  void mapping(const YAML::Node& n, const std::string& key) const;
  /// `parent[name]`, which must exist ("PATH.name: missing"); `parent` must be a mapping.
  YAML::Node require(const YAML::Node& parent, const std::string& path,
                     const std::string& name) const;
  /// The keys of mapping `map` (at `path`) that are not in `known`, handled by `policy`:
  /// kError throws for the first; kNote appends "FILE: unknown key 'PATH.k' ignored" to
  /// `notes`; kIgnore does nothing. Every key must be a name (yaml_key).
  void check_keys(const YAML::Node& map, const std::string& path,
                  const std::set<std::string>& known, UnknownKeys policy = UnknownKeys::kError,
                  std::vector<std::string>* notes = nullptr) const;
  /// check_keys, then `handle(key, value)` for each known entry in file order.
  void each(const YAML::Node& map, const std::string& path, const std::set<std::string>& known,
            const std::function<void(const std::string&, const YAML::Node&)>& handle,
            UnknownKeys policy = UnknownKeys::kError) const;
  /// The root's sections: the root must be a mapping (or empty) whose keys are all in
  /// `known` ("KEY: unknown key (top level: a, b, c)").
  YamlSections sections(const std::vector<std::string>& known) const;

  // ---- single values ----
  std::string string(const YAML::Node& n, const std::string& key) const;
  bool boolean(const YAML::Node& n, const std::string& key) const;
  /// A finite number.
  double number(const YAML::Node& n, const std::string& key) const;
  /// A finite number in [lo, hi] ("KEY: V is out of range (expected LO to HI)").
  double number(const YAML::Node& n, const std::string& key, double lo, double hi) const;
  /// A finite number > 0 ("KEY: must be > 0").
  double positive(const YAML::Node& n, const std::string& key) const;
  /// A finite number >= 0 ("KEY: must be >= 0").
  double non_negative(const YAML::Node& n, const std::string& key) const;
  /// A whole number in [lo, hi], written as 512 or 5e2 ("KEY: '2.5' is not a whole number").
  std::int64_t whole(const YAML::Node& n, const std::string& key,
                     std::int64_t lo = std::numeric_limits<std::int32_t>::min(),
                     std::int64_t hi = std::numeric_limits<std::int32_t>::max()) const;

  // ---- lists ----
  /// A list of finite numbers; `expected` of them unless it is 0.
  std::vector<double> numbers(const YAML::Node& n, const std::string& key,
                              std::size_t expected = 0) const;

 private:
  YamlDoc(std::filesystem::path file, YAML::Node root)
      : file_(std::move(file)), root_(std::move(root)) {}
  /// `n` must be a single value ("KEY: expected WHAT").
  void scalar(const YAML::Node& n, const std::string& key, const char* what) const;

  std::filesystem::path file_;
  YAML::Node root_;
};

}  // namespace geoposed
