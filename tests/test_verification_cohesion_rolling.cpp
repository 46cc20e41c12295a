// Cohesion (SJKR, SJKR2) and rolling friction (CDT) through the whole engine:
//  - two spheres (and a sphere on a wall) without gravity come to rest at the overlap where the
//    Hertz force balances cohesion, solved independently by bisection;
//  - a sphere rolling on a plane decelerates at a = 5/7 mu_r g and stops after v0^2 / (2 a).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "core/simulation.hpp"
#include "core/timestep.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

pb::Wall floor_plane(int material) {
  pb::Wall w;
  w.name = "floor";
  w.shape = pb::WallShape::plane;
  w.point = Vec3::Zero();
  w.normal = Vec3::UnitZ();
  w.material = material;
  return w;
}

// Root of f on [lo, hi] (f(lo) < 0 < f(hi)) by bisection to machine precision.
double bisect(const std::function<double(double)>& f, double lo, double hi) {
  EXPECT_LT(f(lo), 0.0);
  EXPECT_GT(f(hi), 0.0);
  for (int k = 0; k < 200 && hi - lo > 1e-15 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Area of the circle where two sphere surfaces meet, from the circle's geometry (written
// independently of pb::lens_area): the plane of the circle is at x = (r^2 + Ri^2 - Rj^2) / (2 r)
// from centre i, and the circle's radius is a = sqrt(Ri^2 - x^2).
double circle_area(double r, double ri, double rj) {
  const double x = (r * r + ri * ri - rj * rj) / (2.0 * r);
  return pi * (ri * ri - x * x);
}

pb::Material cohesive(double k, pb::CohesionModel model) {
  pb::Material m = pbtest::paper_material();  // E 0.2 GPa, nu 0.3, rho 9187, e 0.7, mu 0.7
  m.cohesion_energy_density = k;
  m.cohesion_model = model;
  m.rolling_friction = 0.0;
  return m;
}

// Runs until the oscillation about equilibrium has decayed, returns the final overlap.
// Net stiffness at equilibrium ~ (2/3) Y* sqrt(R* d) for the linear-area law; with the damping
// of e = 0.7 the amplitude falls by ~3 per period, so 40 periods leave ~1e-19 of the start.
struct RestState {
  double overlap = 0.0;
  double speed = 0.0;
};

RestState settle(pb::Simulation& sim, const std::function<double()>& overlap, double period) {
  const long steps = std::lround(40.0 * period / sim.timestep());
  sim.run(steps);
  RestState out;
  out.overlap = overlap();
  for (const Vec3& v : sim.particles().velocity) out.speed = std::max(out.speed, v.norm());
  return out;
}

struct CohesionCase {
  double k;
  pb::CohesionModel model;
  const char* label;
};

void check_pair_equilibrium(const CohesionCase& c) {
  omp_set_num_threads(1);
  const pb::Material m = cohesive(c.k, c.model);
  const double ri = 14e-6, rj = 10.5e-6;  // 28 and 21 um
  const double rstar = ri * rj / (ri + rj);
  const double mi = pbtest::sphere_mass(ri, m.density), mj = pbtest::sphere_mass(rj, m.density);
  const double mstar = mi * mj / (mi + mj);
  const double ystar = pbtest::hand_ystar(0.2e9, 0.3, 0.2e9, 0.3);
  // Hertz elastic force = cohesion: 4/3 Y* sqrt(R*) d^(3/2) = k A(d).
  auto area = [&](double d) {
    return c.model == pb::CohesionModel::sjkr ? circle_area(ri + rj - d, ri, rj)
                                              : 4.0 * pi * rstar * d;
  };
  auto balance = [&](double d) { return pbtest::hertz_force(ystar, rstar, d) - c.k * area(d); };
  // Bracket: the linear-area estimate (3 pi k sqrt(R*) / Y*)^2 (sjkr2) or a quarter (sjkr);
  // the root lies within a factor 2 of it for these overlaps.
  const double guess = std::pow(3.0 * pi * c.k * std::sqrt(rstar) / ystar, 2) *
                       (c.model == pb::CohesionModel::sjkr ? 0.25 : 1.0);
  const double d_eq = bisect(balance, 0.5 * guess, 2.0 * guess);
  if (c.model == pb::CohesionModel::sjkr)  // what a linear area 2 pi R* d would have given
    std::printf("[verify] %s: linear-area root %.6g m, exact-lens root %.6g m\n", c.label,
                guess, d_eq);

  const double stiffness = 2.0 / 3.0 * ystar * std::sqrt(rstar * d_eq);
  const double period = 2.0 * pi * std::sqrt(mstar / stiffness);
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-4);
  s.domain.max = Vec3::Constant(1e-4);
  s.gravity.initial = Vec3::Zero();
  s.timestep = std::min(period / 200.0, 0.1 * pb::rayleigh_time(rj, m));
  pb::Simulation sim({m}, {}, s);
  const Vec3 dir = Vec3(0.6, -0.48, 0.64);  // unit
  const double d0 = 0.5 * d_eq;            // start inside the well, at rest: never separates
  const auto a = sim.add_particle(Vec3::Zero(), 2 * ri, 0);
  const auto b = sim.add_particle(-dir * (ri + rj - d0), 2 * rj, 0);
  auto overlap = [&] {
    const auto& P = sim.particles();
    return ri + rj - (P.position[pbtest::slot_of(sim, a)] - P.position[pbtest::slot_of(sim, b)]).norm();
  };
  const RestState r = settle(sim, overlap, period);
  pbtest::report(std::string("cohesion equilibrium overlap, pair, ") + c.label, r.overlap, d_eq,
                 "bisection of 4/3 Y* sqrt(R*) d^1.5 = k A(d)");
  // At rest the state is a static equilibrium of the discrete force law itself; the residual
  // oscillation (~1e-19 of d0) and round-off leave far less than the 1 % allowed here.
  EXPECT_REL_NEAR(r.overlap, d_eq, 0.01);
  // Residual oscillation amplitude speed / omega below 1e-6 of the overlap: at rest.
  EXPECT_LT(r.speed * period / (2.0 * pi), 1e-6 * d_eq);
  ASSERT_EQ(sim.contact_count(), 1u);
}

TEST(SjkrEquilibrium, PairSjkrPaperCohesion) {
  check_pair_equilibrium({9e4, pb::CohesionModel::sjkr, "sjkr k 9e4"});
}
TEST(SjkrEquilibrium, PairSjkrStrongCohesionExactLens) {
  // k = 5e6 J/m3 gives d/R* ~ 5 %, where the exact lens is ~1 % below 2 pi R* d and the overlap
  // ~2 % below the linear-area root: the test sees the difference.
  check_pair_equilibrium({5e6, pb::CohesionModel::sjkr, "sjkr k 5e6"});
}
TEST(SjkrEquilibrium, PairSjkr2PaperCohesion) {
  check_pair_equilibrium({9e4, pb::CohesionModel::sjkr2, "sjkr2 k 9e4"});
}
TEST(SjkrEquilibrium, PairSjkr2StrongCohesion) {
  check_pair_equilibrium({2.5e6, pb::CohesionModel::sjkr2, "sjkr2 k 2.5e6"});
}

void check_wall_equilibrium(const CohesionCase& c) {
  omp_set_num_threads(1);
  const pb::Material m = cohesive(c.k, c.model);
  const double R = 14e-6, mass = pbtest::sphere_mass(R, m.density);
  const double ystar = pbtest::hand_ystar(0.2e9, 0.3, 0.2e9, 0.3);  // wall: same material, not rigid
  // Cap cut by the plane at distance R - d from the centre: a^2 = R^2 - (R - d)^2.
  auto area = [&](double d) {
    return c.model == pb::CohesionModel::sjkr ? pi * (R * R - (R - d) * (R - d))
                                              : 2.0 * pi * R * d;
  };
  auto balance = [&](double d) { return pbtest::hertz_force(ystar, R, d) - c.k * area(d); };
  const double guess = std::pow(1.5 * pi * c.k * std::sqrt(R) / ystar, 2);
  const double d_eq = bisect(balance, 0.5 * guess, 2.0 * guess);
  const double period = 2.0 * pi * std::sqrt(mass / (2.0 / 3.0 * ystar * std::sqrt(R * d_eq)));
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-4);
  s.domain.max = Vec3::Constant(1e-4);
  s.gravity.initial = Vec3::Zero();
  s.timestep = std::min(period / 200.0, 0.1 * pb::rayleigh_time(R, m));
  pb::Simulation sim({m}, {floor_plane(0)}, s);
  sim.add_particle(Vec3(0, 0, R - 0.5 * d_eq), 2 * R, 0);
  const RestState r = settle(sim, [&] { return R - sim.particles().position[0].z(); }, period);
  pbtest::report(std::string("cohesion equilibrium overlap, wall, ") + c.label, r.overlap, d_eq,
                 "bisection with A = pi (2 R d - d^2)");
  EXPECT_REL_NEAR(r.overlap, d_eq, 0.01);
  // Residual oscillation amplitude speed / omega below 1e-6 of the overlap: at rest.
  EXPECT_LT(r.speed * period / (2.0 * pi), 1e-6 * d_eq);
}

