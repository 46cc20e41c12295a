// Unit tests of the pure contact laws of core/contact_laws.hpp and the mixing rules of
// core/material.hpp, each against a hand formula of docs/contact-physics.md (or the seed paper's
// eqs. 5-8, written in their own form) or an exact geometric result.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>

#include "core/contact_laws.hpp"
#include "core/material.hpp"
#include "core/simulation.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

pb::ContactParameters paper_pair() {
  const pb::Material m = pbtest::paper_material();
  return pb::particle_pair_parameters(m, m);
}

// ---------------------------------------------------------------- effective parameters

TEST(EffectiveParameters, SeedValuesOfContactPhysicsDoc) {
  const pb::Material m = pbtest::paper_material();
  const double ystar = pb::effective_youngs_modulus(m, m);
  const double gstar = pb::effective_shear_modulus(m, m);
  const double beta = pb::damping_beta(0.7);
  pbtest::report("seed Y* [Pa]", ystar, 1.0989e8);
  pbtest::report("seed G* [Pa]", gstar, 2.2624e7);
  pbtest::report("seed beta", beta, -0.112808);
  EXPECT_REL_NEAR(ystar, 1.0989e8, 1e-4);
  EXPECT_REL_NEAR(gstar, 2.2624e7, 1e-4);
  EXPECT_REL_NEAR(beta, -0.112808, 1e-4);
  // The pair parameters carry them through unchanged.
  const pb::ContactParameters p = paper_pair();
  EXPECT_DOUBLE_EQ(p.effective_youngs_modulus, ystar);
  EXPECT_DOUBLE_EQ(p.effective_shear_modulus, gstar);
  EXPECT_DOUBLE_EQ(p.damping_beta, beta);
  EXPECT_DOUBLE_EQ(p.sliding_friction, 0.7);
  EXPECT_DOUBLE_EQ(p.rolling_friction, 0.15);
  EXPECT_DOUBLE_EQ(p.cohesion_energy_density, 9.0e4);
}

TEST(EffectiveParameters, MixedMaterialsAndRigidWall) {
  const pb::Material glass = pbtest::elastic_material("glass", 48e9, 0.20, 2800);
  const pb::Material lime = pbtest::elastic_material("limestone", 20e9, 0.25, 2500);
  EXPECT_REL_NEAR(pb::effective_youngs_modulus(glass, lime),
                  pbtest::hand_ystar(48e9, 0.20, 20e9, 0.25), 1e-14);
  EXPECT_REL_NEAR(pb::effective_shear_modulus(glass, lime),
                  pbtest::hand_gstar(48e9, 0.20, 20e9, 0.25), 1e-14);
  // Symmetric in the two materials.
  EXPECT_DOUBLE_EQ(pb::effective_youngs_modulus(glass, lime),
                   pb::effective_youngs_modulus(lime, glass));
  // A rigid wall keeps the sphere's compliance only: Y* = E / (1 - nu^2), G* = E / (2 (2-nu)(1+nu)).
  pb::Material rigid = lime;
  rigid.rigid = true;
  EXPECT_REL_NEAR(pb::effective_youngs_modulus(glass, rigid), 48e9 / (1.0 - 0.04), 1e-14);
  EXPECT_REL_NEAR(pb::effective_shear_modulus(glass, rigid), 48e9 / (2.0 * 1.8 * 1.2), 1e-14);
  // A non-rigid wall of the same material halves Y* (contact-physics.md: a wall is NOT rigid).
  EXPECT_REL_NEAR(pb::particle_wall_parameters(glass, glass).effective_youngs_modulus,
                  0.5 * 48e9 / 0.96, 1e-14);
  // e = 1 means no damping at all.
  EXPECT_EQ(pb::damping_beta(1.0), 0.0);
  EXPECT_LT(pb::damping_beta(0.5), 0.0);
  EXPECT_REL_NEAR(pb::damping_beta(0.5), pbtest::hand_beta(0.5), 1e-14);
}

