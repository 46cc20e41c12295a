// Walls and boundary conditions:
//  - nearest-point geometry of every wall shape against analytic distances;
//  - prescribed wall motion, and impacts on moving walls equal impacts on fixed walls seen in the
//    wall's frame (Galilean invariance of the contact laws through v_w);
//  - wall-contact tangential history survives forced rebuilds with particle reordering;
//  - tilting gravity, and particles leaving a non-periodic box.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "core/simulation.hpp"
#include "core/walls.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;
using pbtest::pi;

// ---------------------------------------------------------------- geometry

TEST(WallGeometry, Plane) {
  pb::Wall w;
  w.shape = pb::WallShape::plane;
  w.point = Vec3(1, 2, 3);
  w.normal = Vec3(0, 0.6, 0.8);
  const Vec3 c = Vec3(1, 2, 3) + 0.7 * w.normal + Vec3(5, 0.8, -0.6);  // tangent shift
  const pb::WallProximity p = pb::wall_proximity(w, Vec3::Zero(), c);
  EXPECT_NEAR(p.distance, 0.7, 1e-14);
  EXPECT_NEAR((p.normal - w.normal).norm(), 0.0, 1e-15);
  // Displaced by its motion: the offset moves the plane.
  EXPECT_NEAR(pb::wall_proximity(w, 0.2 * w.normal, c).distance, 0.5, 1e-14);
  // Behind the plane: negative distance.
  EXPECT_NEAR(pb::wall_proximity(w, Vec3::Zero(), Vec3(1, 2, 3) - 0.1 * w.normal).distance, -0.1,
              1e-14);
}

TEST(WallGeometry, RoundedBoxFaceEdgeCorner) {
  pb::Wall w;
  w.shape = pb::WallShape::box;
  w.box_min = Vec3(0, 0, 0);
  w.box_max = Vec3(4, 2, 1);
  w.fillet_radius = 0.25;
  pb::validate_wall(w);
  // Above the top face, away from edges: distance to the face.
  pb::WallProximity p = pb::wall_proximity(w, Vec3::Zero(), Vec3(2, 1, 1.3));
  EXPECT_NEAR(p.distance, 0.3, 1e-14);
  EXPECT_NEAR((p.normal - Vec3::UnitZ()).norm(), 0.0, 1e-15);
  // Beyond the edge x = 4, z = 1: the fillet is a quarter cylinder of radius 0.25 about the
  // core edge (3.75, ., 0.75).
  const Vec3 c(4.1, 1.0, 1.2);
  const Vec3 e(3.75, 1.0, 0.75);
  p = pb::wall_proximity(w, Vec3::Zero(), c);
  EXPECT_NEAR(p.distance, (c - e).norm() - 0.25, 1e-14);
  EXPECT_NEAR((p.normal - (c - e).normalized()).norm(), 0.0, 1e-14);
  // Beyond the corner (4, 2, 1): a sphere of radius 0.25 about the core corner.
  const Vec3 k(3.75, 1.75, 0.75), c2(4.3, 2.2, 1.1);
  EXPECT_NEAR(pb::wall_proximity(w, Vec3::Zero(), c2).distance, (c2 - k).norm() - 0.25, 1e-14);
  // Inside: the deepest penetration through the nearest face (here y = 0, 0.1 inside).
  p = pb::wall_proximity(w, Vec3::Zero(), Vec3(2, 0.1, 0.5));
  EXPECT_NEAR(p.distance, -0.1, 1e-14);
  EXPECT_NEAR((p.normal + Vec3::UnitY()).norm(), 0.0, 1e-15);
}

TEST(WallGeometry, DiskFromBothSidesAndBeyondTheRim) {
  pb::Wall w;
  w.shape = pb::WallShape::disk;
  w.point = Vec3(0, 0, 0);
  w.normal = Vec3::UnitZ();
  w.radius = 1.0;
  pb::WallProximity p = pb::wall_proximity(w, Vec3::Zero(), Vec3(0.3, -0.4, 0.2));
  EXPECT_NEAR(p.distance, 0.2, 1e-15);
  EXPECT_NEAR((p.normal - Vec3::UnitZ()).norm(), 0.0, 1e-15);
  p = pb::wall_proximity(w, Vec3::Zero(), Vec3(0.3, -0.4, -0.2));
  EXPECT_NEAR(p.distance, 0.2, 1e-15);
  EXPECT_NEAR((p.normal + Vec3::UnitZ()).norm(), 0.0, 1e-15);
  // Beyond the rim: nearest point on the rim circle.
  const Vec3 c(1.6, 0.0, 0.8);
  p = pb::wall_proximity(w, Vec3::Zero(), c);
  EXPECT_NEAR(p.distance, std::hypot(0.6, 0.8), 1e-15);
  EXPECT_NEAR((p.normal - Vec3(0.6, 0, 0.8)).norm(), 0.0, 1e-15);
}

