#include "io/yaml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace pb::io {

// ---- Documents ----

namespace {
// YAML parsers keep the first of two equal keys and drop the second without a word; a material
// defined twice would silently be the first. Every map of the document is checked, naming both
// lines. Aliases can make a document refer to itself (`&a [*a]`) or expand exponentially (a
// "billion laughs"): the walk is bounded in depth and in nodes, far above any config's size.
// yaml-cpp also takes a quoted value that is never closed to the end of the file without an error,
// so the rest of the file would vanish into one string: every quoted scalar is checked in `text`.
struct DuplicateKeyWalk {
  std::string file;
  const std::string& text;
  std::size_t nodes = 0;
  static constexpr int max_depth = 64;
  static constexpr std::size_t max_nodes = 1000000;

  void walk(const YAML::Node& node, const std::string& path, int depth) {
    if (depth > max_depth || ++nodes > max_nodes)
      throw InputError(Location{file, path, std::max(node.Mark().line + 1, 0)},
                       "a config without aliases that contain themselves or expand past " +
                           std::to_string(max_nodes) + " values",
                       depth > max_depth ? "values nested deeper than " + std::to_string(max_depth) + " levels"
                                         : "more values than that");
    if (node.IsScalar()) check_closed(node, path);
    if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i) walk(node[i], path + "[" + std::to_string(i) + "]", depth + 1);
      return;
    }
    if (!node.IsMap()) return;
    std::map<std::string, int> first_line;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string name = it->first.Scalar();
      const std::string child = path.empty() ? name : path + "." + name;
      const int line = it->first.Mark().line + 1;
      check_closed(it->first, child);
      const auto [seen, inserted] = first_line.emplace(name, line);
      if (!inserted)
        throw InputError(Location{file, child, line}, "each key once in a map",
                         "'" + name + "' again (first at line " + std::to_string(seen->second) + ")");
      walk(it->second, child, depth + 1);
    }
  }

  // A scalar that starts with a quote must have its closing quote ('' and \" do not close).
  void check_closed(const YAML::Node& scalar, const std::string& path) const {
    const int start = scalar.Mark().pos;
    if (start < 0 || static_cast<std::size_t>(start) >= text.size()) return;
    const char quote = text[static_cast<std::size_t>(start)];
    if (quote != '"' && quote != '\'') return;
    for (std::size_t k = static_cast<std::size_t>(start) + 1; k < text.size(); ++k) {
      if (quote == '"' && text[k] == '\\') {
        ++k;
      } else if (text[k] == quote) {
        if (quote == '\'' && k + 1 < text.size() && text[k + 1] == '\'') {
          ++k;
          continue;
        }
        return;
      }
    }
    throw InputError(Location{file, path, scalar.Mark().line + 1},
                     std::string("YAML syntax error: the quoted value opened here (") + quote +
                         ") is never closed, so the rest of the file would be part of it");
  }
};
}  // namespace

YamlDocument parse_yaml_text(const std::string& text, const std::string& file_label) {
  YamlDocument doc;
  doc.file = file_label;
  try {
    doc.root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(Location{file_label, "", e.mark.line + 1}, "YAML syntax error: " + e.msg);
  }
  DuplicateKeyWalk{file_label, text}.walk(doc.root, "", 0);
  return doc;
}

