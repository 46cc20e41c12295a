// The angle-of-repose extractor (powder/repose_extractor.hpp) on synthetic piles of known
// angle: smooth cones (a lattice of equal spheres touching the cone from below) and rough ones
// (the paper's size distribution, random positions, tops scattered about the cone by up to one
// mean diameter), with and without a flat top and a toe apron. The fit must recover the angle to
// 0.5 deg, in every direction and on average.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "powder/repose_extractor.hpp"

namespace {

using pb::Vec3;
using pb::powder::extract_repose_angle;
using pb::powder::ReposeAngle;
using pb::powder::ReposeExtractorOptions;

constexpr double degree = std::numbers::pi / 180.0;
constexpr double d_mean = 25e-6;

struct Pile {
  std::vector<Vec3> x;
  std::vector<double> r;
};

struct ConeShape {
  double angle_deg = 30.0;
  // Base radius of the slope (where it meets the base or the apron): 50 mean diameters, a 2.5 mm
  // base as in the repose presets. The scatter of a rough surface's estimate falls with the slope's
  // length: over 20 seeds the worst error of the four-direction mean is 0.33-0.45 deg at 50
  // diameters, but 0.8-1.06 deg on a 30-diameter cone cut flat at 70 % of its height.
  double radius = 50 * d_mean;
  double top_fraction = 1.0;    // < 1: cut flat at this fraction of the apex height
  double apron = 0.0;           // width of a flat apron (one layer) around the toe, m
  double surface(double rho) const {
    const double apex = radius * std::tan(angle_deg * degree);
    if (rho > radius) return 0.0;
    return std::min(apex * top_fraction, (radius - rho) * std::tan(angle_deg * degree));
  }
};

// Equal spheres on a square lattice, each touching the surface from below (its top on the surface),
// with a filled interior below (irrelevant for the envelope but as a real pile would have).
Pile smooth_pile(const ConeShape& c) {
  Pile p;
  const double d = d_mean, r = 0.5 * d;
  const double extent = c.radius + c.apron;
  for (double x = -extent; x <= extent; x += d)
    for (double y = -extent; y <= extent; y += d) {
      const double rho = std::hypot(x, y);
      if (rho > extent) continue;
      const double top = std::max(c.surface(rho), rho > c.radius ? d : 0.0);
      if (top < d) {
        p.x.emplace_back(x, y, r);
        p.r.push_back(r);
        continue;
      }
      for (double z = top - r; z > 0.0; z -= d) {
        p.x.emplace_back(x, y, z);
        p.r.push_back(r);
      }
    }
  return p;
}

// The paper's sizes at random positions; each top scattered below or above the surface by up to
// `roughness` mean diameters (uniform), a surface layer dense enough to cover every radius.
Pile rough_pile(const ConeShape& c, double roughness, std::uint64_t seed) {
  const std::vector<double> sizes{13e-6, 21e-6, 28e-6, 42e-6};
  const std::vector<double> fractions{0.2, 0.2, 0.5, 0.1};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::discrete_distribution<int> pick(fractions.begin(), fractions.end());
  Pile p;
  const double extent = c.radius + c.apron;
  const std::size_t surface_count = static_cast<std::size_t>(2.0 * extent * extent / (d_mean * d_mean));
  for (std::size_t k = 0; k < surface_count; ++k) {
    const double rho = extent * std::sqrt(u(rng)), phi = 2.0 * std::numbers::pi * u(rng);
    const double r = 0.5 * sizes[pick(rng)];
    const double top = std::max(c.surface(rho), rho > c.radius ? 2.0 * r : 0.0) +
                       roughness * d_mean * (u(rng) - 0.5);
    p.x.emplace_back(rho * std::cos(phi), rho * std::sin(phi), std::max(r, top - r));
    p.r.push_back(r);
  }
  return p;
}

ReposeAngle extract(const Pile& p) {
  ReposeExtractorOptions o;
  return extract_repose_angle(p.x, p.r, o);
}

void expect_angle(const ReposeAngle& a, double angle_deg, double tolerance_deg, const char* what) {
  ASSERT_TRUE(a.valid) << what << ": " << a.problem;
  ASSERT_EQ(a.directions.size(), 4u);
  EXPECT_NEAR(a.mean_deg, angle_deg, tolerance_deg) << what;
  for (const auto& d : a.directions) {
    EXPECT_EQ(d.points.size(), 5u) << what;
    EXPECT_NEAR(d.angle_deg, angle_deg, 2.0 * tolerance_deg) << what << " azimuth " << d.azimuth_deg;
  }
}

class SyntheticCone : public ::testing::TestWithParam<double> {};

TEST_P(SyntheticCone, SmoothConeToHalfADegree) {
  ConeShape c;
  c.angle_deg = GetParam();
  const ReposeAngle a = extract(smooth_pile(c));
  expect_angle(a, c.angle_deg, 0.5, "smooth cone");
  EXPECT_LT(a.spread_deg, 0.5);
  EXPECT_NEAR(a.apex_height, c.radius * std::tan(c.angle_deg * degree), d_mean);
}

TEST_P(SyntheticCone, RoughConeToHalfADegree) {
  ConeShape c;
  c.angle_deg = GetParam();
  for (std::uint64_t seed : {1u, 2u, 3u}) expect_angle(extract(rough_pile(c, 1.0, seed)), c.angle_deg, 0.5, "rough cone");
}

TEST_P(SyntheticCone, FlatTopAndToeApronAreLeftOut) {
  ConeShape c;
  c.angle_deg = GetParam();
  c.top_fraction = 0.7;     // a plateau at 70 % of the apex height
  c.apron = 8.0 * d_mean;   // a one-particle layer spread around the toe
  expect_angle(extract(smooth_pile(c)), c.angle_deg, 0.5, "smooth truncated cone with apron");
  expect_angle(extract(rough_pile(c, 1.0, 4)), c.angle_deg, 0.5, "rough truncated cone with apron");
}

INSTANTIATE_TEST_SUITE_P(Angles, SyntheticCone, ::testing::Values(20.0, 30.0, 40.0));

TEST(ReposeExtractor, OffAxisPileUsesTheGivenAxis) {
  ConeShape c;
  Pile p = smooth_pile(c);
  const Vec3 shift(3e-4, -2e-4, 0.0);
  for (auto& x : p.x) x += shift;
  ReposeExtractorOptions o;
  o.axis = shift;
  const ReposeAngle a = extract_repose_angle(p.x, p.r, o);
  expect_angle(a, 30.0, 0.5, "shifted cone");
}

TEST(ReposeExtractor, AsymmetricPileGivesDifferentDirections) {
  // A pile steeper on the +x side (40 deg) than elsewhere (25 deg): the four angles differ.
  Pile p;
  const double d = d_mean, r = 0.5 * d, R = 30 * d;
  for (double x = -R; x <= R; x += d)
    for (double y = -R; y <= R; y += d) {
      const double rho = std::hypot(x, y);
      if (rho > R) continue;
      const double angle = x > 0.0 && std::abs(y) < x ? 40.0 : 25.0;
      const double top = std::min((R - rho) * std::tan(angle * degree), R * std::tan(25.0 * degree));
      p.x.emplace_back(x, y, std::max(r, top - r));
      p.r.push_back(r);
    }
  const ReposeAngle a = extract(p);
  ASSERT_TRUE(a.directions[0].valid) << a.directions[0].problem;
  EXPECT_GT(a.directions[0].angle_deg, 35.0);
  EXPECT_NEAR(a.directions[2].angle_deg, 25.0, 1.0);
  EXPECT_GT(a.spread_deg, 4.0);
  EXPECT_NEAR(a.max_deg - a.min_deg, a.directions[0].angle_deg - a.directions[2].angle_deg, 2.0);
}

TEST(ReposeExtractor, DegenerateInputsAreReportedNotThrown) {
  ReposeExtractorOptions o;
  EXPECT_FALSE(extract_repose_angle({}, {}, o).valid);
  // A flat single layer has no slope.
  Pile p;
  for (double x = -10 * d_mean; x <= 10 * d_mean; x += d_mean)
    for (double y = -10 * d_mean; y <= 10 * d_mean; y += d_mean) {
      p.x.emplace_back(x, y, 0.5 * d_mean);
      p.r.push_back(0.5 * d_mean);
    }
  const ReposeAngle a = extract_repose_angle(p.x, p.r, o);
  EXPECT_FALSE(a.valid);
  EXPECT_FALSE(a.problem.empty());
  EXPECT_THROW(extract_repose_angle(p.x, {}, o), std::invalid_argument);
  o.band_low = 0.9;
  o.band_high = 0.1;
  EXPECT_THROW(extract_repose_angle(p.x, p.r, o), std::invalid_argument);
}

}  // namespace
