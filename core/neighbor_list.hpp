#pragma once
// Verlet neighbour lists built from a cell list, with the per-contact state stored beside them.
// The pair list is a half list grouped by the lower particle index; its tangential springs
// survive rebuilds (matched by particle, sign-corrected if the pair's order flips) and are dropped
// when a contact opens. Particle-wall candidates are a second list grouped by particle.
#include <array>
#include <cstdint>
#include <vector>

#include "domain.hpp"
#include "particles.hpp"
#include "walls.hpp"

namespace pb {

struct ContactLists {
  // Pairs (i, partner) with i < partner, for i in [pair_begin[i], pair_begin[i+1]).
  std::vector<std::uint32_t> pair_begin;
  std::vector<std::uint32_t> pair_partner;
  std::vector<Vec3> pair_spring;            // tangential history xi of i relative to partner
  std::vector<std::uint8_t> pair_touching;  // in contact at the last force evaluation
  std::vector<std::uint8_t> pair_image;     // Domain::image_code of x_i - x_partner at the build
  // For a touching pair whose partner lies in a higher thread range of pass 1 (contact_forces.cpp):
  // where pass 1 stored its reaction this step in its range's buffer. Pass 1 writes it for every
  // such pair before pass 2 reads it; other pairs leave it stale (no_reaction after a rebuild).
  static constexpr std::uint32_t no_reaction = 0xffffffffu;
  std::vector<std::uint32_t> pair_reaction_slot;
  // For each particle, the pairs where it is the partner, in increasing pair order.
  std::vector<std::uint32_t> reverse_begin;
  std::vector<std::uint32_t> reverse_pair;
  // Particle-wall candidates grouped by particle.
  std::vector<std::uint32_t> wall_begin;
  std::vector<std::uint16_t> wall_id;
  std::vector<Vec3> wall_spring;
  std::vector<std::uint8_t> wall_touching;

  std::size_t pair_count() const { return pair_partner.size(); }
};

struct CellGrid {
  Vec3 origin;
  Vec3 cell_size;
  std::array<int, 3> cells{1, 1, 1};
  // The axes in the order of rebuild's spatial sort key, slowest first (make_cell_grid).
  std::array<int, 3> axes_slowest_first{0, 1, 2};
  // Cell indices of x per axis, clamped to the grid.
  std::array<int, 3> cell_coordinates(const Vec3& x) const;
  int cell_of(const Vec3& x) const;
  // Key of the cell of x in the order particles are kept in memory (see rebuild's spatial sort).
  std::int64_t memory_order(const Vec3& x) const;
  int count() const { return cells[0] * cells[1] * cells[2]; }
};

// The skin used when none is given: 0.2 of the smallest diameter.
inline double default_skin(double smallest_radius) { return 0.4 * smallest_radius; }

// Neighbour cell edge: the largest pair cutoff, 2 R_max + skin.
inline double neighbour_cell_size(double largest_radius, double skin) { return 2.0 * largest_radius + skin; }

// The shortest periodic length the lists support (minimum image needs L >= 2 cells); 0 if fine.
// Returns the axis (0..2) that is too short, or -1.
int short_periodic_axis(const Domain& domain, double largest_radius, double skin);

// Grid covering the domain with cells no smaller than min_cell_size.
CellGrid make_cell_grid(const Domain& domain, double min_cell_size);

// The pair images of lists built on `position` (the positions at the build).
std::vector<std::uint8_t> pair_images(const std::vector<Vec3>& position, const Domain& domain,
                                      const std::vector<std::uint32_t>& pair_begin,
                                      const std::vector<std::uint32_t>& pair_partner);

// Builds new lists for `particles` (already wrapped, filtered and ordered). `old_to_new` maps each
// old particle slot to its new slot or -1 if removed; history of touching contacts in `old` moves
// to the new lists. `wall_offsets` are the walls' displacements at this time.
void build_contact_lists(const Particles& particles, const Domain& domain, const CellGrid& grid,
                         const std::vector<Wall>& walls, const std::vector<Vec3>& wall_offsets,
                         double skin, const ContactLists& old,
                         const std::vector<std::int64_t>& old_to_new, ContactLists& out,
                         int threads);

}  // namespace pb
