#pragma once
// Particles as a structure of arrays: one array per quantity, index = particle slot.
#include <cstdint>
#include <vector>

#include "types.hpp"

namespace pb {

struct Particles {
  std::vector<Vec3> position;          // m
  std::vector<Vec3> velocity;          // m/s
  std::vector<Vec3> angular_velocity;  // rad/s
  std::vector<Vec3> force;             // N, total on the particle at the last force evaluation
  std::vector<Vec3> torque;            // N m
  std::vector<double> radius;          // m
  std::vector<double> mass;            // kg
  std::vector<double> inverse_mass;
  std::vector<double> inverse_inertia;  // 1 / (2/5 m R^2)
  std::vector<int> material;
  std::vector<std::int64_t> id;  // stable across reordering and removal

  std::size_t size() const { return position.size(); }

  // Adds a sphere of the given diameter and density; returns its id.
  std::int64_t add(const Vec3& pos, double diameter, double density, int material_id,
                   const Vec3& vel = Vec3::Zero(), const Vec3& spin = Vec3::Zero());

  // Fixes the particle in slot i in place (LIGGGHTS `fix freeze`): zero velocity and spin, and
  // zero inverse mass and inertia, so no force, torque or gravity moves it. Its contacts still use
  // its real mass and radius. A glued layer of particles makes a rough wall.
  void fix(std::size_t i);
  bool is_fixed(std::size_t i) const { return inverse_mass[i] == 0.0; }

  // Keeps the particles old_index[k] at new slot k, in that order (drops the rest).
  void reorder(const std::vector<std::uint32_t>& old_index);

  void reserve(std::size_t n);

  std::int64_t next_id = 0;
};

}  // namespace pb
