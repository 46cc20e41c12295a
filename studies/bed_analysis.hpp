#pragma once
// Analysis of a spreading run, as pure functions of the particle state (positions, radii,
// masses, and for the heap the displacement since the blade started) and of the geometry.
// Nothing here touches a Simulation; the unit tests feed synthetic beds. SI units throughout.
//
// Deposition bed (paper section 4.2): the deposition pocket is cut into `sub_regions` equal
// slices along x. Per slice:
//   * particles, mass, mean diameter: the particles whose centre lies in the slice
//     (x in [x_begin, x_end), any y, any z above the plate);
//   * surface: a fine x-y grid of columns tiles the slice (column centres, y periodic). The
//     particle "on the surface" at a column is the one whose sphere is highest right above the
//     column centre (the particle seen from above there), among the slice's own particles (so
//     that mass and thickness come from the same particles, and a sparse slice is not credited
//     with a neighbour's particle overhanging it); its upper border is z + r;
//   * effective layer thickness T: the mean over the covered columns of (upper border - plate),
//     i.e. the mean height of the upper borders of the surface particles, each weighted by the
//     area through which it is seen. The mean converges as the grid is refined. Columns with no
//     particle above them (bare plate) are left out of the mean and reported as 1 - coverage;
//   * relative density: mass / (bulk density * T * width_y * slice length), 0 for an empty slice.
// Reservoir: the particles with centre inside the pocket below the table surface.
// Heap: the particles in front of the blade's leading face whose centre is above the blade's
// lower edge and which have moved forward by more than `min_displacement` since the blade
// started (the undisturbed reservoir ahead has not moved); its angle is the five-point fit of
// calibration/repose_extractor applied to the free surface of everything in front of the blade
// within `window` (the 2-D profile z(x - x_blade), y collapsed since y is periodic).
#include <cstddef>
#include <string>
#include <vector>

#include "calibration/repose_extractor.hpp"
#include "core/types.hpp"

namespace pb::studies {

// ---------------------------------------------------------------- deposition bed
struct BedRegion {
  double x_begin = 0.0, x_end = 0.0;  // the deposition pocket along x
  double y_min = 0.0, y_max = 0.0;    // the periodic width
  double plate_height = 0.0;          // z of the build plate (the layer's bottom)
  int sub_regions = 15;
  double bulk_density = 0.0;  // kg/m3 of the powder's material
  double surface_cell = 0.0;  // m, edge of the surface grid's columns; <= 0: a quarter of the
                              // smallest diameter among the particles given
};

struct BedSlice {
  double x_begin = 0.0, x_end = 0.0;
  std::size_t particles = 0;
  double mass = 0.0;                  // kg
  double mean_diameter = 0.0;         // m, 0 if empty
  double layer_thickness = 0.0;       // m, 0 if empty
  double relative_density = 0.0;      // -, 0 if empty
  double coverage = 0.0;              // fraction of the columns with a particle above them
  std::size_t surface_particles = 0;  // distinct particles seen from above
};

struct BedProfile {
  std::vector<BedSlice> slices;
  double surface_cell = 0.0;  // m, the grid actually used (columns are resized to tile a slice)
  std::size_t particles = 0;  // in the whole pocket
  double mass = 0.0;
};

// Throws std::invalid_argument on inconsistent sizes or an empty region.
BedProfile analyze_bed(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<double>& masses, const BedRegion& region);

// ---------------------------------------------------------------- reservoir
struct ReservoirRegion {
  double x_begin = 0.0, x_end = 0.0;  // the reservoir pocket along x
  double top = 0.0;                   // z of the table surface: centres below it are in the pocket
};

struct PowderSample {
  std::size_t particles = 0;
  double mass = 0.0;           // kg
  double mean_diameter = 0.0;  // m (number mean), 0 if empty
};

PowderSample analyze_reservoir(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                               const std::vector<double>& masses, const ReservoirRegion& region);
// All the particles given (the feedstock).
PowderSample analyze_powder(const std::vector<double>& radii, const std::vector<double>& masses);

// ---------------------------------------------------------------- heap in front of the blade
struct HeapRegion {
  double blade_front = 0.0;                       // x of the blade's leading face now
  double blade_bottom = 0.0;                      // z of its lower edge
  double window = 0.0;                            // m ahead of the blade searched for the heap's free surface
  double min_displacement = 0.0;                  // m moved in +x since the blade started to count as heap
  calibration::ReposeExtractorOptions extractor;  // bands, points, resolution, window; the axis
                                                  // and direction are set here
};

struct HeapState {
  double blade_front = 0.0;
  std::size_t particles = 0;
  double mass = 0.0;  // kg
  bool angle_valid = false;
  std::string problem;        // why the angle is not valid
  double angle_deg = 0.0;     // dynamic angle of repose of the heap's front slope
  double residual_rms = 0.0;  // m, of the five points about the fitted line
  double top_height = 0.0;    // m, smoothed profile maximum (absolute z)
  double toe_height = 0.0;
  double slope_begin = 0.0, slope_end = 0.0;  // m ahead of the blade: where the five points lie
  std::vector<double> point_x, point_z;       // the fitted points: x (absolute) and z, m
};

// displacement_x[i]: x now minus x when the blade started, for particle i.
HeapState analyze_heap(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<double>& masses, const std::vector<double>& displacement_x,
                       const HeapRegion& region);

// ---------------------------------------------------------------- statistics
struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation (n - 1); 0 for fewer than two values
  std::size_t count = 0;
};
MeanStd mean_std(const std::vector<double>& values);

// The steady dynamic angle: mean and spread of the valid heap samples whose blade front lies in
// [x_from, x_to] (the second half of the accumulation zone in the study).
MeanStd steady_angle(const std::vector<HeapState>& samples, double x_from, double x_to);

}  // namespace pb::studies
