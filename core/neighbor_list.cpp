#include "neighbor_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace pb {

std::array<int, 3> CellGrid::cell_coordinates(const Vec3& x) const {
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    const int k = static_cast<int>(std::floor((x[a] - origin[a]) / cell_size[a]));
    c[a] = std::clamp(k, 0, cells[a] - 1);
  }
  return c;
}

int CellGrid::cell_of(const Vec3& x) const {
  const std::array<int, 3> c = cell_coordinates(x);
  return (c[2] * cells[1] + c[1]) * cells[0] + c[0];
}

std::int64_t CellGrid::memory_order(const Vec3& x) const {
  const std::array<int, 3> c = cell_coordinates(x);
  std::int64_t key = 0;
  for (int a : axes_slowest_first) key = key * cells[a] + c[a];
  return key;
}

std::vector<std::uint8_t> pair_images(const std::vector<Vec3>& position, const Domain& domain,
                                      const std::vector<std::uint32_t>& pair_begin,
                                      const std::vector<std::uint32_t>& pair_partner) {
  std::vector<std::uint8_t> images(pair_partner.size());
  for (std::size_t i = 0; i + 1 < pair_begin.size(); ++i)
    for (std::uint32_t p = pair_begin[i]; p < pair_begin[i + 1]; ++p)
      images[p] = domain.image_code(position[i] - position[pair_partner[p]]);
  return images;
}

int short_periodic_axis(const Domain& domain, double largest_radius, double skin) {
  const double cell = neighbour_cell_size(largest_radius, skin);
  const Vec3 L = domain.length();
  for (int a = 0; a < 3; ++a)
    if (domain.periodic[a] && L[a] < 2.0 * cell) return a;
  return -1;
}

CellGrid make_cell_grid(const Domain& domain, double min_cell_size) {
  CellGrid g;
  g.origin = domain.min;
  const Vec3 L = domain.length();
  for (int a = 0; a < 3; ++a) {
    g.cells[a] = std::max(1, static_cast<int>(std::floor(L[a] / min_cell_size)));
  }
  // Bound the total cell count so that a huge, sparse domain cannot exhaust memory: larger cells
  // only add candidates, never lose a neighbour.
  constexpr double max_cells = 1 << 21;
  const double total = static_cast<double>(g.cells[0]) * g.cells[1] * g.cells[2];
  if (total > max_cells) {
    const double shrink = std::cbrt(total / max_cells);
    for (int a = 0; a < 3; ++a) g.cells[a] = std::max(1, static_cast<int>(g.cells[a] / shrink));
  }
  for (int a = 0; a < 3; ++a) g.cell_size[a] = L[a] / g.cells[a];
  // The axis with the most cells varies slowest in memory: a thin, long bed then keeps each
  // particle's neighbour cells within one short cross-section of the particle arrays.
  std::stable_sort(g.axes_slowest_first.begin(), g.axes_slowest_first.end(),
                   [&](int a, int b) { return g.cells[a] > g.cells[b]; });
  return g;
}

namespace {

// Distinct neighbour cells (including itself) of every cell, honouring periodicity.
std::vector<int> neighbour_offsets_for(const CellGrid& g, const Domain& d, int cell,
                                       std::vector<int>& scratch) {
  scratch.clear();
  const int cx = cell % g.cells[0], cy = (cell / g.cells[0]) % g.cells[1],
            cz = cell / (g.cells[0] * g.cells[1]);
  const int base[3] = {cx, cy, cz};
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int off[3] = {dx, dy, dz};
        int k[3];
        bool valid = true;
        for (int a = 0; a < 3; ++a) {
          k[a] = base[a] + off[a];
          if (k[a] < 0 || k[a] >= g.cells[a]) {
            if (!d.periodic[a]) { valid = false; break; }
            k[a] = (k[a] + g.cells[a]) % g.cells[a];
          }
        }
        if (!valid) continue;
        scratch.push_back((k[2] * g.cells[1] + k[1]) * g.cells[0] + k[0]);
      }
  std::sort(scratch.begin(), scratch.end());
  scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
  return scratch;
}

// Contiguous chunks of particles for the threads to take as they come free: the two cores of a
// VM need not run at the same speed, and an even split waits for the slower. The lists are the
// chunks' pieces in chunk order, so they depend neither on the chunking nor on the thread count.
struct Chunks {
  std::size_t n, size, count;
  std::size_t begin(std::size_t c) const { return c * size; }
  std::size_t end(std::size_t c) const { return std::min(n, (c + 1) * size); }
};

