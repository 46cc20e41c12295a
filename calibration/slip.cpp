#include "calibration/slip.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/insertion.hpp"

namespace pb::calibration {

const char* to_string(PlateSurface surface) {
  return surface == PlateSurface::smooth ? "smooth" : "glued_layer";
}

std::size_t slip_particle_count(const powder::PowderSpec& powder, const SlipSetup& s) {
  const double d = powder.mean_diameter();
  const double volume = s.layer.thickness_diameters * s.layer.length_diameters * s.layer.width_diameters * d * d * d;
  return static_cast<std::size_t>(std::lround(s.layer.bulk_packing * volume / powder.mean_volume()));
}

void validate(const SlipSetup& s) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
  };
  require(s.layer.thickness_diameters > 0.0, "layer.thickness_diameters must be > 0");
  require(s.layer.length_diameters > 0.0 && s.layer.width_diameters > 0.0, "layer.length_diameters and layer.width_diameters must be > 0");
  require(s.layer.packing > 0.0 && s.layer.packing < 0.5, "layer.packing must lie in (0, 0.5)");
  require(s.layer.bulk_packing > 0.0 && s.layer.bulk_packing < 0.75, "layer.bulk_packing must lie in (0, 0.75)");
  require(s.layer.gap_diameters >= 0.0, "layer.gap_diameters must be >= 0");
  require(s.settle.rest_energy_per_particle > 0.0 && s.settle.rest_window > 0.0 &&
              s.settle.max_time > s.settle.rest_window,
          "settle: rest_energy_per_particle and rest_window must be > 0 and max_time > rest_window");
  require(s.check_interval > 0.0, "check_interval must be > 0");
  const UniformSlipSpec& u = s.uniform;
  require(u.rate_deg_per_s > 0.0, "uniform_slip.rate_deg_per_s must be > 0");
  require(u.start_deg >= 0.0 && u.start_deg < u.max_deg && u.max_deg <= 90.0,
          "uniform_slip needs 0 <= start_deg < max_deg <= 90");
  require(u.approach_rate_deg_per_s >= 0.0 && u.approach_margin_deg > 0.0,
          "uniform_slip: approach_rate_deg_per_s must be >= 0 and approach_margin_deg > 0");
  require(u.velocity_threshold > 0.0 && u.velocity_window >= 0.0,
          "uniform_slip: velocity_threshold must be > 0 and velocity_window >= 0");
  require(u.moved_fraction > 0.0 && u.moved_fraction <= 1.0, "uniform_slip.moved_fraction must lie in (0, 1]");
  require(u.distance_diameters > 0.0, "uniform_slip.distance_diameters must be > 0");
  const CreepOnsetSpec& c = s.creep;
  require(c.slip_distance_diameters > 0.0, "creep_onset.slip_distance_diameters must be > 0");
  require(c.slip_velocity >= 0.0, "creep_onset.slip_velocity must be >= 0");
  require(c.low_deg >= 0.0 && c.low_deg < c.high_deg && c.high_deg <= 90.0, "creep_onset needs 0 <= low_deg < high_deg <= 90");
  require(c.tolerance_deg > 0.0, "creep_onset.tolerance_deg must be > 0");
  require(c.hold_time > 0.0, "creep_onset.hold_time must be > 0");
}

namespace {

// Mean top surface over cells of one mean diameter (empty cells count as bare plate) and the
// solid fraction below it.
void measure_layer(const Simulation& sim, double Lx, double Ly, double d, SlipResult& out) {
  const int nx = std::max(1, static_cast<int>(std::floor(Lx / d))), ny = std::max(1, static_cast<int>(std::floor(Ly / d)));
  std::vector<double> top(static_cast<std::size_t>(nx) * ny, 0.0);
  const Particles& P = sim.particles();
  double volume = 0.0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const int cx = std::clamp(static_cast<int>(P.position[i].x() / Lx * nx), 0, nx - 1);
    const int cy = std::clamp(static_cast<int>(P.position[i].y() / Ly * ny), 0, ny - 1);
    const std::size_t c = static_cast<std::size_t>(cy) * nx + cx;
    top[c] = std::max(top[c], P.position[i].z() + P.radius[i]);
    volume += 4.0 / 3.0 * std::numbers::pi * std::pow(P.radius[i], 3);
  }
  double sum = 0.0;
  for (double t : top) sum += t;
  out.layer_thickness = sum / static_cast<double>(top.size());
  out.layer_packing = out.layer_thickness > 0.0 ? volume / (Lx * Ly * out.layer_thickness) : 0.0;
}

// Fixes every particle that touches the plate z = 0 (the glued layer); returns how many.
std::size_t glue_to_plate(Simulation& sim) {
  Particles& P = sim.particles();
  std::size_t glued = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (P.position[i].z() < P.radius[i]) {
      P.fix(i);
      ++glued;
    }
  return glued;
}