TEST(SjkrEquilibrium, WallSjkrPaperCohesion) {
  check_wall_equilibrium({9e4, pb::CohesionModel::sjkr, "sjkr k 9e4"});
}
TEST(SjkrEquilibrium, WallSjkrStrongCohesion) {
  check_wall_equilibrium({5e6, pb::CohesionModel::sjkr, "sjkr k 5e6"});
}
TEST(SjkrEquilibrium, WallSjkr2StrongCohesion) {
  check_wall_equilibrium({2.5e6, pb::CohesionModel::sjkr2, "sjkr2 k 2.5e6"});
}

// ---------------------------------------------------------------- CDT rolling

// A sphere rolling without slip in +x on the plane z = 0 (spin w_y = v / R). Forces: friction F
// (along x) at the contact point -R z, CDT torque of magnitude mu_r (k_n d) R = mu_r m g R against
// the spin. Newton and Euler:  m a = F,  I a / R = -R F - mu_r m g R  (torque of F about the
// centre: (-R z) x (F x) = -R F y).  Eliminating F with I = 2/5 m R^2:
//   a (I / R + m R) = -mu_r m g R   =>   a = -mu_r g / (1 + 2/5) = -(5/7) mu_r g.
// The needed friction |F| = (5/7) mu_r m g (here 0.107 m g) stays below mu_s m g = 0.7 m g.
TEST(CdtRolling, DeceleratesAtFiveSeventhsMuRGAndStopsAtPredictedDistance) {
  omp_set_num_threads(1);
  pb::Material m = pbtest::paper_material();  // mu_s 0.7, mu_r 0.15
  m.cohesion_energy_density = 0.0;
  const double R = 14e-6, g = 9.81, mu_r = 0.15, v0 = 0.015;
  const double mass = pbtest::sphere_mass(R, m.density);
  const double ystar = pbtest::hand_ystar(0.2e9, 0.3, 0.2e9, 0.3);
  const double delta0 = std::pow(mass * g / (4.0 / 3.0 * ystar * std::sqrt(R)), 2.0 / 3.0);
  pb::SimulationSettings s;
  s.domain.min = Vec3(-1e-4, -1e-4, -1e-4);
  s.domain.max = Vec3(4e-4, 1e-4, 1e-4);
  s.gravity.initial = Vec3(0, 0, -g);
  s.timestep = 1e-7;  // 19 % of T_R; 1/200 of the period of the normal contact vibration
  pb::Simulation sim({m}, {floor_plane(0)}, s);
  sim.add_particle(Vec3(0, 0, R - delta0), 2 * R, 0, Vec3(v0, 0, 0), Vec3(0, v0 / R, 0));

  const double a_theory = 5.0 / 7.0 * mu_r * g;
  const double t_stop_theory = v0 / a_theory, d_stop_theory = v0 * v0 / (2.0 * a_theory);
  std::vector<double> t, v;
  double max_slip = 0.0, x_stop = -1.0, t_stop = -1.0;
  double prev_x = 0.0, prev_w = v0 / R, prev_t = 0.0;
  const long max_steps = std::lround(1.5 * t_stop_theory / s.timestep);
  for (long n = 0; n < max_steps && t_stop < 0.0; ++n) {
    sim.step();
    const auto& P = sim.particles();
    const double w = P.angular_velocity[0].y();
    if (w <= 0.0) {  // the spin reaches zero: the sphere has stopped rolling
      const double f = prev_w / (prev_w - w);
      x_stop = prev_x + f * (P.position[0].x() - prev_x);
      t_stop = prev_t + f * (sim.time() - prev_t);
      break;
    }
    t.push_back(sim.time());
    v.push_back(P.velocity[0].x());
    const double c = R - 0.5 * (R - P.position[0].z());
    if (sim.time() > 0.1 * t_stop_theory)
      max_slip = std::max(max_slip, std::abs(P.velocity[0].x() - c * w));
    prev_x = P.position[0].x();
    prev_w = w;
    prev_t = sim.time();
  }
  ASSERT_GT(t_stop, 0.0) << "the sphere did not stop";
  // Deceleration from a least-squares line through v(t) over 20 %..80 % of the rolling time.
  double st = 0, sv = 0, stt = 0, stv = 0, n = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < 0.2 * t_stop || t[k] > 0.8 * t_stop) continue;
    st += t[k]; sv += v[k]; stt += t[k] * t[k]; stv += t[k] * v[k]; n += 1;
  }
  const double a = -(n * stv - st * sv) / (n * stt - st * st);
  pbtest::report("CDT rolling deceleration [m/s2]", a, a_theory, "5/7 mu_r g");
  pbtest::report("CDT rolling stop distance [m]", x_stop, d_stop_theory, "v0^2 / (2 a)");
  pbtest::report("CDT rolling stop time [s]", t_stop, t_stop_theory, "v0 / a");
  pbtest::report("CDT rolling stop distance / R", x_stop / R, d_stop_theory / R);
  EXPECT_REL_NEAR(a, a_theory, 0.02);
  EXPECT_REL_NEAR(x_stop, d_stop_theory, 0.02);
  EXPECT_REL_NEAR(t_stop, t_stop_theory, 0.02);
  // Rolls without slipping: the contact-point velocity v - c w stays tiny next to v0.
  EXPECT_LT(max_slip, 1e-3 * v0);
}

}  // namespace