TEST(WallGeometry, CylinderInsideOutsideAndEnd) {
  pb::Wall w;
  w.shape = pb::WallShape::cylinder;
  w.point = Vec3(0, 0, 0);
  w.normal = Vec3::UnitZ();
  w.radius = 2.0;
  w.length = 3.0;
  // Inside, mid-height: distance radius - rho, normal towards the axis.
  pb::WallProximity p = pb::wall_proximity(w, Vec3::Zero(), Vec3(0.6, 0.8, 1.5));
  EXPECT_NEAR(p.distance, 1.0, 1e-15);
  EXPECT_NEAR((p.normal + Vec3(0.6, 0.8, 0)).norm(), 0.0, 1e-15);
  // Outside: rho - radius, normal away from the axis.
  p = pb::wall_proximity(w, Vec3::Zero(), Vec3(0, 3.0, 1.0));
  EXPECT_NEAR(p.distance, 1.0, 1e-15);
  EXPECT_NEAR((p.normal - Vec3::UnitY()).norm(), 0.0, 1e-15);
  // Past the end z = 3: nearest point is on the end rim (2, 0, 3).
  p = pb::wall_proximity(w, Vec3::Zero(), Vec3(1.7, 0, 3.4));
  EXPECT_NEAR(p.distance, 0.5, 1e-14);
  // Infinite cylinder: the axial position does not matter.
  w.length = 0.0;
  EXPECT_NEAR(pb::wall_proximity(w, Vec3::Zero(), Vec3(1.7, 0, 30.4)).distance, 0.3, 1e-14);
}

TEST(WallGeometry, MotionWindowAndVelocityChange) {
  pb::WallMotion m{Vec3(0.1, 0, 0), 1.0, 3.0};
  EXPECT_EQ(m.displacement(0.5), Vec3::Zero());
  EXPECT_NEAR(m.displacement(2.0).x(), 0.1, 1e-15);
  EXPECT_NEAR(m.displacement(10.0).x(), 0.2, 1e-15);
  EXPECT_EQ(m.velocity_at(0.5), Vec3::Zero());
  EXPECT_EQ(m.velocity_at(2.0), Vec3(0.1, 0, 0));
  EXPECT_EQ(m.velocity_at(3.5), Vec3::Zero());
  omp_set_num_threads(1);
  // Through the engine: a wall moved at 1 mm/s for 1000 steps, then at -2 mm/s for 500.
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-3);
  s.domain.max = Vec3::Constant(1e-3);
  s.gravity.initial = Vec3::Zero();
  s.timestep = 1e-6;
  pb::Wall w;
  w.shape = pb::WallShape::plane;
  w.point = Vec3(0, 0, -5e-4);
  pb::Simulation sim({pbtest::paper_material()}, {w}, s);
  sim.add_particle(Vec3::Zero(), 20e-6, 0);
  sim.set_wall_velocity(0, Vec3(1e-3, 0, 0));
  sim.run(1000);
  EXPECT_NEAR(sim.wall_offset(0).x(), 1e-6, 1e-15);
  sim.set_wall_velocity(0, Vec3(-2e-3, 0, 0));
  sim.run(500);
  EXPECT_NEAR(sim.wall_offset(0).x(), 0.0, 1e-15);
}

// ---------------------------------------------------------------- moving walls

pb::Wall plane_z0() {
  pb::Wall w;
  w.name = "floor";
  w.shape = pb::WallShape::plane;
  w.point = Vec3::Zero();
  w.normal = Vec3::UnitZ();
  return w;
}

struct Bounce {
  Vec3 v, w;  // final velocity and spin
};

