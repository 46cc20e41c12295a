// The spreading analysis (studies/bed_analysis.hpp) on synthetic beds with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "studies/bed_analysis.hpp"

namespace {

using pb::Vec3;
using namespace pb::studies;

constexpr double um = 1e-6;
constexpr double rho = 9187.0;
constexpr double pi = std::numbers::pi;

double sphere_mass(double d) { return rho * pi / 6.0 * d * d * d; }

struct Bed {
  std::vector<Vec3> x;
  std::vector<double> r, m;
  void add(const Vec3& p, double d) {
    x.push_back(p);
    r.push_back(0.5 * d);
    m.push_back(sphere_mass(d));
  }
};

// 15 slices of 20 um, width 100 um, plate at z = 50 um.
BedRegion region_15x20() {
  BedRegion g;
  g.x_begin = 1000 * um;
  g.x_end = 1300 * um;
  g.y_min = 0.0;
  g.y_max = 100 * um;
  g.plate_height = 50 * um;
  g.sub_regions = 15;
  g.bulk_density = rho;
  g.surface_cell = 1 * um;
  return g;
}

// Simple cubic stack of spheres of diameter d: `layers(k)` layers in slice k (d = slice length).
Bed cubic_stack(const BedRegion& g, double d, const std::function<int(int)>& layers) {
  Bed b;
  const int nx = static_cast<int>(std::lround((g.x_end - g.x_begin) / d));
  const int ny = static_cast<int>(std::lround((g.y_max - g.y_min) / d));
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int l = 0; l < layers(i); ++l)
        b.add(Vec3(g.x_begin + (i + 0.5) * d, g.y_min + (j + 0.5) * d, g.plate_height + (l + 0.5) * d), d);
  return b;
}

TEST(BedAnalysis, CubicMonolayerHasThicknessOneDiameterAndDensityPiOverSix) {
  const BedRegion g = region_15x20();
  const double d = 20 * um;
  const Bed b = cubic_stack(g, d, [](int) { return 1; });
  const BedProfile p = analyze_bed(b.x, b.r, b.m, g);
  ASSERT_EQ(p.slices.size(), 15u);
  EXPECT_EQ(p.particles, 75u);
  for (const BedSlice& s : p.slices) {
    EXPECT_EQ(s.particles, 5u);
    EXPECT_NEAR(s.layer_thickness, d, 1e-12);
    EXPECT_NEAR(s.relative_density, pi / 6.0, 1e-9);
    EXPECT_NEAR(s.mean_diameter, d, 1e-15);
    EXPECT_NEAR(s.coverage, pi / 4.0, 0.03);  // the disks' share of the plate, on a 1 um grid
    EXPECT_EQ(s.surface_particles, 5u);
    EXPECT_NEAR(s.x_end - s.x_begin, 20 * um, 1e-15);
  }
}

TEST(BedAnalysis, ThicknessFollowsARampOfLayersAndDensityStaysCubic) {
  const BedRegion g = region_15x20();
  const double d = 20 * um;
  const Bed b = cubic_stack(g, d, [](int k) { return 1 + k % 5; });
  const BedProfile p = analyze_bed(b.x, b.r, b.m, g);
  for (int k = 0; k < 15; ++k) {
    EXPECT_NEAR(p.slices[k].layer_thickness, (1 + k % 5) * d, 1e-12) << k;
    EXPECT_NEAR(p.slices[k].relative_density, pi / 6.0, 1e-9) << k;
    EXPECT_EQ(p.slices[k].surface_particles, 5u) << k;  // the lower layers are hidden
  }
}

TEST(BedAnalysis, EmptySlicesGiveZerosAndOutsideParticlesAreIgnored) {
  const BedRegion g = region_15x20();
  Bed b;
  b.add(Vec3(g.x_begin + 50 * um, 30 * um, g.plate_height + 10 * um), 20 * um);  // slice 2
  b.add(Vec3(g.x_begin - 30 * um, 30 * um, g.plate_height + 10 * um), 20 * um);  // before the pocket
  b.add(Vec3(g.x_end + 1 * um, 30 * um, g.plate_height + 10 * um), 20 * um);     // after it
  const BedProfile p = analyze_bed(b.x, b.r, b.m, g);
  EXPECT_EQ(p.particles, 1u);
  for (int k = 0; k < 15; ++k) {
    if (k == 2) continue;
    EXPECT_EQ(p.slices[k].particles, 0u);
    EXPECT_EQ(p.slices[k].layer_thickness, 0.0);
    EXPECT_EQ(p.slices[k].relative_density, 0.0);
    EXPECT_EQ(p.slices[k].mean_diameter, 0.0);
    EXPECT_EQ(p.slices[k].coverage, 0.0);
  }
  // The particle overhangs slice 3 but counts in its own slice only.
  EXPECT_EQ(p.slices[2].particles, 1u);
  EXPECT_NEAR(p.slices[2].layer_thickness, 20 * um, 1e-12);
  const double expected = sphere_mass(20 * um) / (rho * 20 * um * 100 * um * 20 * um);
  EXPECT_NEAR(p.slices[2].relative_density, expected, 1e-9);
}

