#pragma once
// YAML files of the virtual experiments (data/paper/repose.yaml, data/paper/slip.yaml): parsed and
// validated into the plain structs of repose.hpp / slip.hpp. Every mistake is a pb::io::InputError
// whose what() is one line `FILE:LINE: KEY: expected ..., got ...`. Any key can be overridden
// with --set (io/yaml_reader.hpp), e.g. materials.powder.sliding_friction=0.5.
//
// Shared keys:
//   description: text (optional)
//   materials: {NAME: {density, youngs_modulus, poisson_ratio, restitution, sliding_friction,
//               rolling_friction, cohesion_energy_density, cohesion_model (sjkr|sjkr2)}, ...}
//   powder: {material: NAME, diameters: [m...], number_fractions: [...]}
//   timestep: s  |  timestep_rayleigh_fraction: f    (exactly one)
//   seed: integer
// Repose: base {diameter, material}, cloud {...}, settle {...}, extractor {...}
// Slip:   plate {material}, layer {...}, settle {...}, onset {method, ..., bisection {...}, ramp {...}}
// (the full schema with defaults is in docs/virtual-experiments.md).
#include <cstdint>
#include <string>
#include <vector>

#include "powder/powder.hpp"
#include "calibration/repose.hpp"
#include "calibration/slip.hpp"
#include "io/yaml_reader.hpp"

namespace pb::calibration {

struct ReposeConfig {
  std::string file;
  std::string resolved_yaml;  // after --set overrides
  powder::PowderSpec powder;
  ReposeSetup setup;
  std::uint64_t seed = 1;
  std::string wall_material_name;
};

struct SlipConfig {
  std::string file;
  std::string resolved_yaml;
  powder::PowderSpec powder;
  SlipSetup setup;
  std::uint64_t seed = 1;
  std::string wall_material_name;
};

ReposeConfig parse_repose_config(const io::YamlDocument& doc);
// settings: --set values, or the entries of a calibration file's `set:` list (errors name that file).
ReposeConfig load_repose_config(const std::string& path, const std::vector<io::Assignment>& settings = {});
SlipConfig parse_slip_config(const io::YamlDocument& doc);
SlipConfig load_slip_config(const std::string& path, const std::vector<io::Assignment>& settings = {});

}  // namespace pb::calibration