// Sphere (R 2.5 mm alumina of Chung & Ooi test 4) hits the plane; `wall_velocity` is the plane's
// and `v` the sphere's velocity, both in the lab. Runs until the contact has ended.
Bounce bounce(const Vec3& v, const Vec3& wall_velocity) {
  pb::Material m = pbtest::elastic_material("alumina", 380e9, 0.23, 4000);
  m.sliding_friction = 0.092;
  m.restitution = 0.7;
  const double R = 2.5e-3;
  pb::SimulationSettings s;
  s.domain.min = Vec3(-0.05, -0.01, -0.01);
  s.domain.max = Vec3(0.05, 0.01, 0.03);
  s.gravity.initial = Vec3::Zero();
  s.timestep = 1e-8;
  pb::Simulation sim({m}, {plane_z0()}, s);
  sim.set_wall_velocity(0, wall_velocity);
  sim.add_particle(Vec3(0, 0, R + 2e-7), 2 * R, 0, v);
  bool touched = false;
  for (int n = 0; n < 100000; ++n) {
    sim.step();
    const bool now = sim.wall_contact_count() > 0;
    if (touched && !now) break;
    touched = touched || now;
  }
  EXPECT_TRUE(touched);
  return {sim.particles().velocity[0], sim.particles().angular_velocity[0]};
}

TEST(MovingWall, WallMovingTowardsASphereEqualsSphereHittingAFixedWall) {
  omp_set_num_threads(1);
  const double V = 0.5;
  const Bounce fixed = bounce(Vec3(0, 0, -V), Vec3::Zero());
  const Bounce moving = bounce(Vec3::Zero(), Vec3(0, 0, V));
  // In the wall's frame both are the same impact: subtract the frame velocity.
  const Vec3 rel = moving.v - Vec3(0, 0, V);
  pbtest::report("moving wall (normal): rebound speed in the wall frame / fixed wall", rel.z(),
                 fixed.v.z());
  EXPECT_REL_NEAR(rel.z(), fixed.v.z(), 1e-6);
  EXPECT_REL_NEAR(fixed.v.z(), 0.7 * V, 0.005);  // the damped Hertz law restores e
}

TEST(MovingWall, TangentiallyMovingWallEqualsObliqueImpact) {
  omp_set_num_threads(1);
  const double vn = 1.0, vt = 0.8;
  const Bounce fixed = bounce(Vec3(vt, 0, -vn), Vec3::Zero());
  const Bounce moving = bounce(Vec3(0, 0, -vn), Vec3(-vt, 0, 0));  // a conveyor under the sphere
  const Vec3 rel = moving.v - Vec3(-vt, 0, 0);
  EXPECT_LT((rel - fixed.v).norm(), 1e-9 * vn);
  EXPECT_LT((moving.w - fixed.w).norm(), 1e-9 * fixed.w.norm());
  EXPECT_GT(fixed.w.norm(), 0.0);  // friction did act
  EXPECT_LT(fixed.v.x(), vt);
}

// ---------------------------------------------------------------- wall history over rebuilds

// A sphere stuck on a 20 deg incline (mu 0.5) carries its load in the tangential spring of its
// wall contact. If a rebuild lost that spring the sphere would slip by about the spring's
// deflection (4e-11 m) each time. Run B rebuilds and sorts every 50 steps; spectator spheres,
// added during the run in cells that sort before the sphere's, move its slot, so the spring is
// carried through a non-identity reordering. Run A adds the same spectators and never sorts.
std::pair<Vec3, std::int64_t> stuck_sphere(bool rebuilds) {
  pb::Material m = pbtest::paper_material();
  m.sliding_friction = 0.5;
  m.rolling_friction = 1.0;
  m.cohesion_energy_density = 0.0;
  const double R = 14e-6, g = 9.81, th = 20.0 * pi / 180.0;
  const double delta0 = 1.6e-10;  // about the static overlap
  pb::SimulationSettings s;
  s.domain.min = Vec3(-2e-4, -2e-4, -1e-5);  // the sphere sits in the lowest z layer of cells
  s.domain.max = Vec3(2e-4, 2e-4, 3e-4);
  s.gravity.initial = Vec3(g * std::sin(th), 0.0, -g * std::cos(th));
  s.timestep = 5e-8;
  s.sort_interval = rebuilds ? 1 : 0;
  pb::Simulation sim({m}, {plane_z0()}, s);
  const auto id = sim.add_particle(Vec3(0, 0, R - delta0), 2 * R, 0);
  std::size_t slot_moves = 0, last_slot = 0;
  for (int n = 0; n < 20000; ++n) {
    if (n > 0 && n % 5000 == 0)  // a spectator at lower y: earlier in the sort order
      sim.add_particle(Vec3(-1.5e-4 + 4e-5 * (n / 5000), -1.5e-4, R - delta0), 2 * R, 0);
    if (rebuilds && n % 50 == 0) sim.request_rebuild();
    sim.step();
    const std::size_t slot = pbtest::slot_of(sim, id);
    slot_moves += slot != last_slot;
    last_slot = slot;
  }
  if (rebuilds) {
    EXPECT_GE(slot_moves, 3u);
  }
  return {sim.particles().position[pbtest::slot_of(sim, id)], sim.rebuild_count()};
}

