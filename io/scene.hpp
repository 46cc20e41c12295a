#pragma once
// A scene file (YAML) parsed and validated into the plain structs the engine takes.
// SI units throughout; unknown keys are errors; [..] marks optional keys with their default.
//   description: [text]
//   materials: {NAME: {density > 0, youngs_modulus > 0, poisson_ratio in [0, 0.5),
//               restitution in (0, 1], sliding_friction >= 0, rolling_friction >= 0,
//               cohesion_energy_density >= 0, cohesion_model: [sjkr] | sjkr2, rigid: [false]}}
//              (indices in file order; one cohesion model per scene; rigid: walls only)
//   domain: {min: [x,y,z], max: [x,y,z] (> min), periodic: [[false,false,false]]}
//   gravity: [[0,0,-9.81]] | {vector: [..], tilt: {axis: [..], rate_deg_per_s > 0,
//            start_s: [0], max_deg: [90]}}
//   timestep: s | timestep_rayleigh_fraction  (exactly one; checked by pb::choose_timestep)
//   duration: s > 0, skin: [auto] m, max_overlap_fraction: [0.3], output: {snapshot_interval_s}
//   particles: [{diameter, position, material, velocity: [0], angular_velocity: [0]}]
//   insert: [{count >= 1, region: {min, max}, diameters, number_fractions (sum 1), seed,
//             material, velocity: [0]}]
//   walls: [{type: plane|box|disk|cylinder, name: [walls[i]], material: [first non-rigid],
//            velocity: [0], move_start_s: [0], move_stop_s: [never],
//            plane: point, normal | box: min, max, fillet_radius: [0] |
//            disk: center, normal, radius | cylinder: point, axis, radius, length: [0 = infinite]}]
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/insertion.hpp"
#include "core/material.hpp"
#include "core/simulation.hpp"
#include "core/timestep.hpp"
#include "core/walls.hpp"
#include "io/input_error.hpp"
#include "io/yaml_reader.hpp"

namespace pb::io {

struct SceneParticle {
  Vec3 position = Vec3::Zero();  // m
  Vec3 velocity = Vec3::Zero();  // m/s
  Vec3 angular_velocity = Vec3::Zero();  // rad/s
  double diameter = 0.0;         // m
  int material = 0;
};

struct SceneOutput {
  double snapshot_interval = 0.0;  // s; 0: no snapshots
};

struct SceneConfig {
  std::string file;           // the scene file as given
  std::string resolved_yaml;  // the config after --set overrides: rerunning it gives the same run
  std::vector<Material> materials;  // index = order of appearance in the file
  std::vector<std::string> material_names;
  std::vector<Wall> walls;
  SimulationSettings settings;  // domain, gravity, resolved time step, skin, overlap limit
  std::vector<SceneParticle> particles;
  std::vector<InsertionSpec> insertions;
  std::vector<Location> insertion_sources;  // where each insertion is written (placement errors)
  double duration = 0.0;                    // s
  TimestepChoice timestep;  // dt, Rayleigh time of the smallest particle, fraction, warning
  SceneOutput output;

  std::int64_t step_count() const;                   // ceil(duration / dt)
  std::vector<std::string> cohesion_models() const;  // distinct models of the materials
  std::vector<std::uint64_t> seeds() const;          // of the insertions, in order
};

// Reads `path`, applies the --set `overrides`, validates everything and resolves the time step.
SceneConfig load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
SceneConfig parse_scene(const YamlDocument& doc);

// The engine for a scene: simulation, explicit particles, then each insertion in order.
// A region too full for its insertion is an InputError on that insert entry.
std::unique_ptr<Simulation> build_simulation(const SceneConfig& scene);

}  // namespace pb::io