TEST(BedAnalysis, MeanDiameterIsTheNumberMeanOfTheCentresInTheSlice) {
  const BedRegion g = region_15x20();
  Bed b;
  // Slice 0: 13 and 42 um; slice 1: 21, 28, 28 um (centres inside, spheres may overhang).
  b.add(Vec3(g.x_begin + 5 * um, 20 * um, g.plate_height + 6.5 * um), 13 * um);
  b.add(Vec3(g.x_begin + 15 * um, 60 * um, g.plate_height + 21 * um), 42 * um);
  b.add(Vec3(g.x_begin + 25 * um, 10 * um, g.plate_height + 10.5 * um), 21 * um);
  b.add(Vec3(g.x_begin + 30 * um, 40 * um, g.plate_height + 14 * um), 28 * um);
  b.add(Vec3(g.x_begin + 39 * um, 80 * um, g.plate_height + 14 * um), 28 * um);
  const BedProfile p = analyze_bed(b.x, b.r, b.m, g);
  EXPECT_NEAR(p.slices[0].mean_diameter, 27.5 * um, 1e-15);
  EXPECT_NEAR(p.slices[1].mean_diameter, 77.0 / 3.0 * um, 1e-15);
  EXPECT_EQ(p.slices[0].particles, 2u);
  EXPECT_EQ(p.slices[1].particles, 3u);
}

TEST(BedAnalysis, SurfaceWrapsAcrossThePeriodicWidth) {
  const BedRegion g = region_15x20();
  Bed centred, at_edge;
  centred.add(Vec3(g.x_begin + 10 * um, 50.5 * um, g.plate_height + 8 * um), 16 * um);
  at_edge.add(Vec3(g.x_begin + 10 * um, 0.5 * um, g.plate_height + 8 * um), 16 * um);
  const BedProfile a = analyze_bed(centred.x, centred.r, centred.m, g);
  const BedProfile b = analyze_bed(at_edge.x, at_edge.r, at_edge.m, g);
  EXPECT_NEAR(a.slices[0].coverage, b.slices[0].coverage, 1e-12);
  EXPECT_NEAR(b.slices[0].coverage, pi * 64.0 / (20.0 * 100.0), 0.02);
  // Also a particle whose y lies outside [y_min, y_max) (not yet wrapped).
  Bed outside;
  outside.add(Vec3(g.x_begin + 10 * um, 150.5 * um, g.plate_height + 8 * um), 16 * um);
  EXPECT_NEAR(analyze_bed(outside.x, outside.r, outside.m, g).slices[0].coverage, a.slices[0].coverage,
              1e-12);
}

TEST(BedAnalysis, TheSeenParticleIsTheHighestAboveTheColumnNotTheLargest) {
  BedRegion g = region_15x20();
  g.sub_regions = 1;
  Bed b;
  // A small particle resting on top of a big one is seen where it covers the big one.
  b.add(Vec3(g.x_begin + 150 * um, 50 * um, g.plate_height + 21 * um), 42 * um);
  b.add(Vec3(g.x_begin + 150 * um, 50 * um, g.plate_height + 42 * um + 6.5 * um), 13 * um);
  const BedProfile p = analyze_bed(b.x, b.r, b.m, g);
  EXPECT_EQ(p.slices[0].surface_particles, 2u);
  // Mean top: area-weighted between 55 um (small one) and 42 um (the rest of the big disk).
  const double small_area = pi * 6.5 * 6.5, big_area = pi * 21 * 21;
  const double expected = (small_area * 55.0 + (big_area - small_area) * 42.0) / big_area * um;
  EXPECT_NEAR(p.slices[0].layer_thickness, expected, 0.6 * um);
}

