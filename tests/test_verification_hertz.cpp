// Normal Hertz impacts through the whole engine (pb::Simulation):
//  - Chung & Ooi (2011) tests 1 and 2, elastic (e = 1), frictionless, no gravity: maximum overlap,
//    maximum force and contact time within 1 % of the Hertz values of docs/contact-physics.md;
//  - restitution with the LIGGGHTS damping (e = 0.7, paper material at particle scale) does not
//    depend on the impact speed, and equals an independent RK4 integration of the two-body ODE.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <functional>

#include "core/simulation.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

struct ImpactResult {
  double max_overlap = 0.0;
  double max_force = 0.0;
  double contact_time = 0.0;
  double restitution = 0.0;  // relative normal speed after / before
  long steps = 0;
};

// Runs an impact until the contact has ended (and a few steps more). `overlap` and `normal_speed`
// read the state; the contact start and end are located by linear interpolation of the overlap,
// which is linear in time near first touch (the approach speed is finite there).
ImpactResult run_impact(pb::Simulation& sim, double v_approach,
                        const std::function<double(const pb::Simulation&)>& overlap,
                        const std::function<double(const pb::Simulation&)>& normal_speed,
                        const std::function<double(const pb::Simulation&)>& contact_force,
                        long max_steps) {
  ImpactResult out;
  const double dt = sim.timestep();
  double prev = overlap(sim);
  double t_start = -1.0, t_end = -1.0;
  for (long n = 0; n < max_steps; ++n) {
    sim.step();
    const double d = overlap(sim);
    out.max_overlap = std::max(out.max_overlap, d);
    if (d > 0.0) out.max_force = std::max(out.max_force, contact_force(sim));
    if (prev <= 0.0 && d > 0.0 && t_start < 0.0)
      t_start = sim.time() - dt + dt * (-prev) / (d - prev);
    if (prev > 0.0 && d <= 0.0 && t_start >= 0.0) {
      t_end = sim.time() - dt + dt * prev / (prev - d);
      sim.run(5);  // velocities are constant once apart (no gravity, no contact)
      out.restitution = normal_speed(sim) / v_approach;
      out.contact_time = t_end - t_start;
      out.steps = n;
      return out;
    }
    prev = d;
  }
  ADD_FAILURE() << "impact did not end within " << max_steps << " steps";
  return out;
}

pb::SimulationSettings settings_for(double half_box, double dt) {
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-half_box);
  s.domain.max = Vec3::Constant(half_box);
  s.gravity.initial = Vec3::Zero();
  s.timestep = dt;
  return s;
}

// Two equal spheres, each at speed v/2 towards the other along x (approach speed v).
ImpactResult pair_impact(const pb::Material& m, double radius, double v, double dt) {
  pb::Simulation sim({m}, {}, settings_for(4.0 * radius, dt));
  const double gap = 20.0 * v * dt;  // first touch after ~20 steps
  const auto a = sim.add_particle(Vec3(radius + 0.5 * gap, 0, 0), 2 * radius, 0,
                                  Vec3(-0.5 * v, 0, 0));
  const auto b = sim.add_particle(Vec3(-radius - 0.5 * gap, 0, 0), 2 * radius, 0,
                                  Vec3(0.5 * v, 0, 0));
  auto sep = [=](const pb::Simulation& s) {
    return s.particles().position[pbtest::slot_of(s, a)] - s.particles().position[pbtest::slot_of(s, b)];
  };
  auto overlap = [=](const pb::Simulation& s) { return 2.0 * radius - sep(s).norm(); };
  auto speed = [=](const pb::Simulation& s) {
    const auto& P = s.particles();
    return (P.velocity[pbtest::slot_of(s, a)] - P.velocity[pbtest::slot_of(s, b)]).dot(sep(s).normalized());
  };
  auto force = [=](const pb::Simulation& s) {
    return s.particles().force[pbtest::slot_of(s, a)].norm();
  };
  return run_impact(sim, v, overlap, speed, force, 100000);
}

