#include "powder/repose_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace pb::powder {

namespace {

constexpr double degree = std::numbers::pi / 180.0;
const double nan = std::numeric_limits<double>::quiet_NaN();

// Mean of the non-NaN samples in [lo, hi] (indices clamped); NaN if none.
double window_mean(const std::vector<double>& h, long lo, long hi) {
  lo = std::max(lo, 0L);
  hi = std::min(hi, static_cast<long>(h.size()) - 1);
  double sum = 0.0;
  int n = 0;
  for (long k = lo; k <= hi; ++k)
    if (!std::isnan(h[k])) { sum += h[k]; ++n; }
  return n > 0 ? sum / n : nan;
}

DirectionAngle one_direction(const std::vector<Vec3>& x, const std::vector<double>& r,
                             const ReposeExtractorOptions& o, double azimuth, double resolution,
                             double window, double strip, double min_span) {
  DirectionAngle out;
  out.azimuth_deg = azimuth / degree;
  const double ux = std::cos(azimuth), uy = std::sin(azimuth);
  const double cos_sector = std::cos(o.sector_half_angle_deg * degree);
  // Circles (rho, z, r) of the particles in the sector.
  struct Circle { double rho, z, r; };
  std::vector<Circle> circles;
  double rho_max = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i].x() - o.axis.x(), dy = x[i].y() - o.axis.y();
    const double rho = std::hypot(dx, dy);
    const double along = dx * ux + dy * uy, across = -dx * uy + dy * ux;
    const bool in_sector = o.sector_half_angle_deg > 0.0 && rho > 0.0 && along >= cos_sector * rho;
    const bool in_strip = along >= 0.0 && std::abs(across) <= strip;
    if (!in_sector && !in_strip) continue;
    circles.push_back({rho, x[i].z(), r[i]});
    rho_max = std::max(rho_max, rho + r[i]);
  }
  if (circles.empty()) {
    out.problem = "no particles in this direction";
    return out;
  }
  const std::size_t n = static_cast<std::size_t>(std::ceil(rho_max / resolution)) + 1;
  std::vector<double> h(n, nan);
  for (const Circle& c : circles) {
    const long lo = std::max(0L, static_cast<long>(std::ceil((c.rho - c.r) / resolution)));
    const long hi = std::min(static_cast<long>(n) - 1, static_cast<long>(std::floor((c.rho + c.r) / resolution)));
    for (long k = lo; k <= hi; ++k) {
      const double d = k * resolution - c.rho;
      const double top = c.z + std::sqrt(std::max(0.0, c.r * c.r - d * d));
      if (std::isnan(h[k]) || top > h[k]) h[k] = top;
    }
  }
  out.profile.reserve(n);
  for (std::size_t k = 0; k < n; ++k) out.profile.push_back({k * resolution, h[k]});

  const long half = std::max(1L, static_cast<long>(std::lround(0.5 * window / resolution)));
  std::vector<double> smooth(n);
  for (long k = 0; k < static_cast<long>(n); ++k) smooth[k] = window_mean(h, k - half, k + half);

  // Top: the highest smoothed value; toe: the lowest beyond it.
  long k_top = -1;
  for (long k = 0; k < static_cast<long>(n); ++k)
    if (!std::isnan(smooth[k]) && (k_top < 0 || smooth[k] > smooth[k_top])) k_top = k;
  long k_toe = -1;
  for (long k = k_top; k < static_cast<long>(n); ++k)
    if (!std::isnan(smooth[k]) && (k_toe < 0 || smooth[k] < smooth[k_toe])) k_toe = k;
  out.top_height = smooth[k_top];
  out.toe_height = smooth[k_toe];
  const double span = out.top_height - out.toe_height;
  if (!(span > min_span) || k_toe <= k_top) {
    out.problem = "no slope: the profile falls by less than min_height_diameters from its top";
    return out;
  }
  const double z_high = out.toe_height + o.band_high * span;
  const double z_low = out.toe_height + o.band_low * span;
  // Lower end first: the first point beyond the top below z_low; upper end: the last point
  // before it above z_high.
  long k_low = k_toe;
  for (long k = k_top; k <= k_toe; ++k)
    if (!std::isnan(smooth[k]) && smooth[k] <= z_low) { k_low = k; break; }
  long k_high = k_top;
  for (long k = k_low; k >= k_top; --k)
    if (!std::isnan(smooth[k]) && smooth[k] >= z_high) { k_high = k; break; }
  out.rho_top = k_high * resolution;
  out.rho_toe = k_low * resolution;
  const int m = std::max(2, o.points);
  if (out.rho_toe - out.rho_top < (m - 1) * resolution) {
    out.problem = "slope shorter than the point spacing";
    return out;
  }
  // The points, each the mean of the raw profile over the window around it. By default the
  // windows are one point spacing wide and tile the slope: every profile sample between the ends
  // counts once, which cuts the scatter of a rough surface by sqrt(spacing / mean diameter)
  // against a one-diameter window, and the mean of a linear profile over a window centred on the
  // point is still exact.
  const double spacing = (out.rho_toe - out.rho_top) / (m - 1);
  const long point_half = o.point_window > 0.0
                              ? std::max(1L, static_cast<long>(std::lround(0.5 * o.point_window / resolution)))
                              : std::max(1L, static_cast<long>(std::floor(0.5 * spacing / resolution)));
  for (int p = 0; p < m; ++p) {
    const double rho = out.rho_top + spacing * p;
    const long k = static_cast<long>(std::lround(rho / resolution));
    const double z = window_mean(h, k - point_half, k + point_half);
    if (std::isnan(z)) {
      out.problem = "a surface point has no particle under it";
      return out;
    }
    out.points.push_back({rho, z});
  }
  // Least squares z = a + b rho.
  double sr = 0, sz = 0;
  for (const auto& p : out.points) { sr += p.rho; sz += p.height; }
  const double mr = sr / m, mz = sz / m;
  double srr = 0, srz = 0;
  for (const auto& p : out.points) {
    srr += (p.rho - mr) * (p.rho - mr);
    srz += (p.rho - mr) * (p.height - mz);
  }
  out.slope = srz / srr;
  double res = 0;
  for (const auto& p : out.points) {
    const double e = p.height - (mz + out.slope * (p.rho - mr));
    res += e * e;
  }
  out.residual_rms = std::sqrt(res / m);
  out.angle_deg = std::atan(-out.slope) / degree;
  out.valid = true;
  return out;
}

}  // namespace

