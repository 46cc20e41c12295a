#include "studies/sweep_points.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <sstream>

namespace pb::studies {

using io::describe_node;
using io::InputError;
using io::Location;
using io::MapReader;

namespace {

// A swept setting with the node it came from (for the line of an error).
struct Setting {
  std::string key;
  YAML::Node value;
};

struct Axis {
  std::string key;
  std::vector<YAML::Node> values;
};

std::string scalar_text(const YAML::Node& n) { return n.IsNull() ? "~" : n.Scalar(); }

int line_of(const YAML::Node& node) { return std::max(node.Mark().line + 1, 0); }

bool is_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '_'; });
}

// Swept keys set one scalar of the study file, never the sweep itself.
void check_sweepable(const io::YamlDocument& doc, const std::string& key, const YAML::Node& key_node) {
  const Location where{doc.file, key, line_of(key_node), false};
  const std::string first = key.substr(0, key.find_first_of(".["));
  if (first == "sweep" || first == "description")
    throw InputError(where, "a key of the study's config to sweep (sweep.* and description are not)", key);
  const YAML::Node current = io::existing_value(doc.root, key);
  if (current.IsDefined() && !current.IsScalar() && !current.IsNull())
    throw InputError(where, "a key holding a single value (a number, a word)", describe_node(current));
}

std::vector<Axis> read_axes(const io::YamlDocument& doc, const MapReader& sweep) {
  std::vector<Axis> axes;
  if (!sweep.has("keys")) return axes;
  const MapReader keys = sweep.map("keys");
  for (const std::string& key : keys.keys()) {
    const YAML::Node list = keys.value(key);
    const Location where{doc.file, key, line_of(list), false};
    check_sweepable(doc, key, list);
    if (!list.IsSequence() || list.size() == 0)
      throw InputError(where, "a list of the values to sweep, e.g. [21.0e-6, 42.0e-6]", describe_node(list));
    Axis axis{key, {}};
    for (std::size_t k = 0; k < list.size(); ++k) {
      if (!list[k].IsScalar() && !list[k].IsNull())
        throw InputError(Location{doc.file, key + "[" + std::to_string(k) + "]", line_of(list[k]), false},
                         "a single value", describe_node(list[k]));
      for (const YAML::Node& seen : axis.values)
        if (seen.IsNull() == list[k].IsNull() && (seen.IsNull() || seen.Scalar() == list[k].Scalar()))
          throw InputError(where, "distinct values", describe_node(list));
      axis.values.push_back(list[k]);
    }
    axes.push_back(axis);
  }
  return axes;
}

struct Variant {
  std::string name;
  std::vector<Setting> settings;
};

std::vector<Variant> read_variants(const io::YamlDocument& doc, const MapReader& sweep) {
  std::vector<Variant> out;
  if (!sweep.has("variants")) return out;
  for (const MapReader& v : sweep.maps("variants")) {
    v.allow_only({"name", "set"});
    Variant variant;
    variant.name = v.string("name");
    if (!is_name(variant.name))
      throw v.error("name", "a name of letters, digits and '_' (it names the cases' folders)",
                    "'" + variant.name + "'");
    for (const Variant& other : out)
      if (other.name == variant.name) throw v.error("name", "a name no other variant has", "'" + variant.name + "'");
    if (v.has("set")) {
      const MapReader set = v.map("set");
      for (const std::string& key : set.keys()) {
        const YAML::Node value = set.value(key);
        check_sweepable(doc, key, value);
        if (!value.IsScalar() && !value.IsNull())
          throw InputError(Location{doc.file, key, line_of(value), false}, "a single value (or ~ to remove the key)",
                           describe_node(value));
        variant.settings.push_back({key, value});
      }
    }
    out.push_back(variant);
  }
  if (out.empty()) throw sweep.error("variants", "at least one variant", "an empty list");
  return out;
}

// A copy of the map `node` with the value at `path[depth..]` (map keys) replaced by `value`, or
// removed if `value` is null. Every node it does not change is shared, not copied, so the
// study's own keys keep their lines; nothing of `node` is changed.
YAML::Node with_setting(const YAML::Node& node, const std::vector<std::string>& path, std::size_t depth,
                        const YAML::Node& value, const Location& where) {
  if (!node.IsMap())
    throw InputError(where, "a key inside maps of the study file", describe_node(node) + " on the way");
  YAML::Node out(YAML::NodeType::Map);
  const bool last = depth + 1 == path.size();
  bool found = false;
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!(it->first.IsScalar() && it->first.Scalar() == path[depth])) {
      out.force_insert(it->first, it->second);
      continue;
    }
    found = true;
    if (!last)
      out.force_insert(it->first, with_setting(it->second, path, depth + 1, value, where));
    else if (!value.IsNull())
      out.force_insert(path[depth], value);  // a key without a line: errors point at the swept value
  }
  if (!found && !last)
    throw InputError(where, "an existing map '" + path[depth] + "' to set the key in", "no such key");
  if (!found && !value.IsNull()) out.force_insert(path[depth], value);  // a new key: the schema judges it
  return out;
}

