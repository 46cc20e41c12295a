#pragma once
// Progress lines of the spreading study (stderr, one line each, safe from several threads).
#include <string>

#include "studies/spread_study.hpp"

namespace pb::studies::detail {

// "PREFIXpowderbed spread: TEXT\n" on stderr unless options.quiet.
void log_line(const CaseRunOptions& options, const std::string& text);
// printf-style formatting into a std::string (at most 1023 characters).
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace pb::studies::detail
