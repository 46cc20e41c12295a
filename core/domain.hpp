#pragma once
// The simulation box: bounds and periodicity per axis.
#include <array>
#include <cmath>
#include <cstdint>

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

  // The image minimum_image picks for d, as a code: per axis 0 (none), 1 (d - L) or 2 (d + L),
  // axis a weighted 3^a. Positions are wrapped only when the lists are rebuilt, so a list
  // candidate keeps its image until then and the force pass adds image_shifts()[code] to
  // x_i - x_j instead of testing each axis (the same IEEE result: d - L == d + (-L)).
  std::uint8_t image_code(const Vec3& d) const {
    int code = 0;
    for (int a = 0, weight = 1; a < 3; ++a, weight *= 3) {
      if (!periodic[a]) continue;
      const double L = max[a] - min[a];
      if (d[a] > 0.5 * L)
        code += weight;
      else if (d[a] < -0.5 * L)
        code += 2 * weight;
    }
    return static_cast<std::uint8_t>(code);
  }

  static constexpr int image_codes = 27;
  std::array<Vec3, image_codes> image_shifts() const {
    std::array<Vec3, image_codes> shifts;
    for (int code = 0; code < image_codes; ++code)
      for (int a = 0, rest = code; a < 3; ++a, rest /= 3) {
        const double L = max[a] - min[a];
        shifts[code][a] = rest % 3 == 1 ? -L : rest % 3 == 2 ? L : 0.0;
      }
    return shifts;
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
