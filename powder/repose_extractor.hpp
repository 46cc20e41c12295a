#pragma once
// The angle of a pile from its particles alone (paper section 3, Figure 2): along four orthogonal
// directions from the pile's axis, the free-surface profile; five equally spaced points on the
// slope (below the top, above the toe); a least-squares line through them; angle = atan(-slope).
//
// Profile along direction u: the particles in a strip of half-width strip_half_width along the
// ray from the axis (and, if sector_half_angle_deg > 0, also those whose azimuth lies within that
// angle of u), each seen as a circle of its radius at (rho, z) with rho its distance from the axis;
// the profile h(rho) is the upper envelope of those circles, sampled every `resolution`. Using
// rho, not the projection on u, makes an ideal cone's profile exact for any strip width; a strip
// (rather than a sector) keeps the number of particles per unit rho constant, so the upward bias
// of the envelope of a rough surface is the same all along the slope and does not tilt the line.
//
// The slope: H_top is the highest and H_toe the lowest value of the profile smoothed over
// one mean diameter (H_toe searched outward from the top). The slope runs from the last rho where the
// smoothed profile is above H_toe + band_high (H_top - H_toe) to the first rho beyond it where it
// falls below H_toe + band_low (H_top - H_toe) (or the profile's end). The five points are equally
// spaced over that interval; each point's height is the mean of the profile over `point_window`
// around it, by default one point spacing so that the windows tile the slope (a mean of a linear
// profile is exact at the centre; a rough surface averages out). The top and the toe are found on
// the profile smoothed over one mean diameter.
#include <string>
#include <vector>

#include "core/types.hpp"

namespace pb::powder {

struct ReposeExtractorOptions {
  Vec3 axis = Vec3::Zero();          // a point on the pile's vertical axis (x, y used)
  double base_height = 0.0;          // z of the base surface (for the pile height)
  int directions = 4;                // equally spaced azimuths
  double first_direction_deg = 0.0;  // azimuth of the first direction (0: +x)
  double strip_half_width = 0.0;       // m; <= 0: two mean diameters
  double sector_half_angle_deg = 0.0;  // 0: strip only
  int points = 5;
  double band_low = 0.15;   // fraction of the top-to-toe height: the slope's lower end
  double band_high = 0.85;  // and its upper end
  double resolution = 0.0;    // m; <= 0: a tenth of the mean diameter
  double point_window = 0.0;  // m averaged around each point; <= 0: the point spacing
  double min_height_diameters = 2.0;  // top-to-toe height below this many mean diameters: no slope
};

struct SurfacePoint {
  double rho = 0.0;     // m from the axis
  double height = 0.0;  // m (absolute z of the surface)
};

struct DirectionAngle {
  double azimuth_deg = 0.0;
  bool valid = false;
  std::string problem;  // why not valid
  double angle_deg = 0.0;
  double slope = 0.0;        // dz/drho of the fit
  double residual_rms = 0.0; // m, of the five points about the line
  double rho_top = 0.0, rho_toe = 0.0;
  double top_height = 0.0, toe_height = 0.0;  // smoothed profile extremes (absolute z)
  std::vector<SurfacePoint> points;
  std::vector<SurfacePoint> profile;  // the sampled envelope (NaN heights where empty)
};

struct ReposeAngle {
  bool valid = false;       // every direction valid
  std::string problem;      // the first direction's problem
  double mean_deg = 0.0;    // mean of the valid directions
  double spread_deg = 0.0;  // sample standard deviation of the valid directions
  double min_deg = 0.0, max_deg = 0.0;
  double apex_height = 0.0;  // highest particle top above the base, m
  std::vector<DirectionAngle> directions;
};

// Pure function of the particles: positions (m) and radii (m), same length.
ReposeAngle extract_repose_angle(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                                 const ReposeExtractorOptions& options);

}  // namespace pb::powder
