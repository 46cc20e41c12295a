#pragma once
// Results are written to FILE.tmp and renamed over FILE only when complete, so a reader never
// sees a half-written file and a failed write leaves any previous FILE untouched.
#include <functional>
#include <string>

namespace pb::io {

// Calls write(temporary_path), then renames it to `path`; removes the temporary on failure.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace pb::io
