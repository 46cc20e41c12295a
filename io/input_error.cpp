#include "io/input_error.hpp"

namespace pb::io {

namespace {

// Messages stay on one line even if a value contained a newline.
std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text;
}

}  // namespace

std::string location_prefix(const Location& where) {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.line > 0) out.append(":").append(std::to_string(where.line));
  out.append(": ");
  if (!where.key.empty()) {
    out.append(where.key);
    if (where.from_override) out.append(" (from --set)");
    out.append(": ");
  }
  return out;
}

InputError::InputError(Location where, const std::string& expected, const std::string& got)
    : std::runtime_error(one_line(location_prefix(where) + "expected " + expected + ", got " + got)),
      where_(std::move(where)),
      expected_(expected),
      got_(got) {}

InputError::InputError(Location where, const std::string& message)
    : std::runtime_error(one_line(location_prefix(where) + message)),
      where_(std::move(where)),
      expected_(message) {}

}  // namespace pb::io
