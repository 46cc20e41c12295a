#pragma once
// Bad user input: which file, which key, which line, and what was expected instead.
#include <stdexcept>
#include <string>

namespace pb::io {

// Where a value came from. line is 1-based; 0 when unknown (e.g. the value came from --set).
struct Location {
  std::string file;
  std::string key;  // dotted path, e.g. materials.powder.poisson_ratio or walls[2].normal
  int line = 0;
  bool from_override = false;  // the value was given with --set on the command line
};

// what() is one line: `FILE:LINE: KEY: expected ..., got ...`.
class InputError : public std::runtime_error {
 public:
  InputError(Location where, const std::string& expected, const std::string& got);
  // For problems that are not a mismatch, e.g. a refused time step: `FILE:LINE: KEY: MESSAGE`.
  InputError(Location where, const std::string& message);

  const Location& where() const { return where_; }
  const std::string& file() const { return where_.file; }
  const std::string& key() const { return where_.key; }
  int line() const { return where_.line; }
  const std::string& expected() const { return expected_; }
  const std::string& got() const { return got_; }

 private:
  Location where_;
  std::string expected_;
  std::string got_;
};

// The `FILE:LINE: KEY: ` prefix of a message about `where`.
std::string location_prefix(const Location& where);

}  // namespace pb::io
