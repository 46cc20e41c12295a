#include "studies/bed_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pb::studies {

namespace {

void check_sizes(std::size_t positions, std::size_t radii, std::size_t masses, const char* who) {
  if (positions != radii || positions != masses)
    throw std::invalid_argument(std::string(who) + ": positions, radii and masses differ in length");
}

}  // namespace

BedProfile analyze_bed(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<double>& masses, const BedRegion& region) {
  check_sizes(positions.size(), radii.size(), masses.size(), "analyze_bed");
  if (!(region.x_end > region.x_begin) || !(region.y_max > region.y_min))
    throw std::invalid_argument("analyze_bed: empty region");
  if (region.sub_regions < 1) throw std::invalid_argument("analyze_bed: sub_regions must be >= 1");
  if (!(region.bulk_density > 0.0)) throw std::invalid_argument("analyze_bed: bulk_density must be > 0");

  const int n_slices = region.sub_regions;
  const double length = region.x_end - region.x_begin;
  const double width = region.y_max - region.y_min;
  const double slice_length = length / n_slices;

  // The pocket's particles.
  std::vector<std::size_t> in_pocket;
  double smallest_diameter = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const double x = positions[i].x();
    if (x < region.x_begin || x >= region.x_end) continue;
    in_pocket.push_back(i);
    smallest_diameter = std::min(smallest_diameter, 2.0 * radii[i]);
  }
  double cell = region.surface_cell;
  if (!(cell > 0.0)) cell = in_pocket.empty() ? slice_length / 10.0 : 0.25 * smallest_diameter;
  const long nx_slice = std::max(1L, static_cast<long>(std::ceil(slice_length / cell * (1.0 - 1e-12))));
  const long ny = std::max(1L, static_cast<long>(std::ceil(width / cell * (1.0 - 1e-12))));
  const long nx = nx_slice * n_slices;
  const double cx = slice_length / nx_slice, cy = width / ny;

  BedProfile out;
  out.surface_cell = cx;
  out.particles = in_pocket.size();

  // The particle seen from above at each column centre, among the slice's own particles.
  const double minus_inf = -std::numeric_limits<double>::infinity();
  std::vector<double> best(static_cast<std::size_t>(nx * ny), minus_inf);
  std::vector<long> owner(static_cast<std::size_t>(nx * ny), -1);
  for (std::size_t i : in_pocket) {
    const Vec3& p = positions[i];
    const double r = radii[i];
    const long k =
        std::min<long>(n_slices - 1, static_cast<long>(std::floor((p.x() - region.x_begin) / slice_length)));
    const long ix_lo =
        std::max(k * nx_slice, static_cast<long>(std::ceil((p.x() - r - region.x_begin) / cx - 0.5)));
    const long ix_hi = std::min((k + 1) * nx_slice - 1,
                                static_cast<long>(std::floor((p.x() + r - region.x_begin) / cx - 0.5)));
    const long iy_lo = static_cast<long>(std::ceil((p.y() - r - region.y_min) / cy - 0.5));
    long iy_hi = static_cast<long>(std::floor((p.y() + r - region.y_min) / cy - 0.5));
    iy_hi = std::min(iy_hi, iy_lo + ny - 1);  // a sphere wider than the box sees each column once
    for (long ix = ix_lo; ix <= ix_hi; ++ix) {
      const double dx = p.x() - (region.x_begin + (ix + 0.5) * cx);
      for (long iy = iy_lo; iy <= iy_hi; ++iy) {
        // The unwrapped column index gives the periodic image nearest to the particle.
        const double dy = p.y() - (region.y_min + (iy + 0.5) * cy);
        const double d2 = dx * dx + dy * dy;
        if (d2 > r * r) continue;
        const double top_here = p.z() + std::sqrt(r * r - d2);
        const long wrapped = ((iy % ny) + ny) % ny;
        const std::size_t c = static_cast<std::size_t>(ix * ny + wrapped);
        if (top_here > best[c]) {
          best[c] = top_here;
          owner[c] = static_cast<long>(i);
        }
      }
    }
  }

  out.slices.resize(n_slices);
  std::vector<double> diameter_sum(n_slices, 0.0);
  for (int k = 0; k < n_slices; ++k) {
    out.slices[k].x_begin = region.x_begin + k * slice_length;
    out.slices[k].x_end = k + 1 == n_slices ? region.x_end : region.x_begin + (k + 1) * slice_length;
  }
  for (std::size_t i : in_pocket) {
    const int k = std::min(n_slices - 1,
                           static_cast<int>(std::floor((positions[i].x() - region.x_begin) / slice_length)));
    BedSlice& s = out.slices[k];
    ++s.particles;
    s.mass += masses[i];
    diameter_sum[k] += 2.0 * radii[i];
    out.mass += masses[i];
  }
  for (int k = 0; k < n_slices; ++k) {
    BedSlice& s = out.slices[k];
    double top_sum = 0.0;
    std::size_t covered = 0;
    std::vector<long> seen;
    for (long ix = k * nx_slice; ix < (k + 1) * nx_slice; ++ix)
      for (long iy = 0; iy < ny; ++iy) {
        const long o = owner[static_cast<std::size_t>(ix * ny + iy)];
        if (o < 0) continue;
        top_sum += positions[o].z() + radii[o] - region.plate_height;
        ++covered;
        seen.push_back(o);
      }
    std::sort(seen.begin(), seen.end());
    s.surface_particles = static_cast<std::size_t>(std::unique(seen.begin(), seen.end()) - seen.begin());
    s.coverage = static_cast<double>(covered) / static_cast<double>(nx_slice * ny);
    s.layer_thickness = covered > 0 ? top_sum / static_cast<double>(covered) : 0.0;
    s.mean_diameter = s.particles > 0 ? diameter_sum[k] / static_cast<double>(s.particles) : 0.0;
    const double volume = region.bulk_density * s.layer_thickness * width * (s.x_end - s.x_begin);
    s.relative_density = (s.mass > 0.0 && volume > 0.0) ? s.mass / volume : 0.0;
  }
  return out;
}

