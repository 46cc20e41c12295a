// Engine-level verification: energy conservation of the elastic gas, periodic images, thread
// determinism, neighbour lists against brute force, tangential history across rebuilds.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "core/contact_batch.hpp"
#include "core/insertion.hpp"
#include "core/material.hpp"
#include "core/simulation.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

using IdPair = std::pair<std::int64_t, std::int64_t>;

// Touching pairs as the engine's lists say (at the last force evaluation), as sorted id pairs.
std::multiset<IdPair> engine_touching(const pb::Simulation& sim) {
  const auto& L = sim.contact_lists();
  const auto& id = sim.particles().id;
  std::multiset<IdPair> out;
  for (std::size_t i = 0; i + 1 < L.pair_begin.size(); ++i)
    for (std::uint32_t p = L.pair_begin[i]; p < L.pair_begin[i + 1]; ++p)
      if (L.pair_touching[p]) {
        const auto a = id[i], b = id[L.pair_partner[p]];
        out.insert({std::min(a, b), std::max(a, b)});
      }
  return out;
}

// The minimum image written independently of the engine's: the nearest integer multiple of L.
Vec3 independent_minimum_image(Vec3 d, const pb::Domain& D) {
  for (int a = 0; a < 3; ++a)
    if (D.periodic[a]) {
      const double L = D.max[a] - D.min[a];
      d[a] -= L * std::round(d[a] / L);
    }
  return d;
}

// Brute force O(N^2) with the independent minimum image.
std::multiset<IdPair> brute_force_touching(const pb::Simulation& sim) {
  const auto& P = sim.particles();
  const pb::Domain& D = sim.settings().domain;
  std::multiset<IdPair> out;
  for (std::size_t i = 0; i < P.size(); ++i)
    for (std::size_t j = i + 1; j < P.size(); ++j) {
      const Vec3 d = independent_minimum_image(P.position[i] - P.position[j], D);
      const double s = P.radius[i] + P.radius[j];
      if (d.squaredNorm() < s * s)
        out.insert({std::min(P.id[i], P.id[j]), std::max(P.id[i], P.id[j])});
    }
  return out;
}

// Tangential spring of the contact between ids a and b, as xi of a relative to b (the engine
// stores xi of the lower slot relative to its partner). Returns false if the pair is not listed.
bool spring_of(const pb::Simulation& sim, std::int64_t a, std::int64_t b, Vec3& xi,
               bool& touching) {
  const auto& L = sim.contact_lists();
  const std::size_t sa = pbtest::slot_of(sim, a), sb = pbtest::slot_of(sim, b);
  const std::size_t lo = std::min(sa, sb), hi = std::max(sa, sb);
  for (std::uint32_t p = L.pair_begin[lo]; p < L.pair_begin[lo + 1]; ++p)
    if (L.pair_partner[p] == hi) {
      xi = (lo == sa ? 1.0 : -1.0) * L.pair_spring[p];
      touching = L.pair_touching[p] != 0;
      return true;
    }
  return false;
}

pb::Material elastic_paper() {
  pb::Material m = pbtest::paper_material();
  m.restitution = 1.0;
  m.sliding_friction = 0.0;
  m.rolling_friction = 0.0;
  m.cohesion_energy_density = 0.0;
  return m;
}

// ---------------------------------------------------------------- energy

