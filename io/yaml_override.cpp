// --set KEY=VALUE overrides, applied to the YAML tree before the schema reads it.
#include <algorithm>
#include <cctype>

#include "io/yaml_reader.hpp"

namespace pb::io {

namespace {

struct PathPart {
  std::string text;
  bool bracketed = false;  // written as [n]: must index a list
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

// "walls[0].velocity" and "walls.0.velocity" -> walls, 0, velocity.
std::vector<PathPart> split_key_path(const std::string& key, const Location& where) {
  const auto bad = [&] {
    return InputError(where, "a key path such as a.b.c or walls[0].velocity", "'" + key + "'");
  };
  std::vector<PathPart> parts;
  std::size_t begin = 0;
  while (begin <= key.size()) {
    const std::size_t dot = std::min(key.find('.', begin), key.size());
    const std::string segment = key.substr(begin, dot - begin);  // name or name[i][j]
    const std::size_t bracket = std::min(segment.find('['), segment.size());
    const std::string name = segment.substr(0, bracket);
    if (name.empty() && (bracket == segment.size() || parts.empty())) throw bad();
    if (!name.empty()) parts.push_back({name, false});
    for (std::size_t k = bracket; k < segment.size();) {
      const std::size_t close = segment.find(']', k);
      if (segment[k] != '[' || close == std::string::npos) throw bad();
      const std::string index = segment.substr(k + 1, close - k - 1);
      if (!all_digits(index)) throw bad();
      parts.push_back({index, true});
      k = close + 1;
    }
    begin = dot + 1;
  }
  return parts;
}

std::string child_name(const std::string& path, const PathPart& part, bool index) {
  if (index) return path + "[" + part.text + "]";
  return path.empty() ? part.text : path + "." + part.text;
}

// Finds the existing child `part` of `node` (a map key or a list index); null if absent.
YAML::Node existing_child(const YAML::Node& node, const PathPart& part) {
  if (node.IsSequence()) {
    if (!all_digits(part.text)) return YAML::Node(YAML::NodeType::Undefined);
    const std::size_t i = std::stoul(part.text);
    if (i >= node.size()) return YAML::Node(YAML::NodeType::Undefined);
    return node[i];
  }
  if (node.IsMap() && !part.bracketed)
    for (auto it = node.begin(); it != node.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == part.text) return it->second;
  return YAML::Node(YAML::NodeType::Undefined);
}

}  // namespace

std::string set_value(YAML::Node& root, const std::string& key, const YAML::Node& value, const std::string& file,
                      int line) {
  const Location where{file, key, line, line == 0};
  const std::vector<PathPart> parts = split_key_path(key, where);
  YAML::Node node;
  node.reset(root);
  std::string path;
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    const bool index = node.IsSequence();
    const YAML::Node next = existing_child(node, parts[k]);
    path = child_name(path, parts[k], index);
    if (!next.IsDefined() || !(next.IsMap() || next.IsSequence()))
      throw InputError(Location{file, path, line, line == 0}, "an existing map or list to set '" + key + "' in",
                       next.IsDefined() ? describe_node(next) : "no such key");
    node.reset(next);
  }
  const PathPart& last = parts.back();
  if (node.IsSequence()) {
    YAML::Node target = existing_child(node, last);
    path = child_name(path, last, true);
    if (!target.IsDefined())
      throw InputError(Location{file, path, line, line == 0},
                       "an index below the list's length " + std::to_string(node.size()), last.text);
    target = value;
  } else if (node.IsMap() && !last.bracketed) {
    path = child_name(path, last, false);
    YAML::Node target = existing_child(node, last);
    if (value.IsNull())
      node.remove(last.text);  // KEY=~ removes the key: its default applies
    else if (target.IsDefined())
      target = value;
    else
      node[last.text] = value;  // a new key: the schema accepts or rejects it
  } else {
    throw InputError(where, "a map or list to set '" + key + "' in", describe_node(node));
  }
  return path;
}

YAML::Node existing_value(const YAML::Node& root, const std::string& key) {
  const std::vector<PathPart> parts = split_key_path(key, Location{"", key, 0, false});
  YAML::Node node;
  node.reset(root);
  for (const PathPart& part : parts) {
    const YAML::Node next = existing_child(node, part);
    if (!next.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(next);
  }
  return node;
}

std::string apply_override(YAML::Node& root, const std::string& assignment, const std::string& file, int line) {
  const auto eq = assignment.find('=');
  const std::string key = trim(assignment.substr(0, eq == std::string::npos ? 0 : eq));
  Location where{file, key, line, line == 0};
  if (eq == std::string::npos || key.empty())
    throw InputError(Location{file, "", line, false}, line == 0 ? "--set KEY=VALUE" : "an entry KEY=VALUE",
                     "'" + assignment + "'");
  const std::string text = assignment.substr(eq + 1);
  if (trim(text).empty()) throw InputError(where, "a value after '='", "nothing");
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(where, "a YAML value", "'" + text + "' (" + e.msg + ")");
  }
  return set_value(root, key, value, file, line);
}

std::vector<Assignment> command_line_assignments(const std::vector<std::string>& texts) {
  std::vector<Assignment> out;
  for (const std::string& t : texts) out.push_back({t, "", 0});
  return out;
}

std::vector<Assignment> set_list(const YAML::Node& node, const Location& where) {
  if (!node.IsSequence()) throw InputError(where, "a list of KEY=VALUE", describe_node(node));
  std::vector<Assignment> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const YAML::Node entry = node[i];
    Location at = where;
    at.key += "[" + std::to_string(i) + "]";
    if (!where.from_override && entry.Mark().line >= 0) at.line = entry.Mark().line + 1;
    if (!entry.IsScalar() || entry.Scalar().find('=') == std::string::npos)
      throw InputError(at, "a KEY=VALUE string", describe_node(entry));
    if (where.from_override)
      out.push_back({entry.Scalar(), "", 0});
    else
      out.push_back({entry.Scalar(), at.file, at.line});
  }
  return out;
}

std::vector<std::string> assignment_texts(const std::vector<Assignment>& assignments) {
  std::vector<std::string> out;
  for (const Assignment& a : assignments) out.push_back(a.text);
  return out;
}

void apply_overrides(YamlDocument& doc, const std::vector<std::string>& assignments) {
  apply_overrides(doc, command_line_assignments(assignments));
}

void apply_overrides(YamlDocument& doc, const std::vector<Assignment>& assignments) {
  for (const Assignment& a : assignments) {
    if (a.file.empty())
      doc.overrides.push_back({apply_override(doc.root, a.text, doc.file), "", 0});
    else
      doc.overrides.push_back({apply_override(doc.root, a.text, a.file, a.line), a.file, a.line});
  }
}

}  // namespace pb::io