YamlDocument load_yaml_file(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw InputError(Location{path, "", 0}, "a YAML file", "a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(Location{path, "", 0}, "cannot open the file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_yaml_text(text.str(), path);
}

std::string to_yaml_text(const YAML::Node& root) {
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

// ---- Formatting ----

bool Range::contains(double x) const {
  const bool above = min_inclusive ? x >= min : x > min;
  const bool below = max_inclusive ? x <= max : x < max;
  return above && below;
}

std::string format_number(double x) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

std::string Range::describe() const {
  const bool has_min = std::isfinite(min), has_max = std::isfinite(max);
  if (!has_min && !has_max) return "a number";
  if (!has_max) return std::string("a number ") + (min_inclusive ? ">= " : "> ") + format_number(min);
  if (!has_min) return std::string("a number ") + (max_inclusive ? "<= " : "< ") + format_number(max);
  return std::string("a number in ") + (min_inclusive ? "[" : "(") + format_number(min) + ", " +
         format_number(max) + (max_inclusive ? "]" : ")");
}

std::string describe_node(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) {
    std::string text = node.Scalar();
    if (text.empty()) return "an empty string";
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return text;
  }
  if (node.IsMap()) return "a map";
  const bool short_scalars =
      node.size() <= 6 && std::all_of(node.begin(), node.end(), [](const YAML::Node& e) {
        return e.IsScalar() && e.Scalar().size() <= 12;
      });
  if (!short_scalars) return "a list of " + std::to_string(node.size());
  std::string out = "[";
  for (std::size_t k = 0; k < node.size(); ++k) out += (k ? ", " : "") + node[k].Scalar();
  return out + "]";
}

namespace {

std::optional<double> parse_double(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

// The last override that set `path` or a map or list holding it; null if none did.
const YamlDocument::Override* override_of(const YamlDocument& doc, const std::string& path) {
  const YamlDocument::Override* found = nullptr;
  for (const YamlDocument::Override& o : doc.overrides) {
    const std::string& k = o.path;
    if (path == k || (path.size() > k.size() && path.compare(0, k.size(), k) == 0 &&
                      (path[k.size()] == '.' || path[k.size()] == '[')))
      found = &o;
  }
  return found;
}

// The node an entry is reported at: its key, or its value when the key was added to the tree
// after parsing (a swept setting) and so has no position of its own.
YAML::Node reported_node(const YAML::Node& key, const YAML::Node& value) {
  const auto unmarked = [](const YAML::Mark& m) { return m.pos <= 0 && m.line <= 0 && m.column <= 0; };
  return unmarked(key.Mark()) && !unmarked(value.Mark()) ? value : key;
}

// A value given with --set is reported as such; one set from another file (a calibration's
// summary) is reported in that file.
Location override_location(const YamlDocument& doc, const YamlDocument::Override& o, const std::string& path) {
  return o.source.empty() ? Location{doc.file, path, 0, true} : Location{o.source, path, o.line, false};
}

std::string join(std::initializer_list<const char*> words) {
  std::string out;
  for (const char* w : words) out += (out.empty() ? "" : ", ") + std::string(w);
  return out;
}

}  // namespace

// ---- MapReader ----

MapReader::MapReader(const YamlDocument& doc, const YAML::Node& node, std::string path, int line)
    : doc_(&doc), node_(node), path_(std::move(path)), line_(line) {
  if (!node_.IsMap())
    throw InputError(location(), path_.empty() ? "a map of settings" : "a map", describe_node(node_));
}

MapReader MapReader::root(const YamlDocument& doc) {
  const int line = doc.root.IsDefined() ? std::max(doc.root.Mark().line + 1, 1) : 1;
  return MapReader(doc, doc.root, "", line);
}

std::string MapReader::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

Location MapReader::location_of(const std::string& path, const YAML::Node& node) const {
  if (const YamlDocument::Override* o = override_of(*doc_, path)) return override_location(*doc_, *o, path);
  return Location{doc_->file, path, std::max(node.Mark().line + 1, 0), false};
}

Location MapReader::location() const {
  if (const YamlDocument::Override* o = override_of(*doc_, path_)) return override_location(*doc_, *o, path_);
  return Location{doc_->file, path_, line_, false};
}

Location MapReader::location(const std::string& key) const {
  if (auto e = find(key)) return location_of(child_path(key), e->key);
  Location where = location();
  where.key = child_path(key);
  return where;
}

InputError MapReader::error(const std::string& key, const std::string& expected,
                            const std::string& got) const {
  return InputError(location(key), expected, got);
}

InputError MapReader::error(const std::string& key, const std::string& message) const {
  return InputError(location(key), message);
}

std::optional<MapReader::Entry> MapReader::find(const std::string& key) const {
  for (auto it = node_.begin(); it != node_.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == key) return Entry{reported_node(it->first, it->second), it->second};
  return std::nullopt;
}

MapReader::Entry MapReader::require(const std::string& key, const std::string& expected) const {
  auto e = find(key);
  if (!e) throw error(key, expected + " (required)", "nothing");
  return *e;
}

bool MapReader::has(const std::string& key) const { return find(key).has_value(); }

std::vector<std::string> MapReader::keys() const {
  std::vector<std::string> out;
  for (auto it = node_.begin(); it != node_.end(); ++it)
    out.push_back(it->first.IsScalar() ? it->first.Scalar() : describe_node(it->first));
  return out;
}

namespace {
// Levenshtein distance: the fewest one-character insertions, deletions or substitutions.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// " (did you mean 'sliding_friction'?)" for the nearest allowed key, when it is near: a typo
// changes a few characters, a third of the key at most.
std::string nearest_key_hint(const std::string& name, const std::vector<std::string>& allowed) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& a : allowed) {
    const std::size_t d = edit_distance(name, a);
    if (d < best_distance) best_distance = d, best = a;
  }
  const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
  return best_distance <= limit ? " (did you mean '" + best + "'?)" : "";
}
}  // namespace

