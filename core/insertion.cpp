#include "insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace pb {

std::vector<std::size_t> counts_from_fractions(std::size_t count,
                                               const std::vector<double>& fractions) {
  double total = 0.0;
  for (double f : fractions) {
    if (!(f >= 0.0)) throw std::invalid_argument("insertion: number fractions must be >= 0");
    total += f;
  }
  if (fractions.empty() || std::abs(total - 1.0) > 1e-6)
    throw std::invalid_argument("insertion: number fractions must sum to 1");
  std::vector<std::size_t> counts(fractions.size());
  std::vector<std::pair<double, std::size_t>> remainders;
  std::size_t assigned = 0;
  for (std::size_t k = 0; k < fractions.size(); ++k) {
    const double exact = fractions[k] * static_cast<double>(count);
    counts[k] = static_cast<std::size_t>(std::floor(exact));
    assigned += counts[k];
    remainders.push_back({exact - counts[k], k});
  }
  std::stable_sort(remainders.begin(), remainders.end(),
                   [](auto& a, auto& b) { return a.first > b.first; });
  for (std::size_t r = 0; assigned < count; ++r, ++assigned)
    ++counts[remainders[r % remainders.size()].second];
  return counts;
}

namespace {

// Uniform in [0, 1) from the top 53 bits: the same sequence on every platform for a seed.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Hash grid of placed spheres for overlap checks.
class SphereGrid {
 public:
  SphereGrid(double cell, const Domain& d) : cell_(cell), domain_(d) {}
  void add(const Vec3& x, double r) {
    spheres_.push_back({x, r});
    grid_[key(x)].push_back(spheres_.size() - 1);
  }
  // Checks the probe and, near a periodic boundary, its images across that boundary.
  bool overlaps(const Vec3& x, double r, double max_other_radius) const {
    const double reach_length = r + max_other_radius;
    std::vector<Vec3> probes{x};
    for (int a = 0; a < 3; ++a) {
      if (!domain_.periodic[a]) continue;
      const double L = domain_.max[a] - domain_.min[a];
      double shift = 0.0;
      if (x[a] - domain_.min[a] < reach_length) shift = L;
      else if (domain_.max[a] - x[a] < reach_length) shift = -L;
      if (shift == 0.0) continue;
      const std::size_t n = probes.size();
      for (std::size_t k = 0; k < n; ++k) {
        Vec3 p = probes[k];
        p[a] += shift;
        probes.push_back(p);
      }
    }
    for (const Vec3& p : probes)
      if (overlaps_near(p, r, reach_length)) return true;
    return false;
  }

 private:
  bool overlaps_near(const Vec3& x, double r, double reach_length) const {
    const int reach = static_cast<int>(std::ceil(reach_length / cell_));
    const auto c = coords(x);
    for (int dz = -reach; dz <= reach; ++dz)
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          auto it = grid_.find(pack(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == grid_.end()) continue;
          for (std::size_t k : it->second) {
            Vec3 d = x - spheres_[k].first;
            domain_.minimum_image(d);
            const double s = r + spheres_[k].second;
            if (d.squaredNorm() < s * s) return true;
          }
        }
    return false;
  }

  std::array<long, 3> coords(const Vec3& x) const {
    return {static_cast<long>(std::floor(x[0] / cell_)), static_cast<long>(std::floor(x[1] / cell_)),
            static_cast<long>(std::floor(x[2] / cell_))};
  }
  static long pack(long a, long b, long c) { return (a * 73856093L) ^ (b * 19349663L) ^ (c * 83492791L); }
  long key(const Vec3& x) const {
    const auto c = coords(x);
    return pack(c[0], c[1], c[2]);
  }
  double cell_;
  Domain domain_;
  std::vector<std::pair<Vec3, double>> spheres_;
  std::unordered_map<long, std::vector<std::size_t>> grid_;
};

}  // namespace

std::vector<InsertedSphere> random_insertion(const InsertionSpec& spec, const Domain& domain,
                                             const Particles& existing,
                                             const std::vector<Wall>& walls) {
  if (spec.diameters.size() != spec.number_fractions.size() || spec.diameters.empty())
    throw std::invalid_argument("insertion: diameters and number_fractions differ in length");
  const double d_max = *std::max_element(spec.diameters.begin(), spec.diameters.end());
  double existing_max = 0.0;
  for (double r : existing.radius) existing_max = std::max(existing_max, r);
  const double max_other = std::max(0.5 * d_max, existing_max);

  SphereGrid grid(std::max(d_max, 2.0 * existing_max), domain);
  for (std::size_t i = 0; i < existing.size(); ++i) grid.add(existing.position[i], existing.radius[i]);

  // Largest first: big spheres are the hard ones to fit.
  const auto counts = counts_from_fractions(spec.count, spec.number_fractions);
  std::vector<std::size_t> order(spec.diameters.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](auto a, auto b) { return spec.diameters[a] > spec.diameters[b]; });

  std::mt19937_64 rng(spec.seed);
  std::vector<InsertedSphere> out;
  out.reserve(spec.count);
  for (std::size_t k : order) {
    const double r = 0.5 * spec.diameters[k];
    const Vec3 lo = spec.region_min.array() + r, hi = spec.region_max.array() - r;
    if ((hi.array() < lo.array()).any())
      throw std::runtime_error("insertion: region is smaller than a sphere of diameter " +
                               std::to_string(spec.diameters[k]));
    for (std::size_t placed = 0; placed < counts[k]; ++placed) {
      bool ok = false;
      for (std::size_t attempt = 0; attempt < spec.attempts_per_particle && !ok; ++attempt) {
        Vec3 x;
        for (int a = 0; a < 3; ++a) x[a] = lo[a] + (hi[a] - lo[a]) * uniform01(rng);
        domain.wrap(x);
        if (grid.overlaps(x, r, max_other)) continue;
        bool hits_wall = false;
        for (const Wall& w : walls)
          if (wall_proximity(w, Vec3::Zero(), x).distance < r) { hits_wall = true; break; }
        if (hits_wall) continue;
        grid.add(x, r);
        out.push_back({x, spec.diameters[k]});
        ok = true;
      }
      if (!ok) {
        std::ostringstream msg;
        msg << "insertion: placed only " << out.size() << " of " << spec.count
            << " spheres; the region is too full for non-overlapping insertion (enlarge it)";
        throw std::runtime_error(msg.str());
      }
    }
  }
  return out;
}

}  // namespace pb
