#pragma once
// Progress lines of the spreading study (stderr, one line each, safe from several threads).
#include <string>

#include "studies/format_text.hpp"  // format_text, for the lines
#include "studies/spread_study.hpp"

namespace pb::studies::detail {

// "PREFIXpowderbed spread: TEXT\n" on stderr unless options.quiet.
void log_line(const CaseRunOptions& options, const std::string& text);

}  // namespace pb::studies::detail