// 100 elastic, frictionless spheres (25 um) in a fully periodic box, no gravity. Velocity Verlet
// is symplectic: with a force that vanishes between contacts, the energy error is bounded and
// returns to ~0 after each collision; what remains comes from the non-smooth onset of the Hertz
// force (F ~ delta^(3/2)) and is O((dt / t_c)^2) per collision at most. With dt = t_c / 200 of
// the fastest collisions (t_c ~ v^(-1/5), so every collision is resolved by >= 200 steps) the
// accumulated drift must stay below 1e-6 of the total energy.
TEST(EnergyConservation, ElasticGasInPeriodicBox) {
  omp_set_num_threads(1);  // 100 particles: a second thread would only add barriers
  const pb::Material m = elastic_paper();
  const double d = 25e-6, L = 150e-6;  // volume fraction 100 (pi/6) d^3 / L^3 = 0.24
  pb::SimulationSettings s;
  s.domain.min = Vec3::Zero();
  s.domain.max = Vec3::Constant(L);
  s.domain.periodic = {true, true, true};
  s.gravity.initial = Vec3::Zero();
  const double vmax = 0.5;  // per component
  const double mass = pbtest::sphere_mass(0.5 * d, m.density);
  const double ystar = pbtest::hand_ystar(0.2e9, 0.3, 0.2e9, 0.3);
  const double tc_fast =
      pbtest::hertz_contact_time(0.5 * mass, 0.25 * d, ystar, 2.0 * std::sqrt(3.0) * vmax);
  s.timestep = tc_fast / 200.0;
  pb::Simulation sim({m}, {}, s);
  pb::InsertionSpec spec;
  spec.count = 100;
  spec.region_min = s.domain.min;
  spec.region_max = s.domain.max;
  spec.diameters = {d};
  spec.number_fractions = {1.0};
  spec.seed = 7;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-vmax, vmax);
  for (const auto& p : pb::random_insertion(spec, s.domain, sim.particles(), {}))
    sim.add_particle(p.position, p.diameter, 0, Vec3(u(rng), u(rng), u(rng)),
                     Vec3(u(rng), u(rng), u(rng)) * 1e4);
  sim.prepare();
  auto momentum = [&] {
    Vec3 p = Vec3::Zero();
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      p += sim.particles().mass[i] * sim.particles().velocity[i];
    return p;
  };
  const Vec3 p0 = momentum();
  const double e0 = sim.kinetic_energy() + sim.elastic_energy();
  std::vector<double> rel;  // (E - E0) / E0 every 100 steps
  std::size_t collisions_seen = 0, prev_contacts = 0;
  const long steps = 100000;
  for (long n = 1; n <= steps; ++n) {
    sim.step();
    const std::size_t c = sim.contact_count();
    if (c > prev_contacts) collisions_seen += c - prev_contacts;
    prev_contacts = c;
    if (n % 100 == 0) rel.push_back((sim.kinetic_energy() + sim.elastic_energy() - e0) / e0);
  }
  // The full-step energy of velocity Verlet oscillates while contacts are active (by
  // O((dt/t_c)^2) of the energy in those contacts) and returns after them; the drift is the
  // change of its mean: last tenth of the run against the first tenth.
  const std::size_t tenth = rel.size() / 10;
  double first = 0, last = 0, worst = 0;
  for (std::size_t k = 0; k < tenth; ++k) {
    first += rel[k] / tenth;
    last += rel[rel.size() - 1 - k] / tenth;
  }
  for (double r : rel) worst = std::max(worst, std::abs(r));
  pbtest::report("elastic gas: energy drift (mean of last tenth - first tenth) / E0", last - first,
                 0.0, "bound 1e-6");
  pbtest::report("elastic gas: |E_end - E_0| / E_0 after 1e5 steps", std::abs(rel.back()), 0.0);
  pbtest::report("elastic gas: max |E - E_0| / E_0 sampled every 100 steps", worst, 0.0,
                 "in-contact oscillation, bound 1e-5");
  pbtest::report("elastic gas: contacts started", static_cast<double>(collisions_seen), 0.0);
  pbtest::report("elastic gas: dt / t_c(fastest)", s.timestep / tc_fast, 1.0 / 200.0);
  EXPECT_LT(std::abs(last - first), 1e-6);
  EXPECT_LT(std::abs(rel.back()), 1e-5);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(collisions_seen, 1000u);  // the run does exercise many contacts
  EXPECT_GT(sim.rebuild_count(), 10);
  // Linear momentum is conserved to round-off (pair forces are exactly opposite).
  EXPECT_LT((momentum() - p0).norm(), 1e-12 * mass * vmax * 100);
}

// ---------------------------------------------------------------- periodic images

pb::SimulationSettings periodic_box(double L, double dt) {
  pb::SimulationSettings s;
  s.domain.min = Vec3::Zero();
  s.domain.max = Vec3::Constant(L);
  s.domain.periodic = {true, true, true};
  s.gravity.initial = Vec3::Zero();
  s.timestep = dt;
  return s;
}

// The force pass adds the image shift stored with each list pair instead of calling
// minimum_image: for any separation the two must agree bit for bit, on every mix of periodic axes
// (including none) and for separations near +-L/2 and +-L, where the image flips.
TEST(PeriodicImages, StoredImageShiftEqualsTheMinimumImage) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int mask = 0; mask < 8; ++mask) {
    pb::Domain domain;
    domain.min = Vec3(-1.5e-4, 2e-5, 0.0);
    domain.max = Vec3(1.75e-4, 1.95e-4, 3e-4);
    for (int a = 0; a < 3; ++a) domain.periodic[a] = (mask >> a) & 1;
    const auto shifts = domain.image_shifts();
    const Vec3 L = domain.length();
    for (int k = 0; k < 20000; ++k) {
      Vec3 d(unit(rng), unit(rng), unit(rng));
      d = d.cwiseProduct(L);  // within (-L, L) per axis: every image case
      if (k % 4 == 0) d.x() = std::nextafter(0.5 * L.x(), k % 8 ? 1.0 : -1.0);  // at the flip
      Vec3 expected = d;
      domain.minimum_image(expected);
      const std::uint8_t code = domain.image_code(d);
      ASSERT_LT(code, pb::Domain::image_codes);
      const Vec3 got = d + shifts[code];
      for (int a = 0; a < 3; ++a) {
        ASSERT_EQ(std::memcmp(&got[a], &expected[a], sizeof(double)), 0)
            << "mask " << mask << " axis " << a << " d " << d.transpose();
        if (!domain.periodic[a]) {
          ASSERT_EQ(shifts[code][a], 0.0);
        }
      }
    }
  }
}

