#pragma once
// The simulation box: bounds and periodicity per axis.
#include <array>
#include <cmath>

#include "types.hpp"

namespace pb {

struct Domain {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Ones();
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const { return max - min; }

  // Shortest periodic image of a separation vector (valid while |d| < L/2 along periodic axes).
  void minimum_image(Vec3& d) const {
    if (!(periodic[0] || periodic[1] || periodic[2])) return;
    for (int a = 0; a < 3; ++a) {
      if (!periodic[a]) continue;
      const double L = max[a] - min[a];
      if (d[a] > 0.5 * L)
        d[a] -= L;
      else if (d[a] < -0.5 * L)
        d[a] += L;
    }
  }

  // Maps a position back into the box along periodic axes.
  void wrap(Vec3& x) const {
    for (int a = 0; a < 3; ++a) {
      if (!periodic[a]) continue;
      const double L = max[a] - min[a];
      if (x[a] >= min[a] && x[a] < max[a]) continue;
      x[a] -= L * std::floor((x[a] - min[a]) / L);
      if (x[a] >= max[a]) x[a] = min[a];  // rounding of a value just below min
    }
  }

  // True when x lies outside the box along a non-periodic axis.
  bool outside(const Vec3& x) const {
    for (int a = 0; a < 3; ++a)
      if (!periodic[a] && (x[a] < min[a] || x[a] > max[a])) return true;
    return false;
  }
};

}  // namespace pb
