// Simulation::save_state / restore_state: a copy of the engine's memory (simulation_state.hpp).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "simulation.hpp"

namespace pb {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simulation state does not fit: " + what);
}

// Every per-particle array has one entry per particle, every per-pair array one per pair, and
// every index is in range: a damaged file must not index out of bounds.
void check_consistent(const SimulationState& s, std::size_t walls, std::size_t materials) {
  const Particles& P = s.particles;
  const std::size_t n = P.size();
  require(P.velocity.size() == n && P.angular_velocity.size() == n && P.force.size() == n &&
              P.torque.size() == n && P.radius.size() == n && P.mass.size() == n &&
              P.inverse_mass.size() == n && P.inverse_inertia.size() == n && P.material.size() == n &&
              P.id.size() == n,
          "particle arrays differ in length");
  for (int m : P.material) require(m >= 0 && static_cast<std::size_t>(m) < materials, "unknown material");
  // A state with a non-finite value (a damaged file) would blow up at its first step.
  for (std::size_t i = 0; i < n; ++i)
    require(P.position[i].allFinite() && P.velocity[i].allFinite() && P.angular_velocity[i].allFinite() &&
                std::isfinite(P.radius[i]) && P.radius[i] > 0.0 && std::isfinite(P.mass[i]) && P.mass[i] > 0.0,
            "particle " + std::to_string(P.id[i]) + " has a non-finite or non-positive value");
  if (!s.prepared) return;  // not built since the last change: rebuilt before the next step
  require(s.position_at_build.size() == n, "build reference positions do not match the particle count");
  require(s.pair_begin.size() == n + 1 && s.reverse_begin.size() == n + 1 && s.wall_begin.size() == n + 1,
          "list offsets do not match the particle count");
  const std::size_t pairs = s.pair_partner.size();
  require(s.pair_begin.front() == 0 && s.pair_begin.back() == pairs && s.pair_spring.size() == pairs &&
              s.pair_touching.size() == pairs && s.reverse_pair.size() == pairs &&
              s.reverse_begin.front() == 0 && s.reverse_begin.back() == pairs,
          "pair arrays differ in length");
  const std::size_t wall_entries = s.wall_id.size();
  require(s.wall_begin.front() == 0 && s.wall_begin.back() == wall_entries &&
              s.wall_spring.size() == wall_entries && s.wall_touching.size() == wall_entries,
          "wall contact arrays differ in length");
  for (std::size_t i = 0; i < n; ++i)
    require(s.pair_begin[i] <= s.pair_begin[i + 1] && s.reverse_begin[i] <= s.reverse_begin[i + 1] &&
                s.wall_begin[i] <= s.wall_begin[i + 1],
            "list offsets decrease");
  for (auto j : s.pair_partner) require(j < n, "pair partner out of range");
  for (auto p : s.reverse_pair) require(p < pairs, "reverse pair out of range");
  for (auto w : s.wall_id) require(w < walls, "wall contact names an unknown wall");
  require(s.wall_offset_at_build.size() == walls, "wall build offsets do not match the walls");
}

}  // namespace

SimulationState Simulation::save_state() const {
  // Only after an exception escaped run() mid-step: the positions are already half a step on.
  if (drifted_ahead_)
    throw std::logic_error("save_state: the state is between a step's kick and its forces");
  SimulationState s;
  s.particles = particles_;
  const ContactLists& L = lists_;
  s.pair_begin = L.pair_begin;
  s.pair_partner = L.pair_partner;
  s.reverse_begin = L.reverse_begin;
  s.reverse_pair = L.reverse_pair;
  s.wall_begin = L.wall_begin;
  s.pair_spring = L.pair_spring;
  s.wall_spring = L.wall_spring;
  s.pair_touching = L.pair_touching;
  s.wall_touching = L.wall_touching;
  s.wall_id = L.wall_id;
  s.position_at_build = position_at_build_;
  s.wall_offset_at_build = wall_offset_at_build_;
  s.grid_radius = grid_radius_;
  s.rebuilds = rebuilds_;
  s.needs_rebuild = needs_rebuild_;
  s.prepared = prepared_;
  for (const Wall& w : walls_) s.wall_motion.push_back(w.motion);
  s.wall_base = wall_base_;
  s.time = time_;
  s.step = step_;
  s.timestep = settings_.timestep;
  s.skin = settings_.skin;
  s.gravity = settings_.gravity;
  s.max_overlap_ratio = max_overlap_ratio_;
  s.removed = removed_;
  return s;
}

void Simulation::restore_state(const SimulationState& s) {
  require(s.wall_motion.size() == walls_.size() && s.wall_base.size() == walls_.size(),
          "it has " + std::to_string(s.wall_motion.size()) + " walls, the simulation " +
              std::to_string(walls_.size()));
  if (s.timestep != settings_.timestep) {
    std::ostringstream msg;
    msg << "time step " << s.timestep << " s, the simulation's is " << settings_.timestep << " s";
    require(false, msg.str());
  }
  check_consistent(s, walls_.size(), materials_.size());

  particles_ = s.particles;
  ContactLists L;
  L.pair_begin = s.pair_begin;
  L.pair_partner = s.pair_partner;
  L.reverse_begin = s.reverse_begin;
  L.reverse_pair = s.reverse_pair;
  L.wall_begin = s.wall_begin;
  L.pair_spring = s.pair_spring;
  L.wall_spring = s.wall_spring;
  L.pair_touching = s.pair_touching;
  L.wall_touching = s.wall_touching;
  L.wall_id = s.wall_id;
  L.pair_image = pair_images(s.position_at_build, settings_.domain, L.pair_begin, L.pair_partner);
  // Scratch of the force pass: written before it is read.
  L.pair_reaction_slot.assign(L.pair_partner.size(), ContactLists::no_reaction);
  lists_ = std::move(L);
  position_at_build_ = s.position_at_build;
  wall_offset_at_build_ = s.wall_offset_at_build;
  // The grid is a pure function of the domain, the radius it was made for and the skin.
  grid_radius_ = s.grid_radius;
  grid_ = s.grid_radius > 0.0 ? make_cell_grid(settings_.domain, neighbour_cell_size(s.grid_radius, s.skin))
                              : CellGrid{};
  rebuilds_ = s.rebuilds;
  needs_rebuild_ = s.needs_rebuild;
  prepared_ = s.prepared;
  drifted_ahead_ = false;
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_[w].motion = s.wall_motion[w];
  wall_base_ = s.wall_base;
  time_ = s.time;
  step_ = s.step;
  settings_.skin = s.skin;
  settings_.gravity = s.gravity;
  max_overlap_ratio_ = s.max_overlap_ratio;
  removed_ = s.removed;
  material_in_use_.assign(materials_.size(), false);
  for (int m : particles_.material) material_in_use_[m] = true;
}

}  // namespace pb
