#pragma once
// Random insertion of non-overlapping spheres in a box region, reproducible from a seed.
#include <cstdint>
#include <vector>

#include "domain.hpp"
#include "particles.hpp"
#include "walls.hpp"

namespace pb {

struct InsertionSpec {
  std::size_t count = 0;
  Vec3 region_min = Vec3::Zero();
  Vec3 region_max = Vec3::Zero();
  std::vector<double> diameters;         // m
  std::vector<double> number_fractions;  // sum to 1
  std::uint64_t seed = 1;
  int material = 0;
  Vec3 velocity = Vec3::Zero();
  std::size_t attempts_per_particle = 2000;
};

struct InsertedSphere {
  Vec3 position;
  double diameter;
};

// Exact counts per size from number fractions (largest remainder), summing to `count`.
std::vector<std::size_t> counts_from_fractions(std::size_t count,
                                               const std::vector<double>& fractions);

// Places spheres (largest first) so that none overlaps another, an existing particle or a wall
// (walls at their t = 0 position). Throws std::runtime_error if the region is too full.
std::vector<InsertedSphere> random_insertion(const InsertionSpec& spec, const Domain& domain,
                                             const Particles& existing,
                                             const std::vector<Wall>& walls);

}  // namespace pb
