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
// started (the undisturbed reservoir ahead has not moved). Its free surface is read from
// everything in front of the blade within `window` (the 2-D profile z(x - x_blade), y collapsed
// since y is periodic), in two ways:
//   * the five-point fit of powder/repose_extractor: the crest is the top of the profile
//     smoothed over one mean diameter, the toe its lowest point beyond the crest, and five
//     equally spaced points between 85 % and 15 % of the crest-to-toe height carry a
//     least-squares line;
//   * the chord from the crest to the toe, as a reader of a side view sees the heap: the crest
//     where the smoothed surface starts to fall from its top, the toe where it has come down to
//     the level ahead of the heap (each within `chord_level_fraction` of the crest-to-toe height,
//     so that the roughness of a flat top or a flat ground does not move them along x).
// A sample is checked before its angles count (HeapChecks): a heap too small has no slope to
// read; a fitted point next to the blade's face means the fit lies on particles climbing the
// face, not on the heap; a large residual means the five points do not lie on a line (a curved
// or broken front), and only the fit is rejected then, the chord still reads crest to toe.
#include <cstddef>
#include <string>
#include <vector>

#include "powder/repose_extractor.hpp"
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
// The mean height of a settled powder's free surface over [x_begin, x_end): the highest particle
// top in each column `column_width` wide, averaged over the columns (an empty column counts as
// `floor`), less `floor`. The fill height a reader of a side view would give.
double surface_level(const std::vector<Vec3>& positions, const std::vector<double>& radii, double x_begin,
                     double x_end, double column_width, double floor);
// All the particles given (the feedstock).
PowderSample analyze_powder(const std::vector<double>& radii, const std::vector<double>& masses);

// ---------------------------------------------------------------- heap in front of the blade
// What a heap sample must pass for its angles to count.
struct HeapChecks {
  std::size_t min_particles = 50;        // fewer heap particles: too small to have a slope
  double min_mass = 0.0;                 // kg; a lighter heap is too small
  double max_residual_diameters = 0.75;  // rms of the fitted points about their line, in mean diameters
  double face_margin_diameters = 1.0;    // a fitted point this close to the blade's face: the fit climbs it
};

// Fraction of the crest-to-toe height within which the chord's crest and toe are taken.
inline constexpr double chord_level_fraction = 0.05;

struct HeapRegion {
  double blade_front = 0.0;                       // x of the blade's leading face now
  double blade_bottom = 0.0;                      // z of its lower edge
  double window = 0.0;                            // m ahead of the blade searched for the heap's free surface
  double min_displacement = 0.0;                  // m moved in +x since the blade started to count as heap
  double mean_diameter = 0.0;                     // m, the unit of the checks; <= 0: the mean of the
                                                  // particles in the window
  HeapChecks checks;
  powder::ReposeExtractorOptions extractor;  // bands, points, resolution, window; the axis
                                                  // and direction are set here
};

// The first check a sample failed, or valid.
enum class HeapVerdict { valid, too_small, no_slope, climbs_face, rough_fit };
const char* to_string(HeapVerdict v);

struct HeapState {
  double blade_front = 0.0;
  std::size_t particles = 0;
  double mass = 0.0;  // kg
  HeapVerdict verdict = HeapVerdict::no_slope;
  std::string problem;        // why the fit's angle is not valid ("" if it is)
  bool angle_valid = false;   // the five-point fit passed every check
  bool fitted = false;        // the extractor found a slope (angle_deg holds its fit, checked or not)
  double angle_deg = 0.0;     // dynamic angle of repose of the heap's front slope (five-point fit)
  double residual_rms = 0.0;  // m, of the five points about the fitted line
  double top_height = 0.0;    // m, smoothed profile maximum (absolute z)
  double toe_height = 0.0;    // m, its lowest value beyond the top
  double slope_begin = 0.0, slope_end = 0.0;  // m ahead of the blade: where the five points lie
  std::vector<double> point_x, point_z;       // the fitted points: x (absolute) and z, m
  bool chord_valid = false;        // every check but the fit's residual passed
  bool chord_found = false;        // crest and toe were found (chord_angle_deg holds the chord)
  double chord_angle_deg = 0.0;    // atan((crest_z - toe_z) / (toe_x - crest_x))
  double crest_x = 0.0, crest_z = 0.0;  // absolute, m
  double toe_x = 0.0, toe_z = 0.0;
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

// ---------------------------------------------------------------- the steady angle
// The steady angle is read on a plateau of the series: a run of consecutive valid samples whose
// angles all lie within +-tolerance of the middle of their range (max - min <= 2 tolerance),
// over at least `travel` of blade travel; the longest such run (ties: the later one).
struct PlateauSettings {
  double tolerance_deg = 2.0;
  double travel = 250e-6;  // m of blade travel
};

struct SampleRun {
  bool found = false;  // at least one valid sample
  std::size_t first = 0, last = 0;
  double travel = 0.0;  // x[last] - x[first]
};

// The longest run (by x[last] - x[first]; ties: the later) of consecutive samples with a
// non-NaN value, all within max - min <= 2 tolerance. x must not decrease.
SampleRun longest_flat_run(const std::vector<double>& x, const std::vector<double>& value, double tolerance);

struct SteadyHeap {
  bool found = false;
  std::string reason;  // why there is no plateau ("" if found)
  std::size_t first = 0, last = 0;  // its samples
  double x_from = 0.0, x_to = 0.0;  // m, the blade front over it
  MeanStd angle;  // of the valid fit angles over the plateau
  MeanStd chord;  // of the valid chord angles over the same samples
};

SteadyHeap steady_heap(const std::vector<HeapState>& samples, const PlateauSettings& settings);

}  // namespace pb::studies
