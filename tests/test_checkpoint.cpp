// Checkpoints, engine level: a run saved at step k and restored into a fresh Simulation ends bit
// for bit where the uninterrupted run ends, across many neighbour-list rebuilds and spatial sorts,
// with cohesion, friction, walls and a moving blade; the same through a checkpoint file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "core/insertion.hpp"
#include "core/simulation.hpp"
#include "core/timestep.hpp"
#include "io/checkpoint_file.hpp"
#include "io/version.hpp"
#include "support/verification.hpp"

namespace fs = std::filesystem;

namespace {

using pb::Vec3;

constexpr std::int64_t total_steps = 8000;

// 600 cohesive particles thrown down onto a floor, between side walls, pushed by a blade that
// moves at 0.3 m/s: contacts form and open, the lists are rebuilt ~120 times in 8000 steps and
// the particles are re-sorted every third rebuild.
std::unique_ptr<pb::Simulation> make_pour() {
  const pb::Material powder = pbtest::paper_material();
  pb::Material steel = pbtest::paper_material();
  steel.name = "steel";
  steel.rigid = true;
  std::vector<pb::Wall> walls(4);
  walls[0].name = "floor";
  walls[0].material = 1;
  walls[1].name = "back";
  walls[1].point = Vec3(0, 3e-4, 0);
  walls[1].normal = Vec3(0, -1, 0);
  walls[1].material = 1;
  walls[2].name = "front";
  walls[2].normal = Vec3(0, 1, 0);
  walls[2].material = 1;
  walls[3].name = "blade";
  walls[3].shape = pb::WallShape::box;
  walls[3].box_min = Vec3(-5e-5, -1e-4, 4e-5);
  walls[3].box_max = Vec3(0.0, 4e-4, 2e-4);
  walls[3].fillet_radius = 5e-6;
  walls[3].material = 1;
  walls[3].motion.velocity = Vec3(0.3, 0, 0);
  pb::SimulationSettings settings;
  settings.domain.min = Vec3(-1e-4, 0, 0);
  settings.domain.max = Vec3(8e-4, 3e-4, 6e-4);
  settings.timestep = pb::choose_timestep(0.0, 0.15, 1e-5, powder).timestep;
  settings.sort_interval = 3;
  auto sim = std::make_unique<pb::Simulation>(std::vector<pb::Material>{powder, steel}, walls, settings);
  pb::InsertionSpec spec;
  spec.count = 600;
  spec.region_min = Vec3(2e-5, 1e-5, 1e-5);
  spec.region_max = Vec3(6e-4, 2.9e-4, 2e-4);
  spec.diameters = {2e-5, 3e-5};
  spec.number_fractions = {0.5, 0.5};
  spec.seed = 11;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& s : pb::random_insertion(spec, settings.domain, sim->particles(), sim->walls()))
    sim->add_particle(s.position, s.diameter, 0, Vec3(0.1 * u(rng), 0.1 * u(rng), -0.3 + 0.1 * u(rng)),
                      Vec3(1e3 * u(rng), 1e3 * u(rng), 1e3 * u(rng)));
  return sim;
}