void MapReader::allow_only(std::initializer_list<const char*> allowed) const {
  allow_only(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void MapReader::allow_only(const std::vector<std::string>& allowed) const {
  std::set<std::string> seen;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string name = it->first.IsScalar() ? it->first.Scalar() : describe_node(it->first);
    const Location where = location_of(child_path(name), reported_node(it->first, it->second));
    const bool known = std::find(allowed.begin(), allowed.end(), name) != allowed.end();
    if (!it->first.IsScalar() || !known) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where, "one of " + list, "unknown key '" + name + "'" + nearest_key_hint(name, allowed));
    }
    if (!seen.insert(name).second)
      throw InputError(where, "each key once", "'" + name + "' again");
  }
}

YAML::Node MapReader::value(const std::string& key) const { return require(key, "a value").value; }

double MapReader::to_number(const YAML::Node& node, const std::string& path, const Range& range,
                            const std::string& what) const {
  const Location where = location_of(path, node);
  const auto x = node.IsScalar() ? parse_double(node.Scalar()) : std::nullopt;
  if (!x || !range.contains(*x)) throw InputError(where, what, describe_node(node));
  return *x;
}

double MapReader::number(const std::string& key, const Range& range) const {
  const Entry e = require(key, range.describe());
  const Location where = location_of(child_path(key), e.key);
  const auto x = e.value.IsScalar() ? parse_double(e.value.Scalar()) : std::nullopt;
  if (!x || !range.contains(*x)) throw InputError(where, range.describe(), describe_node(e.value));
  return *x;
}

double MapReader::number_or(const std::string& key, double fallback, const Range& range) const {
  return has(key) ? number(key, range) : fallback;
}

std::optional<double> MapReader::optional_number(const std::string& key, const Range& range) const {
  if (!has(key)) return std::nullopt;
  return number(key, range);
}

long long MapReader::integer(const std::string& key, long long min, long long max) const {
  std::string expected = "an integer";
  if (min != std::numeric_limits<long long>::min() && max != std::numeric_limits<long long>::max())
    expected += " in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  else if (min != std::numeric_limits<long long>::min())
    expected += " >= " + std::to_string(min);
  else if (max != std::numeric_limits<long long>::max())
    expected += " <= " + std::to_string(max);
  const Entry e = require(key, expected);
  const std::string text = e.value.IsScalar() ? e.value.Scalar() : std::string();
  long long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  bool ok = !text.empty() && r.ec == std::errc() && r.ptr == text.data() + text.size();
  if (!ok) {  // also accept integral floats such as 1e3
    const auto x = parse_double(text);
    ok = x && std::floor(*x) == *x && std::abs(*x) < 9.0e15;
    if (ok) v = static_cast<long long>(*x);
  }
  if (!ok || v < min || v > max)
    throw InputError(location_of(child_path(key), e.key), expected, describe_node(e.value));
  return v;
}

std::uint64_t MapReader::unsigned_integer(const std::string& key) const {
  const Entry e = require(key, "a non-negative integer");
  const std::string text = e.value.IsScalar() ? e.value.Scalar() : std::string();
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw InputError(location_of(child_path(key), e.key), "a non-negative integer",
                     describe_node(e.value));
  return v;
}

bool MapReader::boolean(const std::string& key) const {
  const Entry e = require(key, "true or false");
  bool v = false;
  if (!e.value.IsScalar() || !YAML::convert<bool>::decode(e.value, v))
    throw InputError(location_of(child_path(key), e.key), "true or false", describe_node(e.value));
  return v;
}

bool MapReader::boolean_or(const std::string& key, bool fallback) const {
  return has(key) ? boolean(key) : fallback;
}

std::string MapReader::string(const std::string& key) const {
  const Entry e = require(key, "a string");
  if (!e.value.IsScalar() || e.value.Scalar().empty())
    throw InputError(location_of(child_path(key), e.key), "a string", describe_node(e.value));
  return e.value.Scalar();
}

