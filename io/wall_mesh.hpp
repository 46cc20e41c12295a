#pragma once
// Triangle surfaces of the analytic walls, for viewing (ParaView via XDMF): a box as its 12
// triangles (the rounded edges drawn sharp), a plane as a square covering the domain, a disk and a
// cylinder as 48-sided polygons. Viewing only: the contact geometry stays analytic (core/walls).
#include <array>
#include <cstdint>
#include <vector>

#include "core/domain.hpp"
#include "core/walls.hpp"

namespace pb::io {

struct TriangleMesh {
  std::vector<Vec3> vertices;                        // m
  std::vector<std::array<std::int64_t, 3>> triangles;  // vertex indices
  std::vector<std::int64_t> wall;                    // per triangle: index of its wall
};

// The walls displaced by offsets[w] (their motion so far; empty: none). `domain` bounds the planes.
TriangleMesh wall_mesh(const std::vector<Wall>& walls, const std::vector<Vec3>& offsets, const Domain& domain);

}  // namespace pb::io
