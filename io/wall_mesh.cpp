#include "io/wall_mesh.hpp"

#include <cmath>
#include <numbers>

namespace pb::io {

namespace {

constexpr int polygon_sides = 48;

// Two unit vectors completing n to an orthonormal frame.
void frame_of(const Vec3& n, Vec3& a, Vec3& b) {
  a = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
  b = n.cross(a);
}

void add_box(TriangleMesh& m, const Vec3& lo, const Vec3& hi, std::int64_t w) {
  const std::int64_t v0 = static_cast<std::int64_t>(m.vertices.size());
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  // Faces as corner quads (bit patterns of the 8 corners), each split into two triangles.
  static const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({v0 + f[0], v0 + f[1], v0 + f[2]});
    m.triangles.push_back({v0 + f[0], v0 + f[2], v0 + f[3]});
    m.wall.insert(m.wall.end(), 2, w);
  }
}

void add_fan(TriangleMesh& m, const Vec3& centre, const Vec3& n, double radius, std::int64_t w) {
  Vec3 a, b;
  frame_of(n, a, b);
  const std::int64_t c = static_cast<std::int64_t>(m.vertices.size());
  m.vertices.push_back(centre);
  for (int k = 0; k < polygon_sides; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / polygon_sides;
    m.vertices.push_back(centre + radius * (std::cos(phi) * a + std::sin(phi) * b));
  }
  for (int k = 0; k < polygon_sides; ++k) {
    m.triangles.push_back({c, c + 1 + k, c + 1 + (k + 1) % polygon_sides});
    m.wall.push_back(w);
  }
}

void add_tube(TriangleMesh& m, const Vec3& start, const Vec3& axis, double radius, double length, std::int64_t w) {
  Vec3 a, b;
  frame_of(axis, a, b);
  const std::int64_t v0 = static_cast<std::int64_t>(m.vertices.size());
  for (int end = 0; end < 2; ++end)
    for (int k = 0; k < polygon_sides; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / polygon_sides;
      m.vertices.push_back(start + end * length * axis + radius * (std::cos(phi) * a + std::sin(phi) * b));
    }
  for (int k = 0; k < polygon_sides; ++k) {
    const std::int64_t i = v0 + k, j = v0 + (k + 1) % polygon_sides;
    m.triangles.push_back({i, j, j + polygon_sides});
    m.triangles.push_back({i, j + polygon_sides, i + polygon_sides});
    m.wall.insert(m.wall.end(), 2, w);
  }
}

}  // namespace

TriangleMesh wall_mesh(const std::vector<Wall>& walls, const std::vector<Vec3>& offsets, const Domain& domain) {
  TriangleMesh m;
  const Vec3 centre = 0.5 * (domain.min + domain.max);
  const double extent = (domain.max - domain.min).norm();
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Wall& wall = walls[w];
    const Vec3 offset = w < offsets.size() ? offsets[w] : Vec3::Zero();
    const auto id = static_cast<std::int64_t>(w);
    switch (wall.shape) {
      case WallShape::box:
        add_box(m, wall.box_min + offset, wall.box_max + offset, id);
        break;
      case WallShape::plane: {
        // A square of the domain's diagonal, centred where the domain's centre projects on it.
        const Vec3 p = wall.point + offset;
        const Vec3 foot = centre - (centre - p).dot(wall.normal) * wall.normal;
        Vec3 a, b;
        frame_of(wall.normal, a, b);
        const std::int64_t v0 = static_cast<std::int64_t>(m.vertices.size());
        for (const auto& [s, t] : {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}})
          m.vertices.push_back(foot + 0.5 * extent * (s * a + t * b));
        m.triangles.push_back({v0, v0 + 1, v0 + 2});
        m.triangles.push_back({v0, v0 + 2, v0 + 3});
        m.wall.insert(m.wall.end(), 2, id);
        break;
      }
      case WallShape::disk:
        add_fan(m, wall.point + offset, wall.normal, wall.radius, id);
        break;
      case WallShape::cylinder: {
        const double length = wall.length > 0.0 ? wall.length : extent;
        const Vec3 start = wall.point + offset - (wall.length > 0.0 ? 0.0 : 0.5 * extent) * wall.normal;
        add_tube(m, start, wall.normal, wall.radius, length, id);
        break;
      }
    }
  }
  return m;
}

}  // namespace pb::io