// The creep onset by bisection; adds its cost to `cost`.
void measure_creep_onset(const Simulation& settled, const SlipSetup& setup, double d, SlipResult& out,
                         double& cost, const ProgressFn& progress) {
  const CreepOnsetSpec& c = setup.creep;
  double lo = c.low_deg, hi = c.high_deg;
  std::shared_ptr<Simulation> last;
  const auto trial = [&](double angle) {
    SlipTrial t = creep_trial(settled, setup, d, angle, &last);
    out.simulated_time += t.time;
    cost += t.particle_steps;
    out.steps += last->step_count() - settled.step_count();
    out.creep_trials.push_back(t);
    if (progress)
      progress(*last, out.simulated_time, last->kinetic_energy() / std::max<std::size_t>(1, last->particles().size()));
    return t.slipped;
  };
  out.creep_measured = true;
  if (!trial(hi)) {
    out.creep_found = false;
    lo = hi;
    out.warnings.push_back("the layer held at creep_onset.high_deg: no creep onset below it");
  } else {
    while (hi - lo > c.tolerance_deg) {
      const double mid = 0.5 * (lo + hi);
      (trial(mid) ? hi : lo) = mid;
    }
    out.creep_found = true;
  }
  out.creep_onset_deg = 0.5 * (lo + hi);
  out.creep_low_deg = lo;
  out.creep_high_deg = hi;
}

}  // namespace

SlipResult run_slip(const powder::PowderSpec& powder, const SlipSetup& setup, std::uint64_t seed,
                    const ProgressFn& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  powder.validate();
  validate(setup);
  SlipResult out;
  out.seed = seed;
  std::string dt_warning;
  const double dt = powder::resolve_timestep(powder, &dt_warning);
  if (!dt_warning.empty()) out.warnings.push_back(dt_warning);
  out.timestep = dt;

  const double d = powder.mean_diameter(), d_max = powder.largest_diameter();
  const double Lx = setup.layer.length_diameters * d, Ly = setup.layer.width_diameters * d;
  const std::size_t count = slip_particle_count(powder, setup);
  const double solid = static_cast<double>(count) * powder.mean_volume();
  const double bottom = setup.layer.gap_diameters * d;
  const double cloud_top = bottom + solid / (setup.layer.packing * Lx * Ly) + d_max;

  SimulationSettings settings;
  settings.timestep = dt;
  settings.domain.min = Vec3(0.0, 0.0, -2.0 * d_max);
  settings.domain.max = Vec3(Lx, Ly, cloud_top + 10.0 * d_max);
  settings.domain.periodic = {setup.layer.periodic_x, setup.layer.periodic_y, false};
  Wall plate;
  plate.name = "plate";
  plate.shape = WallShape::plane;
  plate.point = Vec3::Zero();
  plate.normal = Vec3::UnitZ();
  plate.material = 1;
  auto sim = std::make_shared<Simulation>(std::vector<Material>{powder.powder, powder.wall},
                                          std::vector<Wall>{plate}, settings);
  InsertionSpec spec;
  spec.count = count;
  spec.region_min = Vec3(0.0, 0.0, bottom);
  spec.region_max = Vec3(Lx, Ly, cloud_top);
  spec.diameters = powder.diameters;
  spec.number_fractions = powder.number_fractions;
  spec.seed = seed;
  for (const auto& s : random_insertion(spec, settings.domain, sim->particles(), sim->walls()))
    sim->add_particle(s.position, s.diameter, 0);

  const SettleOutcome settle = settle_simulation(*sim, setup.settle, progress);
  out.settled = settle.settled;
  out.settle_time = settle.time;
  if (!out.settled) out.warnings.push_back("the layer did not come to rest within settle.max_time");
  out.particles = sim->particles().size();
  measure_layer(*sim, Lx, Ly, d, out);
  if (setup.plate_surface == PlateSurface::glued_layer) {
    out.glued_particles = glue_to_plate(*sim);
    if (out.glued_particles == out.particles)
      throw std::invalid_argument("every particle of the layer touches the plate: a glued_layer plate needs a "
                                  "layer thicker than one particle (layer.thickness_diameters)");
  }
  out.settled_state = sim;
  out.simulated_time = sim->time();
  out.steps = sim->step_count();
  double cost = settle.particle_steps;

  if (setup.creep.enabled) measure_creep_onset(*sim, setup, d, out, cost, progress);
  cost += uniform_slip_ramp(*sim, setup, d, out, progress, out.simulated_time);
  out.simulated_time += out.approach_time + out.ramp_time;
  out.particle_steps = cost;
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

}  // namespace pb::calibration
