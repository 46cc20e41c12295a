#pragma once
// Materials and the mixing rules of contact-physics.md ("Effective parameters").
#include <string>
#include <vector>

namespace pb {

enum class CohesionModel { sjkr, sjkr2 };

const char* to_string(CohesionModel model);

struct Material {
  std::string name;
  double density = 0.0;                  // kg/m3
  double youngs_modulus = 0.0;           // Pa
  double poisson_ratio = 0.0;            // -
  double restitution = 1.0;              // - in (0, 1]
  double sliding_friction = 0.0;         // mu_s
  double rolling_friction = 0.0;         // mu_r (CDT)
  double cohesion_energy_density = 0.0;  // k, J/m3
  CohesionModel cohesion_model = CohesionModel::sjkr;
  bool rigid = false;  // walls only: no compliance term in Y*, G*
};

// Parameters of one contact, fixed for a pair of materials. Kept apart from per-contact state.
struct ContactParameters {
  double effective_youngs_modulus = 0.0;  // Y*
  double effective_shear_modulus = 0.0;   // G*
  double damping_beta = 0.0;              // beta = ln e / sqrt(ln^2 e + pi^2), <= 0
  double sliding_friction = 0.0;
  double rolling_friction = 0.0;
  double cohesion_energy_density = 0.0;
  CohesionModel cohesion_model = CohesionModel::sjkr;
  double tangential_damping_ratio = 0.0;  // gamma_t / gamma_n = sqrt(4 G* / Y*)
};

double damping_beta(double restitution);
double effective_youngs_modulus(const Material& a, const Material& b);
double effective_shear_modulus(const Material& a, const Material& b);

// Particle-particle: Y*, G* from both; e, mu_s, mu_r, k are the arithmetic mean of the two
// materials (identical materials give their own values). The cohesion model must agree.
ContactParameters particle_pair_parameters(const Material& a, const Material& b);

// Particle-wall: Y*, G* from both (only the particle's term if the wall is rigid);
// restitution, friction, rolling friction and cohesion follow the wall's material.
ContactParameters particle_wall_parameters(const Material& particle, const Material& wall);

// Dense tables of parameters for every material pair and every (particle material, wall).
class ContactTable {
 public:
  ContactTable() = default;
  ContactTable(const std::vector<Material>& materials, const std::vector<int>& wall_materials);
  const ContactParameters& pair(int a, int b) const { return pairs_[a * count_ + b]; }
  const ContactParameters& wall(int particle_material, int wall_index) const {
    return walls_[wall_index * count_ + particle_material];
  }
  int material_count() const { return count_; }

 private:
  int count_ = 0;
  std::vector<ContactParameters> pairs_;
  std::vector<ContactParameters> walls_;
};

}  // namespace pb