// Dyadic coordinates: every coordinate and the separation a + b have few significant bits, so
// (c + a) - (c - b) and a - (L - b) + L are exact; the two pairs then see bit-identical
// separations and velocities, and every force and torque component must be identical.
TEST(PeriodicImages, PairAcrossCornerFeelsExactlyTheSameForce) {
  omp_set_num_threads(1);
  const double u = std::ldexp(1.0, -10);  // 2^-10 m
  const double L = 16 * u, R = u;         // box 16 R; cell 2.4 R: 6 cells per axis
  pb::Material m = pbtest::paper_material();  // damping, friction, rolling and cohesion all on
  m.cohesion_energy_density = 1e5;
  pb::Simulation sim({m}, {}, periodic_box(L, 1e-6));
  const Vec3 half_sep = Vec3(0.9375, 0.25, 0.125) * u;  // |2 half_sep| = 1.957 R: overlap 4.3 % R
  const Vec3 c = Vec3::Constant(0.5 * L);
  const Vec3 vi(0.01, -0.02, 0.005), vj(-0.03, 0.01, 0.02), wi(5, -3, 2), wj(-1, 4, 7);
  const auto mid_i = sim.add_particle(c + half_sep, 2 * R, 0, vi, wi);
  const auto mid_j = sim.add_particle(c - half_sep, 2 * R, 0, vj, wj);
  // Same pair with i just inside the corner (0, 0, 0) and j just inside (L, L, L).
  const auto per_i = sim.add_particle(half_sep, 2 * R, 0, vi, wi);
  const auto per_j = sim.add_particle(Vec3::Constant(L) - half_sep, 2 * R, 0, vj, wj);
  sim.prepare();
  ASSERT_EQ(sim.contact_count(), 2u);
  const auto& P = sim.particles();
  for (auto [a, b] : {std::pair{mid_i, per_i}, std::pair{mid_j, per_j}}) {
    const std::size_t sa = pbtest::slot_of(sim, a), sb = pbtest::slot_of(sim, b);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(P.force[sa][k], P.force[sb][k]) << "component " << k;
      EXPECT_EQ(P.torque[sa][k], P.torque[sb][k]) << "component " << k;
    }
    EXPECT_GT(P.force[sa].norm(), 0.0);
    EXPECT_GT(P.torque[sa].norm(), 0.0);
  }
}

// General coordinates: a colliding, frictional, cohesive pair once in the middle of the box and
// once straddling a corner, run through the whole contact with rebuilds and wrapping. The two
// evolutions differ only by round-off of the absolute coordinates (ulp(L) / R ~ 1e-16 per
// step), so the relative state agrees to a tolerance far below any physical effect.
TEST(PeriodicImages, CollisionAcrossBoundaryMatchesCollisionInside) {
  omp_set_num_threads(1);
  const double R = 10.5e-6, L = 7.3e-5;
  pb::Material m = pbtest::paper_material();
  pb::Simulation sim({m}, {}, periodic_box(L, 2e-8));
  const Vec3 sep = Vec3(1.3, 0.7, -0.4).normalized() * (2.0 * R + 0.3e-6);  // just apart
  const Vec3 vi(-0.21, -0.1, 0.07), vj(0.18, 0.05, -0.02), wi(3e3, -1e3, 2e3), wj(-2e3, 4e3, 1e3);
  const Vec3 c(0.51 * L, 0.47 * L, 0.53 * L);
  const Vec3 corner(1.1e-7, L - 0.9e-7, 0.3e-7);
  const auto mi = sim.add_particle(c + 0.5 * sep, 2 * R, 0, vi, wi);
  const auto mj = sim.add_particle(c - 0.5 * sep, 2 * R, 0, vj, wj);
  Vec3 xi = corner + 0.5 * sep, xj = corner - 0.5 * sep;
  sim.settings().domain.wrap(xi);
  sim.settings().domain.wrap(xj);
  const auto ci = sim.add_particle(xi, 2 * R, 0, vi, wi);
  const auto cj = sim.add_particle(xj, 2 * R, 0, vj, wj);
  // Pairs stay far from each other: no cross contacts.
  std::size_t max_contacts = 0;
  for (int n = 0; n < 1500; ++n) {
    sim.step();
    max_contacts = std::max(max_contacts, sim.contact_count());
  }
  EXPECT_EQ(max_contacts, 2u);  // both pairs collided (and only they)
  const auto& P = sim.particles();
  const auto s = [&](std::int64_t id) { return pbtest::slot_of(sim, id); };
  Vec3 d_mid = P.position[s(mi)] - P.position[s(mj)];
  Vec3 d_per = P.position[s(ci)] - P.position[s(cj)];
  sim.settings().domain.minimum_image(d_mid);
  sim.settings().domain.minimum_image(d_per);
  EXPECT_LT((d_mid - d_per).norm(), 1e-9 * R);
  for (auto [a, b] : {std::pair{mi, ci}, std::pair{mj, cj}}) {
    EXPECT_LT((P.velocity[s(a)] - P.velocity[s(b)]).norm(), 1e-9 * vi.norm());
    EXPECT_LT((P.angular_velocity[s(a)] - P.angular_velocity[s(b)]).norm(), 1e-9 * wi.norm());
  }
  // The collision did change the state (so the comparison is not trivially between free flights).
  EXPECT_GT((P.velocity[s(mi)] - vi).norm(), 0.01 * vi.norm());
}