TEST(BedAnalysis, ThicknessConvergesAsTheSurfaceGridIsRefined) {
  BedRegion g = region_15x20();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(g.x_begin, g.x_end), uy(0.0, 100 * um), uz(0.0, 60 * um);
  Bed b;
  const double sizes[] = {13 * um, 21 * um, 28 * um, 42 * um};
  for (int i = 0; i < 600; ++i) {
    const double d = sizes[i % 4];
    b.add(Vec3(ux(rng), uy(rng), g.plate_height + 0.5 * d + uz(rng)), d);
  }
  g.surface_cell = 0.5 * um;
  const BedProfile fine = analyze_bed(b.x, b.r, b.m, g);
  g.surface_cell = 2 * um;
  const BedProfile coarse = analyze_bed(b.x, b.r, b.m, g);
  g.surface_cell = 0.0;  // default: a quarter of the smallest diameter
  const BedProfile automatic = analyze_bed(b.x, b.r, b.m, g);
  EXPECT_NEAR(automatic.surface_cell, 20 * um / 7.0, 1e-12);  // 3.25 um, resized to tile 20 um
  for (int k = 0; k < 15; ++k) {
    EXPECT_NEAR(coarse.slices[k].layer_thickness, fine.slices[k].layer_thickness, 1.5 * um) << k;
    EXPECT_NEAR(automatic.slices[k].layer_thickness, fine.slices[k].layer_thickness, 2.5 * um) << k;
    EXPECT_EQ(coarse.slices[k].particles, fine.slices[k].particles);
  }
}

TEST(BedAnalysis, RejectsInconsistentInput) {
  const BedRegion g = region_15x20();
  std::vector<Vec3> x{Vec3::Zero()};
  std::vector<double> r{1e-6}, m;
  EXPECT_THROW(analyze_bed(x, r, m, g), std::invalid_argument);
  BedRegion bad = g;
  bad.sub_regions = 0;
  EXPECT_THROW(analyze_bed({}, {}, {}, bad), std::invalid_argument);
  bad = g;
  bad.x_end = bad.x_begin;
  EXPECT_THROW(analyze_bed({}, {}, {}, bad), std::invalid_argument);
}

TEST(ReservoirAnalysis, CountsTheCentresInThePocketBelowItsTop) {
  Bed b;
  b.add(Vec3(100 * um, 0, 100 * um), 20 * um);  // in
  b.add(Vec3(200 * um, 0, 249 * um), 40 * um);  // in: centre just below the top
  b.add(Vec3(200 * um, 0, 251 * um), 40 * um);  // above the top
  b.add(Vec3(20 * um, 0, 100 * um), 20 * um);   // before the pocket
  b.add(Vec3(400 * um, 0, 100 * um), 20 * um);  // at its end (excluded)
  const PowderSample s = analyze_reservoir(b.x, b.r, b.m, ReservoirRegion{50 * um, 400 * um, 250 * um});
  EXPECT_EQ(s.particles, 2u);
  EXPECT_NEAR(s.mass, sphere_mass(20 * um) + sphere_mass(40 * um), 1e-20);
  EXPECT_NEAR(s.mean_diameter, 30 * um, 1e-15);
  const PowderSample all = analyze_powder(b.r, b.m);
  EXPECT_EQ(all.particles, 5u);
  EXPECT_NEAR(all.mean_diameter, 28 * um, 1e-15);
  EXPECT_EQ(analyze_reservoir({}, {}, {}, ReservoirRegion{0, 1, 1}).mean_diameter, 0.0);
}

// A heap leaning on the blade: a triangular x-z lattice of spheres of diameter d (repeated over
// `rows_y` rows across the width) under the surface z = bottom + height(x - blade), on a flat
// ground two diameters deep below the blade's lower edge. The particles above the edge have
// moved with the blade (the heap); the ground has not.
struct Heap {
  Bed bed;
  std::vector<double> moved;
  std::size_t heap_particles = 0;
  double heap_mass = 0.0;
  void add(const Vec3& p, double d, bool in_heap) {
    bed.add(p, d);
    moved.push_back(in_heap ? 40 * um : 0.0);
    if (in_heap) {
      ++heap_particles;
      heap_mass += sphere_mass(d);
    }
  }
};

