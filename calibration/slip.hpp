#pragma once
// Virtual slipping-angle experiment (paper section 3): "a thin layer of powder was spread on a flat
// surface which was slowly tilted until the powder started slipping uniformly". A layer of the
// powder is settled on a plate (a plane wall of the plate material), periodic in plane unless
// configured otherwise, then tilted by rotating gravity about y (equivalent to tilting the plate).
//
// The plate's surface is either smooth (the bare wall) or a glued layer: after settling, the
// particles touching the plate are fixed in place (Particles::fix), so the layer above rests on a
// rough bed of its own particles, as powder that adheres to a lab plate does.
//
// Two angles are measured from the same settled layer:
//  - the slipping angle (`angle_deg`, the paper's definition): one run tilting at a constant rate
//    from start_deg until the layer slips as a whole (UniformSlipSpec); the tilt at which that
//    slip began is the slipping angle, and the ramp stops once the slip is confirmed.
//  - the creep onset (`creep_onset_deg`, optional): bisection over static inclinations. Each
//    trial starts from the settled layer, tilts to a fixed angle at trial_rate and holds. It
//    creeps on when the layer's motion does not die out: the median down-slope displacement over
//    the hold's second half is at least that over its first half and its rate above
//    slip_velocity; or the median displacement passes slip_distance (which ends the trial early).
//    The angle is the middle of the final bracket [highest angle that held, lowest that crept].
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "powder/powder.hpp"
#include "calibration/repose.hpp"
#include "core/simulation.hpp"

