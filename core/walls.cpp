#include "walls.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pb {

const char* to_string(WallShape shape) {
  switch (shape) {
    case WallShape::plane: return "plane";
    case WallShape::box: return "box";
    case WallShape::disk: return "disk";
    case WallShape::cylinder: return "cylinder";
  }
  return "?";
}

Vec3 WallMotion::displacement(double t) const {
  const double moving = std::clamp(t, start_time, stop_time) - start_time;
  return velocity * moving;
}

Vec3 WallMotion::velocity_at(double t) const {
  return (t >= start_time && t < stop_time) ? velocity : Vec3::Zero();
}

namespace {

WallProximity from_nearest(const Vec3& centre, const Vec3& nearest, const Vec3& fallback_normal) {
  const Vec3 d = centre - nearest;
  const double r = d.norm();
  if (r > 0.0) return {d / r, r};
  return {fallback_normal, 0.0};
}

WallProximity plane(const Wall& w, const Vec3& offset, const Vec3& c) {
  return {w.normal, (c - w.point - offset).dot(w.normal)};
}

WallProximity box(const Wall& w, const Vec3& offset, const Vec3& c) {
  // A rounded box is the Minkowski sum of a core box and a sphere of the fillet radius:
  // the nearest surface point lies along the line from the nearest core point.
  const Vec3 p = c - offset;
  const Vec3 core_min = w.box_min.array() + w.fillet_radius;
  const Vec3 core_max = w.box_max.array() - w.fillet_radius;
  const Vec3 q = p.cwiseMax(core_min).cwiseMin(core_max);
  const Vec3 d = p - q;
  const double r = d.norm();
  if (r > 0.0) return {d / r, r - w.fillet_radius};
  // Centre inside the core: report the deepest penetration through the nearest face.
  int axis = 0;
  double best = std::numeric_limits<double>::infinity();
  Vec3 n = Vec3::UnitZ();
  for (int a = 0; a < 3; ++a) {
    const double to_min = p[a] - w.box_min[a], to_max = w.box_max[a] - p[a];
    if (to_min < best) { best = to_min; axis = a; n = -Vec3::Unit(a); }
    if (to_max < best) { best = to_max; axis = a; n = Vec3::Unit(a); }
  }
  (void)axis;
  return {n, -best};
}

WallProximity disk(const Wall& w, const Vec3& offset, const Vec3& c) {
  const Vec3 rel = c - w.point - offset;
  const double h = rel.dot(w.normal);
  Vec3 in_plane = rel - h * w.normal;
  const double rho = in_plane.norm();
  if (rho > w.radius) in_plane *= w.radius / rho;
  const Vec3 fallback = h >= 0.0 ? w.normal : Vec3(-w.normal);
  return from_nearest(rel, in_plane, fallback);
}

WallProximity cylinder(const Wall& w, const Vec3& offset, const Vec3& c) {
  const Vec3 rel = c - w.point - offset;
  double s = rel.dot(w.normal);
  const Vec3 radial = rel - s * w.normal;
  const double rho = radial.norm();
  if (w.length > 0.0) s = std::clamp(s, 0.0, w.length);
  Vec3 dir;
  if (rho > 0.0) {
    dir = radial / rho;
  } else {  // on the axis: any radial direction is nearest
    dir = w.normal.unitOrthogonal();
  }
  const Vec3 nearest = s * w.normal + w.radius * dir;
  return from_nearest(rel, nearest, -dir);
}

}  // namespace

WallProximity wall_proximity(const Wall& wall, const Vec3& offset, const Vec3& centre) {
  switch (wall.shape) {
    case WallShape::plane: return plane(wall, offset, centre);
    case WallShape::box: return box(wall, offset, centre);
    case WallShape::disk: return disk(wall, offset, centre);
    case WallShape::cylinder: return cylinder(wall, offset, centre);
  }
  return {Vec3::UnitZ(), std::numeric_limits<double>::infinity()};
}

void validate_wall(const Wall& w) {
  const std::string who = "wall '" + w.name + "': ";
  if (w.shape != WallShape::box && std::abs(w.normal.norm() - 1.0) > 1e-9)
    throw std::invalid_argument(who + "normal must be a unit vector");
  if (w.shape == WallShape::box) {
    if ((w.box_max.array() <= w.box_min.array()).any())
      throw std::invalid_argument(who + "box max must exceed min on every axis");
    const double half = 0.5 * (w.box_max - w.box_min).minCoeff();
    if (w.fillet_radius < 0.0 || w.fillet_radius > half)
      throw std::invalid_argument(who + "fillet_radius must lie in [0, half the smallest side]");
  }
  if ((w.shape == WallShape::disk || w.shape == WallShape::cylinder) && !(w.radius > 0.0))
    throw std::invalid_argument(who + "radius must be positive");
  if (w.motion.stop_time < w.motion.start_time)
    throw std::invalid_argument(who + "motion stop_time is before start_time");
}

}  // namespace pb