Heap heap_under(const std::function<double(double)>& height, double blade, double bottom, double length,
                double d, int rows_y = 3) {
  Heap h;
  double highest = 0.0;
  for (double u = 0.0; u <= length; u += 0.1 * d) highest = std::max(highest, height(u));
  const double dz = d * std::sqrt(3.0) / 2.0;
  for (int row = 0;; ++row) {
    const double z = bottom - 2.0 * d + (row + 0.5) * dz;
    if (z > bottom + highest + d) break;
    for (int col = 0;; ++col) {
      const double x = blade + 0.5 * d + col * d + (row % 2) * 0.5 * d;
      if (x > blade + length) break;
      const double surface = bottom + std::max(0.0, height(x - blade));
      if (z + 0.5 * d > surface + 0.25 * d) continue;  // tops within a quarter diameter of the surface
      for (int j = 0; j < rows_y; ++j) h.add(Vec3(x, (j + 0.5) * d, z), d, z > bottom);
    }
  }
  return h;
}

// A planar slope at theta from the blade's face down to the ground.
std::function<double(double)> planar(double theta_deg, double height) {
  const double t = std::tan(theta_deg * pi / 180.0);
  return [=](double u) { return height - t * u; };
}

HeapRegion heap_region(double blade, double bottom, double window, double d) {
  HeapRegion h;
  h.blade_front = blade;
  h.blade_bottom = bottom;
  h.window = window;
  h.min_displacement = 25 * um;
  h.mean_diameter = d;
  return h;
}

HeapState analyze(const Heap& heap, const HeapRegion& region) {
  return analyze_heap(heap.bed.x, heap.bed.r, heap.bed.m, heap.moved, region);
}

// How far an angle moves when the horizontal run it is read over is off by one diameter: the
// envelope of a lattice of spheres puts each end of a slope within half a diameter of the ideal
// surface's, so a reading over `run` is good to about this.
double one_diameter_tolerance_deg(double theta_deg, double run, double d) {
  const double theta = theta_deg * pi / 180.0;
  return std::sin(theta) * std::cos(theta) * d / run * 180.0 / pi;
}

constexpr double blade = 500 * um, bottom = 250 * um, d20 = 20 * um;

TEST(HeapAnalysis, CleanPlanarSlopeReadsItsAngleByTheFitAndTheChord) {
  const double height = 300 * um;
  for (double theta : {25.0, 36.0, 45.0, 60.0}) {
    const double t = std::tan(theta * pi / 180.0);
    const Heap heap = heap_under(planar(theta, height), blade, bottom, 1000 * um, d20);
    const HeapState s = analyze(heap, heap_region(blade, bottom, 1000 * um, d20));
    ASSERT_TRUE(s.angle_valid) << theta << ": " << s.problem;
    EXPECT_EQ(s.verdict, HeapVerdict::valid);
    EXPECT_TRUE(s.problem.empty());
    // The fit reads between 85 % and 15 % of the height, the chord between 95 % and 5 %.
    EXPECT_NEAR(s.angle_deg, theta, one_diameter_tolerance_deg(theta, 0.7 * height / t, d20)) << theta;
    ASSERT_TRUE(s.chord_valid) << theta;
    EXPECT_NEAR(s.chord_angle_deg, theta, one_diameter_tolerance_deg(theta, 0.9 * height / t, d20)) << theta;
    // Crest and toe lie where the ideal surface is at 95 % and 5 % of its height, and on it: each
    // within a diameter along x (the lattice's spacing), so within d tan(theta) in z.
    auto surface = [&](double x) { return bottom + std::max(0.0, height - t * (x - blade)); };
    EXPECT_NEAR(s.crest_x - blade, 0.05 * height / t, d20) << theta;
    EXPECT_NEAR(s.toe_x - blade, 0.95 * height / t, d20) << theta;
    EXPECT_NEAR(s.crest_z, surface(s.crest_x), d20 * std::max(1.0, t)) << theta;
    EXPECT_NEAR(s.toe_z, surface(s.toe_x), d20 * std::max(1.0, t)) << theta;
    EXPECT_EQ(s.point_x.size(), 5u);
    EXPECT_GT(s.point_x.front() - blade, d20);  // clear of the blade's face
    EXPECT_LT(s.point_x.back(), blade + height / t + d20);
    EXPECT_LT(s.residual_rms, 0.5 * d20);
    EXPECT_EQ(s.particles, heap.heap_particles);
  }
}

