#include "io/json_writer.hpp"

#include <fstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace pb::io {

void write_json_file(const std::string& path, const nlohmann::json& value) {
  write_atomically(path, [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    // dump() replaces invalid UTF-8 instead of throwing half-way through a file.
    out << value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    out.close();
    if (!out) throw std::runtime_error("cannot write " + temporary);
  });
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}

}  // namespace pb::io
