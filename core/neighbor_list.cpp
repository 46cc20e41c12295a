#include "neighbor_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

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

// The threads' pieces of a list, in thread order (so the list does not depend on the count).
template <class T>
void concatenate(const std::vector<std::vector<T>>& pieces, std::vector<T>& out) {
  std::size_t size = 0;
  for (const auto& piece : pieces) size += piece.size();
  out.clear();
  out.reserve(size);
  for (const auto& piece : pieces) out.insert(out.end(), piece.begin(), piece.end());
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
  for (std::size_t i = 0; i < n_new; ++i) begin[i + 1] += begin[i];
  entries.resize(begin[n_new]);
  std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
  visit([&](std::int64_t na, std::int64_t nb, std::uint32_t p) {
    const bool same_order = na < nb;
    entries[fill[std::min(na, nb)]++] = {static_cast<std::uint32_t>(std::max(na, nb)),
                                        same_order ? 1.0 : -1.0, old.pair_spring[p]};
  });
}

}  // namespace

void build_contact_lists(const Particles& P, const Domain& domain, const CellGrid& grid,
                         const std::vector<Wall>& walls, const std::vector<Vec3>& wall_offsets,
                         double skin, const ContactLists& old,
                         const std::vector<std::int64_t>& old_to_new, ContactLists& out,
                         int threads) {
  const std::size_t n = P.size();
  // Bin particles into cells (counting sort keeps index order inside a cell).
  const int n_cells = grid.count();
  std::vector<int> cell_of(n);
  std::vector<std::uint32_t> cell_begin(n_cells + 1, 0), cell_items(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of[i] = grid.cell_of(P.position[i]);
    ++cell_begin[cell_of[i] + 1];
  }
  for (int c = 0; c < n_cells; ++c) cell_begin[c + 1] += cell_begin[c];
  {
    std::vector<std::uint32_t> fill(cell_begin.begin(), cell_begin.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_items[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }

  std::vector<std::uint32_t> old_begin;
  std::vector<OldContact> old_entries;
  collect_old_pairs(old, old_to_new, n, old_begin, old_entries);

  // Each thread builds the pairs of a contiguous range of first particles; the concatenation
  // is independent of the thread count.
  std::vector<std::vector<std::uint32_t>> partners(threads);
  std::vector<std::vector<Vec3>> springs(threads);
  std::vector<std::vector<std::uint8_t>> touching(threads), images(threads);
  const auto image_shift = domain.image_shifts();
  out.pair_begin.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    // Split by the team the runtime gave, which may be smaller than asked.
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const std::size_t lo = n * t / team, hi = n * (t + 1) / team;
    std::vector<int> neighbour_cells;
    std::vector<std::pair<std::uint32_t, std::uint8_t>> found;  // partner, image
    auto& my_partners = partners[t];
    auto& my_springs = springs[t];
    auto& my_touching = touching[t];
    int cell_of_neighbours = -1;  // particles are sorted by cell: consecutive ones share it
    for (std::size_t i = lo; i < hi; ++i) {
      found.clear();
      if (cell_of[i] != cell_of_neighbours) {
        neighbour_offsets_for(grid, domain, cell_of[i], neighbour_cells);
        cell_of_neighbours = cell_of[i];
      }
      for (int c : neighbour_cells)
        for (std::uint32_t k = cell_begin[c]; k < cell_begin[c + 1]; ++k) {
          const std::uint32_t j = cell_items[k];
          if (j <= i) continue;
          const Vec3 d_raw = P.position[i] - P.position[j];
          const std::uint8_t image = domain.image_code(d_raw);
          const Vec3 d = d_raw + image_shift[image];  // the minimum image
          const double cut = P.radius[i] + P.radius[j] + skin;
          if (d.squaredNorm() < cut * cut) found.push_back({j, image});
        }
      std::sort(found.begin(), found.end());
      out.pair_begin[i + 1] = static_cast<std::uint32_t>(found.size());
      for (const auto& [j, image] : found) {
        Vec3 spring = Vec3::Zero();
        std::uint8_t was_touching = 0;
        for (std::uint32_t e = old_begin[i]; e < old_begin[i + 1]; ++e)
          if (old_entries[e].partner == j) {
            spring = old_entries[e].sign * old_entries[e].spring;
            was_touching = 1;
            break;
          }
        my_partners.push_back(j);
        my_springs.push_back(spring);
        my_touching.push_back(was_touching);
        images[t].push_back(image);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) out.pair_begin[i + 1] += out.pair_begin[i];
  const std::size_t n_pairs = out.pair_begin[n];
  concatenate(partners, out.pair_partner);
  concatenate(springs, out.pair_spring);
  concatenate(touching, out.pair_touching);
  concatenate(images, out.pair_image);
  out.pair_reaction_slot.assign(n_pairs, ContactLists::no_reaction);

  // Reverse incidence: pairs where each particle is the partner, in increasing pair index.
  out.reverse_begin.assign(n + 1, 0);
  for (std::size_t p = 0; p < n_pairs; ++p) ++out.reverse_begin[out.pair_partner[p] + 1];
  for (std::size_t i = 0; i < n; ++i) out.reverse_begin[i + 1] += out.reverse_begin[i];
  out.reverse_pair.resize(n_pairs);
  {
    std::vector<std::uint32_t> fill(out.reverse_begin.begin(), out.reverse_begin.end() - 1);
    for (std::size_t p = 0; p < n_pairs; ++p)
      out.reverse_pair[fill[out.pair_partner[p]]++] = static_cast<std::uint32_t>(p);
  }

  // Wall candidates, with the history of touching wall contacts carried over.
  std::vector<std::int64_t> new_to_old(n, -1);
  for (std::size_t a = 0; a < old_to_new.size(); ++a)
    if (old_to_new[a] >= 0) new_to_old[old_to_new[a]] = static_cast<std::int64_t>(a);
  // Each thread finds the candidates of a contiguous range of particles, as for the pairs.
  std::vector<std::vector<std::uint16_t>> wall_ids(threads);
  std::vector<std::vector<Vec3>> wall_springs(threads);
  std::vector<std::vector<std::uint8_t>> wall_touching(threads);
  out.wall_begin.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    // Split by the team the runtime gave, which may be smaller than asked.
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const std::size_t lo = n * t / team, hi = n * (t + 1) / team;
    for (std::size_t i = lo; i < hi; ++i) {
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
        wall_ids[t].push_back(static_cast<std::uint16_t>(w));
        wall_springs[t].push_back(spring);
        wall_touching[t].push_back(was_touching);
        ++count;
      }
      out.wall_begin[i + 1] = count;
    }
  }
  for (std::size_t i = 0; i < n; ++i) out.wall_begin[i + 1] += out.wall_begin[i];
  concatenate(wall_ids, out.wall_id);
  concatenate(wall_springs, out.wall_spring);
  concatenate(wall_touching, out.wall_touching);
}

}  // namespace pb
