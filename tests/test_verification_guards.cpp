// Engine guards and insertion:
//  - time-step policy (pb::choose_timestep) against the Rayleigh time of contact-physics.md;
//  - blow-up guard: pb::BlowUpError with the right particle ids, step and time;
//  - random insertion: no overlaps, exact counts from number fractions, reproducible by seed.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/insertion.hpp"
#include "core/simulation.hpp"
#include "core/timestep.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

// ---------------------------------------------------------------- time step

// T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double hand_rayleigh(double R, double E, double nu, double rho) {
  return pi * R * std::sqrt(rho * 2.0 * (1.0 + nu) / E) / (0.1631 * nu + 0.8766);
}

std::string four_digits(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

TEST(TimestepPolicy, PaperStepWarnsAndIsAccepted) {
  const pb::Material m = pbtest::paper_material();
  const double R = 6.5e-6;  // 13 um, the smallest particle of the seed
  const double tr = hand_rayleigh(R, 0.2e9, 0.3, 9187.0);
  EXPECT_REL_NEAR(pb::rayleigh_time(R, m), tr, 1e-12);
  pbtest::report("Rayleigh time of the 13 um particle [s]", pb::rayleigh_time(R, m), 2.41e-7,
                 "contact-physics.md");
  EXPECT_REL_NEAR(pb::rayleigh_time(R, m), 2.41e-7, 0.01);
  const pb::TimestepChoice c = pb::choose_timestep(4e-8, 0.0, R, m);
  pbtest::report("paper dt 4e-8 s as a fraction of T_R", c.fraction, 0.166, "contact-physics.md");
  EXPECT_EQ(c.timestep, 4e-8);
  EXPECT_REL_NEAR(c.fraction, 0.166, 0.01);
  EXPECT_REL_NEAR(c.rayleigh_time, tr, 1e-12);
  EXPECT_FALSE(c.warning.empty());  // above the customary 15 %
  EXPECT_NE(c.warning.find("T_R"), std::string::npos) << c.warning;
}

TEST(TimestepPolicy, PlainlyUnstableStepIsRefusedWithTheNumbers) {
  const pb::Material m = pbtest::paper_material();
  const double R = 6.5e-6, tr = hand_rayleigh(R, 0.2e9, 0.3, 9187.0);
  try {
    pb::choose_timestep(0.5 * tr, 0.0, R, m);
    FAIL() << "0.5 T_R was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    std::printf("[verify] refusal message: %s\n", what.c_str());
    EXPECT_NE(what.find("T_R = " + four_digits(tr)), std::string::npos) << what;
    EXPECT_NE(what.find("40 %"), std::string::npos) << what;  // the limit fraction
    EXPECT_NE(what.find(four_digits(0.4 * tr)), std::string::npos) << what;  // the limit step
  }
  // Just below the limit: accepted (with a warning).
  EXPECT_FALSE(pb::choose_timestep(0.39 * tr, 0.0, R, m).warning.empty());
  // A fraction instead of a step gives dt = fraction T_R; 10 % is quiet.
  const pb::TimestepChoice f = pb::choose_timestep(0.0, 0.1, R, m);
  EXPECT_REL_NEAR(f.timestep, 0.1 * tr, 1e-12);
  EXPECT_TRUE(f.warning.empty());
  EXPECT_THROW(pb::choose_timestep(0.0, 0.0, R, m), std::invalid_argument);
}

TEST(TimestepPolicy, RequestingExactlyTheCustomaryFractionDoesNotWarn) {
  // timestep_rayleigh_fraction = 0.15 is the bound itself and must not be reported as above it
  // (dt / T_R computed back from dt = 0.15 T_R may round to 0.15000000000000002).
  const pb::Material m = pbtest::paper_material();
  for (double R : {6.5e-6, 10.5e-6, 14e-6, 21e-6}) {
    const pb::TimestepChoice c = pb::choose_timestep(0.0, 0.15, R, m);
    EXPECT_TRUE(c.warning.empty()) << "R = " << R << ": " << c.warning;
  }
}

// ---------------------------------------------------------------- blow-up guard

pb::SimulationSettings small_box(double dt) {
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-5e-5);
  s.domain.max = Vec3::Constant(5e-5);
  s.gravity.initial = Vec3::Zero();
  s.timestep = dt;
  return s;
}

