#include "io/material_schema.hpp"

namespace pb::io {

const std::vector<MaterialParameter>& material_parameters() {
  static const std::vector<MaterialParameter> table{
      {"density", "", &Material::density, Range::positive(), "particle density, kg/m3"},
      {"youngs_modulus", "", &Material::youngs_modulus, Range::positive(), "Young's modulus E, Pa"},
      {"poisson_ratio", "", &Material::poisson_ratio, Range::half_open(0.0, 0.5), "Poisson's ratio nu"},
      {"restitution", "", &Material::restitution, Range::open_closed(0.0, 1.0), "coefficient of restitution e"},
      {"sliding_friction", "mu_s", &Material::sliding_friction, Range::non_negative(),
       "coefficient of sliding friction mu_s"},
      {"rolling_friction", "mu_r", &Material::rolling_friction, Range::non_negative(),
       "coefficient of rolling friction mu_r (constant directional torque)"},
      {"cohesion_energy_density", "k", &Material::cohesion_energy_density, Range::non_negative(),
       "cohesion energy density k of the SJKR model, J/m3"},
  };
  return table;
}

const MaterialParameter* find_material_parameter(const std::string& key_or_alias) {
  for (const MaterialParameter& p : material_parameters())
    if (key_or_alias == p.key || (*p.alias && key_or_alias == p.alias)) return &p;
  return nullptr;
}

std::string material_parameter_list(bool with_aliases) {
  std::string out;
  for (const MaterialParameter& p : material_parameters()) {
    out += (out.empty() ? "" : ", ") + std::string(p.key);
    if (with_aliases && *p.alias) out += std::string("|") + p.alias;
  }
  return out;
}

Material read_material(const std::string& name, const MapReader& m, bool allow_rigid) {
  std::vector<std::string> keys;
  for (const MaterialParameter& p : material_parameters()) keys.push_back(p.key);
  keys.push_back("cohesion_model");
  if (allow_rigid) keys.push_back("rigid");
  m.allow_only(keys);
  Material out;
  out.name = name;
  for (const MaterialParameter& p : material_parameters()) out.*p.member = m.number(p.key, p.range);
  out.cohesion_model = m.choice("cohesion_model", {"sjkr", "sjkr2"}, "sjkr") == "sjkr2" ? CohesionModel::sjkr2
                                                                                        : CohesionModel::sjkr;
  if (allow_rigid) out.rigid = m.boolean_or("rigid", false);
  return out;
}

}  // namespace pb::io