std::string MapReader::string_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& options,
                              const std::string& fallback) const {
  std::string expected = "one of";
  for (std::size_t k = 0; k < options.size(); ++k) expected += (k ? ", " : " ") + options[k];
  if (!has(key) && !fallback.empty()) return fallback;
  const Entry e = require(key, expected);
  const std::string text = e.value.IsScalar() ? e.value.Scalar() : std::string();
  if (std::find(options.begin(), options.end(), text) == options.end() || text.empty())
    throw InputError(location_of(child_path(key), e.key), expected, describe_node(e.value));
  return text;
}

Vec3 MapReader::vec3(const std::string& key, const Range& range) const {
  const std::string expected = "a list of 3 numbers [x, y, z]";
  const Entry e = require(key, expected);
  if (!e.value.IsSequence() || e.value.size() != 3)
    throw InputError(location_of(child_path(key), e.key), expected, describe_node(e.value));
  Vec3 v;
  for (int a = 0; a < 3; ++a)
    v[a] = to_number(e.value[a], child_path(key) + "[" + std::to_string(a) + "]", range,
                     range.describe());
  return v;
}

Vec3 MapReader::vec3_or(const std::string& key, const Vec3& fallback) const {
  return has(key) ? vec3(key) : fallback;
}

Vec3 MapReader::direction(const std::string& key) const {
  const Vec3 v = vec3(key);
  const double length = v.norm();
  if (!(length > 0.0)) throw error(key, "a non-zero direction", describe_node(value(key)));
  return v / length;
}

std::vector<double> MapReader::numbers(const std::string& key, const Range& range,
                                       std::size_t min_count) const {
  const std::string expected = "a list of numbers";
  const Entry e = require(key, expected);
  if (!e.value.IsSequence() || e.value.size() < min_count)
    throw InputError(location_of(child_path(key), e.key),
                     expected + " (at least " + std::to_string(min_count) + ")",
                     describe_node(e.value));
  std::vector<double> out;
  for (std::size_t k = 0; k < e.value.size(); ++k)
    out.push_back(to_number(e.value[k], child_path(key) + "[" + std::to_string(k) + "]", range,
                            range.describe()));
  return out;
}

std::vector<bool> MapReader::booleans(const std::string& key, std::size_t count) const {
  const std::string expected = "a list of " + std::to_string(count) + " booleans " +
                               (count == 2 ? "[x, y]" : count == 3 ? "[x, y, z]" : "");
  const Entry e = require(key, expected);
  const Location where = location_of(child_path(key), e.key);
  if (!e.value.IsSequence() || e.value.size() != count) throw InputError(where, expected, describe_node(e.value));
  std::vector<bool> out(count);
  for (std::size_t a = 0; a < count; ++a) {
    bool v = false;
    if (!e.value[a].IsScalar() || !YAML::convert<bool>::decode(e.value[a], v))
      throw InputError(where, expected, describe_node(e.value));
    out[a] = v;
  }
  return out;
}

std::array<bool, 3> MapReader::bools3(const std::string& key) const {
  const std::vector<bool> v = booleans(key, 3);
  return {v[0], v[1], v[2]};
}

MapReader MapReader::map(const std::string& key) const {
  const Entry e = require(key, "a map");
  const Location where = location_of(child_path(key), e.key);
  if (!e.value.IsMap()) throw InputError(where, "a map", describe_node(e.value));
  return MapReader(*doc_, e.value, child_path(key), where.line);
}

std::vector<MapReader> MapReader::maps(const std::string& key, bool optional) const {
  if (optional && !has(key)) return {};
  const Entry e = require(key, "a list of maps");
  const Location where = location_of(child_path(key), e.key);
  if (!e.value.IsSequence()) throw InputError(where, "a list of maps", describe_node(e.value));
  std::vector<MapReader> out;
  for (std::size_t k = 0; k < e.value.size(); ++k) {
    const std::string path = child_path(key) + "[" + std::to_string(k) + "]";
    out.emplace_back(*doc_, e.value[k], path, location_of(path, e.value[k]).line);
  }
  return out;
}

std::vector<std::pair<std::string, MapReader>> MapReader::named_maps(const std::string& key) const {
  const MapReader names = map(key);
  std::vector<std::pair<std::string, MapReader>> out;
  for (auto it = names.node_.begin(); it != names.node_.end(); ++it) {
    const std::string name = it->first.IsScalar() ? it->first.Scalar() : describe_node(it->first);
    const std::string path = names.child_path(name);
    out.emplace_back(name, MapReader(*doc_, it->second, path, location_of(path, it->first).line));
  }
  return out;
}

}  // namespace pb::io
