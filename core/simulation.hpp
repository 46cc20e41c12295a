#pragma once
// The DEM engine: velocity Verlet (LIGGGHTS nve/sphere) with the contact laws of
// contact_laws.hpp, Verlet lists with skin, walls, periodicity, time-dependent gravity.
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "domain.hpp"
#include "material.hpp"
#include "gravity.hpp"
#include "load_balance.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"
#include "simulation_state.hpp"
#include "step_profile.hpp"
#include "walls.hpp"

namespace pb {

struct ForceViews;  // contact_forces.cpp

// The reaction of a pair on a partner in a higher thread range: pass 1 stores it, pass 2 adds it.
struct PairReaction {
  Vec3 force_on_i;
  Vec3 torque_on_partner;
};
// One range's stored reactions, on a cache line of its own (ranges run on different threads).
struct alignas(64) RangeReactions {
  std::vector<PairReaction> items;
};

struct SimulationSettings {
  Domain domain;
  GravitySchedule gravity;
  double timestep = 0.0;              // s, resolved by choose_timestep
  double skin = 0.0;                  // m; <= 0 picks 0.2 x smallest diameter
  double max_overlap_fraction = 0.3;  // of the smaller radius; above it the run stops
  int sort_interval = 20;             // rebuilds between spatial sorts of the particles; 0: never
  // Below this many particles a step runs on one thread: starting threads costs more than it saves.
  std::size_t min_particles_for_threads = 1000;
  // Threads of the step's OpenMP team; 0: the calling thread's OpenMP default. The trajectory is
  // the same for any count.
  int threads = 0;
};

// A run that blew up: NaN or an overlap beyond the limit.
class BlowUpError : public std::runtime_error {
 public:
  BlowUpError(const std::string& what, std::int64_t id_a, std::int64_t id_b, std::int64_t step,
              double time)
      : std::runtime_error(what), particle_a(id_a), particle_b(id_b), step(step), time(time) {}
  std::int64_t particle_a, particle_b;  // particle ids (b = -1 for a wall or a single particle)
  std::int64_t step;
  double time;
};

class Simulation {
 public:
  Simulation(std::vector<Material> materials, std::vector<Wall> walls, SimulationSettings settings);

  Particles& particles() { return particles_; }
  const Particles& particles() const { return particles_; }
  const std::vector<Material>& materials() const { return materials_; }
  const std::vector<Wall>& walls() const { return walls_; }
  const SimulationSettings& settings() const { return settings_; }

  // Adds a particle; the lists are rebuilt before the next force evaluation.
  std::int64_t add_particle(const Vec3& position, double diameter, int material,
                            const Vec3& velocity = Vec3::Zero(), const Vec3& spin = Vec3::Zero());
  // Changes a wall's motion from now on (the wall keeps the displacement it has).
  void set_wall_velocity(std::size_t wall, const Vec3& velocity, double stop_time =
                                                                     std::numeric_limits<double>::infinity());
  void set_gravity(const GravitySchedule& gravity) { settings_.gravity = gravity; }

  void step();
  // `steps` steps; each but the last does its final kick and the next step's kick and drift in
  // one sweep (the same operations as step() by step(), to the bit). If a step throws (a
  // BlowUpError), the state may already hold the next step's kick and drift: run() or step()
  // continue from it exactly, and save_state() refuses it.
  void run(std::int64_t steps);

  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double timestep() const { return settings_.timestep; }
  double skin() const { return settings_.skin; }
  Vec3 wall_offset(std::size_t wall) const { return walls_[wall].motion.displacement(time_) + wall_base_[wall]; }

  // Diagnostics.
  double kinetic_energy() const;      // translational + rotational, J
  double elastic_energy() const;      // Hertz normal energy 8/15 Y* sqrt(R*) delta^(5/2) of all contacts, J
  std::size_t contact_count() const;  // particle-particle contacts in touch
  std::size_t wall_contact_count() const;
  double max_overlap_ratio() const { return max_overlap_ratio_; }  // largest seen, overlap / min radius
  std::int64_t rebuild_count() const { return rebuilds_; }
  std::int64_t removed_count() const { return removed_; }
  const ContactLists& contact_lists() const { return lists_; }
  // Wall time by phase and thread since construction or the last reset_profile().
  const StepProfile& profile() const { return profile_; }
  void reset_profile() { profile_ = StepProfile{}; }
  // Bytes held by the particle arrays and the contact lists (allocated capacity, not size).
  std::size_t memory_bytes() const;

