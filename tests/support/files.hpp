#pragma once
// Small file helpers shared by the command-level tests.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pbtest {

// The whole file as text ("" if it cannot be opened).
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace pbtest
