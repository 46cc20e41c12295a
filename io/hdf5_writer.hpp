#pragma once
// Particle state files (HDF5). Layout, SI units:
//   /particles/position, /particles/velocity, /particles/angular_velocity  N x 3 float64
//   /particles/diameter N float64, /particles/id N int64, /particles/material N int32
//   /config             scalar UTF-8 string: the resolved scene YAML (rerun it to reproduce)
//   root attributes     time_s, timestep_s (float64), step (int64), powderbed_version,
//                       git_revision (strings), seed (uint64 list, one per insertion; absent if none)
// Particles are stored in increasing id order.
#include <cstdint>
#include <string>
#include <vector>

#include "core/simulation.hpp"

namespace pb::io {

struct ParticleState {
  std::vector<Vec3> position;          // m
  std::vector<Vec3> velocity;          // m/s
  std::vector<Vec3> angular_velocity;  // rad/s
  std::vector<double> diameter;        // m
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> material;
  std::vector<std::uint8_t> fixed;     // 1: held in place (Particles::fix); empty when none is
  double time_s = 0.0;
  double timestep_s = 0.0;
  std::int64_t step = 0;
  std::string powderbed_version;
  std::string git_revision;
  std::string config;                // resolved YAML
  std::vector<std::uint64_t> seeds;  // one per insertion

  std::size_t size() const { return id.size(); }
};

// The simulation's particles sorted by id, stamped with this build's version and revision.
ParticleState capture_state(const Simulation& sim, const std::string& config_yaml,
                            const std::vector<std::uint64_t>& seeds);

// Writes through PATH.tmp and a rename; throws std::runtime_error on failure.
void write_particle_state(const std::string& path, const ParticleState& state);
// Throws std::runtime_error if the file is missing or not a particle state file.
ParticleState read_particle_state(const std::string& path);

}  // namespace pb::io