// ---------------------------------------------------------------- threads

struct FinalState {
  std::vector<std::int64_t> id;
  std::vector<Vec3> x, v, w;
  std::int64_t rebuilds = 0;
};

// one_step_at_a_time: 4000 calls of step() instead of run(4000), which does each step's final
// kick and the next step's kick and drift in one sweep.
FinalState pour(int threads, bool one_step_at_a_time = false) {
  omp_set_num_threads(threads);
  const pb::Material m = pbtest::paper_material();
  pb::SimulationSettings s;
  s.domain.min = Vec3(0, 0, 0);
  s.domain.max = Vec3(400e-6, 175e-6, 600e-6);
  s.domain.periodic = {true, true, false};
  s.timestep = 4e-8;
  s.sort_interval = 2;
  s.min_particles_for_threads = 0;  // both thread counts must really run threaded
  pb::Wall floor;
  floor.name = "floor";
  floor.shape = pb::WallShape::plane;
  floor.normal = Vec3::UnitZ();
  floor.material = 0;
  pb::Simulation sim({m}, {floor}, s);
  pb::InsertionSpec spec;
  spec.count = 500;
  spec.region_min = Vec3(0, 0, 0);
  spec.region_max = Vec3(400e-6, 175e-6, 300e-6);
  spec.diameters = {13e-6, 21e-6, 28e-6, 42e-6};
  spec.number_fractions = {0.2, 0.2, 0.5, 0.1};
  spec.seed = 2024;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (const auto& p : pb::random_insertion(spec, s.domain, sim.particles(), {floor}))
    sim.add_particle(p.position, p.diameter, 0, Vec3(u(rng), u(rng), u(rng) - 1.0));
  if (one_step_at_a_time)
    for (int k = 0; k < 4000; ++k) sim.step();
  else
    sim.run(4000);
  FinalState f;
  const auto& P = sim.particles();
  f.id = P.id;
  f.x = P.position;
  f.v = P.velocity;
  f.w = P.angular_velocity;
  f.rebuilds = sim.rebuild_count();
  // The step profile accounts for every step and for each thread's share of both passes.
  const pb::StepProfile& prof = sim.profile();
  EXPECT_EQ(prof.steps, 4000);
  EXPECT_EQ(prof.pair_pass_s.size(), static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    EXPECT_GT(prof.pair_pass_s[t], 0.0) << "thread " << t;
    EXPECT_GT(prof.gather_pass_s[t], 0.0) << "thread " << t;
    EXPECT_LE(prof.pair_pass_s[t] + prof.gather_pass_s[t], prof.force_s) << "thread " << t;
  }
  EXPECT_GT(prof.rebuild_s, 0.0);
  EXPECT_GT(sim.contact_count(), 100u);
  EXPECT_GT(sim.wall_contact_count(), 10u);
  return f;
}

TEST(Threads, OneAndTwoThreadsGiveBitIdenticalPour) {
  const FinalState a = pour(1);
  const FinalState b = pour(2);
  omp_set_num_threads(2);
  pbtest::report("pour: rebuilds in 4000 steps", static_cast<double>(a.rebuilds), 0.0);
  EXPECT_GT(a.rebuilds, 20);  // several rebuilds, every second one with a spatial sort
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  ASSERT_EQ(a.id, b.id);  // same order after the sorts
  ASSERT_EQ(a.x.size(), b.x.size());
  EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.w.data(), b.w.data(), a.w.size() * sizeof(Vec3)));
}

