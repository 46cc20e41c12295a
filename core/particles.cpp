#include "particles.hpp"

#include <numbers>

namespace pb {

std::int64_t Particles::add(const Vec3& pos, double diameter, double density, int material_id,
                            const Vec3& vel, const Vec3& spin) {
  const double r = 0.5 * diameter;
  const double m = density * (4.0 / 3.0) * std::numbers::pi * r * r * r;
  position.push_back(pos);
  velocity.push_back(vel);
  angular_velocity.push_back(spin);
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(r);
  mass.push_back(m);
  inverse_mass.push_back(1.0 / m);
  inverse_inertia.push_back(1.0 / (0.4 * m * r * r));
  material.push_back(material_id);
  id.push_back(next_id);
  return next_id++;
}

void Particles::fix(std::size_t i) {
  velocity[i] = Vec3::Zero();
  angular_velocity[i] = Vec3::Zero();
  inverse_mass[i] = 0.0;
  inverse_inertia[i] = 0.0;
}

namespace {
template <class T>
void gather(std::vector<T>& v, const std::vector<std::uint32_t>& old_index) {
  std::vector<T> out;
  out.reserve(old_index.size());
  for (auto k : old_index) out.push_back(v[k]);
  v.swap(out);
}
}  // namespace

void Particles::reorder(const std::vector<std::uint32_t>& old_index) {
  gather(position, old_index);
  gather(velocity, old_index);
  gather(angular_velocity, old_index);
  gather(force, old_index);
  gather(torque, old_index);
  gather(radius, old_index);
  gather(mass, old_index);
  gather(inverse_mass, old_index);
  gather(inverse_inertia, old_index);
  gather(material, old_index);
  gather(id, old_index);
}

void Particles::reserve(std::size_t n) {
  position.reserve(n);
  velocity.reserve(n);
  angular_velocity.reserve(n);
  force.reserve(n);
  torque.reserve(n);
  radius.reserve(n);
  mass.reserve(n);
  inverse_mass.reserve(n);
  inverse_inertia.reserve(n);
  material.reserve(n);
  id.reserve(n);
}

}  // namespace pb
