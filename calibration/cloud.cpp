#include "calibration/cloud.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace pb::calibration {

double AxisymmetricRegion::volume() const {
  const double base = std::numbers::pi * radius * radius;
  return shape == Shape::cylinder ? base * height : base * height / 3.0;
}

double AxisymmetricRegion::top(double rho) const {
  if (rho > radius) return 0.0;
  return shape == Shape::cylinder ? height : height * (1.0 - rho / radius);
}

namespace {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform cell grid over the region's bounding box, each cell a list of sphere indices.
class Grid {
 public:
  Grid(const Vec3& lo, const Vec3& hi, double cell) : lo_(lo), cell_(cell) {
    for (int a = 0; a < 3; ++a) n_[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / cell)));
    cells_.resize(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2]);
  }
  void add(const Vec3& x, double r) {
    spheres_.push_back({x, r});
    cells_[index(coords(x))].push_back(spheres_.size() - 1);
  }
  bool overlaps(const Vec3& x, double r) const {
    const auto c = coords(x);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::array<int, 3> q{c[0] + dx, c[1] + dy, c[2] + dz};
          if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= n_[0] || q[1] >= n_[1] || q[2] >= n_[2]) continue;
          for (std::size_t k : cells_[index(q)]) {
            const double s = r + spheres_[k].second;
            if ((x - spheres_[k].first).squaredNorm() < s * s) return true;
          }
        }
    return false;
  }

 private:
  std::array<int, 3> coords(const Vec3& x) const {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor((x[a] - lo_[a]) / cell_)), 0, n_[a] - 1);
    return c;
  }
  std::size_t index(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
  }
  Vec3 lo_;
  double cell_;
  std::array<int, 3> n_{1, 1, 1};
  std::vector<std::vector<std::size_t>> cells_;
  std::vector<std::pair<Vec3, double>> spheres_;
};

}  // namespace

std::vector<InsertedSphere> axisymmetric_cloud(const AxisymmetricRegion& g, std::size_t count,
                                               const std::vector<double>& diameters,
                                               const std::vector<double>& fractions,
                                               std::uint64_t seed, std::size_t attempts) {
  if (diameters.empty() || diameters.size() != fractions.size())
    throw std::invalid_argument("cloud: diameters and number_fractions differ in length");
  if (!(g.radius > 0.0) || !(g.height > 0.0)) throw std::invalid_argument("cloud: empty region");
  const double d_max = *std::max_element(diameters.begin(), diameters.end());
  const Vec3 lo(g.axis.x() - g.radius, g.axis.y() - g.radius, g.bottom);
  const Vec3 hi(g.axis.x() + g.radius, g.axis.y() + g.radius, g.bottom + g.height + d_max);
  Grid grid(lo, hi, d_max);

  const auto counts = counts_from_fractions(count, fractions);
  std::vector<std::size_t> order(diameters.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return diameters[a] > diameters[b]; });

  std::mt19937_64 rng(seed);
  std::vector<InsertedSphere> out;
  out.reserve(count);
  for (std::size_t k : order) {
    const double r = 0.5 * diameters[k];
    for (std::size_t placed = 0; placed < counts[k]; ++placed) {
      bool ok = false;
      for (std::size_t attempt = 0; attempt < attempts && !ok; ++attempt) {
        // Uniform in the bounding cylinder, rejected outside the region.
        const double u = uniform01(rng), phi = 2.0 * std::numbers::pi * uniform01(rng), w = uniform01(rng);
        const double rho = g.radius * std::sqrt(u);
        const Vec3 x(g.axis.x() + rho * std::cos(phi), g.axis.y() + rho * std::sin(phi),
                     g.bottom + r + w * std::max(0.0, g.height - r));
        if (x.z() > g.bottom + g.top(rho)) continue;
        if (grid.overlaps(x, r)) continue;
        grid.add(x, r);
        out.push_back({x, diameters[k]});
        ok = true;
      }
      if (!ok) {
        std::ostringstream msg;
        msg << "cloud: placed only " << out.size() << " of " << count
            << " spheres; the cloud is too dense for non-overlapping insertion (lower cloud.packing)";
        throw std::runtime_error(msg.str());
      }
    }
  }
  return out;
}

}  // namespace pb::calibration