// A fresh simulation with the same materials, walls and settings but no particles: everything
// else must come from the state.
std::unique_ptr<pb::Simulation> make_empty_twin() {
  auto sim = make_pour();
  pb::SimulationSettings settings = sim->settings();
  settings.skin = 0.0;  // resolved by prepare() in the original: must come back from the state
  std::vector<pb::Wall> walls = sim->walls();
  return std::make_unique<pb::Simulation>(sim->materials(), walls, settings);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every double of the particles (in slot order), every spring, the clock and the walls.
void expect_bit_identical(const pb::Simulation& a, const pb::Simulation& b) {
  const pb::Particles &P = a.particles(), &Q = b.particles();
  EXPECT_EQ(P.id, Q.id) << "particle order";
  EXPECT_TRUE(same_bits(P.position, Q.position));
  EXPECT_TRUE(same_bits(P.velocity, Q.velocity));
  EXPECT_TRUE(same_bits(P.angular_velocity, Q.angular_velocity));
  EXPECT_TRUE(same_bits(P.force, Q.force));
  EXPECT_TRUE(same_bits(P.torque, Q.torque));
  for (std::size_t i = 0; i < std::min(P.size(), Q.size()); ++i) {
    ASSERT_EQ(P.position[i], Q.position[i]) << "slot " << i;  // names the first difference
    ASSERT_EQ(P.velocity[i], Q.velocity[i]) << "slot " << i;
    ASSERT_EQ(P.angular_velocity[i], Q.angular_velocity[i]) << "slot " << i;
  }
  EXPECT_EQ(a.contact_lists().pair_partner, b.contact_lists().pair_partner);
  EXPECT_TRUE(same_bits(a.contact_lists().pair_spring, b.contact_lists().pair_spring));
  EXPECT_TRUE(same_bits(a.contact_lists().wall_spring, b.contact_lists().wall_spring));
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.step_count(), b.step_count());
  EXPECT_EQ(a.rebuild_count(), b.rebuild_count());
  for (std::size_t w = 0; w < a.walls().size(); ++w) EXPECT_EQ(a.wall_offset(w), b.wall_offset(w));
}

TEST(checkpoint, RestoredRunIsBitIdenticalAcrossRebuildsAndSorts) {
  auto reference = make_pour();
  reference->run(total_steps);
  // The run is a real test of the lists: many rebuilds, several sorts, contacts with history.
  ASSERT_GE(reference->rebuild_count(), 12) << "too few rebuilds to exercise the sort interval";
  ASSERT_GT(reference->contact_count(), 20u);  // ~40 bouncing, cohesive contacts with history
  ASSERT_GT(reference->wall_contact_count(), 2u);
  EXPECT_GT(reference->wall_offset(3).x(), 5e-5);

  // Before the first step (not yet prepared), mid-way between rebuilds, and late.
  for (const std::int64_t k : {std::int64_t{0}, std::int64_t{1}, std::int64_t{1234}, std::int64_t{5678}, std::int64_t{7999}}) {
    SCOPED_TRACE("saved at step " + std::to_string(k));
    auto first = make_pour();
    first->run(k);
    const pb::SimulationState state = first->save_state();
    first.reset();  // nothing of the original survives but the state
    auto resumed = make_empty_twin();
    resumed->restore_state(state);
    resumed->run(total_steps - k);
    expect_bit_identical(*reference, *resumed);
  }
}

TEST(checkpoint, SavedRightAfterARebuildAndAfterAWallVelocityChange) {
  // Find a step that rebuilt the lists (the state is then fresh lists with carried springs).
  auto probe = make_pour();
  probe->run(500);
  std::int64_t rebuild_step = -1;
  for (std::int64_t before = probe->rebuild_count(); rebuild_step < 0 && probe->step_count() < 3000;) {
    probe->step();
    if (probe->rebuild_count() != before) rebuild_step = probe->step_count();
  }
  ASSERT_GT(rebuild_step, 0);

  auto run_with_stop = [](pb::Simulation& sim, std::int64_t from, std::int64_t to) {
    for (std::int64_t s = from; s < to; ++s) {
      if (s == 4000) sim.set_wall_velocity(3, Vec3(0.0, 0.0, 0.2), sim.time() + 2e-5);  // the blade lifts
      sim.step();
    }
  };
  auto reference = make_pour();
  run_with_stop(*reference, 0, total_steps);
  for (const std::int64_t k : {rebuild_step, std::int64_t{5000}}) {
    SCOPED_TRACE("saved at step " + std::to_string(k));
    auto first = make_pour();
    run_with_stop(*first, 0, k);
    auto resumed = make_empty_twin();
    resumed->restore_state(first->save_state());
    run_with_stop(*resumed, k, total_steps);
    expect_bit_identical(*reference, *resumed);
  }
}

