#pragma once
// The material parameters, once. Each row names a key of a config's material map, the Material
// member it sets, the values it may take and what it means. The readers of materials (scenes,
// the calibration's experiments, spreading studies), the calibration's parameter names and
// ranges, a calibration's set applied to a study and the bench's fingerprint all use this table:
// a new parameter is one row.
#include <string>
#include <vector>

#include "core/material.hpp"
#include "io/yaml_reader.hpp"

namespace pb::io {

struct MaterialParameter {
  const char* key;    // e.g. "sliding_friction"
  const char* alias;  // the short name a calibration file may use ("mu_s"), or ""
  double Material::*member;
  Range range;
  const char* meaning;  // with its unit
};

// In the order the bench's fingerprint hashes them: density, youngs_modulus, poisson_ratio,
// restitution, sliding_friction, rolling_friction, cohesion_energy_density.
const std::vector<MaterialParameter>& material_parameters();

// The row of a key or an alias; nullptr if there is none.
const MaterialParameter* find_material_parameter(const std::string& key_or_alias);

// "density, youngs_modulus, ..." (with "|alias" after a key when with_aliases), for messages.
std::string material_parameter_list(bool with_aliases = false);

// Reads the material map `m` named `name`: every parameter of the table, `cohesion_model`
// (sjkr | sjkr2, default sjkr) and, where walls may be rigid (a scene), `rigid`.
Material read_material(const std::string& name, const MapReader& m, bool allow_rigid = false);

}  // namespace pb::io