TEST(Threads, RunGivesTheTrajectoryOfSingleStepsOnOneAndTwoThreads) {
  // run() fuses the final kick of one step with the kick and drift of the next (and decides the
  // next rebuild from displacements found in the previous step's force region); step() does not.
  // Both must do the same operations in the same order, across rebuilds and sorts.
  for (const int threads : {1, 2}) {
    const FinalState fused = pour(threads);
    const FinalState single = pour(threads, true);
    EXPECT_EQ(fused.rebuilds, single.rebuilds) << threads << " thread(s)";
    ASSERT_EQ(fused.id, single.id) << threads << " thread(s)";
    EXPECT_EQ(0, std::memcmp(fused.x.data(), single.x.data(), fused.x.size() * sizeof(Vec3)));
    EXPECT_EQ(0, std::memcmp(fused.v.data(), single.v.data(), fused.v.size() * sizeof(Vec3)));
    EXPECT_EQ(0, std::memcmp(fused.w.data(), single.w.data(), fused.w.size() * sizeof(Vec3)));
  }
  omp_set_num_threads(2);
}

TEST(Threads, ATeamSmallerThanPlannedStillCoversEveryParticle) {
  // Inside an outer parallel region (nested regions disabled) the engine plans for 2 threads but
  // the runtime gives each of its regions 1: every range must still be done, in the same order.
  const FinalState a = pour(1);
  FinalState b;
  omp_set_max_active_levels(1);
#pragma omp parallel num_threads(2)
#pragma omp single
  b = pour(2);
  omp_set_num_threads(2);
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.w.data(), b.w.data(), a.w.size() * sizeof(Vec3)));
}

// ---------------------------------------------------------------- neighbour lists

// A random aggregate in a periodic box of edge L: each new sphere is placed touching a random
// earlier one (overlap up to 20 % of the smaller radius, random direction) unless it overlaps any
// other by more than that; one in ten is placed anywhere. Many contacts, many cells, periodic
// images included; radii 21 and 6.5 um (42 and 13 um, about 1:4 in number).
struct Aggregate {
  std::vector<Vec3> x;
  std::vector<double> r;
};

Aggregate random_aggregate(double L, std::size_t count, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> gauss;
  std::vector<Vec3> xs;
  std::vector<double> rs;
  for (int k = 0; k < 200000 && xs.size() < count; ++k) {
    const double r = (k % 5 == 0) ? 21e-6 : 6.5e-6;
    Vec3 x;
    if (xs.empty() || k % 10 == 0) {
      x = Vec3(u(rng), u(rng), u(rng)) * L;
    } else {
      const std::size_t j = static_cast<std::size_t>(u(rng) * xs.size());
      const Vec3 dir = Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized();
      x = xs[j] + dir * (r + rs[j] - 0.2 * u(rng) * std::min(r, rs[j]));
      for (int a = 0; a < 3; ++a) x[a] -= L * std::floor(x[a] / L);
    }
    bool ok = true;
    for (std::size_t j = 0; j < xs.size() && ok; ++j) {
      Vec3 d = x - xs[j];
      for (int a = 0; a < 3; ++a) d[a] -= L * std::round(d[a] / L);
      ok = r + rs[j] - d.norm() < 0.2 * std::min(r, rs[j]);
    }
    if (!ok) continue;
    xs.push_back(x);
    rs.push_back(r);
  }
  return {xs, rs};
}

TEST(NeighbourLists, TouchingPairsEqualBruteForceWithSizeRatio3p2) {
  omp_set_num_threads(2);
  // A soft material (E 2 MPa) so that the random initial overlaps release little energy.
  pb::Material m = pbtest::paper_material();
  m.youngs_modulus = 2e6;
  const double L = 250e-6;
  pb::SimulationSettings s = periodic_box(L, 4e-8);
  s.max_overlap_fraction = 1.0;  // a dense random packing, not a physical run
  s.sort_interval = 3;
  pb::Simulation sim({m}, {}, s);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> v(-0.5, 0.5);
  const Aggregate agg = random_aggregate(L, 800, rng);
  const std::vector<Vec3>& xs = agg.x;
  const std::vector<double>& rs = agg.r;
  for (std::size_t k = 0; k < xs.size(); ++k)
    sim.add_particle(xs[k], 2 * rs[k], 0, Vec3(v(rng), v(rng), v(rng)));
  sim.prepare();
  std::size_t checked = 0, min_touching = 1u << 30, mixed_pairs = 0;
  {
    const auto& P = sim.particles();
    for (const auto& [a, b] : brute_force_touching(sim))
      mixed_pairs += P.radius[pbtest::slot_of(sim, a)] != P.radius[pbtest::slot_of(sim, b)];
  }
  for (int round = 0; round < 8; ++round) {
    const auto engine = engine_touching(sim);
    const auto brute = brute_force_touching(sim);
    EXPECT_EQ(engine, brute) << "round " << round;
    // No pair is listed twice (a double entry would count its force twice).
    EXPECT_EQ(std::set<IdPair>(engine.begin(), engine.end()).size(), engine.size());
    min_touching = std::min(min_touching, brute.size());
    std::printf("[verify] neighbour lists round %d: %zu touching pairs (engine %zu)\n", round,
                brute.size(), engine.size());
    ++checked;
    sim.run(60);
  }
  pbtest::report("neighbour lists: particles", static_cast<double>(xs.size()), 0.0);
  pbtest::report("neighbour lists: fewest touching pairs in a check", static_cast<double>(min_touching), 0.0);
  pbtest::report("neighbour lists: rebuilds", static_cast<double>(sim.rebuild_count()), 0.0);
  EXPECT_GT(min_touching, 400u);
  EXPECT_GT(mixed_pairs, 100u);  // 13-42 um contacts, the case a too-small cell would miss
  EXPECT_GT(sim.rebuild_count(), 5);
}

