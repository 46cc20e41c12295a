#pragma once
// JSON result files (summaries), written atomically.
#include <nlohmann/json.hpp>
#include <string>

namespace pb::io {

// Writes `value` (indented) to `path` through a temporary file; throws std::runtime_error on failure.
void write_json_file(const std::string& path, const nlohmann::json& value);
nlohmann::json read_json_file(const std::string& path);

}  // namespace pb::io