PowderSample analyze_reservoir(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                               const std::vector<double>& masses, const ReservoirRegion& region) {
  check_sizes(positions.size(), radii.size(), masses.size(), "analyze_reservoir");
  PowderSample s;
  double diameter_sum = 0.0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3& p = positions[i];
    if (p.x() < region.x_begin || p.x() >= region.x_end || !(p.z() < region.top)) continue;
    ++s.particles;
    s.mass += masses[i];
    diameter_sum += 2.0 * radii[i];
  }
  s.mean_diameter = s.particles > 0 ? diameter_sum / static_cast<double>(s.particles) : 0.0;
  return s;
}

PowderSample analyze_powder(const std::vector<double>& radii, const std::vector<double>& masses) {
  if (radii.size() != masses.size())
    throw std::invalid_argument("analyze_powder: radii and masses differ in length");
  PowderSample s;
  s.particles = radii.size();
  for (std::size_t i = 0; i < radii.size(); ++i) {
    s.mass += masses[i];
    s.mean_diameter += 2.0 * radii[i];
  }
  if (s.particles > 0) s.mean_diameter /= static_cast<double>(s.particles);
  return s;
}

HeapState analyze_heap(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<double>& masses, const std::vector<double>& displacement_x,
                       const HeapRegion& region) {
  check_sizes(positions.size(), radii.size(), masses.size(), "analyze_heap");
  if (displacement_x.size() != positions.size())
    throw std::invalid_argument("analyze_heap: displacement_x differs in length from positions");
  if (!(region.window > 0.0)) throw std::invalid_argument("analyze_heap: window must be > 0");
  HeapState h;
  h.blade_front = region.blade_front;
  std::vector<Vec3> ahead;
  std::vector<double> ahead_radii;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3& p = positions[i];
    const double along = p.x() - region.blade_front;
    if (along < 0.0) continue;
    if (p.z() > region.blade_bottom && displacement_x[i] > region.min_displacement) {
      ++h.particles;
      h.mass += masses[i];
    }
    if (along <= region.window) {
      ahead.push_back(Vec3(p.x(), 0.0, p.z()));  // y collapsed: the heap is uniform across the width
      ahead_radii.push_back(radii[i]);
    }
  }
  calibration::ReposeExtractorOptions o = region.extractor;
  o.axis = Vec3(region.blade_front, 0.0, 0.0);
  o.base_height = region.blade_bottom;
  o.directions = 1;
  o.first_direction_deg = 0.0;
  o.sector_half_angle_deg = 90.0;
  const calibration::ReposeAngle a = calibration::extract_repose_angle(ahead, ahead_radii, o);
  if (a.directions.empty()) {
    h.problem = a.problem.empty() ? "no particles ahead of the blade" : a.problem;
    return h;
  }
  const calibration::DirectionAngle& d = a.directions.front();
  h.angle_valid = d.valid;
  h.problem = d.problem;
  h.angle_deg = d.angle_deg;
  h.residual_rms = d.residual_rms;
  h.top_height = d.top_height;
  h.toe_height = d.toe_height;
  h.slope_begin = d.rho_top;
  h.slope_end = d.rho_toe;
  for (const calibration::SurfacePoint& q : d.points) {
    h.point_x.push_back(region.blade_front + q.rho);
    h.point_z.push_back(q.height);
  }
  return h;
}

MeanStd mean_std(const std::vector<double>& values) {
  MeanStd m;
  m.count = values.size();
  if (values.empty()) return m;
  m.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  if (values.size() < 2) return m;
  double var = 0.0;
  for (double v : values) var += (v - m.mean) * (v - m.mean);
  m.std = std::sqrt(var / static_cast<double>(values.size() - 1));
  return m;
}

MeanStd steady_angle(const std::vector<HeapState>& samples, double x_from, double x_to) {
  std::vector<double> angles;
  for (const HeapState& s : samples)
    if (s.angle_valid && s.blade_front >= x_from && s.blade_front <= x_to) angles.push_back(s.angle_deg);
  return mean_std(angles);
}

}  // namespace pb::studies