namespace {

// ---------------------------------------------------------------- cohesion + CDT on a slope

// A cohesive sphere at rest on a plane tilted by theta (gravity tilted instead). Normal balance:
// the elastic force F_el = 4/3 Y* sqrt(R) d^1.5 carries the weight's normal part and the
// cohesion, F_el = m g cos(theta) + k A(d), A = pi (2 R d - d^2). Tangentially the static friction
// f = m g sin(theta) holds the centre; its torque f R about the centre must be balanced by the
// CDT torque mu_r F_el R (CDT uses the elastic force, which includes what balances cohesion).
// So the sphere rolls once  m g sin(theta) > mu_r F_el(theta),  and above that angle it rolls
// without slip at  a = 5/7 (g sin(theta) - mu_r F_el / m)  (as in the flat-plane test above).
// With the paper's k 9e4 J/m3 cohesion is 2-3 m g, so a 21 um sphere holds to 37.6 deg and a
// 42 um one to 27.0 deg, far above atan(mu_r) = 8.5 deg: this is what lifts a layer's slipping
// angle (docs/virtual-experiments.md).
struct SlopeTheory {
  double onset = 0.0;  // rad
  std::function<double(double)> elastic_force;  // F_el(theta), N
};

SlopeTheory slope_theory(double R, double mass, double ystar, double k, double mu_r, double g) {
  SlopeTheory s;
  s.elastic_force = [=](double theta) {
    auto balance = [&](double d) {
      return pbtest::hertz_force(ystar, R, d) - mass * g * std::cos(theta) - k * pi * (2 * R * d - d * d);
    };
    return pbtest::hertz_force(ystar, R, bisect(balance, 1e-16, 0.1 * R));
  };
  s.onset = bisect([&](double th) { return mass * g * std::sin(th) - mu_r * s.elastic_force(th); }, 0.0,
                   0.5 * pi - 1e-9);
  return s;
}

// Holds the sphere at `theta` for `duration`; returns the down-slope displacement and the
// acceleration from a line through v(t) over the second half.
struct SlopeRun {
  double displacement = 0.0, acceleration = 0.0;
};

SlopeRun hold_on_slope(const pb::Material& m, double R, double theta, double overlap, double duration) {
  const double g = 9.81;
  pb::SimulationSettings s;
  s.domain.min = Vec3(-2e-4, -1e-4, -1e-4);
  s.domain.max = Vec3(2e-4, 1e-4, 1e-4);
  s.gravity.initial = g * Vec3(-std::sin(theta), 0.0, -std::cos(theta));  // down-slope is -x
  s.timestep = 4e-8;  // the paper's
  pb::Simulation sim({m}, {floor_plane(0)}, s);
  sim.add_particle(Vec3(0, 0, R - overlap), 2 * R, 0);
  const long steps = std::lround(duration / s.timestep);
  double st = 0, sv = 0, stt = 0, stv = 0, n = 0;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    if (k < steps / 2) continue;
    const double t = sim.time(), v = -sim.particles().velocity[0].x();
    st += t; sv += v; stt += t * t; stv += t * v; n += 1;
  }
  return {-sim.particles().position[0].x(), (n * stv - st * sv) / (n * stt - st * st)};
}