TEST(BlowUpGuard, HugeInitialOverlapStopsBeforeTheFirstStep) {
  omp_set_num_threads(1);
  pb::Simulation sim({pbtest::paper_material()}, {}, small_box(1e-8));
  const double R = 7e-6;
  sim.add_particle(Vec3(3e-5, 0, 0), 2 * R, 0);  // a bystander with a lower id
  const auto a = sim.add_particle(Vec3(0.25 * R, 0, 0), 2 * R, 0);
  const auto b = sim.add_particle(Vec3(-0.25 * R, 0, 0), 2 * R, 0);  // overlap 1.5 R
  try {
    sim.step();
    FAIL() << "no BlowUpError";
  } catch (const pb::BlowUpError& e) {
    EXPECT_EQ(std::min(e.particle_a, e.particle_b), a);
    EXPECT_EQ(std::max(e.particle_a, e.particle_b), b);
    EXPECT_EQ(e.step, 0);
    EXPECT_EQ(e.time, 0.0);
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos);
  }
}

TEST(BlowUpGuard, FastApproachIsCaughtAtTheStepTheOverlapExceedsTheLimit) {
  omp_set_num_threads(1);
  // No force acts before contact, so the motion is exact: surface gap g(n) = g0 - 2 v dt n.
  // R = 4 um, v = 1 m/s each, dt = 1 us, g0 = 8.5 um: g(4) = +0.5 um (apart),
  // g(5) = -1.5 um = 0.375 R > 0.3 R. The guard must fire in step 5 at t = 5 us.
  const double R = 4e-6, dt = 1e-6, g0 = 8.5e-6;
  pb::Simulation sim({pbtest::paper_material()}, {}, small_box(dt));
  const auto a = sim.add_particle(Vec3(R + 0.5 * g0, 0, 0), 2 * R, 0, Vec3(-1, 0, 0));
  const auto b = sim.add_particle(Vec3(-R - 0.5 * g0, 0, 0), 2 * R, 0, Vec3(1, 0, 0));
  try {
    for (int n = 0; n < 10; ++n) sim.step();
    FAIL() << "no BlowUpError";
  } catch (const pb::BlowUpError& e) {
    EXPECT_EQ(std::min(e.particle_a, e.particle_b), a);
    EXPECT_EQ(std::max(e.particle_a, e.particle_b), b);
    EXPECT_EQ(e.step, 5);
    EXPECT_REL_NEAR(e.time, 5e-6, 1e-12);
    const std::string what = e.what();
    EXPECT_NE(what.find("step 5"), std::string::npos) << what;
  }
}

// run() does each step's final kick and the next step's kick and drift in one sweep, so when the
// guard stops it, the state already holds the next step's kick and drift. The spreading study
// then removes the crushed particle and runs on: that must continue exactly as step() by step()
// does (no second kick and drift, none left out). Gravity on, so every step changes every state.
// With the default skin every step rebuilds the lists (the particles move 1 um a step); with a
// 15 um skin none does before the guard: both paths of a step are covered.
TEST(BlowUpGuard, RunContinuesAfterTheGuardExactlyAsStepDoes) {
  omp_set_num_threads(1);
  auto crush_and_go_on = [](bool by_run, double skin) {
    const double R = 4e-6, dt = 1e-6, g0 = 8.5e-6;  // as above: the guard fires in step 5
    pb::SimulationSettings s = small_box(dt);
    s.gravity.initial = Vec3(0, 0, -9.81);
    s.skin = skin;
    pb::Simulation sim({pbtest::paper_material()}, {}, s);
    sim.add_particle(Vec3(R + 0.5 * g0, 0, 0), 2 * R, 0, Vec3(-1, 0, 0));
    sim.add_particle(Vec3(-R - 0.5 * g0, 0, 0), 2 * R, 0, Vec3(1, 0, 0));
    sim.add_particle(Vec3(0, 3e-5, 0), 2 * R, 0, Vec3(0.3, -0.2, 0.1), Vec3(1e3, 0, 0));
    auto advance = [&](int steps) {
      if (by_run)
        sim.run(steps);
      else
        for (int n = 0; n < steps; ++n) sim.step();
    };
    try {
      advance(10);
      ADD_FAILURE() << "no BlowUpError";
    } catch (const pb::BlowUpError& e) {
      EXPECT_EQ(e.step, 5);
      pb::Particles& P = sim.particles();  // remove one of the two, as the spreading study does
      std::size_t i = 0;
      while (P.id[i] != e.particle_a) ++i;
      P.position[i].z() = s.domain.max.z() + 1.0;
      P.velocity[i].setZero();
      P.angular_velocity[i].setZero();
      sim.request_rebuild();
    }
    advance(10);
    return sim.particles();
  };
  for (const double skin : {0.0, 15e-6}) {  // 0: the default, 0.2 x the smallest diameter
    const pb::Particles a = crush_and_go_on(true, skin), b = crush_and_go_on(false, skin);
    ASSERT_EQ(a.id, b.id);  // the partner, thrown far by the deep contact, may have left the box
    ASSERT_FALSE(a.id.empty());
    EXPECT_EQ(a.id.back(), 2);  // the bystander
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a.position[i], b.position[i]) << "particle " << a.id[i] << ", skin " << skin;
      EXPECT_EQ(a.velocity[i], b.velocity[i]) << "particle " << a.id[i] << ", skin " << skin;
      EXPECT_EQ(a.angular_velocity[i], b.angular_velocity[i]) << "particle " << a.id[i];
    }
  }
}

