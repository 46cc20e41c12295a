#include "io/version.hpp"

#include <ctime>

#include "git_revision.h"  // generated at build time: POWDERBED_GIT_REVISION_STRING

#ifndef POWDERBED_VERSION_STRING
#define POWDERBED_VERSION_STRING "unknown"
#endif
#ifndef POWDERBED_GIT_REVISION_STRING
#define POWDERBED_GIT_REVISION_STRING "unknown"
#endif

namespace pb {

const char* version() { return POWDERBED_VERSION_STRING; }
const char* git_revision() { return POWDERBED_GIT_REVISION_STRING; }

namespace {
std::string recorded_command_line;

std::string shell_quoted(const std::string& a) {
  if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+@%") ==
                        std::string::npos)
    return a;
  std::string q = "'";
  for (char ch : a) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}
}  // namespace

void set_command_line(int argc, char** argv) {
  recorded_command_line.clear();
  for (int i = 0; i < argc; ++i) recorded_command_line += (i ? " " : "") + shell_quoted(argv[i]);
}

const std::string& command_line() { return recorded_command_line; }

namespace {
std::string time_now(bool utc, const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm t{};
  if (utc)
    gmtime_r(&now, &t);
  else
    localtime_r(&now, &t);
  char text[64];
  std::strftime(text, sizeof text, format, &t);
  return text;
}
}  // namespace

std::string utc_time_now() { return time_now(true, "%Y-%m-%dT%H:%M:%SZ"); }
std::string local_time_now() { return time_now(false, "%Y-%m-%d %H:%M:%S %z"); }

}  // namespace pb
