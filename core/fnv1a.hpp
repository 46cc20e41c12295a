#pragma once
// FNV-1a, 64 bit: a hash that is the same on every machine and build (unlike std::hash), for
// file names, cache keys, state fingerprints and checks that MPI ranks agree.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace pb {

class Fnv1a {
 public:
  Fnv1a& add(const void* data, std::size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) hash_ = (hash_ ^ b[i]) * 1099511628211ull;
    return *this;
  }
  Fnv1a& add(std::string_view text) { return add(text.data(), text.size()); }
  std::uint64_t value() const { return hash_; }
  // 16 lower-case hex digits.
  std::string hex() const {
    char out[17];
    std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(hash_));
    return out;
  }

 private:
  std::uint64_t hash_ = 1469598103934665603ull;
};

}  // namespace pb