TEST(EffectiveParameters, WallContactFollowsWallMaterial) {
  pb::Material powder = pbtest::paper_material();
  pb::Material plate = pbtest::paper_material();
  plate.sliding_friction = 0.3;
  plate.rolling_friction = 0.05;
  plate.restitution = 0.5;
  plate.cohesion_energy_density = 1e3;
  const pb::ContactParameters w = pb::particle_wall_parameters(powder, plate);
  EXPECT_EQ(w.sliding_friction, 0.3);
  EXPECT_EQ(w.rolling_friction, 0.05);
  EXPECT_EQ(w.cohesion_energy_density, 1e3);
  EXPECT_REL_NEAR(w.damping_beta, pbtest::hand_beta(0.5), 1e-14);
}

// ---------------------------------------------------------------- normal (Hertz)

TEST(HertzNormal, StiffnessForceAndDampingAgainstPaperEquations) {
  const pb::ContactParameters p = paper_pair();
  const double ystar = 1.0 / (2.0 * (1.0 - 0.09) / 0.2e9);
  const double gstar = 1.0 / (2.0 * 2.0 * (2.0 - 0.3) * (1.0 + 0.3) / 0.2e9);
  const double beta = pbtest::hand_beta(0.7);
  const double rstar = 0.5 * 12.5e-6, mstar = 0.5 * pbtest::sphere_mass(12.5e-6, 9187.0);
  const double delta = 1.3e-8, vn = -0.37;  // approaching
  const pb::NormalContact c = pb::hertz_normal(delta, vn, rstar, mstar, p);

  // Seed paper eqs. (5)-(8) with eps = e: k_n = 4/3 E_r sqrt(R_r d), k_t = 8 G_r sqrt(R_r d),
  // gamma_n = -2 beta sqrt(5/3 m_r E_r sqrt(R_r d)), gamma_t = -4 beta sqrt(5/3 m_r G_r sqrt(R_r d)).
  const double root = std::sqrt(rstar * delta);
  const double kn = 4.0 / 3.0 * ystar * root;
  const double kt = 8.0 * gstar * root;
  const double gamma_n = -2.0 * beta * std::sqrt(5.0 / 3.0 * mstar * ystar * root);
  const double gamma_t = -4.0 * beta * std::sqrt(5.0 / 3.0 * mstar * gstar * root);
  EXPECT_REL_NEAR(c.elastic_force, kn * delta, 1e-12);
  // F_n = k_n delta - gamma_n v_n: damping pushes apart while approaching (v_n < 0).
  EXPECT_REL_NEAR(c.force, kn * delta - gamma_n * vn, 1e-12);
  EXPECT_GT(c.force, c.elastic_force);
  EXPECT_REL_NEAR(c.tangential_stiffness, kt, 1e-12);
  EXPECT_REL_NEAR(c.tangential_damping, gamma_t, 1e-12);

  // Separating: damping pulls, and the force is not clipped at zero (contact-physics.md).
  const pb::NormalContact s = pb::hertz_normal(delta, +50.0, rstar, mstar, p);
  EXPECT_REL_NEAR(s.force, kn * delta - gamma_n * 50.0, 1e-12);
  EXPECT_LT(s.force, 0.0);

  // e = 1: purely elastic, F = 4/3 Y* sqrt(R*) delta^(3/2) whatever the velocity.
  pb::ContactParameters elastic = p;
  elastic.damping_beta = 0.0;
  const pb::NormalContact e = pb::hertz_normal(delta, vn, rstar, mstar, elastic);
  EXPECT_REL_NEAR(e.force, pbtest::hertz_force(ystar, rstar, delta), 1e-12);
  EXPECT_EQ(e.tangential_damping, 0.0);
}

// ---------------------------------------------------------------- cohesion areas

TEST(CohesionArea, LensAreaExactGeometry) {
  // Spheres R 5 and 4 with centres 3 apart: x^2 + a^2 = 25 and (x - 3)^2 + a^2 = 16 give x = 3
  // (the plane through the small sphere's centre) and circle radius a = 4, so A = 16 pi.
  EXPECT_REL_NEAR(pb::lens_area(3.0, 5.0, 4.0), 16.0 * pi, 1e-14);
  EXPECT_REL_NEAR(pb::lens_area(3.0, 4.0, 5.0), 16.0 * pi, 1e-14);
  // Equal spheres R at distance r: circle radius^2 = R^2 - r^2/4.
  const double R = 21e-6, r = 2.0 * R - 0.9e-6;
  EXPECT_REL_NEAR(pb::lens_area(r, R, R), pi * (R * R - 0.25 * r * r), 1e-12);
}

