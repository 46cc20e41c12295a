#pragma once
// Number checks for command-line options with a readable message: CLI11's own PositiveNumber and
// NonNegativeNumber print their range up to DBL_MAX in full (a 300-digit number).
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace pb::app {

namespace detail {
inline CLI::Validator number_check(const char* description, bool (*ok)(double)) {
  return CLI::Validator(
      [description, ok](std::string& text) -> std::string {
        double x = 0.0;
        std::size_t used = 0;
        try {
          x = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || !std::isfinite(x) || !ok(x))
          return std::string("expected ") + description + ", got '" + text + "'";
        return "";
      },
      description);
}
}  // namespace detail

inline CLI::Validator positive_number() {
  return detail::number_check("a number > 0", [](double x) { return x > 0.0; });
}
inline CLI::Validator non_negative_number() {
  return detail::number_check("a number >= 0", [](double x) { return x >= 0.0; });
}

// A whole number in [lo, hi], checked on the text before CLI11 converts it: an unsigned option
// would otherwise take "-5" as 2^64 - 5. `why` (optional) says in the message where the bounds
// come from.
inline CLI::Validator count_in(long long lo, long long hi, const std::string& why = "") {
  const std::string range = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  const std::string description = why.empty() ? range : range + " (" + why + ")";
  return CLI::Validator(
      [lo, hi, description](std::string& text) -> std::string {
        long long x = 0;
        std::size_t used = 0;
        try {
          x = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (text.empty() || used != text.size() || x < lo || x > hi)
          return "expected " + description + ", got '" + text + "'";
        return "";
      },
      range);
}

}  // namespace pb::app
