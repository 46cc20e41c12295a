#pragma once
// The size of a job, checked before anything is allocated: a particle count that cannot fit its
// region, or that the machine's memory cannot hold, is bad input naming the key that set it.
#include <cstddef>
#include <string>

#include "io/input_error.hpp"

namespace pb::io {

// Bytes a particle costs with its share of the contact lists, the sorting buffers and the copies
// taken for output and analysis: the engine holds about 320 B (docs/performance.md); the rest is a
// margin, so a count refused here would surely not have run.
inline constexpr double bytes_per_particle = 1024.0;

// The densest packing of equal spheres (pi / sqrt(18)); no count of particles fills more.
inline constexpr double densest_packing = 0.7405;

// Physical memory of this machine in bytes (0 if unknown), or POWDERBED_MAX_MEMORY_BYTES if set.
double memory_limit_bytes();

// Throws InputError at `where` when `count` particles would need more than memory_limit_bytes().
// `what` names the job, e.g. "the pile of base.diameter 0.02 m".
void check_particle_memory(double count, const Location& where, const std::string& what);

// Throws InputError at `where` when `count` particles of mean volume `mean_volume` (m3) cannot
// fit in `region_volume` (m3) at the densest packing.
void check_particles_fit(double count, double mean_volume, double region_volume, const Location& where);

}  // namespace pb::io