void check_slope_onset(double R, double expected_onset_deg) {
  omp_set_num_threads(1);
  pb::Material m = pbtest::paper_material();  // mu_s 0.7, mu_r 0.15
  m.cohesion_energy_density = 9e4;
  m.cohesion_model = pb::CohesionModel::sjkr;
  const double g = 9.81, mu_r = 0.15, mass = pbtest::sphere_mass(R, m.density);
  const double ystar = pbtest::hand_ystar(0.2e9, 0.3, 0.2e9, 0.3);
  const SlopeTheory th = slope_theory(R, mass, ystar, m.cohesion_energy_density, mu_r, g);
  const double deg = pi / 180.0;
  pbtest::report("cohesive sphere rolling onset on a slope [deg], R " + std::to_string(R), th.onset / deg,
                 expected_onset_deg, "sin th = mu_r F_el(th) / (m g)");
  // The theory itself, against the numbers quoted above (solved independently in Python).
  EXPECT_NEAR(th.onset / deg, expected_onset_deg, 0.1);
  auto overlap_at = [&](double theta) {
    const double f = th.elastic_force(theta);
    return std::pow(f / (4.0 / 3.0 * ystar * std::sqrt(R)), 2.0 / 3.0);
  };
  // 2 deg below the onset it holds: the centre moves less than 1 % of R in 5 ms (CDT chatter and
  // the tangential spring's give only); a sphere rolling at even 0.1 m/s2 would cover 12 % of R.
  const double below = th.onset - 2 * deg;
  const SlopeRun held = hold_on_slope(m, R, below, overlap_at(below), 5e-3);
  EXPECT_LT(std::abs(held.displacement), 0.01 * R) << "rolled at " << below / deg << " deg";
  // 3 deg above it rolls without slip at a = 5/7 (g sin th - mu_r F_el / m).
  const double above = th.onset + 3 * deg;
  const SlopeRun rolled = hold_on_slope(m, R, above, overlap_at(above), 5e-3);
  const double a_theory = 5.0 / 7.0 * (g * std::sin(above) - mu_r * th.elastic_force(above) / mass);
  pbtest::report("cohesive sphere rolling acceleration 3 deg above onset [m/s2]", rolled.acceleration, a_theory,
                 "5/7 (g sin th - mu_r F_el / m)");
  EXPECT_REL_NEAR(rolled.acceleration, a_theory, 0.05);
}

TEST(CdtRollingCohesion, Sphere21umOnSlopeRollsAboveTheoryOnset) { check_slope_onset(10.5e-6, 37.6); }
TEST(CdtRollingCohesion, Sphere42umOnSlopeRollsAboveTheoryOnset) { check_slope_onset(21e-6, 27.0); }

}  // namespace
