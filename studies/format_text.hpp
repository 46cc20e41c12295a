#pragma once
// printf-style formatting into a std::string, for log lines and reasons (at most 1023 characters).
#include <cstdarg>
#include <cstdio>
#include <string>

namespace pb::studies {

std::string format_text(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline std::string format_text(const char* fmt, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  return buffer;
}

}  // namespace pb::studies
