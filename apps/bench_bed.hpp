#pragma once
// The bench's settled bed: the paper's spreading bed filled and settled once, then kept in a cache
// file whose name carries the particle count, the seed, the time step and a fingerprint of the
// geometry and the powder (bench/liggghts/export_settled.py reads the same file).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/material.hpp"
#include "core/simulation.hpp"
#include "studies/spreading_geometry.hpp"

namespace pb::app {

// What the bed depends on, from the bench's options.
struct BedSpec {
  std::size_t particles = 4500;
  std::uint64_t seed = 1;
  double timestep = 4e-8;
  std::string cache_dir;
};

struct SavedState {
  std::vector<Vec3> position, velocity, spin;
  std::vector<double> diameter;
};

// FNV-1a of the geometry's values and the powder's material (see bench_bed.cpp).
std::string bed_fingerprint(const studies::SpreadingGeometry& g, const Material& m);
// DIR/settled-N-seedS-dtTps-HASH.bin.
std::string cache_file(const BedSpec& o);
// The particle count of the cached bed at `path`; none when there is no file, or one that is cut
// short or not a cached bed at all (the bed is then settled afresh and the file replaced).
std::optional<std::uint64_t> cached_count(const std::string& path);
// An empty simulation of the bench bed's walls, powder and time step.
Simulation make_bed(const BedSpec& o, const studies::SpreadingLayout& layout);
// The cached bed, or one filled and settled now (and cached).
SavedState settled_bed(const BedSpec& o, const studies::SpreadingLayout& layout);

}  // namespace pb::app