TEST(WallHistory, SpringOfAStuckSphereSurvivesRebuildsAndSorts) {
  omp_set_num_threads(1);
  const auto [x_plain, n_plain] = stuck_sphere(false);
  const auto [x_rebuilt, n_rebuilt] = stuck_sphere(true);
  EXPECT_GE(n_rebuilt, 400);
  EXPECT_LT(n_plain, 10);
  pbtest::report("stuck sphere: |x(rebuilds) - x(no rebuilds)| [m]", (x_rebuilt - x_plain).norm(),
                 0.0, "a lost spring would slip ~4e-11 m per rebuild");
  // 1e-13 m is 1/400 of one spring deflection; 400 rebuilds that lost it would add ~1e-8 m.
  EXPECT_LT((x_rebuilt - x_plain).norm(), 1e-13);
}

// ---------------------------------------------------------------- gravity and box

TEST(GravitySchedule, TiltsAboutTheAxisAtTheRateAndStops) {
  pb::GravitySchedule g;
  g.initial = Vec3(0, 0, -9.81);
  g.tilt_axis = Vec3::UnitY();
  g.tilt_rate = 0.1;
  g.tilt_start = 1.0;
  g.tilt_max = 0.5;
  EXPECT_EQ(g.at(0.5), g.initial);
  const double a = 0.2;  // at t = 3 s
  EXPECT_NEAR(g.tilt_angle(3.0), a, 1e-15);
  // Right-handed rotation about +y takes -z towards -x.
  EXPECT_NEAR((g.at(3.0) - Vec3(-9.81 * std::sin(a), 0, -9.81 * std::cos(a))).norm(), 0.0, 1e-14);
  EXPECT_NEAR(g.tilt_angle(100.0), 0.5, 1e-15);
  EXPECT_NEAR(g.at(100.0).norm(), 9.81, 1e-14);
}

TEST(DomainBoundary, ParticleLeavingANonPeriodicBoxIsRemoved) {
  omp_set_num_threads(1);
  pb::SimulationSettings s;
  s.domain.min = Vec3::Constant(-1e-4);
  s.domain.max = Vec3::Constant(1e-4);
  s.domain.periodic = {true, false, false};
  s.gravity.initial = Vec3::Zero();
  s.timestep = 1e-7;
  pb::Simulation sim({pbtest::paper_material()}, {}, s);
  const auto stay = sim.add_particle(Vec3(9e-5, 0, 0), 20e-6, 0, Vec3(1.0, 0, 0));  // wraps in x
  const auto leave = sim.add_particle(Vec3(0, 9e-5, 0), 20e-6, 0, Vec3(0, 1.0, 0));
  sim.run(200);  // 20 um: the second one is out along y
  EXPECT_EQ(sim.removed_count(), 1);
  ASSERT_EQ(sim.particles().size(), 1u);
  EXPECT_EQ(sim.particles().id[0], stay);
  (void)leave;
  // The periodic one was wrapped: x in the box, moved by 2e-5 m from 9e-5 through +1e-4.
  EXPECT_NEAR(sim.particles().position[0].x(), -1e-4 + 1e-5, 1e-5);
  EXPECT_GE(sim.particles().position[0].x(), -1e-4);
}

}  // namespace