Chunks chunks_for(std::size_t n, int threads) {
  // About 16 chunks per thread (a few percent of imbalance at most), none under 64 particles.
  const std::size_t size = threads > 1 ? std::max<std::size_t>(64, n / (16 * threads)) : std::max<std::size_t>(1, n);
  return {n, size, (n + size - 1) / size};
}

// One list's pieces, in chunk order.
template <class Piece, class T>
void concatenate(const std::vector<Piece>& pieces, std::vector<T> Piece::*list, std::vector<T>& out) {
  std::size_t size = 0;
  for (const Piece& piece : pieces) size += (piece.*list).size();
  out.clear();
  out.reserve(size);
  for (const Piece& piece : pieces) out.insert(out.end(), (piece.*list).begin(), (piece.*list).end());
}

struct PairPiece {
  std::vector<std::uint32_t> partner;
  std::vector<Vec3> spring;
  std::vector<std::uint8_t> touching, image;
};

struct WallPiece {
  std::vector<std::uint16_t> id;
  std::vector<Vec3> spring;
  std::vector<std::uint8_t> touching;
};

// The first slot of cell items [begin, end) holding a particle above i: a cell's items rise with
// the index, so the pairs (i, j > i) never read the positions of the particles below i.
inline std::uint32_t first_above(const std::uint32_t* items, std::uint32_t begin,
                                 std::uint32_t end, std::size_t i) {
  while (end > begin && items[end - 1] > i) --end;
  return end;
}

// Counts per group (begin[g + 1]) into offsets (begin[g]).
void prefix_sum(std::vector<std::uint32_t>& begin) {
  for (std::size_t i = 0; i + 1 < begin.size(); ++i) begin[i + 1] += begin[i];
}

// Indices 0..count-1 grouped by key(index) < groups, by counting sort (index order kept inside a
// group): group g is items[begin[g]], ..., items[begin[g + 1] - 1].
template <class Key>
void group_by_key(std::size_t count, std::size_t groups, Key key, std::vector<std::uint32_t>& begin,
                  std::vector<std::uint32_t>& items) {
  begin.assign(groups + 1, 0);
  for (std::size_t k = 0; k < count; ++k) ++begin[key(k) + 1];
  prefix_sum(begin);
  items.resize(count);
  std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
  for (std::size_t k = 0; k < count; ++k) items[fill[key(k)]++] = static_cast<std::uint32_t>(k);
}

struct OldContact {
  std::uint32_t partner;
  double sign;
  Vec3 spring;
};

// Touching contacts of the old lists, regrouped by new lower index.
void collect_old_pairs(const ContactLists& old, const std::vector<std::int64_t>& old_to_new,
                       std::size_t n_new, std::vector<std::uint32_t>& begin,
                       std::vector<OldContact>& entries) {
  begin.assign(n_new + 1, 0);
  const std::size_t n_old = old.pair_begin.empty() ? 0 : old.pair_begin.size() - 1;
  auto visit = [&](auto&& fn) {
    for (std::size_t a = 0; a < n_old; ++a)
      for (std::uint32_t p = old.pair_begin[a]; p < old.pair_begin[a + 1]; ++p) {
        if (!old.pair_touching[p]) continue;
        const std::int64_t na = old_to_new[a], nb = old_to_new[old.pair_partner[p]];
        if (na < 0 || nb < 0) continue;
        fn(na, nb, p);
      }
  };
  visit([&](std::int64_t na, std::int64_t nb, std::uint32_t) { ++begin[std::min(na, nb) + 1]; });
  prefix_sum(begin);
  entries.resize(begin[n_new]);
  std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
  visit([&](std::int64_t na, std::int64_t nb, std::uint32_t p) {
    const bool same_order = na < nb;
    entries[fill[std::min(na, nb)]++] = {static_cast<std::uint32_t>(std::max(na, nb)),
                                        same_order ? 1.0 : -1.0, old.pair_spring[p]};
  });
}

