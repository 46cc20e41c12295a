// Scene file: checks of the whole particle set before anything runs. A particle larger than the
// domain, or two given particles overlapping past the engine's limit, would stop the run at its
// first step with a blow-up message about the time step; they are input errors instead.
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "io/scene_parts.hpp"

namespace pb::io::detail {

namespace {

// The separation of two centres, each periodic axis by its nearest image.
Vec3 separation(const Domain& d, const Vec3& a, const Vec3& b) {
  Vec3 r = b - a;
  for (int k = 0; k < 3; ++k) {
    if (!d.periodic[k]) continue;
    const double length = d.max[k] - d.min[k];
    r[k] -= length * std::round(r[k] / length);
  }
  return r;
}

// Integer cell of a point in a grid of `cell`-sized cubes anchored at the domain's min corner;
// along a periodic axis of `cells[k]` cells the index wraps (the last, partial cell joins the first).
std::array<long, 3> cell_of(const Domain& d, const Vec3& x, double cell, const std::array<long, 3>& cells) {
  std::array<long, 3> c{};
  for (int k = 0; k < 3; ++k) {
    c[k] = static_cast<long>(std::floor((x[k] - d.min[k]) / cell));
    if (d.periodic[k]) c[k] = ((c[k] % cells[k]) + cells[k]) % cells[k];
  }
  return c;
}

struct CellHash {
  std::size_t operator()(const std::array<long, 3>& c) const {
    return static_cast<std::size_t>(c[0] * 73856093L ^ c[1] * 19349663L ^ c[2] * 83492791L);
  }
};

}  // namespace

void check_particles_fit(const MapReader& root, const Domain& d, double largest_diameter) {
  for (int k = 0; k < 3; ++k) {
    if (d.periodic[k] || d.max[k] - d.min[k] >= largest_diameter) continue;
    throw InputError(root.map("domain").location("max"),
                     std::string("a domain at least one largest diameter (") + format_number(largest_diameter) +
                         " m) long along axis " + "xyz"[k],
                     format_number(d.max[k] - d.min[k]) + " m");
  }
}

void check_initial_overlaps(const MapReader& root, const Domain& d, const std::vector<SceneParticle>& particles,
                            double max_overlap_fraction) {
  if (particles.size() < 2) return;
  double largest = 0.0;
  for (const SceneParticle& p : particles) largest = std::max(largest, p.diameter);
  // Cells one largest diameter wide: a touching pair is in the same or a neighbouring cell.
  const double cell = largest;
  std::array<long, 3> cells{};
  for (int k = 0; k < 3; ++k) cells[k] = std::max(1L, static_cast<long>(std::floor((d.max[k] - d.min[k]) / cell)));
  std::unordered_map<std::array<long, 3>, std::vector<std::size_t>, CellHash> grid;
  for (std::size_t i = 0; i < particles.size(); ++i) grid[cell_of(d, particles[i].position, cell, cells)].push_back(i);
  const std::vector<MapReader> entries = root.maps("particles", true);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const std::array<long, 3> c = cell_of(d, particles[i].position, cell, cells);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          std::array<long, 3> n{c[0] + dx, c[1] + dy, c[2] + dz};
          for (int k = 0; k < 3; ++k)
            if (d.periodic[k]) n[k] = ((n[k] % cells[k]) + cells[k]) % cells[k];
          const auto found = grid.find(n);
          if (found == grid.end()) continue;
          for (std::size_t j : found->second) {
            if (j <= i) continue;
            const double ri = 0.5 * particles[i].diameter, rj = 0.5 * particles[j].diameter;
            const double overlap = ri + rj - separation(d, particles[i].position, particles[j].position).norm();
            if (!(overlap > max_overlap_fraction * std::min(ri, rj))) continue;
            throw InputError(entries[j].location("position"),
                             "a position not overlapping particles[" + std::to_string(i) + "] by more than " +
                                 "max_overlap_fraction = " + format_number(max_overlap_fraction) +
                                 " of the smaller radius (the run would stop at its first step)",
                             format_vec3(particles[j].position) + ", an overlap of " +
                                 format_number(std::round(100.0 * overlap / std::min(ri, rj))) +
                                 " % with particles[" + std::to_string(i) + "] at " +
                                 format_vec3(particles[i].position));
          }
        }
  }
}

}  // namespace pb::io::detail
