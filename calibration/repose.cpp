#include "calibration/repose.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "calibration/cloud.hpp"

namespace pb::calibration {

namespace {
constexpr double degree = std::numbers::pi / 180.0;
}

SettleOutcome settle_simulation(Simulation& sim, const SettleSpec& spec, const ProgressFn& progress) {
  const double check_interval = std::max(spec.rest_window / 5.0, sim.timestep());
  const auto steps_per_check = static_cast<std::int64_t>(std::ceil(check_interval / sim.timestep()));
  SettleOutcome r;
  const double t0 = sim.time();
  double rest_since = -1.0;
  while (sim.time() - t0 < spec.max_time) {
    r.particle_steps += static_cast<double>(sim.particles().size()) * static_cast<double>(steps_per_check);
    sim.run(steps_per_check);
    const std::size_t n = std::max<std::size_t>(1, sim.particles().size());
    r.kinetic_energy_per_particle = sim.kinetic_energy() / static_cast<double>(n);
    r.time = sim.time() - t0;
    if (r.kinetic_energy_per_particle < spec.rest_energy_per_particle) {
      if (rest_since < 0.0) rest_since = sim.time();
      if (sim.time() - rest_since >= spec.rest_window - 0.5 * sim.timestep()) r.settled = true;
    } else {
      rest_since = -1.0;
    }
    if (progress) progress(sim, r.time, r.kinetic_energy_per_particle);
    if (r.settled) break;
  }
  return r;
}

void validate(const ReposeSetup& s) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
  };
  require(s.base_diameter > 0.0, "base_diameter must be > 0");
  require(s.cloud.angle_deg > 0.0 && s.cloud.angle_deg < 90.0, "cloud.angle_deg must lie in (0, 90)");
  require(s.cloud.packing > 0.0 && s.cloud.packing < 0.5, "cloud.packing must lie in (0, 0.5)");
  require(s.cloud.bulk_packing > 0.0 && s.cloud.bulk_packing < 0.75, "cloud.bulk_packing must lie in (0, 0.75)");
  require(s.cloud.radius_fraction > 0.0 && s.cloud.radius_fraction <= 1.0, "cloud.radius_fraction must lie in (0, 1]");
  require(s.cloud.gap_diameters >= 0.0, "cloud.gap_diameters must be >= 0");
  require(s.settle.rest_energy_per_particle > 0.0, "settle.rest_energy_per_particle must be > 0");
  require(s.settle.rest_window > 0.0, "settle.rest_window must be > 0");
  require(s.settle.max_time > s.settle.rest_window, "settle.max_time must exceed settle.rest_window");
}

namespace {

AxisymmetricRegion cloud_region(const powder::PowderSpec& powder, const ReposeSetup& s, std::size_t count) {
  AxisymmetricRegion g;
  g.shape = s.cloud.shape == ReposeCloud::Shape::cone ? AxisymmetricRegion::Shape::cone
                                                      : AxisymmetricRegion::Shape::cylinder;
  g.radius = s.cloud.radius_fraction * 0.5 * s.base_diameter;
  g.bottom = s.cloud.gap_diameters * powder.mean_diameter();
  const double solid = static_cast<double>(count) * powder.mean_volume();
  const double area = std::numbers::pi * g.radius * g.radius;
  g.height = solid / s.cloud.packing / area * (g.shape == AxisymmetricRegion::Shape::cone ? 3.0 : 1.0);
  return g;
}

}  // namespace

powder::ReposeAngle measure_pile(const Simulation& sim, double R, const powder::ReposeExtractorOptions& options,
                         std::size_t* pile_particles) {
  std::vector<Vec3> x;
  std::vector<double> r;
  const Particles& P = sim.particles();
  for (std::size_t i = 0; i < P.size(); ++i)
    if (P.position[i].z() > 0.0 && std::hypot(P.position[i].x(), P.position[i].y()) <= R + P.radius[i]) {
      x.push_back(P.position[i]);
      r.push_back(P.radius[i]);
    }
  if (pile_particles) *pile_particles = x.size();
  powder::ReposeExtractorOptions ex = options;
  ex.axis = Vec3::Zero();
  ex.base_height = 0.0;
  return powder::extract_repose_angle(x, r, ex);
}