// The tangential springs of the old lists' touching contacts, looked up by new pair (i, j > i).
// When every particle kept its slot (most rebuilds: no spatial sort, nothing removed), the old
// lists are already grouped by the new lower index and are read where they are; otherwise their
// touching contacts are regrouped first.
class OldSprings {
 public:
  OldSprings(const ContactLists& old, const std::vector<std::int64_t>& old_to_new, std::size_t n_new)
      : old_(old), in_place_(kept_slots(old, old_to_new, n_new)) {
    if (!in_place_) collect_old_pairs(old, old_to_new, n_new, begin_, entries_);
  }

  // The spring of pair (i, j) seen from i, if it was touching; nullopt otherwise.
  std::optional<Vec3> find(std::size_t i, std::uint32_t j) const {
    if (in_place_) {
      for (std::uint32_t p = old_.pair_begin[i]; p < old_.pair_begin[i + 1]; ++p)
        if (old_.pair_partner[p] == j)
          return old_.pair_touching[p] ? std::optional<Vec3>(old_.pair_spring[p]) : std::nullopt;
      return std::nullopt;
    }
    for (std::uint32_t e = begin_[i]; e < begin_[i + 1]; ++e)
      if (entries_[e].partner == j) return Vec3(entries_[e].sign * entries_[e].spring);
    return std::nullopt;
  }

 private:
  static bool kept_slots(const ContactLists& old, const std::vector<std::int64_t>& old_to_new,
                         std::size_t n_new) {
    if (old.pair_begin.size() != n_new + 1 || old_to_new.size() != n_new) return false;
    for (std::size_t a = 0; a < n_new; ++a)
      if (old_to_new[a] != static_cast<std::int64_t>(a)) return false;
    return true;
  }

  const ContactLists& old_;
  bool in_place_;
  std::vector<std::uint32_t> begin_;
  std::vector<OldContact> entries_;
};

// Particles binned into cells (group_by_key: index order inside a cell).
struct CellBins {
  std::vector<int> cell_of;                     // per particle
  std::vector<std::uint32_t> begin, items;      // items of cell c: [begin[c], begin[c + 1])
};

CellBins bin_particles(const Particles& P, const CellGrid& grid) {
  CellBins bins;
  bins.cell_of.resize(P.size());
  for (std::size_t i = 0; i < P.size(); ++i) bins.cell_of[i] = grid.cell_of(P.position[i]);
  group_by_key(P.size(), grid.count(), [&](std::size_t i) { return bins.cell_of[i]; }, bins.begin,
               bins.items);
  return bins;
}

// The pairs (i, j > i) within the cutoff plus skin of chunk `chunk`, each with its periodic
// image, its spring and whether it touched (carried from the old lists); counts in pair_begin[i + 1].
void find_chunk_pairs(const Particles& P, const Domain& domain, const CellGrid& grid,
                      const CellBins& bins, double skin, const OldSprings& old_springs,
                      const Chunks& chunks, std::size_t chunk, PairPiece& piece,
                      std::vector<std::uint32_t>& pair_begin) {
  const auto image_shift = domain.image_shifts();
  std::vector<int> neighbour_cells;
  std::vector<std::pair<std::uint32_t, std::uint8_t>> found;  // partner, image
  int cell_of_neighbours = -1;  // particles are sorted by cell: consecutive ones share it
  const Vec3* position = P.position.data();
  const double* radius = P.radius.data();
  const std::uint32_t* items = bins.items.data();
  for (std::size_t i = chunks.begin(chunk); i < chunks.end(chunk); ++i) {
    found.clear();
    const Vec3 x_i = position[i];
    const double r_i = radius[i];
    if (bins.cell_of[i] != cell_of_neighbours) {
      neighbour_offsets_for(grid, domain, bins.cell_of[i], neighbour_cells);
      cell_of_neighbours = bins.cell_of[i];
    }
    for (int c : neighbour_cells) {
      // Read once: the pushes below could, as far as the compiler knows, change them.
      const std::uint32_t stop = bins.begin[c + 1];
      for (std::uint32_t k = first_above(items, bins.begin[c], stop, i); k < stop; ++k) {
        const std::uint32_t j = items[k];
        const Vec3 d_raw = x_i - position[j];
        const std::uint8_t image = domain.image_code(d_raw);
        const Vec3 d = d_raw + image_shift[image];  // the minimum image
        const double cut = r_i + radius[j] + skin;
        if (d.squaredNorm() < cut * cut) found.push_back({j, image});
      }
    }
    std::sort(found.begin(), found.end());
    pair_begin[i + 1] = static_cast<std::uint32_t>(found.size());
    for (const auto& [j, image] : found) {
      const std::optional<Vec3> spring = old_springs.find(i, j);
      piece.partner.push_back(j);
      piece.spring.push_back(spring.value_or(Vec3::Zero()));
      piece.touching.push_back(spring.has_value());
      piece.image.push_back(image);
    }
  }
}