TEST(CohesionArea, LensAreaSmallOverlapIsTwoPiRstarDelta) {
  // A = 2 pi R* delta (1 + O(delta / R)): with delta / R ~ 1e-7 the relative difference is < 1e-6.
  const double ri = 21e-6, rj = 6.5e-6, delta = 2e-12, rstar = ri * rj / (ri + rj);
  const double a = pb::lens_area(ri + rj - delta, ri, rj);
  EXPECT_REL_NEAR(a, 2.0 * pi * rstar * delta, 1e-6);
  // At finite overlap the exact area falls below the linear form.
  const double big = 0.05 * rj;
  EXPECT_LT(pb::lens_area(ri + rj - big, ri, rj), 2.0 * pi * rstar * big);
}

TEST(CohesionArea, WallAreaIsSphericalCapAndLimitOfLens) {
  const double R = 14e-6, delta = 0.4e-6;
  const double cap = pi * (2.0 * R * delta - delta * delta);
  EXPECT_REL_NEAR(pb::wall_cohesion_area(pb::CohesionModel::sjkr, R, delta), cap, 1e-14);
  EXPECT_REL_NEAR(pb::wall_cohesion_area(pb::CohesionModel::sjkr2, R, delta),
                  2.0 * pi * R * delta, 1e-14);
  // A plane is a sphere of infinite radius: the lens area with R_j -> infinity tends to the cap
  // (relative difference ~ delta / R_j).
  const double Rj = 1e5 * R;
  EXPECT_REL_NEAR(pb::lens_area(R + Rj - delta, R, Rj), cap, 1e-4);
}

TEST(CohesionArea, Sjkr2IsTwiceSjkrForSmallOverlap) {
  const double ri = 14e-6, rj = 10.5e-6, rstar = ri * rj / (ri + rj);
  const double delta = 1e-12;
  const double a1 =
      pb::pair_cohesion_area(pb::CohesionModel::sjkr, ri + rj - delta, ri, rj, rstar, delta);
  const double a2 =
      pb::pair_cohesion_area(pb::CohesionModel::sjkr2, ri + rj - delta, ri, rj, rstar, delta);
  EXPECT_REL_NEAR(a2, 4.0 * pi * rstar * delta, 1e-14);
  EXPECT_REL_NEAR(a2 / a1, 2.0, 1e-6);
  // F = -k A, attractive.
  EXPECT_DOUBLE_EQ(pb::sjkr_cohesion_force(9e4, a1), -9e4 * a1);
}

// ---------------------------------------------------------------- tangential history

TEST(TangentialHistory, StickIsSpringPlusDamping) {
  const Vec3 n = Vec3(1, 2, 2) / 3.0;
  const Vec3 xi0 = Vec3(2, -1, 0) * 1e-9;  // tangent: xi0 . n = 0
  const Vec3 v = Vec3(0, 1, -1) * 1e-3;    // tangent
  const double dt = 1e-7, kt = 3.0, gt = 2e-6, limit = 1.0;
  const pb::TangentialContact c = pb::tangential_history(xi0, v, n, dt, kt, gt, limit);
  const Vec3 xi = xi0 + v * dt;
  const Vec3 f = -kt * xi - gt * v;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(c.spring[a], xi[a], 1e-24);
    EXPECT_NEAR(c.force[a], f[a], 1e-20);
  }
}