TEST(HeapAnalysis, ConvexFrontReadsLowerByTheChordThanByTheFit) {
  // A block pushed by the blade: a nearly flat top falling 15 % of the height over 250 um, then a
  // planar 60 deg front. The fit (85 % to 15 %) lies on the front; the chord starts on the top.
  const double height = 300 * um, shoulder = 250 * um, front_deg = 60.0;
  const double t = std::tan(front_deg * pi / 180.0);
  auto block = [=](double u) {
    return u < shoulder ? height - 0.15 * height * u / shoulder : 0.85 * height - t * (u - shoulder);
  };
  const Heap heap = heap_under(block, blade, bottom, 1000 * um, d20);
  const HeapState s = analyze(heap, heap_region(blade, bottom, 1000 * um, d20));
  ASSERT_TRUE(s.angle_valid) << s.problem;
  ASSERT_TRUE(s.chord_valid);
  // The ideal chord: from the top's 95 % level to the front's 5 % level.
  const double u95 = shoulder * 0.05 / 0.15, u05 = shoulder + 0.8 * height / t;
  const double chord_deg = std::atan(0.9 * height / (u05 - u95)) * 180.0 / pi;
  const double fit_tolerance = one_diameter_tolerance_deg(front_deg, 0.7 * height / t, d20);
  const double chord_tolerance = one_diameter_tolerance_deg(chord_deg, u05 - u95, d20);
  EXPECT_NEAR(s.angle_deg, front_deg, fit_tolerance);
  EXPECT_NEAR(s.chord_angle_deg, chord_deg, chord_tolerance);
  EXPECT_LT(s.chord_angle_deg, s.angle_deg - (front_deg - chord_deg) / 2.0);
}

TEST(HeapAnalysis, JetClimbingTheBladeFaceIsRejected) {
  const double height = 200 * um;
  Heap heap = heap_under(planar(40.0, height), blade, bottom, 800 * um, d20);
  const HeapRegion region = heap_region(blade, bottom, 800 * um, d20);
  ASSERT_TRUE(analyze(heap, region).angle_valid);  // the heap alone reads
  // A column of particles against the face from the heap's top to 300 um above it.
  for (double z = bottom + height + 0.5 * d20; z < bottom + height + 300 * um; z += d20)
    for (int j = 0; j < 3; ++j) heap.add(Vec3(blade + 0.5 * d20, (j + 0.5) * d20, z), d20, true);
  const HeapState s = analyze(heap, region);
  EXPECT_FALSE(s.angle_valid);
  EXPECT_FALSE(s.chord_valid);
  EXPECT_EQ(s.verdict, HeapVerdict::climbs_face);
  EXPECT_NE(s.problem.find("blade's face"), std::string::npos) << s.problem;
  ASSERT_FALSE(s.point_x.empty());
  EXPECT_LT(s.point_x.front() - blade, d20);  // the fit's first point lies on the jet
  // The crest is the jet's top, not the heap's.
  EXPECT_GT(s.top_height, bottom + height + 250 * um);
}

TEST(HeapAnalysis, TinyHeapIsRejectedAsTooSmall) {
  // Two diameters high: a handful of particles, no slope to read.
  const Heap heap = heap_under(planar(40.0, 2 * d20), blade, bottom, 400 * um, d20);
  ASSERT_GT(heap.heap_particles, 0u);
  ASSERT_LT(heap.heap_particles, 50u);
  HeapRegion region = heap_region(blade, bottom, 400 * um, d20);
  const HeapState s = analyze(heap, region);
  EXPECT_FALSE(s.angle_valid);
  EXPECT_FALSE(s.chord_valid);
  EXPECT_EQ(s.verdict, HeapVerdict::too_small);
  EXPECT_EQ(s.problem.rfind("heap too small: " + std::to_string(heap.heap_particles) + " particles", 0), 0u)
      << s.problem;
  // By mass: enough particles, but lighter than the minimum.
  region.checks.min_particles = 0;
  region.checks.min_mass = 2.0 * heap.heap_mass;
  const HeapState by_mass = analyze(heap, region);
  EXPECT_EQ(by_mass.verdict, HeapVerdict::too_small);
  EXPECT_NEAR(by_mass.mass, heap.heap_mass, 1e-6 * heap.heap_mass);
}