TEST(checkpoint, ThroughACheckpointFile) {
  const fs::path dir = fs::temp_directory_path() / ("pb_test_checkpoint_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "checkpoint.h5").string();
  auto reference = make_pour();
  reference->run(total_steps);

  auto first = make_pour();
  first->run(4700);
  pb::io::Checkpoint c;
  c.state = first->save_state();
  c.scene = "duration: 1\n";
  c.counters = {{"particle_steps", 5.1e5}, {"wall_time_s", 2.5}};
  c.snapshot_next = 1.5e-4;
  pb::io::StateSnapshot snap;
  snap.time = 1e-4;
  snap.step = 1600;
  snap.stage = "run";
  snap.numbers = {{"blade_front_x_m", 1e-4}};
  snap.wall_offsets = {Vec3(1, 2, 3)};
  snap.state.position = {Vec3(0.1, 0.2, 0.3)};
  snap.state.velocity = {Vec3(1, 1, 1)};
  snap.state.angular_velocity = {Vec3(0, 0, 7)};
  snap.state.diameter = {2e-5};
  snap.state.id = {42};
  snap.state.material = {0};
  c.snapshots = {snap};
  pb::io::write_checkpoint(path, c);
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const pb::io::Checkpoint r = pb::io::read_checkpoint(path);
  EXPECT_EQ(r.scene, c.scene);
  EXPECT_EQ(r.written_by_git_revision, pb::git_revision());
  EXPECT_EQ(r.counter("particle_steps"), 5.1e5);
  EXPECT_EQ(r.counter("wall_time_s"), 2.5);
  EXPECT_EQ(r.counter("missing", -1.0), -1.0);
  EXPECT_EQ(r.snapshot_next, 1.5e-4);
  ASSERT_EQ(r.snapshots.size(), 1u);
  EXPECT_EQ(r.snapshots[0].stage, "run");
  EXPECT_EQ(r.snapshots[0].step, 1600);
  EXPECT_EQ(r.snapshots[0].numbers, snap.numbers);
  EXPECT_EQ(r.snapshots[0].wall_offsets, snap.wall_offsets);
  EXPECT_EQ(r.snapshots[0].state.position, snap.state.position);
  EXPECT_EQ(r.snapshots[0].state.angular_velocity, snap.state.angular_velocity);
  EXPECT_EQ(r.snapshots[0].state.id, snap.state.id);
  EXPECT_EQ(r.state.wall_motion.size(), 4u);
  EXPECT_EQ(r.state.wall_motion[0].stop_time, std::numeric_limits<double>::infinity());

  auto resumed = make_empty_twin();
  resumed->restore_state(r.state);
  resumed->run(total_steps - 4700);
  expect_bit_identical(*reference, *resumed);
  fs::remove_all(dir);
}

TEST(checkpoint, RefusesAStateThatDoesNotFit) {
  auto sim = make_pour();
  sim->run(200);
  const pb::SimulationState state = sim->save_state();

  pb::SimulationSettings other_dt = sim->settings();
  other_dt.timestep *= 0.5;
  pb::Simulation slower(sim->materials(), sim->walls(), other_dt);
  EXPECT_THROW(slower.restore_state(state), std::invalid_argument);

  std::vector<pb::Wall> fewer = sim->walls();
  fewer.pop_back();
  pb::Simulation no_blade(sim->materials(), fewer, sim->settings());
  EXPECT_THROW(no_blade.restore_state(state), std::invalid_argument);

  pb::SimulationState damaged = state;
  damaged.pair_partner.back() = static_cast<std::uint32_t>(damaged.particles.size());
  auto twin = make_empty_twin();
  EXPECT_THROW(twin->restore_state(damaged), std::invalid_argument);
  damaged = state;
  damaged.particles.velocity.pop_back();
  EXPECT_THROW(twin->restore_state(damaged), std::invalid_argument);
}

TEST(checkpoint, ReadingSomethingElseFailsClearly) {
  const fs::path dir = fs::temp_directory_path() / ("pb_test_checkpoint_bad_" + std::to_string(getpid()));
  fs::create_directories(dir);
  EXPECT_THROW(pb::io::read_checkpoint((dir / "missing.h5").string()), std::runtime_error);
  std::ofstream(dir / "text.h5") << "not hdf5\n";
  try {
    pb::io::read_checkpoint((dir / "text.h5").string());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("text.h5"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