TEST(TangentialHistory, SlipCapsAtCoulombWithoutDampingAndResetsSpring) {
  const Vec3 n = Vec3::UnitZ();
  const Vec3 xi0(3e-6, 4e-6, 0.0);
  const Vec3 v(1e-2, 0.0, 0.0);
  const double dt = 1e-7, kt = 2.0;
  const double limit = 1e-6;  // << k_t |xi| ~ 1e-5
  const pb::TangentialContact a = pb::tangential_history(xi0, v, n, dt, kt, 0.0, limit);
  const pb::TangentialContact b = pb::tangential_history(xi0, v, n, dt, kt, 7.0, limit);
  EXPECT_REL_NEAR(a.force.norm(), limit, 1e-14);
  // Direction of the trial elastic force -k_t xi.
  const Vec3 trial = -(xi0 + v * dt);
  EXPECT_NEAR(a.force.normalized().dot(trial.normalized()), 1.0, 1e-14);
  // No damping while sliding: the damping coefficient does not matter.
  EXPECT_EQ(a.force, b.force);
  // Spring reset to -F / k_t, so that the spring sits on the Coulomb limit.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.spring[k], -a.force[k] / kt, 1e-22);
  EXPECT_REL_NEAR(kt * a.spring.norm(), limit, 1e-14);
}

TEST(TangentialHistory, SpringIsProjectedWhenTheNormalRotates) {
  // A spring laid down in the plane z = 0; the normal then tilts by alpha about y.
  const Vec3 xi0(5e-9, 0.0, 0.0);
  const double alpha = 0.3;
  const Vec3 n(std::sin(alpha), 0.0, std::cos(alpha));
  const pb::TangentialContact c =
      pb::tangential_history(xi0, Vec3::Zero(), n, 1e-7, 1.0, 0.0, 1.0);
  EXPECT_NEAR(c.spring.dot(n), 0.0, 1e-24);
  // Projection, length not restored: |xi| = |xi0| cos(alpha).
  EXPECT_REL_NEAR(c.spring.norm(), 5e-9 * std::cos(alpha), 1e-14);
  EXPECT_NEAR(c.spring.y(), 0.0, 1e-30);
}

// ---------------------------------------------------------------- rolling (CDT)

TEST(CdtRolling, MagnitudeDirectionAndTorsionRemoved) {
  const Vec3 n = Vec3::UnitZ();
  const double mu_r = 0.15, fel = 2.5e-6, rstar = 7e-6;
  // Spin in the tangent plane: |M| = mu_r F_el R*, along the spin.
  const Vec3 w(3.0, -4.0, 0.0);
  const Vec3 m = pb::cdt_rolling_torque(w, n, mu_r, fel, rstar);
  EXPECT_REL_NEAR(m.norm(), mu_r * fel * rstar, 1e-14);
  EXPECT_NEAR(m.normalized().dot(w.normalized()), 1.0, 1e-14);
  // Independent of the spin rate (constant directional torque).
  const Vec3 m_slow = pb::cdt_rolling_torque(1e-6 * w, n, mu_r, fel, rstar);
  EXPECT_REL_NEAR(m_slow.norm(), m.norm(), 1e-12);
  // Spin with a normal (torsion) part: that part is removed after scaling by |w|.
  const Vec3 w2(3.0, 0.0, 4.0);
  const Vec3 m2 = pb::cdt_rolling_torque(w2, n, mu_r, fel, rstar);
  EXPECT_NEAR(m2.z(), 0.0, 1e-30);
  EXPECT_REL_NEAR(m2.x(), mu_r * fel * rstar * 3.0 / 5.0, 1e-14);
  // Zero spin or zero coefficient: no torque.
  EXPECT_EQ(pb::cdt_rolling_torque(Vec3::Zero(), n, mu_r, fel, rstar), Vec3::Zero());
  EXPECT_EQ(pb::cdt_rolling_torque(w, n, 0.0, fel, rstar), Vec3::Zero());
}

// ---------------------------------------------------------------- one full contact

// Pair: j below i (n = +z), i slides in +x relative to j and spins relative to j.
struct PairCase {
  pb::ContactParameters p;
  pb::ContactKinematics kin;
  double ri = 14e-6, rj = 10.5e-6;
};