// Reverse incidence: the pairs where each particle is the partner, in increasing pair index.
void build_reverse_incidence(ContactLists& out, std::size_t n) {
  group_by_key(out.pair_partner.size(), n, [&](std::size_t p) { return out.pair_partner[p]; },
               out.reverse_begin, out.reverse_pair);
}

// The wall candidates of chunk `chunk`, with the history of touching wall contacts carried over
// (new_to_old: each particle's old slot, -1 if new); counts in wall_begin[i + 1].
void find_chunk_wall_candidates(const Particles& P, const std::vector<Wall>& walls,
                                const std::vector<Vec3>& wall_offsets, double skin,
                                const ContactLists& old, const std::vector<std::int64_t>& new_to_old,
                                const Chunks& chunks, std::size_t chunk, WallPiece& piece,
                                std::vector<std::uint32_t>& wall_begin) {
  for (std::size_t i = chunks.begin(chunk); i < chunks.end(chunk); ++i) {
    std::uint32_t count = 0;
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const WallProximity prox = wall_proximity(walls[w], wall_offsets[w], P.position[i]);
      if (!(prox.distance < P.radius[i] + skin)) continue;
      Vec3 spring = Vec3::Zero();
      std::uint8_t was_touching = 0;
      const std::int64_t a = new_to_old[i];
      if (a >= 0 && !old.wall_begin.empty())
        for (std::uint32_t e = old.wall_begin[a]; e < old.wall_begin[a + 1]; ++e)
          if (old.wall_id[e] == w && old.wall_touching[e]) {
            spring = old.wall_spring[e];
            was_touching = 1;
            break;
          }
      piece.id.push_back(static_cast<std::uint16_t>(w));
      piece.spring.push_back(spring);
      piece.touching.push_back(was_touching);
      ++count;
    }
    wall_begin[i + 1] = count;
  }
}

}  // namespace

void build_contact_lists(const Particles& P, const Domain& domain, const CellGrid& grid,
                         const std::vector<Wall>& walls, const std::vector<Vec3>& wall_offsets,
                         double skin, const ContactLists& old,
                         const std::vector<std::int64_t>& old_to_new, ContactLists& out,
                         int threads) {
  const std::size_t n = P.size();
  const CellBins bins = bin_particles(P, grid);
  const OldSprings old_springs(old, old_to_new, n);
  const Chunks chunks = chunks_for(n, threads);

  std::vector<PairPiece> pair_pieces(chunks.count);
  out.pair_begin.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::size_t chunk = 0; chunk < chunks.count; ++chunk)
    find_chunk_pairs(P, domain, grid, bins, skin, old_springs, chunks, chunk, pair_pieces[chunk],
                     out.pair_begin);
  prefix_sum(out.pair_begin);
  concatenate(pair_pieces, &PairPiece::partner, out.pair_partner);
  concatenate(pair_pieces, &PairPiece::spring, out.pair_spring);
  concatenate(pair_pieces, &PairPiece::touching, out.pair_touching);
  concatenate(pair_pieces, &PairPiece::image, out.pair_image);
  out.pair_reaction_slot.assign(out.pair_partner.size(), ContactLists::no_reaction);
  build_reverse_incidence(out, n);

  std::vector<std::int64_t> new_to_old(n, -1);
  for (std::size_t a = 0; a < old_to_new.size(); ++a)
    if (old_to_new[a] >= 0) new_to_old[old_to_new[a]] = static_cast<std::int64_t>(a);
  std::vector<WallPiece> wall_pieces(chunks.count);
  out.wall_begin.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::size_t chunk = 0; chunk < chunks.count; ++chunk)
    find_chunk_wall_candidates(P, walls, wall_offsets, skin, old, new_to_old, chunks, chunk,
                               wall_pieces[chunk], out.wall_begin);
  prefix_sum(out.wall_begin);
  concatenate(wall_pieces, &WallPiece::id, out.wall_id);
  concatenate(wall_pieces, &WallPiece::spring, out.wall_spring);
  concatenate(wall_pieces, &WallPiece::touching, out.wall_touching);
}

}  // namespace pb