// ---------------------------------------------------------------- force assembly

// Every particle's force and torque at the first evaluation (springs zero, no history increment)
// equals the brute-force O(N^2) sum of the pair law over all touching pairs, each pair's force
// added to both particles, plus gravity. On two threads the particles are cut into two ranges, so
// pairs across the cut take the stored-reaction path of pass 2.
struct ForceCheck {
  double force_error = 0.0, torque_error = 0.0;  // largest per-particle difference, relative
  std::size_t touching = 0;
};

ForceCheck brute_force_check(int threads) {
  omp_set_num_threads(threads);
  pb::Material m = pbtest::paper_material();
  m.youngs_modulus = 2e6;
  const double L = 250e-6;
  pb::SimulationSettings s = periodic_box(L, 4e-8);
  s.gravity.initial = Vec3(1.0, -2.0, -9.81);
  s.max_overlap_fraction = 1.0;
  s.min_particles_for_threads = 0;
  pb::Simulation sim({m}, {}, s);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> v(-0.5, 0.5);
  const Aggregate agg = random_aggregate(L, 800, rng);
  for (std::size_t k = 0; k < agg.x.size(); ++k)
    sim.add_particle(agg.x[k], 2 * agg.r[k], 0, Vec3(v(rng), v(rng), v(rng)),
                     Vec3(v(rng), v(rng), v(rng)) * 2e5);
  sim.prepare();
  const auto& P = sim.particles();
  const std::size_t n = P.size();
  const pb::ContactParameters params = pb::particle_pair_parameters(m, m);
  std::vector<Vec3> force(n), torque(n, Vec3::Zero());
  for (std::size_t i = 0; i < n; ++i) force[i] = P.mass[i] * s.gravity.initial;
  ForceCheck out;
  double largest_force = 0.0, largest_torque = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3 d = independent_minimum_image(P.position[i] - P.position[j], s.domain);
      const double r = d.norm(), ri = P.radius[i], rj = P.radius[j];
      if (!(r < ri + rj)) continue;
      const pb::ContactKinematics kin = pb::pair_kinematics(
          d, r, ri, rj, ri * rj / (ri + rj), P.mass[i] * P.mass[j] / (P.mass[i] + P.mass[j]), params,
          P.velocity[i] - P.velocity[j], P.angular_velocity[i], P.angular_velocity[j]);
      const pb::ContactResult res = pb::evaluate_contact(kin, params, Vec3::Zero(), 0.0);
      force[i] += res.force_on_i;
      force[j] -= res.force_on_i;
      torque[i] += res.torque_on_i;
      torque[j] += res.torque_on_j;
      largest_force = std::max(largest_force, res.force_on_i.norm());
      largest_torque = std::max({largest_torque, res.torque_on_i.norm(), res.torque_on_j.norm()});
      ++out.touching;
    }
  for (std::size_t i = 0; i < n; ++i) {
    out.force_error = std::max(out.force_error, (P.force[i] - force[i]).norm() / largest_force);
    out.torque_error = std::max(out.torque_error, (P.torque[i] - torque[i]).norm() / largest_torque);
  }
  omp_set_num_threads(2);
  return out;
}

TEST(ForceAssembly, EveryParticleGetsTheBruteForceSumOfItsContacts) {
  for (int threads : {1, 2}) {
    const ForceCheck c = brute_force_check(threads);
    std::printf("[verify] force assembly, %d thread(s): %zu touching pairs, force error %.2e, torque error %.2e\n",
                threads, c.touching, c.force_error, c.torque_error);
    EXPECT_GT(c.touching, 400u);
    // Sums of a dozen terms in another order: a few ulps of the largest contact force.
    EXPECT_LT(c.force_error, 1e-13) << threads << " thread(s)";
    EXPECT_LT(c.torque_error, 1e-13) << threads << " thread(s)";
  }
}