  // Sets every tangential spring to zero, as a restart from positions and velocities alone would
  // (LIGGGHTS read_data): for cross-checks with another code from an identical state.
  void forget_tangential_history();

  // Forces the neighbour lists to be rebuilt before the next force evaluation.
  void request_rebuild() { needs_rebuild_ = true; }
  // Computes forces at the current state without advancing (done before the first step).
  void prepare();

  // The complete dynamic state (simulation_state.hpp). restore_state() into a Simulation built
  // with the same materials, walls and settings continues bit for bit as this one would.
  // Throws std::invalid_argument if the state does not fit this simulation's walls, materials
  // or time step.
  SimulationState save_state() const;
  void restore_state(const SimulationState& state);

 private:
  void rebuild();
  // Forces and torques at the current state; final_kick > 0 also applies v += final_kick F / m.
  // drift_next: also the next step's kick and drift (see advance()).
  void compute_forces(bool update_history, double final_kick = 0.0, bool drift_next = false);
  // Kick, drift and, unless the lists must be rebuilt first, the forces and the final kick, in
  // one parallel region. Returns false (forces not computed) if the lists must be rebuilt.
  bool integrate_and_compute_forces(double wall_displacement, bool drift_next);
  ForceViews plan_forces(bool update_history, double final_kick, int team, bool drift_next);
  void adopt_next_drift(const ForceViews& f);
  // One step. drift_next: the next step follows at once, with nothing reading or changing the
  // state in between (inside run()), so this step's force region also does the next step's kick
  // and drift, in the same sweep as its final kick.
  void advance(bool drift_next);
  void finish_forces(double start, double ratio, std::int64_t a, std::int64_t b);
  int team_size() const;
  [[noreturn]] void report_non_finite() const;
  void check_overlap_guard(double worst_ratio, std::int64_t a, std::int64_t b);
  double max_cutoff_radius() const;

  std::vector<Material> materials_;
  std::vector<Wall> walls_;
  std::vector<Vec3> wall_base_;        // displacement accumulated before the current motion began
  std::vector<bool> material_in_use_;  // by at least one particle
  SimulationSettings settings_;
  ContactTable table_;
  Particles particles_;
  ContactLists lists_;
  CellGrid grid_;
  std::vector<Vec3> position_at_build_;
  std::vector<Vec3> wall_offset_at_build_;
  std::vector<Vec3> wall_offsets_now_, wall_velocities_now_;  // scratch of compute_forces
  AdaptiveSplit pair_split_, gather_split_;  // threads' shares of the two force passes
  std::vector<std::size_t> pair_bounds_now_, gather_bounds_now_;
  std::vector<double> pair_busy_now_, gather_busy_now_, drift_busy_now_;
  // Largest squared displacement since the build per thread (or range) after the kick and drift
  // of this step, and of the next step when the force region did it (next_max_disp2_).
  std::vector<double> thread_max_disp2_, next_max_disp2_;
  std::vector<RangeReactions> reactions_now_;  // per pass-1 range; capacity kept across steps
  std::vector<std::uint8_t> stored_for_;       // ForceViews::stored_for
  double time_ = 0.0;
  std::int64_t step_ = 0;
  bool needs_rebuild_ = true;
  bool prepared_ = false;
  // The current step's kick and drift were done by the previous step (advance(true)); only
  // inside run(), or after it threw.
  bool drifted_ahead_ = false;
  double grid_radius_ = 0.0;
  double max_overlap_ratio_ = 0.0;
  std::int64_t rebuilds_ = 0;
  std::int64_t removed_ = 0;
  StepProfile profile_;
};

}  // namespace pb