PairCase pair_case() {
  PairCase c;
  c.p = paper_pair();
  const double delta = 2e-8;
  pb::ContactGeometry& g = c.kin.geometry;
  g.normal = Vec3::UnitZ();
  g.overlap = delta;
  g.effective_radius = c.ri * c.rj / (c.ri + c.rj);
  g.effective_mass =
      1.0 / (1.0 / pbtest::sphere_mass(c.ri, 9187.0) + 1.0 / pbtest::sphere_mass(c.rj, 9187.0));
  g.lever_i = c.ri - 0.5 * delta;
  g.lever_j = c.rj - 0.5 * delta;
  g.cohesion_area = pb::lens_area(c.ri + c.rj - delta, c.ri, c.rj);
  c.kin.relative_velocity = Vec3(1e-4, 0.0, -2e-3);
  c.kin.spin_i = Vec3(0.0, 3.0, 0.5);
  c.kin.spin_j = Vec3(0.0, -1.0, 0.0);
  return c;
}

TEST(EvaluateContact, ForcesAndTorqueSignsByHand) {
  const PairCase c = pair_case();
  const pb::ContactGeometry& g = c.kin.geometry;
  const double dt = 4e-8;
  const pb::ContactResult r = pb::evaluate_contact(c.kin, c.p, Vec3::Zero(), dt);

  // By hand (contact-physics.md): s = sqrt(R* delta)
  const double s = std::sqrt(g.effective_radius * g.overlap);
  const double ystar = c.p.effective_youngs_modulus, gstar = c.p.effective_shear_modulus;
  const double b = c.p.damping_beta, m = g.effective_mass;
  const double vn = -2e-3;
  const double fn = 4.0 / 3.0 * ystar * s * g.overlap +
                    2.0 * std::sqrt(5.0 / 6.0) * b * std::sqrt(2.0 * ystar * s * m) * vn;
  const double fcoh = -9e4 * g.cohesion_area;
  // Slip: v_t + n x (c_i w_i + c_j w_j); n = z, so n x (0, wy, wz) = (-wy, 0, 0).
  const double slip_x = 1e-4 - (g.lever_i * 3.0 + g.lever_j * -1.0);
  const double kt = 8.0 * gstar * s, gt = -2.0 * std::sqrt(5.0 / 6.0) * b * std::sqrt(kt * m);
  double ft_x = -kt * slip_x * dt - gt * slip_x;  // sticks (checked below)
  ASSERT_LT(std::abs(ft_x), 0.7 * std::abs(fn));
  EXPECT_REL_NEAR(r.normal_force, fn + fcoh, 1e-12);
  EXPECT_REL_NEAR(r.force_on_i.z(), fn + fcoh, 1e-12);
  EXPECT_REL_NEAR(r.force_on_i.x(), ft_x, 1e-12);
  EXPECT_EQ(r.force_on_i.y(), 0.0);
  EXPECT_REL_NEAR(r.spring.x(), slip_x * dt, 1e-12);

  // Friction on i acts at its lowest point (-c_i z): T_i = -c_i n x F_t; on j at its top
  // (+c_j z) with force -F_t: T_j = c_j n x (-F_t) = -c_j n x F_t.
  const Vec3 ft(ft_x, 0.0, 0.0);
  const Vec3 t_i_sliding = -g.lever_i * Vec3::UnitZ().cross(ft);
  const Vec3 t_j_sliding = -g.lever_j * Vec3::UnitZ().cross(ft);
  // Rolling: relative spin (0, 4, 0.5) -> M along +y (torsion dropped), |M| = mu_r k_n delta R*.
  const double mroll = 0.15 * (4.0 / 3.0 * ystar * s * g.overlap) * g.effective_radius *
                       4.0 / std::sqrt(16.0 + 0.25);
  EXPECT_REL_NEAR(r.torque_on_i.y(), t_i_sliding.y() - mroll, 1e-12);
  EXPECT_REL_NEAR(r.torque_on_j.y(), t_j_sliding.y() + mroll, 1e-12);
  EXPECT_EQ(r.torque_on_i.x(), 0.0);
  EXPECT_EQ(r.torque_on_i.z(), 0.0);
  // The rolling torque opposes i's spin relative to j and drives j's.
  EXPECT_LT(r.torque_on_i.y() - t_i_sliding.y(), 0.0);
  EXPECT_GT(r.torque_on_j.y() - t_j_sliding.y(), 0.0);
}

