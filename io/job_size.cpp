#include "io/job_size.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace pb::io {

namespace {
std::string count_text(double n) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", n);
  return buffer;
}
}  // namespace

double memory_limit_bytes() {
  if (const char* v = std::getenv("POWDERBED_MAX_MEMORY_BYTES")) {
    char* end = nullptr;
    const double limit = std::strtod(v, &end);
    if (end != v && limit > 0.0) return limit;
  }
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

void check_particle_memory(double count, const Location& where, const std::string& what) {
  const double limit = memory_limit_bytes();
  if (!(count >= 0.0) || !std::isfinite(count))
    throw InputError(where, "a finite particle count", count_text(count) + " particles for " + what);
  if (limit > 0.0 && count * bytes_per_particle > limit)
    throw InputError(where,
                     "a job this machine can hold: at most " + count_text(limit / bytes_per_particle) +
                         " particles in " + count_text(limit / (1024.0 * 1024.0 * 1024.0)) +
                         " GiB (POWDERBED_MAX_MEMORY_BYTES raises the limit)",
                     count_text(count) + " particles for " + what);
}

void check_particles_fit(double count, double mean_volume, double region_volume, const Location& where) {
  const double most = densest_packing * region_volume / mean_volume;
  if (count > most)
    throw InputError(where, "at most " + count_text(std::floor(most)) +
                                " particles: the region holds no more at the densest packing of spheres (0.74)",
                     count_text(count));
}

}  // namespace pb::io
