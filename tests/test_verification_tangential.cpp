// Tangential (history) model through the whole engine:
//  - Chung & Ooi (2011) test 4: oblique impacts of an alumina sphere on a flat alumina wall;
//    in gross sliding the tangential restitution follows rigid-body impulse theory;
//  - Coulomb's law on an inclined plane: a sphere sticks for tan(theta) < mu and slides with
//    a = g (sin(theta) - mu cos(theta)) for tan(theta) > mu.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/simulation.hpp"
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

// ---------------------------------------------------------------- Chung & Ooi test 4

// Alumina of Chung & Ooi (2011) test 4. Normal restitution 0.98 (their input for this test);
// no rolling friction, no cohesion. The wall is a second body of the same material, not rigid.
pb::Material alumina() {
  pb::Material m = pbtest::elastic_material("alumina", 380e9, 0.23, 4000);
  m.sliding_friction = 0.092;
  m.restitution = 0.98;
  return m;
}

struct Oblique {
  double angle_deg, et, en;
};

Oblique oblique_impact(double angle_deg) {
  const pb::Material m = alumina();
  const double R = 2.5e-3, v = 3.9, th = angle_deg * pi / 180.0;
  const double vn = v * std::cos(th), vt = v * std::sin(th);
  const double mass = pbtest::sphere_mass(R, m.density);
  const double ystar = pbtest::hand_ystar(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus,
                                          m.poisson_ratio);
  const double tc = pbtest::hertz_contact_time(mass, R, ystar, vn);
  pb::SimulationSettings s;
  s.domain.min = Vec3(-0.1, -0.02, -0.02);
  s.domain.max = Vec3(0.1, 0.02, 0.02);
  s.gravity.initial = Vec3::Zero();
  s.timestep = tc / 1000.0;
  pb::Simulation sim({m}, {floor_plane(0)}, s);
  sim.add_particle(Vec3(0, 0, R + 5.0 * vn * s.timestep), 2 * R, 0, Vec3(vt, 0, -vn));
  bool touched = false;
  for (long n = 0; n < 20000; ++n) {
    sim.step();
    const double overlap = R - sim.particles().position[0].z();
    if (overlap > 0.0) touched = true;
    if (touched && overlap < 0.0) {
      sim.run(3);
      const Vec3 u = sim.particles().velocity[0];
      return {angle_deg, u.x() / vt, u.z() / vn};
    }
  }
  ADD_FAILURE() << "oblique impact at " << angle_deg << " deg did not end";
  return {angle_deg, 0, 0};
}

TEST(ChungOoiTest4, TangentialRestitutionOfObliqueImpacts) {
  omp_set_num_threads(1);
  const double mu = 0.092;
  // Rigid-body impulse theory: while sliding, the friction impulse is mu times the normal impulse
  // m vn (1 + e_n), so e_t = 1 - mu (1 + e_n) / tan(theta). The contact slides throughout when the
  // slip velocity (7/2 of the centre's loss, I = 2/5 m R^2) does not reach zero:
  // tan(theta) > 7/2 mu (1 + e_n) = 0.638, theta > 32.5 deg.
  std::vector<double> angles;
  for (int a = 5; a <= 85; a += 5) angles.push_back(a);
  angles.push_back(79);
  std::printf("[verify] C&O test 4: angle  e_t(model)  e_n(model)  e_t(gross-sliding theory)\n");
  for (double a : angles) {
    const Oblique r = oblique_impact(a);
    const double theory = 1.0 - mu * (1.0 + r.en) / std::tan(a * pi / 180.0);
    std::printf("[verify] C&O test 4: %5.1f  %.5f  %.5f  %.5f\n", a, r.et, r.en, theory);
    EXPECT_REL_NEAR(r.en, 0.98, 0.005) << a << " deg";  // the damped Hertz law gives e exactly
    const bool sliding = std::tan(a * pi / 180.0) > 3.5 * mu * (1.0 + r.en);
    if (a == 50 || a == 60 || a == 70 || a == 79) {
      ASSERT_TRUE(sliding);
      pbtest::report("C&O test 4 e_t at " + std::to_string(int(a)) + " deg", r.et, theory,
                     "gross sliding theory");
      EXPECT_REL_NEAR(r.et, theory, 0.02) << a << " deg";
    }
    if (a == 50) {
      pbtest::report("C&O test 4 e_t at 50 deg vs Kharaz", r.et, 0.848, "experiment");
      EXPECT_REL_NEAR(r.et, 0.848, 0.02);
    }
    if (a == 79) {
      pbtest::report("C&O test 4 e_t at 79 deg vs Kharaz", r.et, 0.970, "experiment");
      EXPECT_REL_NEAR(r.et, 0.970, 0.02);
    }
    if (a == 20)  // documented, not asserted: the stick regime depends on k_t / k_n
      pbtest::report("C&O test 4 e_t at 20 deg vs Kharaz (not asserted)", r.et, 0.599,
                     "experiment");
    // Whatever the regime, friction only removes tangential speed: e_t <= 1.
    EXPECT_LE(r.et, 1.0 + 1e-9);
  }
}