ReposeAngle extract_repose_angle(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                                 const ReposeExtractorOptions& o) {
  if (positions.size() != radii.size())
    throw std::invalid_argument("extract_repose_angle: positions and radii differ in length");
  if (o.directions < 1 || o.points < 2 || !(o.band_low >= 0.0) || !(o.band_high <= 1.0) ||
      !(o.band_low < o.band_high) || !(o.sector_half_angle_deg >= 0.0 && o.sector_half_angle_deg <= 90.0))
    throw std::invalid_argument("extract_repose_angle: inconsistent options");
  ReposeAngle out;
  if (positions.empty()) {
    out.problem = "no particles";
    return out;
  }
  double mean_d = 0.0;
  for (double r : radii) mean_d += 2.0 * r;
  mean_d /= static_cast<double>(radii.size());
  const double resolution = o.resolution > 0.0 ? o.resolution : 0.1 * mean_d;
  const double window = mean_d;  // smoothing that finds the top and the toe
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < positions.size(); ++i) top = std::max(top, positions[i].z() + radii[i]);
  out.apex_height = top - o.base_height;

  std::vector<double> valid;
  for (int k = 0; k < o.directions; ++k) {
    const double az = (o.first_direction_deg + 360.0 * k / o.directions) * degree;
    out.directions.push_back(one_direction(positions, radii, o, az, resolution, window,
                                                 o.strip_half_width > 0.0 ? o.strip_half_width : 2.0 * mean_d,
                                                 o.min_height_diameters * mean_d));
    const DirectionAngle& d = out.directions.back();
    if (d.valid)
      valid.push_back(d.angle_deg);
    else if (out.problem.empty())
      out.problem = "direction " + std::to_string(k) + ": " + d.problem;
  }
  out.valid = valid.size() == static_cast<std::size_t>(o.directions);
  if (valid.empty()) return out;
  const double mean = std::accumulate(valid.begin(), valid.end(), 0.0) / valid.size();
  double var = 0.0;
  for (double a : valid) var += (a - mean) * (a - mean);
  out.mean_deg = mean;
  out.spread_deg = valid.size() > 1 ? std::sqrt(var / (valid.size() - 1)) : 0.0;
  out.min_deg = *std::min_element(valid.begin(), valid.end());
  out.max_deg = *std::max_element(valid.begin(), valid.end());
  return out;
}

}  // namespace pb::powder
