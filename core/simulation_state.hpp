#pragma once
// Everything a Simulation needs to continue exactly where it was: a plain struct, so that core
// stays free of file formats (io/checkpoint_file.hpp writes it to disk).
//
// Bit-identity: the state is the engine's own memory, not a re-derivation. Particles keep their
// slot order (the spatial sort permutes them), the contact lists keep their pair order (forces
// are summed in that order) with every tangential spring, and the rebuild schedule (the build
// reference positions, the rebuild counter that drives the sort interval) is restored as it was,
// so a restored run rebuilds and sorts on exactly the steps the uninterrupted run does. Nothing
// is recomputed on restore except what is a pure function of stored values (the cell grid).
// Rolling friction (cdt) has no per-contact state, and the engine draws no random numbers
// (insertion happens before the run), so there is no other hidden state.
#include <cstdint>
#include <vector>

#include "gravity.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"
#include "walls.hpp"

namespace pb {

struct SimulationState {
  // Particles: every array of Particles, in slot order.
  Particles particles;
  // Contact lists (pair_reaction_slot is scratch of the force pass: not stored).
  std::vector<std::uint32_t> pair_begin, pair_partner, reverse_begin, reverse_pair, wall_begin;
  std::vector<Vec3> pair_spring, wall_spring;
  std::vector<std::uint8_t> pair_touching, wall_touching;
  std::vector<std::uint16_t> wall_id;
  // Rebuild schedule.
  std::vector<Vec3> position_at_build, wall_offset_at_build;
  double grid_radius = 0.0;  // the largest radius the cell grid was made for (0: none yet)
  std::int64_t rebuilds = 0;
  bool needs_rebuild = true;
  bool prepared = false;
  // Walls: each one's current motion and the displacement accumulated before it.
  std::vector<WallMotion> wall_motion;
  std::vector<Vec3> wall_base;
  // Clock, settings that change during a run, diagnostics.
  double time = 0.0;
  std::int64_t step = 0;
  double timestep = 0.0;  // checked against the target's on restore
  double skin = 0.0;      // resolved by prepare()
  GravitySchedule gravity;
  double max_overlap_ratio = 0.0;
  std::int64_t removed = 0;
};

}  // namespace pb
