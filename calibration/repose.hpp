#pragma once
// Virtual angle-of-repose experiment by the cloud method (paper section 3): a loose cloud of the
// powder above a round base (a disk wall of the wall material), settled until at rest; particles
// that fall past the base's edge leave the domain and are removed. The angle is read from the
// particles by powder::extract_repose_angle (four directions, five points each).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "powder/powder.hpp"
#include "powder/repose_extractor.hpp"
#include "core/simulation.hpp"

namespace pb::calibration {

// When a run counts as at rest: mean kinetic energy per particle (translational + rotational)
// below `rest_energy_per_particle` at every check for `rest_window` of simulated time; checks
// every rest_window / 5. `max_time` bounds the settling.
struct SettleSpec {
  double rest_energy_per_particle = 1e-16;  // J
  double rest_window = 1e-3;                // s
  double max_time = 0.1;                    // s
};

struct SettleOutcome {
  bool settled = false;
  double particle_steps = 0.0;  // sum over steps of the particle count (the cost)
  double time = 0.0;  // s of simulated settling (to the end of the rest window, or max_time)
  double kinetic_energy_per_particle = 0.0;  // J at the last check
};

// Runs `sim` until at rest per `spec` (the criterion of studies::settle, which it mirrors, plus
// the cost in particle-steps).
// Called at every settle check (and after every slip trial) with the simulation, the simulated
// time since the experiment's settling began and the mean kinetic energy per particle (J).
using ProgressFn = std::function<void(const Simulation& sim, double time, double ke_per_particle)>;

SettleOutcome settle_simulation(Simulation& sim, const SettleSpec& spec, const ProgressFn& progress = {});

struct ReposeCloud {
  enum class Shape { cone, cylinder } shape = Shape::cone;
  // The steepest pile the cloud can build: it holds the particles of a cone (cone shape) or a
  // column of height R tan(angle) (cylinder shape) over the whole base at bulk_packing.
  double angle_deg = 55.0;
  double packing = 0.30;       // solid fraction of the cloud
  double bulk_packing = 0.55;  // assumed solid fraction of the settled pile (sizes the cloud only)
  double radius_fraction = 1.0;  // cloud radius / base radius
  double gap_diameters = 0.5;    // lowest particle bottom above the base, in mean diameters
  std::size_t particle_count = 0;  // > 0: this many (the cloud's height follows); 0: from angle_deg
};

struct ReposeSetup {
  double base_diameter = 0.8e-3;  // m, the disk
  // Which reading is `angle_deg`: the five-point fit (paper section 3, Figure 2; default) or the
  // height angle atan(H / R) of the lab's equation (9), which any pile has, also one too small or
  // too flat for five points on its slope (the shrunken piles of a quick calibration).
  enum class AngleReading { five_point, height } angle_reading = AngleReading::five_point;
  ReposeCloud cloud;
  SettleSpec settle;
  powder::ReposeExtractorOptions extractor;  // axis and base height are set by the experiment
};

struct ReposeResult {
  double angle_deg = 0.0;  // mean of the four fitted angles
  double spread_deg = 0.0; // their sample standard deviation
  std::vector<double> angle_per_direction_deg;
  double height_angle_deg = 0.0;  // atan(apex height / base radius), the lab's eq. (9)
  double apex_height = 0.0;       // m
  powder::ReposeAngle extraction;         // the full extractor output
  bool angle_valid = false;
  std::size_t particles_inserted = 0;
  std::size_t particles = 0;  // on the base at the end
  double cloud_height = 0.0;  // m, top of the cloud region above the base
  bool settled = false;
  double settle_time = 0.0;      // s of simulated settling
  double simulated_time = 0.0;   // s
  std::int64_t steps = 0;
  double particle_steps = 0.0;
  double timestep = 0.0;
  double wall_time = 0.0;  // s
  double final_kinetic_energy_per_particle = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::string> warnings;  // e.g. the time step above 15 % of T_R, angle near the cap
  std::shared_ptr<Simulation> final_state;  // the settled pile
};

// The angle of the pile in `sim` (base: a disk of `base_radius` at z = 0 centred on the z axis):
// the particles whose centre is above the base surface, through powder::extract_repose_angle.
powder::ReposeAngle measure_pile(const Simulation& sim, double base_radius, const powder::ReposeExtractorOptions& options,
                         std::size_t* pile_particles = nullptr);

// Number of particles and the cloud region for a setup (what run_repose inserts).
std::size_t repose_particle_count(const powder::PowderSpec& powder, const ReposeSetup& setup);

// Throws std::invalid_argument on an inconsistent setup (message names the field).
void validate(const ReposeSetup& setup);

// Deterministic for a given (powder, setup, seed) and any thread count: the cloud depends only on
// the seed, the distribution and the geometry (not on the materials), so a calibration sees
// common random numbers. Throws BlowUpError if the run blows up.
ReposeResult run_repose(const powder::PowderSpec& powder, const ReposeSetup& setup, std::uint64_t seed,
                        const ProgressFn& progress = {});

}  // namespace pb::calibration