// One sphere onto a plane wall z = 0 (normal +z) made of `wall`.
ImpactResult wall_impact(const pb::Material& m, const pb::Material& wall, double radius, double v,
                         double dt) {
  pb::Wall plane;
  plane.name = "floor";
  plane.shape = pb::WallShape::plane;
  plane.point = Vec3::Zero();
  plane.normal = Vec3::UnitZ();
  plane.material = 1;
  pb::Simulation sim({m, wall}, {plane}, settings_for(4.0 * radius, dt));
  const double gap = 20.0 * v * dt;
  sim.add_particle(Vec3(0, 0, radius + gap), 2 * radius, 0, Vec3(0, 0, -v));
  auto overlap = [=](const pb::Simulation& s) { return radius - s.particles().position[0].z(); };
  auto speed = [](const pb::Simulation& s) { return s.particles().velocity[0].z(); };
  auto force = [](const pb::Simulation& s) { return s.particles().force[0].norm(); };
  return run_impact(sim, v, overlap, speed, force, 100000);
}

// ---------------------------------------------------------------- Chung & Ooi tests 1, 2

struct HertzCase {
  const char* name;
  double E, nu, rho, radius, v;  // v: approach speed
  bool rigid_wall;
  double table_delta, table_force, table_tc;  // contact-physics.md
};

void check_hertz_case(const HertzCase& c) {
  omp_set_num_threads(1);  // two bodies: threads would only add synchronisation
  const pb::Material m = pbtest::elastic_material(c.name, c.E, c.nu, c.rho);
  const double mass = pbtest::sphere_mass(c.radius, c.rho);
  const double mstar = c.rigid_wall ? mass : 0.5 * mass;
  const double rstar = c.rigid_wall ? c.radius : 0.5 * c.radius;
  // Y* of a pair mixes both spheres; a rigid wall contributes no compliance.
  const double ystar = c.rigid_wall ? c.E / (1 - c.nu * c.nu)
                                    : pbtest::hand_ystar(c.E, c.nu, c.E, c.nu);
  const double delta = pbtest::hertz_delta_max(mstar, rstar, ystar, c.v);
  const double force = pbtest::hertz_force(ystar, rstar, delta);
  const double tc = pbtest::hertz_contact_time(mstar, rstar, ystar, c.v);
  const double dt = tc / 2000.0;

  ImpactResult r;
  if (c.rigid_wall) {
    pb::Material wall = m;
    wall.name = "rigid";
    wall.rigid = true;
    r = wall_impact(m, wall, c.radius, c.v, dt);
  } else {
    r = pair_impact(m, c.radius, c.v, dt);
  }
  const std::string n = c.name;
  pbtest::report(n + " delta_max [m]", r.max_overlap, c.table_delta, "table; Hertz " + pbtest::num(delta));
  pbtest::report(n + " F_max [N]", r.max_force, c.table_force, "table; Hertz " + pbtest::num(force));
  pbtest::report(n + " t_c [s]", r.contact_time, c.table_tc, "table; Hertz " + pbtest::num(tc));
  pbtest::report(n + " restitution (e = 1)", r.restitution, 1.0);
  // Against the table of contact-physics.md (3 significant digits) ...
  EXPECT_REL_NEAR(r.max_overlap, c.table_delta, 0.01);
  EXPECT_REL_NEAR(r.max_force, c.table_force, 0.01);
  EXPECT_REL_NEAR(r.contact_time, c.table_tc, 0.01);
  // ... and against the closed-form Hertz values: with dt = t_c / 2000 the discretisation error
  // of velocity Verlet is O((dt/t_c)^2) ~ 1e-6, the peak sampling error O((dt/t_c)^2) too.
  EXPECT_REL_NEAR(r.max_overlap, delta, 1e-3);
  EXPECT_REL_NEAR(r.max_force, force, 1e-3);
  EXPECT_REL_NEAR(r.contact_time, tc, 1e-3);
  // Elastic: the energy comes back (no damping for e = 1).
  EXPECT_NEAR(r.restitution, 1.0, 1e-4);
}

TEST(HertzImpact, ChungOoiTest1GlassPair) {
  check_hertz_case({"C&O test 1 glass pair", 48e9, 0.20, 2800, 0.010, 20.0, false, 274e-6,
                    10.70e3, 40.3e-6});
}

TEST(HertzImpact, ChungOoiTest1LimestonePair) {
  check_hertz_case({"C&O test 1 limestone pair", 20e9, 0.25, 2500, 0.010, 20.0, false, 368e-6,
                    7.11e3, 54.2e-6});
}