TEST(BlowUpGuard, WallOverlapReportsTheParticleAndNoPartner) {
  omp_set_num_threads(1);
  pb::Wall floor;
  floor.name = "floor";
  floor.shape = pb::WallShape::plane;
  floor.point = Vec3(0, 0, -2e-5);
  floor.normal = Vec3::UnitZ();
  pb::Simulation sim({pbtest::paper_material()}, {floor}, small_box(1e-8));
  sim.add_particle(Vec3(2e-5, 2e-5, 2e-5), 14e-6, 0);
  const auto a = sim.add_particle(Vec3(0, 0, -2e-5 + 3e-6), 14e-6, 0);  // 4 um into the plane
  try {
    sim.step();
    FAIL() << "no BlowUpError";
  } catch (const pb::BlowUpError& e) {
    EXPECT_EQ(e.particle_a, a);
    EXPECT_EQ(e.particle_b, -1);
    EXPECT_EQ(e.step, 0);
  }
}

// Two spheres apart, one of them given `velocity` and `spin`: the run must stop at step 1 with a
// BlowUpError that names that particle alone.
void expect_first_step_blow_up_of(const Vec3& velocity, const Vec3& spin) {
  omp_set_num_threads(1);
  const double dt = 1e-8;
  pb::Simulation sim({pbtest::paper_material()}, {}, small_box(dt));
  sim.add_particle(Vec3(2e-5, 0, 0), 14e-6, 0, Vec3(0.1, 0, 0));
  const auto bad = sim.add_particle(Vec3(-2e-5, 0, 0), 14e-6, 0, velocity, spin);
  try {
    sim.run(3);
    FAIL() << "no BlowUpError";
  } catch (const pb::BlowUpError& e) {
    EXPECT_EQ(e.particle_a, bad);
    EXPECT_EQ(e.particle_b, -1);
    EXPECT_EQ(e.step, 1);
    EXPECT_REL_NEAR(e.time, dt, 1e-12);
  }
}

TEST(BlowUpGuard, NonFiniteVelocityIsReportedWithItsParticle) {
  expect_first_step_blow_up_of(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0), Vec3::Zero());
}

// The finiteness test also covers the spin (kick_and_drift's second reduction): an infinite
// angular velocity, with a finite position and no contact, stops the run at the first step,
// naming the particle. (Negative finite spins must not trip it: every rolling test checks that.)
TEST(BlowUpGuard, NonFiniteSpinIsReportedWithItsParticle) {
  expect_first_step_blow_up_of(Vec3::Zero(), Vec3(0, -std::numeric_limits<double>::infinity(), 0));
}

// ---------------------------------------------------------------- insertion

pb::InsertionSpec paper_spec(std::size_t n, std::uint64_t seed) {
  pb::InsertionSpec spec;
  spec.count = n;
  spec.region_min = Vec3(0, 0, 0);
  spec.region_max = Vec3(800e-6, 175e-6, 400e-6);
  spec.diameters = {13e-6, 21e-6, 28e-6, 42e-6};
  spec.number_fractions = {0.2, 0.2, 0.5, 0.1};
  spec.seed = seed;
  return spec;
}

pb::Domain paper_domain() {
  pb::Domain d;
  d.min = Vec3(0, 0, 0);
  d.max = Vec3(800e-6, 175e-6, 1000e-6);
  d.periodic = {false, true, false};
  return d;
}