TEST(HeapAnalysis, BrokenFrontFailsTheResidualButKeepsTheChord) {
  // A planar 40 deg slope with a flat terrace 200 um long half way down: the five points are not
  // on a line (on the ideal surface their rms about the fitted line is 24 um, 1.2 diameters).
  const double height = 300 * um, t = std::tan(40.0 * pi / 180.0), step_at = 0.5 * height / t;
  auto terraced = [=](double u) {
    if (u < step_at) return height - t * u;
    if (u < step_at + 200 * um) return 0.5 * height;
    return 0.5 * height - t * (u - step_at - 200 * um);
  };
  const Heap heap = heap_under(terraced, blade, bottom, 1000 * um, d20);
  const HeapRegion region = heap_region(blade, bottom, 1000 * um, d20);
  const HeapState s = analyze(heap, region);
  EXPECT_EQ(s.verdict, HeapVerdict::rough_fit) << s.problem;
  EXPECT_FALSE(s.angle_valid);
  EXPECT_GT(s.residual_rms, region.checks.max_residual_diameters * d20);
  EXPECT_NE(s.problem.find("residual"), std::string::npos) << s.problem;
  // The chord reads crest to toe over the terrace: 0.9 H over the slope's run plus the terrace.
  ASSERT_TRUE(s.chord_valid);
  const double run = 0.9 * height / t + 200 * um;
  const double chord_deg = std::atan(0.9 * height / run) * 180.0 / pi;
  EXPECT_NEAR(s.chord_angle_deg, chord_deg, one_diameter_tolerance_deg(chord_deg, run, d20));
}

TEST(HeapAnalysis, HeapMassCountsMovedParticlesAboveTheEdgeAheadOfTheBlade) {
  Bed b;
  std::vector<double> moved;
  auto add = [&](double x, double z, double dx) {
    b.add(Vec3(x * um, 0, z * um), 20 * um);
    moved.push_back(dx * um);
  };
  add(520, 270, 40);  // heap
  add(560, 300, 30);  // heap
  add(600, 270, 10);  // ahead but not moved: undisturbed reservoir
  add(520, 240, 40);  // moved but below the blade's lower edge
  add(480, 270, 40);  // behind the blade (left on the bed)
  HeapRegion h;
  h.blade_front = 500 * um;
  h.blade_bottom = 250 * um;
  h.window = 400 * um;
  h.min_displacement = 25 * um;
  const HeapState s = analyze_heap(b.x, b.r, b.m, moved, h);
  EXPECT_EQ(s.particles, 2u);
  EXPECT_NEAR(s.mass, 2 * sphere_mass(20 * um), 1e-20);
  EXPECT_THROW(analyze_heap(b.x, b.r, b.m, {}, h), std::invalid_argument);
  HeapRegion no_window = h;
  no_window.window = 0.0;
  EXPECT_THROW(analyze_heap(b.x, b.r, b.m, moved, no_window), std::invalid_argument);
}

TEST(HeapAnalysis, NothingAheadOfTheBladeGivesNoAngle) {
  HeapRegion h;
  h.blade_front = 500 * um;
  h.window = 400 * um;
  const HeapState s = analyze_heap({}, {}, {}, {}, h);
  EXPECT_FALSE(s.angle_valid);
  EXPECT_FALSE(s.problem.empty());
  EXPECT_EQ(s.mass, 0.0);
}

