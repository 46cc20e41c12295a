#pragma once
// Loose, non-overlapping clouds of the powder's distribution in an axisymmetric region above a
// base (the repose pile's cloud), reproducible from a seed.
#include <cstdint>
#include <vector>

#include "core/insertion.hpp"
#include "core/types.hpp"

namespace pb::calibration {

// Region: centres with rho = |(x, y) - axis| <= radius and bottom + r <= z <= bottom + top(rho),
// top(rho) = height for a cylinder, height (1 - rho / radius) for a cone.
struct AxisymmetricRegion {
  enum class Shape { cylinder, cone } shape = Shape::cone;
  Vec3 axis = Vec3::Zero();  // x, y of the axis
  double bottom = 0.0;       // m
  double radius = 0.0;       // m
  double height = 0.0;       // m
  double volume() const;     // of the region
  double top(double rho) const;
};

// Random sequential addition, largest spheres first, exact counts from the fractions; none
// overlaps another. Throws std::runtime_error (with the count reached) if the region is too full.
std::vector<InsertedSphere> axisymmetric_cloud(const AxisymmetricRegion& region, std::size_t count,
                                               const std::vector<double>& diameters,
                                               const std::vector<double>& number_fractions,
                                               std::uint64_t seed,
                                               std::size_t attempts_per_particle = 20000);

}  // namespace pb::calibration
