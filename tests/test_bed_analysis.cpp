// The spreading analysis (studies/bed_analysis.hpp) on synthetic beds with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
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

// A heap leaning on the blade: a triangular lattice of 20 um spheres under the line
// z = top - tan(theta) (x - blade) above a flat bed at the blade's lower edge.
Bed wedge(double theta_deg, double blade, double bottom, double height, double d,
          std::vector<double>* moved = nullptr) {
  Bed b;
  const double t = std::tan(theta_deg * pi / 180.0);
  const double dz = d * std::sqrt(3.0) / 2.0;
  for (int row = 0; bottom + (row + 0.5) * dz < bottom + height + d; ++row) {
    const double z = bottom - 2.0 * d + (row + 0.5) * dz;  // starts two diameters below the edge
    for (int col = 0; col < 200; ++col) {
      const double x = blade + 0.5 * d + col * d + (row % 2) * 0.5 * d;
      const double surface = std::max(bottom, bottom + height - t * (x - blade));
      if (z + 0.5 * d > surface + 0.25 * d) continue;
      if (x > blade + 900e-6) break;
      b.add(Vec3(x, 0.0, z), d);
      if (moved) moved->push_back(z > bottom ? 40e-6 : 0.0);
    }
  }
  return b;
}

TEST(HeapAnalysis, FiveCrossFitRecoversTheSlopeOfASyntheticHeap) {
  for (double theta : {25.0, 36.0, 45.0}) {
    const double blade = 500 * um, bottom = 250 * um;
    std::vector<double> moved;
    const Bed b = wedge(theta, blade, bottom, 200 * um, 20 * um, &moved);
    HeapRegion h;
    h.blade_front = blade;
    h.blade_bottom = bottom;
    h.window = 800 * um;
    h.min_displacement = 25 * um;
    const HeapState s = analyze_heap(b.x, b.r, b.m, moved, h);
    ASSERT_TRUE(s.angle_valid) << theta << ": " << s.problem;
    EXPECT_NEAR(s.angle_deg, theta, 2.5) << theta;
    EXPECT_EQ(s.point_x.size(), 5u);
    EXPECT_GT(s.point_x.front(), blade);
    EXPECT_LT(s.point_x.back(), blade + 200 * um / std::tan(theta * pi / 180.0) + 20 * um);
  }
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

TEST(Statistics, SteadyAngleUsesValidSamplesInsideTheWindow) {
  std::vector<HeapState> samples(5);
  const double front[] = {100, 200, 300, 400, 500};
  const double angle[] = {10, 30, 32, 34, 90};
  for (int k = 0; k < 5; ++k) {
    samples[k].blade_front = front[k];
    samples[k].angle_deg = angle[k];
    samples[k].angle_valid = true;
  }
  samples[2].angle_valid = false;
  const MeanStd s = steady_angle(samples, 150, 450);
  EXPECT_EQ(s.count, 2u);
  EXPECT_DOUBLE_EQ(s.mean, 32.0);
}

}  // namespace
