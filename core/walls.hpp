#pragma once
// Analytic walls. Each shape gives, for a particle centre, the nearest point of the wall surface as
// a unit normal (from the wall towards the centre) and a distance; contact when distance < R_i.
// Every wall may move with a prescribed velocity inside a time window (a blade).
#include <Eigen/Geometry>
#include <limits>
#include <string>

#include "types.hpp"

namespace pb {

enum class WallShape {
  plane,     // infinite plane through `point` with unit `normal`; particles live on the normal side
  box,       // solid axis-aligned box [box_min, box_max] with edges rounded by `fillet_radius`
  disk,      // thin circular plate: centre `point`, unit `normal`, `radius`; touched from both sides
  cylinder,  // lateral surface: axis through `point` along unit `normal`, `radius`, `length`
             // (length <= 0: infinite; otherwise the axis runs from point to point + length*normal)
};

const char* to_string(WallShape shape);

struct WallMotion {
  Vec3 velocity = Vec3::Zero();  // m/s while moving
  double start_time = 0.0;       // s
  double stop_time = std::numeric_limits<double>::infinity();

  Vec3 displacement(double t) const;
  Vec3 velocity_at(double t) const;
};

struct Wall {
  std::string name;
  WallShape shape = WallShape::plane;
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  Vec3 box_min = Vec3::Zero();
  Vec3 box_max = Vec3::Zero();
  double radius = 0.0;
  double length = 0.0;
  double fillet_radius = 0.0;
  int material = 0;
  WallMotion motion;
};

struct WallProximity {
  Vec3 normal;      // unit, from the wall surface towards the centre
  double distance;  // from the surface to the centre (negative: centre behind a plane or inside a box)
};

// Nearest-point geometry of `centre` to the wall displaced by `offset` (its motion so far).
WallProximity wall_proximity(const Wall& wall, const Vec3& offset, const Vec3& centre);

// Throws std::invalid_argument if the wall's shape parameters are inconsistent.
void validate_wall(const Wall& wall);

}  // namespace pb