TEST(Statistics, MeanAndSampleStandardDeviation) {
  const MeanStd m = mean_std({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.std, std::sqrt(5.0 / 3.0), 1e-15);
  EXPECT_EQ(m.count, 4u);
  EXPECT_EQ(mean_std({7.0}).std, 0.0);
  EXPECT_EQ(mean_std({}).count, 0u);
}

// ---------------------------------------------------------------- plateau of the series

constexpr double no_angle = std::numeric_limits<double>::quiet_NaN();  // an invalid sample

std::vector<double> blade_positions(std::size_t n, double spacing) {
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = 200 * um + spacing * static_cast<double>(k);
  return x;
}

std::vector<HeapState> samples_of(const std::vector<double>& x, const std::vector<double>& angle,
                                  const std::vector<double>& chord) {
  std::vector<HeapState> out(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    out[k].blade_front = x[k];
    out[k].angle_valid = !std::isnan(angle[k]);
    out[k].angle_deg = angle[k];
    out[k].chord_valid = !std::isnan(chord[k]);
    out[k].chord_angle_deg = chord[k];
  }
  return out;
}

TEST(HeapPlateau, RisingThenFlatSeriesFindsTheFlatPart) {
  // 20 samples rising 1 deg per 25 um from 20 to 39 deg, then 20 at 40 +- 0.5 deg.
  const std::vector<double> x = blade_positions(40, 25 * um);
  std::vector<double> angle, chord;
  for (int k = 0; k < 40; ++k) {
    angle.push_back(k < 20 ? 20.0 + k : 40.0 + 0.5 * std::sin(1.7 * k));
    chord.push_back(angle.back() - 5.0);
  }
  const PlateauSettings settings{2.0, 250 * um};
  const SteadyHeap p = steady_heap(samples_of(x, angle, chord), settings);
  ASSERT_TRUE(p.found) << p.reason;
  EXPECT_TRUE(p.reason.empty());
  // The plateau holds every flat sample and at most the rise's last 4 deg (within 2 tol).
  EXPECT_LE(p.x_from, x[20]);
  EXPECT_GE(p.x_from, x[20] - 4.5 * 25 * um);
  EXPECT_DOUBLE_EQ(p.x_to, x.back());
  EXPECT_NEAR(p.angle.mean, 40.0, settings.tolerance_deg);
  EXPECT_NEAR(p.chord.mean, p.angle.mean - 5.0, 1e-9);  // over the same samples
  EXPECT_EQ(p.chord.count, p.angle.count);
  for (std::size_t k = p.first; k <= p.last; ++k) EXPECT_NEAR(angle[k], p.angle.mean, 2.0 * settings.tolerance_deg);
}

TEST(HeapPlateau, SeriesThatNeverSettlesHasNone) {
  // Rising 1 deg per 25 um: any 4 deg band spans 100 um of travel, short of 250 um.
  const std::vector<double> x = blade_positions(40, 25 * um);
  std::vector<double> angle;
  for (int k = 0; k < 40; ++k) angle.push_back(20.0 + k);
  const SteadyHeap p = steady_heap(samples_of(x, angle, angle), PlateauSettings{2.0, 250 * um});
  EXPECT_FALSE(p.found);
  EXPECT_EQ(p.reason.rfind("no plateau: ", 0), 0u) << p.reason;
  EXPECT_EQ(p.angle.count, 0u);
  // Nothing valid at all: none either.
  const std::vector<double> none(40, no_angle);
  const SteadyHeap q = steady_heap(samples_of(x, none, none), PlateauSettings{2.0, 250 * um});
  EXPECT_FALSE(q.found);
  EXPECT_EQ(q.reason.rfind("no plateau: ", 0), 0u) << q.reason;
}

TEST(HeapPlateau, ARunOfExactlyThePlateauTravelCounts) {
  // Blade positions summed from steps, as in a run: 10 steps of 10 um make 99.99999... um.
  std::vector<double> x{300 * um};
  for (int k = 0; k < 10; ++k) x.push_back(x.back() + 10 * um);
  const std::vector<double> angle(x.size(), 35.0);
  const SteadyHeap p = steady_heap(samples_of(x, angle, angle), PlateauSettings{2.0, 100 * um});
  EXPECT_TRUE(p.found) << p.reason;
  EXPECT_NEAR(p.x_to - p.x_from, 100 * um, 1e-12);
}

TEST(HeapPlateau, AnInvalidSampleEndsARunAndTiesGoToTheLaterRun) {
  const std::vector<double> x = blade_positions(21, 25 * um);
  std::vector<double> angle(21, 30.0);
  angle[10] = no_angle;  // two flat runs of 10 samples each (225 um), at 30 and at 50 deg
  for (int k = 11; k < 21; ++k) angle[k] = 50.0;
  const SampleRun run = longest_flat_run(x, angle, 2.0);
  ASSERT_TRUE(run.found);
  EXPECT_EQ(run.first, 11u);
  EXPECT_EQ(run.last, 20u);
  EXPECT_NEAR(run.travel, 9 * 25 * um, 1e-12);
  // The earlier run made longer wins.
  angle[10] = 31.0;
  const SampleRun longer = longest_flat_run(x, angle, 2.0);
  EXPECT_EQ(longer.first, 0u);
  EXPECT_EQ(longer.last, 10u);
  // A spike outside the band splits a run as an invalid sample does.
  std::vector<double> spiky(21, 30.0);
  spiky[5] = 80.0;
  const SampleRun split = longest_flat_run(x, spiky, 2.0);
  EXPECT_EQ(split.first, 6u);
  EXPECT_EQ(split.last, 20u);
}

}  // namespace