// A cohesive pair whose contact slides (tangential relative velocity 1 m/s, mu = 0.05) with the
// pair's normal along y and the two centres on either side of a cell boundary in x: as they slide
// past each other the spatial sort swaps their order. Run B rebuilds (and sorts) before every step,
// run A never sorts. The spring, oriented from the lower id to the higher, must be the same.
struct SlidingRun {
  std::vector<Vec3> spring;
  std::vector<int> sliding;  // |F_t| = mu |F_n| at that step
  std::vector<int> flipped;  // slot order of the pair opposite to the initial one
};

SlidingRun sliding_pair(bool rebuild_every_step) {
  omp_set_num_threads(1);
  pb::Material m = pbtest::paper_material();
  m.sliding_friction = 0.05;
  m.rolling_friction = 0.0;
  m.cohesion_energy_density = 5e6;
  const double R = 12.5e-6, L = 200e-6;
  pb::SimulationSettings s;
  s.domain.min = Vec3::Zero();
  s.domain.max = Vec3::Constant(L);
  s.gravity.initial = Vec3::Zero();
  s.timestep = 2e-8;
  s.sort_interval = rebuild_every_step ? 1 : 0;
  pb::Simulation sim({m}, {}, s);
  // Cells: 2 R + skin (0.4 R) = 30 um -> 6 cells of 33.3 um; x = 100 um is a cell boundary.
  const double delta0 = 2.7e-7, y0 = 350e-6 / 3.0, z0 = y0, eps = 0.05e-6;
  // Spectators far away, added first so that the pair's slots move when sorted.
  sim.add_particle(Vec3(180e-6, 20e-6, 20e-6), 2 * R, 0);
  sim.add_particle(Vec3(20e-6, 180e-6, 180e-6), 2 * R, 0);
  const auto a = sim.add_particle(Vec3(100e-6 - eps, y0 + R - 0.5 * delta0, z0), 2 * R, 0,
                                  Vec3(0.5, 0, 0));
  const auto b = sim.add_particle(Vec3(100e-6 + eps, y0 - R + 0.5 * delta0, z0), 2 * R, 0,
                                  Vec3(-0.5, 0, 0));
  sim.prepare();
  const bool a_first = pbtest::slot_of(sim, a) < pbtest::slot_of(sim, b);
  SlidingRun out;
  for (int n = 0; n < 150; ++n) {
    if (rebuild_every_step) sim.request_rebuild();
    sim.step();
    Vec3 xi;
    bool touching = false;
    EXPECT_TRUE(spring_of(sim, a, b, xi, touching));
    EXPECT_TRUE(touching);
    out.spring.push_back(xi);
    const auto& P = sim.particles();
    const std::size_t sa = pbtest::slot_of(sim, a), sb = pbtest::slot_of(sim, b);
    out.flipped.push_back((sa < sb) != a_first);
    // Contact force on a (its only force): normal part + cohesion k A, tangential part.
    Vec3 d = P.position[sa] - P.position[sb];
    const double r = d.norm();
    const Vec3 n_ab = d / r;
    const double fn_total = P.force[sa].dot(n_ab);
    const double fn = fn_total + 5e6 * pb::lens_area(r, R, R);  // Hertz + damping, no cohesion
    const Vec3 ft = P.force[sa] - fn_total * n_ab;
    const bool sliding = std::abs(ft.norm() - 0.05 * std::abs(fn)) < 1e-9 * std::abs(fn);
    out.sliding.push_back(sliding);
    // While sliding the stored spring sits on the Coulomb limit: k_t |xi| = |F_t| (the spring is
    // reset to -F_t / k_t), with k_t = 8 G* sqrt(R* delta) written out here.
    if (sliding) {
      const double kt = 8.0 * pbtest::hand_gstar(0.2e9, 0.3, 0.2e9, 0.3) *
                        std::sqrt(0.5 * R * (2.0 * R - r));
      EXPECT_REL_NEAR(kt * xi.norm(), ft.norm(), 1e-9) << "step " << n;
    }
  }
  return out;
}

TEST(NeighbourLists, SlidingSpringSurvivesRebuildAndReorder) {
  const SlidingRun plain = sliding_pair(false);
  const SlidingRun sorted = sliding_pair(true);
  int sliding_and_flipped = 0;
  for (std::size_t n = 0; n < plain.spring.size(); ++n) {
    EXPECT_LT((plain.spring[n] - sorted.spring[n]).norm(), 1e-9 * plain.spring[n].norm())
        << "step " << n;
    EXPECT_EQ(plain.sliding[n], sorted.sliding[n]) << "step " << n;
    if (sorted.sliding[n] && sorted.flipped[n]) ++sliding_and_flipped;
  }
  EXPECT_FALSE(plain.flipped.back());  // no sort: order unchanged
  pbtest::report("history: steps sliding with the pair order swapped by the sort",
                 sliding_and_flipped, 0.0);
  EXPECT_GT(sliding_and_flipped, 50);  // the sign-corrected transfer was exercised while sliding
}