TEST(HertzImpact, ChungOoiTest2AluminiumOnRigidWall) {
  check_hertz_case({"C&O test 2 Al alloy, rigid wall", 70e9, 0.30, 2699, 0.1, 0.2, true, 49.7e-6,
                    11.37e3, 0.73e-3});
}

TEST(HertzImpact, ChungOoiTest2MagnesiumOnRigidWall) {
  check_hertz_case({"C&O test 2 Mg alloy, rigid wall", 40e9, 0.35, 1800, 0.1, 0.2, true, 52.1e-6,
                    7.23e3, 0.77e-3});
}

// ---------------------------------------------------------------- damped restitution

pb::Material paper_damped_only() {
  pb::Material m = pbtest::paper_material();  // E 0.2 GPa, nu 0.3, rho 9187, e 0.7
  m.sliding_friction = 0.0;
  m.rolling_friction = 0.0;
  m.cohesion_energy_density = 0.0;
  return m;
}

// The Hertz law with gamma_n ~ (m* S_n)^(1/2) ~ delta^(1/4) is self-similar: scaling
// delta by delta_max and t by t_c removes m*, R*, Y* and v from the ODE, so the restitution
// depends on beta alone. Three speeds over two decades must therefore agree.
TEST(DampedRestitution, IndependentOfSpeedAndEqualToOde) {
  omp_set_num_threads(1);
  const pb::Material m = paper_damped_only();
  const double radius = 12.5e-6;  // 25 um spheres
  const double mass = pbtest::sphere_mass(radius, m.density);
  const double mstar = 0.5 * mass, rstar = 0.5 * radius;
  const double ystar = pbtest::hand_ystar(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus,
                                          m.poisson_ratio);
  const double beta = pbtest::hand_beta(0.7);
  const double speeds[] = {0.01, 0.1, 1.0};
  double e_sim[3];
  for (int k = 0; k < 3; ++k) {
    const double v = speeds[k];
    const double tc = pbtest::hertz_contact_time(mstar, rstar, ystar, v);
    const ImpactResult r = pair_impact(m, radius, v, tc / 1000.0);
    e_sim[k] = r.restitution;
    const pbtest::OdeImpact ode = pbtest::integrate_damped_hertz(mstar, rstar, ystar, beta, v);
    pbtest::report("paper pair restitution at " + pbtest::num(v) + " m/s", r.restitution,
                   ode.restitution, "reference: RK4 of the two-body ODE; nominal e 0.7");
    EXPECT_REL_NEAR(r.restitution, ode.restitution, 0.005);
    EXPECT_REL_NEAR(r.contact_time, ode.contact_time, 0.005);
    EXPECT_REL_NEAR(r.max_overlap, ode.max_overlap, 0.005);
  }
  const double lo = std::min({e_sim[0], e_sim[1], e_sim[2]});
  const double hi = std::max({e_sim[0], e_sim[1], e_sim[2]});
  pbtest::report("paper pair restitution spread (max-min)/max over 0.01..1 m/s", (hi - lo) / hi, 0.0);
  EXPECT_LT((hi - lo) / hi, 0.005);
}

TEST(DampedRestitution, SphereOnWallOfSameMaterialEqualsOde) {
  omp_set_num_threads(1);
  const pb::Material m = paper_damped_only();
  const double radius = 12.5e-6, v = 0.1;
  const double mass = pbtest::sphere_mass(radius, m.density);
  // The wall is not rigid: Y* mixes the sphere and the wall (same material).
  const double ystar = pbtest::hand_ystar(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus,
                                          m.poisson_ratio);
  const double tc = pbtest::hertz_contact_time(mass, radius, ystar, v);
  const ImpactResult r = wall_impact(m, m, radius, v, tc / 1000.0);
  const pbtest::OdeImpact ode =
      pbtest::integrate_damped_hertz(mass, radius, ystar, pbtest::hand_beta(0.7), v);
  pbtest::report("paper sphere-wall restitution at 0.1 m/s", r.restitution, ode.restitution,
                 "reference: RK4 of the ODE");
  EXPECT_REL_NEAR(r.restitution, ode.restitution, 0.005);
  EXPECT_REL_NEAR(r.contact_time, ode.contact_time, 0.005);
}

}  // namespace