namespace pb::calibration {

struct SlipLayer {
  double thickness_diameters = 4.0;  // nominal, at bulk_packing, in mean diameters
  double length_diameters = 20.0;    // plate extent along x (down-slope), mean diameters
  double width_diameters = 20.0;     // along y (the tilt axis)
  bool periodic_x = true, periodic_y = true;
  double packing = 0.30;       // solid fraction of the inserted cloud
  double bulk_packing = 0.55;  // assumed solid fraction of the settled layer (sizes it)
  double gap_diameters = 0.5;  // lowest particle bottom above the plate
};

enum class PlateSurface { smooth, glued_layer };
const char* to_string(PlateSurface surface);

// The slipping angle: a slow ramp and a criterion on the whole layer. The layer slips when the
// down-slope velocity that half the mass of its free particles exceeds (or their mass-mean
// velocity) rises above velocity_threshold and stays above it for at least velocity_window and
// until a mass fraction moved_fraction of them has moved distance_diameters down-slope (the layer
// moves as a whole, not a few particles). The slipping angle is the tilt at which that episode
// began; the ramp stops when it is confirmed.
//
// To spend the slow ramp only where it matters, a faster ramp (approach_rate) can find the slip
// first; the slow ramp then starts approach_margin below that reading, from the fast ramp's state
// there. The approach decides only where the slow ramp starts: a margin of 5 or 10 deg gives the
// same angle (docs/virtual-experiments.md).
struct UniformSlipSpec {
  double rate_deg_per_s = 250.0;
  double start_deg = 0.0;  // tilted to at once before the ramp
  double max_deg = 90.0;
  double approach_rate_deg_per_s = 0.0;  // <= 0: no approach, one ramp from start_deg
  double approach_margin_deg = 5.0;
  // Which velocity of the layer the threshold applies to: the mass mean, or the mass median (at
  // least half the layer's mass moves faster).
  enum class Velocity { mean, median } velocity = Velocity::median;
  double velocity_threshold = 1e-3;  // m/s
  double velocity_window = 1e-3;     // s
  double moved_fraction = 0.5;       // of the free particles' mass ...
  double distance_diameters = 1.0;   // ... moved this far down-slope since the ramp began, mean diameters
  // The ramp starts with every tangential spring at zero, as a code started from positions and
  // velocities alone does (LIGGGHTS read_data): for the cross-check of bench/liggghts/slip.
  bool forget_contact_history = false;
};

// The creep onset: bisection over static inclinations.
struct CreepOnsetSpec {
  bool enabled = true;
  double slip_distance_diameters = 0.5;  // median down-slope displacement that ends a trial
  double slip_velocity = 1e-4;           // m/s: slower motion over the hold's second half dies out
  double low_deg = 0.0;                  // assumed to hold
  double high_deg = 90.0;                // tried first; if it holds, there is no creep onset
  double tolerance_deg = 0.5;            // final bracket width
  double trial_rate_deg_per_s = 0.0;     // tilting to a trial angle; <= 0: at once
  double hold_time = 5e-3;               // s at the trial angle
};

struct SlipSetup {
  SlipLayer layer;
  PlateSurface plate_surface = PlateSurface::glued_layer;
  SettleSpec settle;             // of the layer on the flat plate
  double check_interval = 2e-5;  // s between checks of the layer's motion
  UniformSlipSpec uniform;
  CreepOnsetSpec creep;
};

// The layer's motion at one check, over its free (not glued) particles.
struct SlipSample {
  double time = 0.0;       // s since the trial (or ramp) began
  double angle_deg = 0.0;  // tilt at that time
  double median_displacement = 0.0;  // m down-slope
  double mean_velocity = 0.0;        // m/s down-slope, mass mean
  double median_velocity = 0.0;      // m/s down-slope, mass median (half the mass moves faster)
  double moved_fraction = 0.0;       // mass fraction moved at least UniformSlipSpec::distance_diameters
};

struct SlipTrial {
  double angle_deg = 0.0;
  bool slipped = false;
  double time = 0.0;  // s simulated in the trial
  double particle_steps = 0.0;
  double median_displacement = 0.0;  // m down-slope at the end (since the trial began)
  double mean_velocity = 0.0;        // m/s down-slope at the end
  double first_half = 0.0;   // m, median displacement over the first half of the hold
  double second_half = 0.0;  // m, over the second half (creeps on if >= first_half, at >= slip_velocity)
  bool plain_slip = false;   // ended early: the median displacement passed slip_distance
  std::vector<SlipSample> history;  // every check_interval
};

struct SlipResult {
  double angle_deg = 0.0;  // the slipping angle (uniform slip); ramp max_deg if not found
  bool found = false;      // the layer slipped uniformly before max_deg
  double confirmed_deg = 0.0;  // tilt at which the slip was confirmed (the ramp stopped)
  double ramp_start_deg = 0.0;  // where the (slow) ramp began
  double ramp_time = 0.0;       // s of (slow) ramp simulated
  std::vector<SlipSample> ramp_history;  // every check_interval
  double approach_deg = 0.0;    // the approach ramp's reading (when there is one)
  double approach_time = 0.0;   // s
  std::vector<SlipSample> approach_history;
  // Creep onset (when enabled).
  bool creep_measured = false, creep_found = false;
  double creep_onset_deg = 0.0;
  double creep_low_deg = 0.0, creep_high_deg = 0.0;  // final bracket
  std::vector<SlipTrial> creep_trials;               // in order
  std::size_t particles = 0;
  std::size_t glued_particles = 0;  // fixed on the plate (glued_layer surface)
  double layer_thickness = 0.0;  // m, mean top surface above the plate after settling
  double layer_packing = 0.0;    // solid volume / (plate area x layer_thickness)
  bool settled = false;
  double settle_time = 0.0;     // s
  double simulated_time = 0.0;  // s, settling plus every trial and the ramp
  std::int64_t steps = 0;
  double particle_steps = 0.0;  // the cost: sum over steps of the particle count
  double timestep = 0.0;
  double wall_time = 0.0;  // s
  std::uint64_t seed = 0;
  std::vector<std::string> warnings;
  std::shared_ptr<Simulation> settled_state;  // the layer on the flat plate (glued layer fixed)
  std::shared_ptr<Simulation> final_state;    // at the end of the ramp
};

std::size_t slip_particle_count(const powder::PowderSpec& powder, const SlipSetup& setup);
void validate(const SlipSetup& setup);

// Deterministic for a given (powder, setup, seed) and any thread count; the layer's cloud depends
// only on the seed, the distribution and the geometry.
SlipResult run_slip(const powder::PowderSpec& powder, const SlipSetup& setup, std::uint64_t seed,
                    const ProgressFn& progress = {});

// One creep-onset trial from a settled layer: tilt to angle_deg and hold.
SlipTrial creep_trial(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                      double angle_deg, std::shared_ptr<Simulation>* final_state = nullptr);

// The uniform-slip ramp (and its approach) from a settled layer. `result` receives the angles,
// histories and times of the ramps, final_state and their steps; returns their particle-steps.
double uniform_slip_ramp(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                         SlipResult& result, const ProgressFn& progress = {}, double progress_offset = 0.0);

}  // namespace pb::calibration