TEST(Insertion, NoOverlapsExactCountsInsideRegion) {
  const pb::InsertionSpec spec = paper_spec(1000, 42);
  const pb::Domain dom = paper_domain();
  const auto out = pb::random_insertion(spec, dom, pb::Particles{}, {});
  ASSERT_EQ(out.size(), 1000u);
  std::map<double, std::size_t> count;
  for (const auto& s : out) ++count[s.diameter];
  EXPECT_EQ(count[13e-6], 200u);
  EXPECT_EQ(count[21e-6], 200u);
  EXPECT_EQ(count[28e-6], 500u);
  EXPECT_EQ(count[42e-6], 100u);
  std::size_t overlaps = 0;
  double closest = std::numeric_limits<double>::infinity();  // gap / sum of radii
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double ri = 0.5 * out[i].diameter;
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(out[i].position[a], spec.region_min[a] + ri * (1 - 1e-12));
      EXPECT_LE(out[i].position[a], spec.region_max[a] - ri * (1 - 1e-12));
    }
    for (std::size_t j = i + 1; j < out.size(); ++j) {
      Vec3 d = out[i].position - out[j].position;
      d.y() -= 175e-6 * std::round(d.y() / 175e-6);  // periodic y: minimum image
      const double sum = ri + 0.5 * out[j].diameter;
      if (d.norm() < sum) ++overlaps;
      closest = std::min(closest, d.norm() / sum - 1.0);
    }
  }
  pbtest::report("insertion: closest relative gap (>= 0)", closest, 0.0);
  EXPECT_EQ(overlaps, 0u);
  const double mean_d = (0.2 * 13 + 0.2 * 21 + 0.5 * 28 + 0.1 * 42) * 1e-6;
  double measured_mean = 0;
  for (const auto& s : out) measured_mean += s.diameter / out.size();
  EXPECT_REL_NEAR(measured_mean, mean_d, 1e-12);  // the paper's D_m = 25 um
}

TEST(Insertion, CountsFromFractionsAreExactAndSumToTheTotal) {
  const std::vector<double> f = {0.2, 0.2, 0.5, 0.1};
  for (std::size_t n : {0u, 1u, 7u, 10u, 33u, 999u, 1000u, 4500u}) {
    const auto c = pb::counts_from_fractions(n, f);
    std::size_t sum = 0;
    for (std::size_t k = 0; k < f.size(); ++k) {
      sum += c[k];
      EXPECT_LT(std::abs(static_cast<double>(c[k]) - f[k] * n), 1.0) << "n " << n << " k " << k;
    }
    EXPECT_EQ(sum, n);
  }
  // Multiples of 10: exactly N f.
  const auto c = pb::counts_from_fractions(4500, f);
  EXPECT_EQ(c, (std::vector<std::size_t>{900, 900, 2250, 450}));
}

TEST(Insertion, SameSeedSamePositionsOtherSeedOtherPositions) {
  const pb::Domain dom = paper_domain();
  const auto a = pb::random_insertion(paper_spec(300, 7), dom, pb::Particles{}, {});
  const auto b = pb::random_insertion(paper_spec(300, 7), dom, pb::Particles{}, {});
  const auto c = pb::random_insertion(paper_spec(300, 8), dom, pb::Particles{}, {});
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  std::size_t same_as_other_seed = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].diameter, b[i].diameter);
    same_as_other_seed += a[i].position == c[i].position;
  }
  EXPECT_EQ(same_as_other_seed, 0u);
}

TEST(Insertion, AvoidsExistingParticlesAndWalls) {
  const pb::Domain dom = paper_domain();
  pb::Particles existing;
  for (int k = 0; k < 20; ++k)
    existing.add(Vec3(40e-6 * (k + 1), 87.5e-6, 100e-6), 42e-6, 9187.0, 0);
  pb::Wall floor;
  floor.name = "floor";
  floor.shape = pb::WallShape::plane;
  floor.point = Vec3(0, 0, 60e-6);  // cuts through the region
  floor.normal = Vec3::UnitZ();
  pb::InsertionSpec spec = paper_spec(400, 3);
  const auto out = pb::random_insertion(spec, dom, existing, {floor});
  ASSERT_EQ(out.size(), 400u);
  for (const auto& s : out) {
    const double r = 0.5 * s.diameter;
    EXPECT_GE(s.position.z() - 60e-6, r);  // on the normal side, not touching the plane
    for (std::size_t k = 0; k < existing.size(); ++k) {
      Vec3 d = s.position - existing.position[k];
      d.y() -= 175e-6 * std::round(d.y() / 175e-6);
      EXPECT_GE(d.norm(), r + existing.radius[k]);
    }
  }
  // A region that cannot hold the spheres is refused.
  pb::InsertionSpec full = paper_spec(5000, 3);
  full.region_max = Vec3(200e-6, 175e-6, 100e-6);
  EXPECT_THROW(pb::random_insertion(full, dom, pb::Particles{}, {}), std::runtime_error);
}

}  // namespace