TEST(EvaluateContact, FrictionCapIgnoresCohesionAndRollingIgnoresDamping) {
  PairCase c = pair_case();
  c.kin.relative_velocity.x() = 0.5;  // a large slip: the contact slides
  const pb::ContactResult r = pb::evaluate_contact(c.kin, c.p, Vec3::Zero(), 4e-8);
  const pb::NormalContact nc =
      pb::hertz_normal(c.kin.geometry.overlap, -2e-3, c.kin.geometry.effective_radius,
                       c.kin.geometry.effective_mass, c.p);
  const Vec3 ft = r.force_on_i - r.force_on_i.dot(Vec3::UnitZ()) * Vec3::UnitZ();
  // LIGGGHTS tangential_reduce off: |F_t| = mu |F_n(Hertz + damping)|, cohesion not included.
  EXPECT_REL_NEAR(ft.norm(), 0.7 * std::abs(nc.force), 1e-12);
  EXPECT_GT(std::abs(r.normal_force - nc.force), 1e-3 * std::abs(nc.force));  // cohesion matters
  // Rolling uses k_n delta only: a different normal velocity changes F_n, not the rolling torque.
  PairCase d = pair_case();
  d.kin.relative_velocity.z() = -0.2;
  const pb::ContactResult r0 = pb::evaluate_contact(pair_case().kin, d.p, Vec3::Zero(), 0.0);
  const pb::ContactResult r1 = pb::evaluate_contact(d.kin, d.p, Vec3::Zero(), 0.0);
  const Vec3 n_x_ft0 = Vec3::UnitZ().cross(r0.force_on_i);
  const Vec3 n_x_ft1 = Vec3::UnitZ().cross(r1.force_on_i);
  const Vec3 roll0 = -(r0.torque_on_i + c.kin.geometry.lever_i * n_x_ft0);
  const Vec3 roll1 = -(r1.torque_on_i + c.kin.geometry.lever_i * n_x_ft1);
  EXPECT_REL_NEAR(roll1.norm(), roll0.norm(), 1e-12);
  EXPECT_GT(std::abs(r1.normal_force - r0.normal_force), 0.1 * std::abs(r0.normal_force));
}

// ---------------------------------------------------------------- Newton's third law

TEST(PairForces, NewtonThirdLawAndAngularMomentumBalance) {
  omp_set_num_threads(1);
  // Two particles in an oblique, spinning, cohesive, frictional contact, no gravity: the pair
  // force on j is exactly minus the force on i, and the total torque about the origin
  // x_i x F_i + x_j x F_j + T_i + T_j vanishes because c_i + c_j = |x_i - x_j|.
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-4);
  s.domain.max = Vec3::Constant(1e-4);
  s.gravity.initial = Vec3::Zero();
  s.timestep = 2e-9;
  pb::Simulation sim({pbtest::paper_material()}, {}, s);
  const double d1 = 28e-6, d2 = 13e-6;
  const Vec3 dir = Vec3(0.3, -0.5, 0.8).normalized();
  const Vec3 x1(1e-6, 2e-6, -3e-6);
  const Vec3 x2 = x1 - dir * (0.5 * (d1 + d2) - 0.2e-6);
  const auto a = sim.add_particle(x1, d1, 0, Vec3(0.01, -0.02, -0.03), Vec3(100, 20, -50));
  const auto b = sim.add_particle(x2, d2, 0, Vec3(-0.02, 0.01, 0.04), Vec3(-30, 80, 10));
  for (int step = 0; step < 50; ++step) {
    sim.step();
    ASSERT_EQ(sim.contact_count(), 1u);
    const auto& P = sim.particles();
    const std::size_t i = pbtest::slot_of(sim, a), j = pbtest::slot_of(sim, b);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(P.force[i][k], -P.force[j][k]);
    const Vec3 total = P.position[i].cross(P.force[i]) + P.position[j].cross(P.force[j]) +
                       P.torque[i] + P.torque[j];
    const double scale = P.force[i].norm() * d1 + P.torque[i].norm();
    EXPECT_LT(total.norm(), 1e-12 * scale) << "step " << step;
  }
}

}  // namespace