TEST(NeighbourLists, SpringDroppedWhenContactOpens) {
  omp_set_num_threads(1);
  pb::Material m = pbtest::paper_material();
  m.cohesion_energy_density = 0.0;
  const double R = 12.5e-6;
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-4);
  s.domain.max = Vec3::Constant(1e-4);
  s.gravity.initial = Vec3::Zero();
  s.timestep = 2e-9;
  s.sort_interval = 1;
  pb::Simulation sim({m}, {}, s);
  // Oblique collision: normal approach 0.2 m/s, tangential 0.2 m/s.
  const auto a = sim.add_particle(Vec3(R + 0.05e-6, 0, 0), 2 * R, 0, Vec3(-0.1, 0.1, 0));
  const auto b = sim.add_particle(Vec3(-R - 0.05e-6, 0, 0), 2 * R, 0, Vec3(0.1, -0.1, 0));
  bool was_touching = false, opened = false;
  double max_spring = 0.0;
  for (int n = 0; n < 20000 && !opened; ++n) {
    sim.step();
    Vec3 xi;
    bool touching = false;
    ASSERT_TRUE(spring_of(sim, a, b, xi, touching));
    if (touching) {
      was_touching = true;
      max_spring = std::max(max_spring, xi.norm());
    } else if (was_touching) {
      opened = true;
      EXPECT_EQ(xi, Vec3::Zero());  // dropped at the step the contact opens
    }
  }
  ASSERT_TRUE(opened);
  EXPECT_GT(max_spring, 0.0);
  // Still within the skin: after a forced rebuild (with a sort) the pair is listed, untouched,
  // with no spring carried over.
  sim.request_rebuild();
  sim.step();
  Vec3 xi;
  bool touching = true;
  ASSERT_TRUE(spring_of(sim, a, b, xi, touching));
  EXPECT_FALSE(touching);
  EXPECT_EQ(xi, Vec3::Zero());
}

}  // namespace

// ---------------------------------------------------------------- fixed particles

// A fixed particle (Particles::fix, LIGGGHTS `fix freeze`) carries a damped elastic sphere resting
// on it under gravity. Statics: the sphere comes to rest where the Hertz force balances its
// weight, m g = 4/3 Y* sqrt(R*) delta^(3/2) with R* = R/2 and Y* = E / (2 (1 - nu^2)) for two
// equal spheres of one material; the fixed one stays where it was, to the bit, though it carries
// the weight and gravity acts on it too.
TEST(FixedParticles, AFixedSphereCarriesARestingOneAtTheHertzOverlapWithoutMoving) {
  pb::Material m = pbtest::paper_material();
  m.sliding_friction = 0.0;
  m.rolling_friction = 0.0;
  m.cohesion_energy_density = 0.0;
  m.restitution = 0.3;  // strong damping: the sphere settles within the run
  const double R = 15e-6;
  pb::SimulationSettings s;
  s.domain.min = Vec3(0, 0, 0);
  s.domain.max = Vec3(200e-6, 200e-6, 400e-6);
  s.timestep = 1e-8;
  pb::Simulation sim({m}, {}, s);
  const Vec3 base(100e-6, 100e-6, 100e-6);
  const std::int64_t fixed_id = sim.add_particle(base, 2 * R, 0);
  const std::int64_t free_id = sim.add_particle(base + Vec3(0, 0, 2 * R), 2 * R, 0);
  sim.particles().fix(pbtest::slot_of(sim, fixed_id));
  sim.run(200000);  // 2 ms: tens of damped oscillation periods
  const auto& P = sim.particles();
  const std::size_t a = pbtest::slot_of(sim, fixed_id), b = pbtest::slot_of(sim, free_id);
  EXPECT_TRUE(P.is_fixed(a));
  EXPECT_EQ(P.position[a], base);
  EXPECT_EQ(P.velocity[a], Vec3::Zero());
  const double mass = pbtest::sphere_mass(R, m.density);
  const double ystar = m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
  const double delta = std::pow(mass * 9.81 / (4.0 / 3.0 * ystar * std::sqrt(R / 2.0)), 2.0 / 3.0);
  const double overlap = 2 * R - (P.position[b] - P.position[a]).norm();
  EXPECT_NEAR(overlap, delta, 0.01 * delta);
  EXPECT_LT(P.velocity[b].norm(), 1e-6);
}