// ---------------------------------------------------------------- Coulomb on an incline

struct InclineRun {
  std::vector<double> t, x, vx;
  std::vector<double> phi;  // rotation angle about y, integrated with the half-step spins
  double spin_max = 0.0;
  double lever = 0.0;       // c = R - delta / 2 at the end
  double mass = 0.0, radius = 0.0, overlap = 0.0;
};

pb::Material incline_material() {
  pb::Material m = pbtest::paper_material();
  m.sliding_friction = 0.5;
  m.rolling_friction = 1.0;
  m.cohesion_energy_density = 0.0;
  return m;
}

// A 28 um sphere on the plane z = 0, gravity g = 9.81 (sin th, 0, -cos th), so "down the slope"
// is +x. Sliding friction 0.5 (wall material), rolling friction 1 > tan(th) so that the CDT torque
// (mu_r k_n delta R) exceeds the friction torque (<= mu m g cos(th) R) and the sphere cannot roll.
InclineRun incline(double theta_deg, double t_end, double dt) {
  const pb::Material m = incline_material();
  const double R = 14e-6, g = 9.81, th = theta_deg * pi / 180.0;
  const double mass = pbtest::sphere_mass(R, m.density);
  const double ystar = pbtest::hand_ystar(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus,
                                          m.poisson_ratio);
  // Start at the static Hertz overlap under the normal load so that the normal transient is small.
  const double delta0 =
      std::pow(mass * g * std::cos(th) / (4.0 / 3.0 * ystar * std::sqrt(R)), 2.0 / 3.0);
  pb::SimulationSettings s;
  s.domain.min = Vec3(-2e-4, -1e-4, -1e-4);
  s.domain.max = Vec3(2e-4, 1e-4, 1e-4);
  s.gravity.initial = Vec3(g * std::sin(th), 0.0, -g * std::cos(th));
  s.timestep = dt;
  pb::Simulation sim({m}, {floor_plane(0)}, s);
  sim.add_particle(Vec3(0, 0, R - delta0), 2 * R, 0);
  InclineRun out;
  out.mass = mass;
  out.radius = R;
  const long steps = std::lround(t_end / s.timestep);
  double phi = 0.0;
  for (long n = 0; n < steps; ++n) {
    sim.step();
    const auto& P = sim.particles();
    // The engine moves with the half-step spin w_{n+1/2} = w_{n+1} - dt/2 T_{n+1} / I.
    const double w_half = P.angular_velocity[0].y() - 0.5 * dt * P.torque[0].y() * P.inverse_inertia[0];
    phi += dt * w_half;
    out.t.push_back(sim.time());
    out.x.push_back(P.position[0].x());
    out.vx.push_back(P.velocity[0].x());
    out.phi.push_back(phi);
    out.spin_max = std::max(out.spin_max, P.angular_velocity[0].norm());
  }
  out.overlap = R - sim.particles().position[0].z();
  out.lever = R - 0.5 * out.overlap;
  return out;
}

