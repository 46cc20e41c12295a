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

}  // namespace pb::app
