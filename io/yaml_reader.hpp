#pragma once
// Typed, validated reading of YAML config files. Every config (scene, repose, slip, calibrate,
// spreading studies) reads its tree through MapReader, so that every mistake is reported the
// same way: one line naming the file, the key path, the line and what was expected.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/types.hpp"
#include "io/input_error.hpp"

namespace pb::io {

// A parsed YAML file and the --set overrides applied to it.
struct YamlDocument {
  std::string file;
  YAML::Node root;
  // A value set after the file was read: its normalised path (walls[0].velocity) and where it
  // came from ("" for --set on the command line, else the file, e.g. a calibration's summary).
  struct Override {
    std::string path;
    std::string source;
    int line = 0;  // its line in `source` (0: not known)
  };
  std::vector<Override> overrides;
};

// Reads and parses a file; a missing file or a YAML syntax error is an InputError.
YamlDocument load_yaml_file(const std::string& path);
// Parses text as if it were the file `file_label` (for tests and embedded defaults).
YamlDocument parse_yaml_text(const std::string& text, const std::string& file_label);

// `a.b.c=value` (or `walls[0].velocity=[1,0,0]`; `walls.0.velocity` also works): the value is
// parsed as YAML (scalar, [list] or {map}); `a.b.c=~` removes the key (its default applies). Every key but the last must exist; the last may be
// new if its parent map exists (the schema then accepts or rejects it). Returns the normalised
// path. Errors are InputErrors with `file` as the file name.
// `line` > 0: the assignment is an entry of a `set:` list at that line of `file`, not a --set.
std::string apply_override(YAML::Node& root, const std::string& assignment,
                           const std::string& file = "--set", int line = 0);

// A KEY=VALUE assignment and where it was written: on the command line (`file` empty: --set), or
// as an entry of a `set:` list in another file (a calibration's experiments, a pipeline's stages).
struct Assignment {
  std::string text;
  std::string file;
  int line = 0;
};
std::vector<Assignment> command_line_assignments(const std::vector<std::string>& texts);
// The KEY=VALUE strings of the `set:` list `node`, found at `where` (MapReader::location of the
// key), each with its line there; a list given with --set stays a --set. An InputError names the
// entry that is not a KEY=VALUE string.
std::vector<Assignment> set_list(const YAML::Node& node, const Location& where);
std::vector<std::string> assignment_texts(const std::vector<Assignment>& assignments);

void apply_overrides(YamlDocument& doc, const std::vector<std::string>& assignments);
// Errors and later refusals of the schema name where each assignment was written.
void apply_overrides(YamlDocument& doc, const std::vector<Assignment>& assignments);
// Sets the dotted `key` (as apply_override) to `value`; errors name `file` and `line` (0: --set).
std::string set_value(YAML::Node& root, const std::string& key, const YAML::Node& value,
                      const std::string& file, int line);
// The node at the dotted `key`, or an undefined node if there is none.
YAML::Node existing_value(const YAML::Node& root, const std::string& key);

// The YAML text of a tree (the resolved config stored with results).
std::string to_yaml_text(const YAML::Node& root);

// Allowed interval of a number, with its description for messages.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), false, true}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static Range half_open(double lo, double hi) { return {lo, hi, true, false}; }  // [lo, hi)
  static Range open_closed(double lo, double hi) { return {lo, hi, false, true}; }  // (lo, hi]
  bool contains(double x) const;
  std::string describe() const;  // "a number > 0", "a number in [0, 0.5)"
};

// Short description of a node for "got ...": the scalar text, "a list of 2", "a map", "nothing".
std::string describe_node(const YAML::Node& node);

// Formats a number for messages (shortest form that reads back the same).
std::string format_number(double x);

// A YAML map at a known path. Missing required keys, wrong types, out-of-range values and
// (via allow_only) unknown keys throw InputError. The document must outlive the reader.
class MapReader {
 public:
  MapReader(const YamlDocument& doc, const YAML::Node& node, std::string path, int line);
  static MapReader root(const YamlDocument& doc);

  // Rejects every key not in `allowed` (call once per map, with its whole schema).
  void allow_only(std::initializer_list<const char*> allowed) const;
  void allow_only(const std::vector<std::string>& allowed) const;
  bool has(const std::string& key) const;
  std::vector<std::string> keys() const;  // in file order

  double number(const std::string& key, const Range& range = Range::any()) const;
  double number_or(const std::string& key, double fallback, const Range& range = Range::any()) const;
  std::optional<double> optional_number(const std::string& key,
                                        const Range& range = Range::any()) const;
  long long integer(const std::string& key, long long min = std::numeric_limits<long long>::min(),
                    long long max = std::numeric_limits<long long>::max()) const;
  std::uint64_t unsigned_integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  bool boolean_or(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string_or(const std::string& key, const std::string& fallback) const;
  // One of `options`; `fallback` (if non-empty) when the key is absent.
  std::string choice(const std::string& key, const std::vector<std::string>& options,
                     const std::string& fallback = "") const;

  Vec3 vec3(const std::string& key, const Range& range = Range::any()) const;
  Vec3 vec3_or(const std::string& key, const Vec3& fallback) const;
  Vec3 direction(const std::string& key) const;  // a vec3, normalised; the zero vector is an error
  std::vector<double> numbers(const std::string& key, const Range& range = Range::any(),
                              std::size_t min_count = 1) const;
  // A list of `count` booleans, e.g. periodic: [true, false].
  std::vector<bool> booleans(const std::string& key, std::size_t count) const;
  std::array<bool, 3> bools3(const std::string& key) const;

  MapReader map(const std::string& key) const;
  // A list of maps (e.g. walls); each element's path is key[i]. Absent key: empty when optional.
  std::vector<MapReader> maps(const std::string& key, bool optional = false) const;
  // A map of name -> map (e.g. materials), in file order.
  std::vector<std::pair<std::string, MapReader>> named_maps(const std::string& key) const;

  // The raw value of a key (must exist).
  YAML::Node value(const std::string& key) const;

  Location location() const;                        // of this map
  Location location(const std::string& key) const;  // of a key (this map's if absent)
  Location location_of(const std::string& path, const YAML::Node& node) const;
  InputError error(const std::string& key, const std::string& expected,
                   const std::string& got) const;
  InputError error(const std::string& key, const std::string& message) const;
  std::string child_path(const std::string& key) const;
  const std::string& path() const { return path_; }
  const YamlDocument& document() const { return *doc_; }

 private:
  struct Entry {
    YAML::Node key;  // where the entry is reported: the key's node, or its value's if the key has no line
    YAML::Node value;
  };
  std::optional<Entry> find(const std::string& key) const;
  Entry require(const std::string& key, const std::string& expected) const;
  double to_number(const YAML::Node& node, const std::string& path, const Range& range,
                   const std::string& what) const;

  const YamlDocument* doc_;
  YAML::Node node_;
  std::string path_;
  int line_;
};

}  // namespace pb::io