// Least-squares slope of y(t) over samples [lo, hi).
double slope(const std::vector<double>& t, const std::vector<double>& y, std::size_t lo,
             std::size_t hi) {
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(hi - lo);
  for (std::size_t k = lo; k < hi; ++k) {
    st += t[k]; sy += y[k]; stt += t[k] * t[k]; sty += t[k] * y[k];
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

TEST(CoulombIncline, SticksBelowFrictionAngle) {
  omp_set_num_threads(1);
  const double th = 20.0 * pi / 180.0, g = 9.81, dt = 5e-8;  // tan 20 deg = 0.364 < mu = 0.5
  const InclineRun r = incline(20.0, 2e-3, dt);
  const std::size_t half = r.t.size() / 2, last = r.t.size() - 1;
  // Reference length: the elastic tangential deflection that carries the load,
  // xi = m g sin(th) / k_t with k_t = 8 G* sqrt(R delta), a few 1e-11 m.
  const double gstar = pbtest::hand_gstar(0.2e9, 0.3, 0.2e9, 0.3);
  const double xi = r.mass * g * std::sin(th) / (8.0 * gstar * std::sqrt(r.radius * r.overlap));
  // 1) Coulomb: the contact point does not slip. Slip = dx - c dphi (the engine's slip velocity
  //    v_x - c w_y, integrated); over the second millisecond it stays below xi. A sliding contact
  //    would accumulate slip without bound (the spring is reset on the cap, the slip is not).
  const double slip = (r.x[last] - r.x[half]) - r.lever * (r.phi[last] - r.phi[half]);
  pbtest::report("incline 20 deg: contact slip over the 2nd ms [m]", slip, xi,
                 "bound: elastic deflection m g sin / k_t");
  EXPECT_LT(std::abs(slip), xi);
  // 2) CDT has no spring: the spin chatters about zero with kicks of dt (mu_r + tan) m g cos R / I
  //    per step, and the asymmetric kicks give a net rolling creep bounded by R times one kick.
  //    (This is the rolling model, not the Coulomb law; it vanishes with dt, checked below.)
  const double inertia = 0.4 * r.mass * r.radius * r.radius;
  const double kick = dt * (1.0 + std::tan(th)) * r.mass * g * std::cos(th) * r.radius / inertia;
  const double creep = slope(r.t, r.x, half, r.t.size());
  pbtest::report("incline 20 deg: rolling creep velocity, dt 5e-8 [m/s]", creep, r.radius * kick,
                 "bound: R x one CDT spin kick");
  EXPECT_LT(std::abs(creep), r.radius * kick);
  EXPECT_LE(r.spin_max, 1.01 * kick);
  // 3) The creep is a discretisation effect of the spring-less CDT: it halves with dt.
  const InclineRun fine = incline(20.0, 2e-3, 0.5 * dt);
  const double creep_fine = slope(fine.t, fine.x, fine.t.size() / 2, fine.t.size());
  pbtest::report("incline 20 deg: creep(dt/2) / creep(dt)", creep_fine / creep, 0.5);
  EXPECT_NEAR(creep_fine / creep, 0.5, 0.1);
}

TEST(CoulombIncline, SlidesAboveFrictionAngleWithCoulombAcceleration) {
  omp_set_num_threads(1);
  const double th = 35.0, mu = 0.5, g = 9.81;  // tan 35 deg = 0.700 > mu = 0.5
  const InclineRun r = incline(th, 1e-3, 5e-8);
  const double a_theory = g * (std::sin(th * pi / 180) - mu * std::cos(th * pi / 180));
  // Window after the normal transient (damped in ~0.1 ms): the second half.
  const std::size_t half = r.t.size() / 2, last = r.t.size() - 1;
  const double a = slope(r.t, r.vx, half, r.t.size());
  pbtest::report("incline 35 deg: sliding acceleration [m/s2]", a, a_theory, "g (sin - mu cos)");
  EXPECT_REL_NEAR(a, a_theory, 0.02);
  // It slides rather than rolls: the contact slip is nearly the whole displacement.
  const double slip = (r.x[last] - r.x[half]) - r.lever * (r.phi[last] - r.phi[half]);
  EXPECT_REL_NEAR(slip, r.x[last] - r.x[half], 1e-3);
  std::printf("[verify] incline 35 deg: max spin %.4g rad/s (CDT chatter; rolling would need %.4g)\n",
              r.spin_max, r.vx.back() / r.radius);
}

}  // namespace
