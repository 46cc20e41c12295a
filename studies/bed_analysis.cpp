#include "studies/bed_analysis.hpp"
#include "studies/format_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <numbers>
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

double surface_level(const std::vector<Vec3>& positions, const std::vector<double>& radii, double x_begin,
                     double x_end, double column_width, double floor) {
  if (positions.size() != radii.size()) throw std::invalid_argument("surface_level: positions and radii differ in length");
  if (!(x_end > x_begin) || !(column_width > 0.0)) throw std::invalid_argument("surface_level: an empty range");
  const auto columns = static_cast<std::size_t>(std::max(1.0, std::floor((x_end - x_begin) / column_width)));
  std::vector<double> top(columns, floor);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const double x = positions[i].x();
    if (x < x_begin || x >= x_end) continue;
    const auto k = std::min(columns - 1, static_cast<std::size_t>((x - x_begin) / (x_end - x_begin) * columns));
    top[k] = std::max(top[k], positions[i].z() + radii[i]);
  }
  double sum = 0.0;
  for (double t : top) sum += t - floor;
  return sum / static_cast<double>(columns);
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

namespace {

constexpr double degree = std::numbers::pi / 180.0;


// The particles the heap is read from: everything within the window ahead of the blade (y
// collapsed: the heap is uniform across the periodic width); and the heap's own count and mass.
struct AheadOfBlade {
  std::vector<Vec3> positions;
  std::vector<double> radii;
  std::size_t heap_particles = 0;
  double heap_mass = 0.0;
  double mean_diameter() const {
    if (radii.empty()) return 0.0;
    return 2.0 * std::accumulate(radii.begin(), radii.end(), 0.0) / static_cast<double>(radii.size());
  }
};

AheadOfBlade select_ahead(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                          const std::vector<double>& masses, const std::vector<double>& displacement_x,
                          const HeapRegion& region) {
  AheadOfBlade a;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3& p = positions[i];
    const double along = p.x() - region.blade_front;
    if (along < 0.0) continue;
    if (p.z() > region.blade_bottom && displacement_x[i] > region.min_displacement) {
      ++a.heap_particles;
      a.heap_mass += masses[i];
    }
    if (along <= region.window) {
      a.positions.push_back(Vec3(p.x(), 0.0, p.z()));
      a.radii.push_back(radii[i]);
    }
  }
  return a;
}

// One direction (+x from the blade's face, every particle ahead of it) of the repose extractor.
powder::ReposeExtractorOptions extractor_options(const HeapRegion& region) {
  powder::ReposeExtractorOptions o = region.extractor;
  o.axis = Vec3(region.blade_front, 0.0, 0.0);
  o.base_height = region.blade_bottom;
  o.directions = 1;
  o.first_direction_deg = 0.0;
  o.sector_half_angle_deg = 90.0;
  return o;
}

void copy_fit(const powder::DirectionAngle& d, double blade_front, HeapState& h) {
  h.fitted = d.valid;
  h.problem = d.problem;
  h.angle_deg = d.angle_deg;
  h.residual_rms = d.residual_rms;
  h.top_height = d.top_height;
  h.toe_height = d.toe_height;
  h.slope_begin = d.rho_top;
  h.slope_end = d.rho_toe;
  for (const powder::SurfacePoint& q : d.points) {
    h.point_x.push_back(blade_front + q.rho);
    h.point_z.push_back(q.height);
  }
}

// The profile's heights averaged over [k - half, k + half] (NaN samples left out), as the
// extractor smooths them to find the crest and the toe.
std::vector<double> smoothed(const std::vector<powder::SurfacePoint>& profile, long half) {
  const long n = static_cast<long>(profile.size());
  std::vector<double> out(profile.size(), std::numeric_limits<double>::quiet_NaN());
  for (long k = 0; k < n; ++k) {
    double sum = 0.0;
    int count = 0;
    for (long j = std::max(0L, k - half); j <= std::min(n - 1, k + half); ++j)
      if (!std::isnan(profile[j].height)) {
        sum += profile[j].height;
        ++count;
      }
    if (count > 0) out[k] = sum / count;
  }
  return out;
}