std::size_t repose_particle_count(const powder::PowderSpec& powder, const ReposeSetup& s) {
  if (s.cloud.particle_count > 0) return s.cloud.particle_count;
  const double R = 0.5 * s.base_diameter;
  const double column = std::numbers::pi * R * R * R * std::tan(s.cloud.angle_deg * degree);
  const double volume = s.cloud.shape == ReposeCloud::Shape::cone ? column / 3.0 : column;
  return static_cast<std::size_t>(std::lround(s.cloud.bulk_packing * volume / powder.mean_volume()));
}

ReposeResult run_repose(const powder::PowderSpec& powder, const ReposeSetup& setup, std::uint64_t seed,
                        const ProgressFn& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  powder.validate();
  validate(setup);
  ReposeResult out;
  out.seed = seed;
  std::string dt_warning;
  const double dt = powder::resolve_timestep(powder, &dt_warning);
  if (!dt_warning.empty()) out.warnings.push_back(dt_warning);

  const double R = 0.5 * setup.base_diameter;
  const double d_max = powder.largest_diameter();
  const std::size_t count = repose_particle_count(powder, setup);
  const AxisymmetricRegion region = cloud_region(powder, setup, count);
  out.cloud_height = region.bottom + region.height;

  SimulationSettings settings;
  settings.timestep = dt;
  const double margin = 2.0 * d_max;
  settings.domain.min = Vec3(-R - margin, -R - margin, -margin);
  settings.domain.max = Vec3(R + margin, R + margin, out.cloud_height + 10.0 * d_max);
  settings.domain.periodic = {false, false, false};
  Wall base;
  base.name = "base";
  base.shape = WallShape::disk;
  base.point = Vec3::Zero();
  base.normal = Vec3::UnitZ();
  base.radius = R;
  base.material = 1;
  auto sim = std::make_shared<Simulation>(std::vector<Material>{powder.powder, powder.wall},
                                          std::vector<Wall>{base}, settings);
  for (const auto& s : axisymmetric_cloud(region, count, powder.diameters, powder.number_fractions, seed))
    sim->add_particle(s.position, s.diameter, 0);
  out.particles_inserted = sim->particles().size();

  const SettleOutcome settle = settle_simulation(*sim, setup.settle, progress);
  out.settled = settle.settled;
  out.settle_time = settle.time;
  out.final_kinetic_energy_per_particle = settle.kinetic_energy_per_particle;
  out.simulated_time = sim->time();
  out.steps = sim->step_count();
  out.particle_steps = settle.particle_steps;
  out.timestep = dt;

  out.extraction = measure_pile(*sim, R, setup.extractor, &out.particles);
  out.angle_valid = out.extraction.valid;
  out.angle_deg = out.extraction.mean_deg;
  out.spread_deg = out.extraction.spread_deg;
  for (const auto& d : out.extraction.directions) out.angle_per_direction_deg.push_back(d.valid ? d.angle_deg : std::nan(""));
  out.apex_height = out.extraction.apex_height;
  out.height_angle_deg = std::atan(out.apex_height / R) / degree;
  if (setup.angle_reading == ReposeSetup::AngleReading::height) {
    out.angle_deg = out.height_angle_deg;
    out.angle_valid = out.particles > 0;
  } else if (!out.angle_valid) {
    out.warnings.push_back("angle extraction: " + out.extraction.problem);
  }
  if (!out.settled) out.warnings.push_back("the pile did not come to rest within settle.max_time");
  const double cap = setup.cloud.particle_count > 0 ? 90.0 : setup.cloud.angle_deg;
  if (out.angle_valid && out.angle_deg > cap - 5.0)
    out.warnings.push_back("the angle is within 5 deg of the steepest pile the cloud can build (cloud.angle_deg); raise it");
  out.final_state = sim;
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

}  // namespace pb::calibration
