#include "material.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace pb {

const char* to_string(CohesionModel model) {
  return model == CohesionModel::sjkr ? "sjkr" : "sjkr2";
}

double damping_beta(double restitution) {
  if (restitution >= 1.0) return 0.0;
  const double log_e = std::log(restitution);
  return log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
}

double effective_youngs_modulus(const Material& a, const Material& b) {
  double compliance = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus;
  if (!b.rigid) compliance += (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus;
  return 1.0 / compliance;
}

double effective_shear_modulus(const Material& a, const Material& b) {
  auto term = [](const Material& m) {
    return 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus;
  };
  double compliance = term(a);
  if (!b.rigid) compliance += term(b);
  return 1.0 / compliance;
}

ContactParameters particle_pair_parameters(const Material& a, const Material& b) {
  if (a.cohesion_model != b.cohesion_model)
    throw std::invalid_argument("materials '" + a.name + "' and '" + b.name +
                                "' use different cohesion models; particles in contact need one");
  ContactParameters p;
  p.effective_youngs_modulus = effective_youngs_modulus(a, b);
  p.effective_shear_modulus = effective_shear_modulus(a, b);
  p.damping_beta = damping_beta(0.5 * (a.restitution + b.restitution));
  p.sliding_friction = 0.5 * (a.sliding_friction + b.sliding_friction);
  p.rolling_friction = 0.5 * (a.rolling_friction + b.rolling_friction);
  p.cohesion_energy_density = 0.5 * (a.cohesion_energy_density + b.cohesion_energy_density);
  p.cohesion_model = a.cohesion_model;
  p.tangential_damping_ratio = std::sqrt(4.0 * p.effective_shear_modulus / p.effective_youngs_modulus);
  return p;
}

ContactParameters particle_wall_parameters(const Material& particle, const Material& wall) {
  ContactParameters p;
  p.effective_youngs_modulus = effective_youngs_modulus(particle, wall);
  p.effective_shear_modulus = effective_shear_modulus(particle, wall);
  p.damping_beta = damping_beta(wall.restitution);
  p.sliding_friction = wall.sliding_friction;
  p.rolling_friction = wall.rolling_friction;
  p.cohesion_energy_density = wall.cohesion_energy_density;
  p.cohesion_model = wall.cohesion_model;
  p.tangential_damping_ratio = std::sqrt(4.0 * p.effective_shear_modulus / p.effective_youngs_modulus);
  return p;
}

ContactTable::ContactTable(const std::vector<Material>& materials,
                           const std::vector<int>& wall_materials)
    : count_(static_cast<int>(materials.size())) {
  pairs_.resize(static_cast<size_t>(count_) * count_);
  // Pairs whose cohesion models differ cannot be tabulated; they stay empty and the engine
  // refuses particles of both materials in one simulation (a wall may use another model).
  for (int a = 0; a < count_; ++a)
    for (int b = 0; b < count_; ++b)
      if (materials[a].cohesion_model == materials[b].cohesion_model && !materials[a].rigid &&
          !materials[b].rigid)
        pairs_[a * count_ + b] = particle_pair_parameters(materials[a], materials[b]);
  walls_.resize(wall_materials.size() * count_);
  for (size_t w = 0; w < wall_materials.size(); ++w)
    for (int a = 0; a < count_; ++a)
      walls_[w * count_ + a] = particle_wall_parameters(materials[a], materials[wall_materials[w]]);
}

}  // namespace pb
