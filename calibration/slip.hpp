#pragma once
// Virtual slipping-angle experiment (paper section 3): a thin layer of the powder settled on a flat
// plate (a plane wall of the wall material), periodic in plane unless configured otherwise, then
// tilted by rotating gravity about y (equivalent to tilting the plate, and simpler).
//
// Two onset definitions:
//  - bisection (default): independent trials from the same settled layer, each tilting gravity to
//    a fixed angle at trial_rate and holding it. A trial slips when the layer's motion does not die
//    out: at the end of the hold, the median down-slope displacement of the particles over the
//    hold's second half is at least that over its first half (steady or accelerating motion; a
//    layer that only creeps after the tilt slows down) and its rate is above slip_velocity; or, at any time,
//    the median displacement passes slip_distance (a plain slip, which ends the trial early).
//    The angle is the middle of the final bracket [highest angle that held, lowest that slipped].
//    (A fixed displacement within the hold alone would be an acceleration threshold: a layer just
//    past the onset accelerates slowly from rest and covers little ground in a short hold.)
//  - ramp: one run tilting at ramp_rate; the onset is the tilt at which the mass-mean down-slope
//    velocity first exceeds velocity_threshold and stays above it for velocity_window. The tilt at
//    which the median displacement passes slip_distance is reported beside it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "calibration/powder.hpp"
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

struct SlipSetup {
  SlipLayer layer;
  SettleSpec settle;  // of the layer on the flat plate
  enum class Method { bisection, ramp } method = Method::bisection;
  double slip_distance_diameters = 0.5;  // median down-slope displacement that is a plain slip
  double slip_velocity = 1e-4;           // m/s: slower motion over the hold's second half is creep
  double check_interval = 2e-5;          // s between displacement / velocity checks
  // Bisection.
  double low_deg = 0.0;        // assumed to hold
  double high_deg = 90.0;      // tried first; if it holds, the layer does not slip at all
  double tolerance_deg = 0.5;  // final bracket width
  double trial_rate_deg_per_s = 0.0;  // tilting to a trial angle; <= 0: at once
  double hold_time = 5e-3;            // s at the trial angle
  // Ramp.
  double ramp_rate_deg_per_s = 1000.0;
  double ramp_start_deg = 0.0;  // tilted to at once before the ramp
  double ramp_max_deg = 90.0;
  double velocity_threshold = 1e-3;  // m/s
  double velocity_window = 1e-3;     // s
};

struct SlipSample {
  double time = 0.0;       // s since the trial (or ramp) began
  double angle_deg = 0.0;  // tilt at that time
  double median_displacement = 0.0;  // m down-slope
  double mean_velocity = 0.0;        // m/s down-slope, mass mean
};

struct SlipTrial {
  double angle_deg = 0.0;
  bool slipped = false;
  double time = 0.0;  // s simulated in the trial
  double particle_steps = 0.0;
  double median_displacement = 0.0;  // m down-slope at the end (since the trial began)
  double mean_velocity = 0.0;        // m/s down-slope at the end
  double first_half = 0.0;   // m, median displacement over the first half of the hold
  double second_half = 0.0;  // m, over the second half (slip if >= first_half, at >= slip_velocity)
  bool plain_slip = false;   // ended early: the median displacement passed slip_distance
  std::vector<SlipSample> history;   // every check_interval
};

struct SlipResult {
  double angle_deg = 0.0;
  bool found = false;  // an onset within [low_deg, high_deg] (bisection) or before ramp_max_deg
  double bracket_low_deg = 0.0, bracket_high_deg = 0.0;  // bisection
  double displacement_onset_deg = 0.0;                   // ramp: median displacement criterion
  std::vector<SlipTrial> trials;  // bisection trials in order
  std::vector<SlipSample> ramp_history;  // ramp: every check_interval
  std::size_t particles = 0;
  double layer_thickness = 0.0;  // m, mean top surface above the plate after settling
  double layer_packing = 0.0;    // solid volume / (plate area x layer_thickness)
  bool settled = false;
  double settle_time = 0.0;     // s
  double simulated_time = 0.0;  // s, settling plus every trial (or the ramp)
  std::int64_t steps = 0;
  double particle_steps = 0.0;  // the cost: sum over steps of the particle count
  double timestep = 0.0;
  double wall_time = 0.0;  // s
  std::uint64_t seed = 0;
  std::vector<std::string> warnings;
  std::shared_ptr<Simulation> settled_state;  // the layer on the flat plate
  std::shared_ptr<Simulation> final_state;    // after the last trial (or the ramp)
};

std::size_t slip_particle_count(const PowderSpec& powder, const SlipSetup& setup);
void validate(const SlipSetup& setup);

// Deterministic for a given (powder, setup, seed) and any thread count; the layer's cloud depends
// only on the seed, the distribution and the geometry.
SlipResult run_slip(const PowderSpec& powder, const SlipSetup& setup, std::uint64_t seed,
                    const ProgressFn& progress = {});

// One trial from a settled layer: tilt to angle_deg and hold (what the bisection runs).
SlipTrial slip_trial(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                     double angle_deg, std::shared_ptr<Simulation>* final_state = nullptr);

}  // namespace pb::calibration