struct CrestAndToe {
  long crest = -1, toe = -1;  // indices into the profile; -1: none
};

// On the smoothed heights: the top, the lowest point beyond it, then the crest as the last point
// still within the level tolerance of the top and the toe as the first point down within it of
// the lowest level.
CrestAndToe crest_and_toe(const std::vector<double>& s) {
  const long n = static_cast<long>(s.size());
  long top = -1;
  for (long k = 0; k < n; ++k)
    if (!std::isnan(s[k]) && (top < 0 || s[k] > s[top])) top = k;
  if (top < 0) return {};
  long low = top;
  for (long k = top; k < n; ++k)
    if (!std::isnan(s[k]) && s[k] < s[low]) low = k;
  const double level = chord_level_fraction * (s[top] - s[low]);
  if (!(level > 0.0)) return {};
  CrestAndToe c{top, low};
  for (long k = top; k <= low; ++k)
    if (!std::isnan(s[k]) && s[k] <= s[low] + level) {
      c.toe = k;
      break;
    }
  for (long k = c.toe; k >= top; --k)
    if (!std::isnan(s[k]) && s[k] >= s[top] - level) {
      c.crest = k;
      break;
    }
  return c.toe > c.crest ? c : CrestAndToe{};
}

// The chord from the crest to the toe of the profile smoothed over `smoothing` (m).
void find_chord(const std::vector<powder::SurfacePoint>& profile, double smoothing, double blade_front,
                HeapState& h) {
  if (profile.size() < 2) return;
  const double resolution = profile[1].rho - profile[0].rho;
  const long half = std::max(1L, static_cast<long>(std::lround(0.5 * smoothing / resolution)));
  const std::vector<double> s = smoothed(profile, half);
  const CrestAndToe c = crest_and_toe(s);
  if (c.crest < 0) return;
  h.chord_found = true;
  h.crest_x = blade_front + profile[c.crest].rho;
  h.crest_z = s[c.crest];
  h.toe_x = blade_front + profile[c.toe].rho;
  h.toe_z = s[c.toe];
  h.chord_angle_deg = std::atan((h.crest_z - h.toe_z) / (h.toe_x - h.crest_x)) / degree;
}

// The first check the sample fails, with its reason; valid if none.
void check_heap(const HeapChecks& c, double mean_diameter, double blade_front, HeapState& h) {
  auto fail = [&h](HeapVerdict v, std::string why) {
    h.verdict = v;
    h.problem = std::move(why);
  };
  if (h.particles < c.min_particles || h.mass < c.min_mass) {
    fail(HeapVerdict::too_small, format_text("heap too small: %zu particles, %.3g kg (minimum %zu particles, %.3g kg)",
                                             h.particles, h.mass, c.min_particles, c.min_mass));
    return;
  }
  if (!h.fitted || !h.chord_found) {
    fail(HeapVerdict::no_slope, h.problem.empty() ? "no crest and toe on the profile" : h.problem);
    return;
  }
  const double margin = c.face_margin_diameters * mean_diameter;
  const double nearest = *std::min_element(h.point_x.begin(), h.point_x.end()) - blade_front;
  if (nearest < margin) {
    fail(HeapVerdict::climbs_face,
         format_text("the fit climbs the blade's face: a fitted point %.3g m from it "
                     "(margin %.3g m, %.3g mean diameters)",
                     nearest, margin, c.face_margin_diameters));
    return;
  }
  h.chord_valid = true;
  const double max_residual = c.max_residual_diameters * mean_diameter;
  if (h.residual_rms > max_residual) {
    fail(HeapVerdict::rough_fit,
         format_text("the fit's residual %.3g m exceeds %.3g mean diameters (%.3g m): the points are not on a line",
                     h.residual_rms, c.max_residual_diameters, max_residual));
    return;
  }
  h.verdict = HeapVerdict::valid;
  h.problem.clear();
  h.angle_valid = true;
}

}  // namespace