std::vector<std::string> key_path(const std::string& key, const Location& where) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    parts.push_back(key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
    if (parts.back().empty() || parts.back().find('[') != std::string::npos)
      throw InputError(where, "a dotted key of maps, e.g. geometry.blade_clearance", "'" + key + "'");
    if (dot == std::string::npos) return parts;
    begin = dot + 1;
  }
}

// The study document with the point's settings in place of the file's values (`~` removes a
// key: its default applies), and without sweep.keys and sweep.variants.
SpreadConfig point_config(const io::YamlDocument& doc, const std::vector<Setting>& settings,
                          const std::string& label) {
  io::YamlDocument point;
  point.file = doc.file;
  // A swept value replaces a --set one: errors about it point at the sweep.
  for (const io::YamlDocument::Override& o : doc.overrides)
    if (std::none_of(settings.begin(), settings.end(), [&](const Setting& s) { return s.key == o.path; }))
      point.overrides.push_back(o);
  point.root = doc.root;
  const Location sweep_at{doc.file, "sweep", 0, false};
  point.root = with_setting(point.root, {"sweep", "keys"}, 0, YAML::Node(YAML::NodeType::Null), sweep_at);
  point.root = with_setting(point.root, {"sweep", "variants"}, 0, YAML::Node(YAML::NodeType::Null), sweep_at);
  for (const Setting& s : settings) {
    const Location where{doc.file, s.key, line_of(s.value), false};
    point.root = with_setting(point.root, key_path(s.key, where), 0, s.value, where);
  }
  try {
    return parse_spread_config(point);
  } catch (const InputError& e) {
    const std::string where = " (in sweep point '" + label + "')";
    if (e.got().empty()) throw InputError(e.where(), e.expected() + where);
    throw InputError(e.where(), e.expected(), e.got() + where);
  }
}

}  // namespace

std::string setting_label(const SweptSetting& s) {
  const std::size_t dot = s.key.find_last_of('.');
  std::string name = dot == std::string::npos ? s.key : s.key.substr(dot + 1);
  std::string value = s.value == "~" ? "none" : s.value;
  char* end = nullptr;
  const double x = std::strtod(value.c_str(), &end);
  if (!value.empty() && end == value.c_str() + value.size()) {
    std::ostringstream text;
    text.precision(4);
    text << x;
    value = text.str();
  }
  for (char& c : value)
    if (c == '.') c = 'p';
    else if (c == '+') c = '_';
    else if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return name + value;
}

std::vector<SpreadPoint> read_sweep_points(const io::YamlDocument& doc, const MapReader& sweep,
                                           std::size_t cases_per_point) {
  const std::vector<Axis> axes = read_axes(doc, sweep);
  std::vector<Variant> variants = read_variants(doc, sweep);
  // Counted before any point is built: a sweep of a million points is a typo, not a study.
  double cases = static_cast<double>(cases_per_point) * static_cast<double>(std::max<std::size_t>(1, variants.size()));
  for (const Axis& a : axes) cases *= static_cast<double>(a.values.size());
  if (cases > static_cast<double>(max_spread_cases))
    throw sweep.error(axes.empty() ? "variants" : "keys",
                      "a sweep of at most " + std::to_string(max_spread_cases) + " cases",
                      io::format_number(cases) + " cases (points x speeds x gaps x seeds)");
  if (axes.empty() && variants.empty()) return {SpreadPoint{}};
  for (const Variant& v : variants)
    for (const Setting& s : v.settings)
      for (const Axis& a : axes)
        if (a.key == s.key)
          throw InputError(Location{doc.file, s.key, line_of(s.value), false},
                           "a key that sweep.keys does not sweep too (variant '" + v.name + "')", s.key);
  if (variants.empty()) variants.push_back(Variant{});

  std::vector<SpreadPoint> points;
  for (const Variant& v : variants) {
    // Every combination of the axes' values: an odometer over their indices, the last fastest.
    std::vector<std::size_t> index(axes.size(), 0);
    while (true) {
      std::vector<Setting> settings = v.settings;
      SpreadPoint p;
      p.variant = v.name;
      for (const Axis& a : axes) p.keys.push_back(a.key);
      std::string label = v.name;
      for (std::size_t a = 0; a < axes.size(); ++a) settings.push_back({axes[a].key, axes[a].values[index[a]]});
      for (const Setting& s : settings) p.settings.push_back({s.key, scalar_text(s.value)});
      for (std::size_t a = 0; a < axes.size(); ++a)
        label += (label.empty() ? "" : "-") + setting_label({axes[a].key, scalar_text(axes[a].values[index[a]])});
      p.label = label;
      p.config = std::make_shared<const SpreadConfig>(point_config(doc, settings, label));
      points.push_back(p);
      std::size_t a = axes.size();
      while (a > 0 && ++index[a - 1] == axes[a - 1].values.size()) index[--a] = 0;
      if (a == 0) break;
    }
  }
  return points;
}

}  // namespace pb::studies