const char* to_string(HeapVerdict v) {
  switch (v) {
    case HeapVerdict::valid: return "valid";
    case HeapVerdict::too_small: return "too_small";
    case HeapVerdict::no_slope: return "no_slope";
    case HeapVerdict::climbs_face: return "climbs_face";
    case HeapVerdict::rough_fit: return "rough_fit";
  }
  return "unknown";
}

HeapState analyze_heap(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<double>& masses, const std::vector<double>& displacement_x,
                       const HeapRegion& region) {
  check_sizes(positions.size(), radii.size(), masses.size(), "analyze_heap");
  if (displacement_x.size() != positions.size())
    throw std::invalid_argument("analyze_heap: displacement_x differs in length from positions");
  if (!(region.window > 0.0)) throw std::invalid_argument("analyze_heap: window must be > 0");
  const AheadOfBlade ahead = select_ahead(positions, radii, masses, displacement_x, region);
  HeapState h;
  h.blade_front = region.blade_front;
  h.particles = ahead.heap_particles;
  h.mass = ahead.heap_mass;
  const powder::ReposeAngle a =
      powder::extract_repose_angle(ahead.positions, ahead.radii, extractor_options(region));
  if (a.directions.empty()) {
    h.problem = a.problem.empty() ? "no particles ahead of the blade" : a.problem;
  } else {
    copy_fit(a.directions.front(), region.blade_front, h);
    // The extractor smooths over the mean diameter of the particles it is given.
    find_chord(a.directions.front().profile, ahead.mean_diameter(), region.blade_front, h);
  }
  const double unit = region.mean_diameter > 0.0 ? region.mean_diameter : ahead.mean_diameter();
  check_heap(region.checks, unit, region.blade_front, h);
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

SampleRun longest_flat_run(const std::vector<double>& x, const std::vector<double>& value, double tolerance) {
  if (x.size() != value.size()) throw std::invalid_argument("longest_flat_run: x and value differ in length");
  // Below any sample spacing: runs this close in travel are a tie, and the later one wins.
  constexpr double tie = 1e-12;
  SampleRun best;
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(value[i])) continue;
    double lo = value[i], hi = value[i];
    std::size_t j = i;
    while (j + 1 < n && !std::isnan(value[j + 1]) &&
           std::max(hi, value[j + 1]) - std::min(lo, value[j + 1]) <= 2.0 * tolerance) {
      ++j;
      lo = std::min(lo, value[j]);
      hi = std::max(hi, value[j]);
    }
    const double travel = x[j] - x[i];
    if (!best.found || travel >= best.travel - tie) best = {true, i, j, travel};
  }
  return best;
}

SteadyHeap steady_heap(const std::vector<HeapState>& samples, const PlateauSettings& settings) {
  std::vector<double> x, angle;
  for (const HeapState& s : samples) {
    x.push_back(s.blade_front);
    angle.push_back(s.angle_valid ? s.angle_deg : std::numeric_limits<double>::quiet_NaN());
  }
  const SampleRun run = longest_flat_run(x, angle, settings.tolerance_deg);
  SteadyHeap out;
  if (!run.found) {
    out.reason = "no plateau: no valid heap angle in the series";
    return out;
  }
  // The blade's positions are sums of time steps: a run of 100 um may span 99.9999999 um.
  const double rounding = 1e-9 * settings.travel;
  if (run.travel < settings.travel - rounding) {
    out.reason = format_text(
        "no plateau: the longest run of valid angles within +-%.3g deg spans %.3g m of blade travel "
        "(blade front %.4g to %.4g m), less than %.3g m",
        settings.tolerance_deg, run.travel, x[run.first], x[run.last], settings.travel);
    return out;
  }
  out.found = true;
  out.first = run.first;
  out.last = run.last;
  out.x_from = x[run.first];
  out.x_to = x[run.last];
  std::vector<double> fits, chords;
  for (std::size_t k = run.first; k <= run.last; ++k) {
    fits.push_back(samples[k].angle_deg);
    if (samples[k].chord_valid) chords.push_back(samples[k].chord_angle_deg);
  }
  out.angle = mean_std(fits);
  out.chord = mean_std(chords);
  return out;
}

}  // namespace pb::studies
