#include "calibration/slip.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/insertion.hpp"

namespace pb::calibration {

namespace {

constexpr double degree = std::numbers::pi / 180.0;
const Vec3 down_g(0.0, 0.0, -9.81);

Vec3 tilted(double angle_deg) { return Eigen::AngleAxisd(angle_deg * degree, Vec3::UnitY()) * down_g; }

// The down-slope unit vector in the plate's plane (x y) for a tilt about +y.
Vec3 down_slope() {
  Vec3 g = tilted(1.0);
  g.z() = 0.0;
  return g.normalized();
}

// Per-particle unwrapped displacement since the start, by particle id.
class LayerTracker {
 public:
  explicit LayerTracker(const Simulation& sim) : domain_(sim.settings().domain) {
    const Particles& P = sim.particles();
    last_.assign(P.next_id, Vec3::Zero());
    disp_.assign(P.next_id, Vec3::Zero());
    for (std::size_t i = 0; i < P.size(); ++i) last_[P.id[i]] = P.position[i];
    initial_count_ = P.size();
  }
  void update(const Simulation& sim) {
    const Particles& P = sim.particles();
    for (std::size_t i = 0; i < P.size(); ++i) {
      Vec3 d = P.position[i] - last_[P.id[i]];
      domain_.minimum_image(d);
      disp_[P.id[i]] += d;
      last_[P.id[i]] = P.position[i];
    }
  }
  // Median down-slope displacement; particles that left the domain count as infinitely far.
  double median_displacement(const Simulation& sim, const Vec3& dir) const {
    const Particles& P = sim.particles();
    std::vector<double> s;
    s.reserve(initial_count_);
    for (std::size_t i = 0; i < P.size(); ++i) s.push_back(disp_[P.id[i]].dot(dir));
    while (s.size() < initial_count_) s.push_back(std::numeric_limits<double>::infinity());
    if (s.empty()) return 0.0;
    const std::size_t mid = s.size() / 2;
    std::nth_element(s.begin(), s.begin() + mid, s.end());
    return s[mid];
  }

 private:
  Domain domain_;
  std::vector<Vec3> last_, disp_;
  std::size_t initial_count_ = 0;
};

double mean_velocity(const Simulation& sim, const Vec3& dir) {
  const Particles& P = sim.particles();
  double mv = 0.0, m = 0.0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    mv += P.mass[i] * P.velocity[i].dot(dir);
    m += P.mass[i];
  }
  return m > 0.0 ? mv / m : 0.0;
}

std::int64_t steps_for(double interval, double dt) {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(interval / dt)));
}

}  // namespace

std::size_t slip_particle_count(const PowderSpec& powder, const SlipSetup& s) {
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
  require(s.slip_distance_diameters > 0.0, "slip_distance_diameters must be > 0");
  require(s.slip_velocity >= 0.0, "slip_velocity must be >= 0");
  require(s.check_interval > 0.0, "check_interval must be > 0");
  require(s.low_deg >= 0.0 && s.low_deg < s.high_deg && s.high_deg <= 90.0, "bisection needs 0 <= low_deg < high_deg <= 90");
  require(s.tolerance_deg > 0.0, "tolerance_deg must be > 0");
  require(s.hold_time > 0.0, "hold_time must be > 0");
  require(s.ramp_rate_deg_per_s > 0.0, "ramp_rate_deg_per_s must be > 0");
  require(s.ramp_start_deg >= 0.0 && s.ramp_start_deg < s.ramp_max_deg && s.ramp_max_deg <= 90.0,
          "ramp needs 0 <= ramp_start_deg < ramp_max_deg <= 90");
  require(s.velocity_threshold > 0.0 && s.velocity_window > 0.0, "velocity_threshold and velocity_window must be > 0");
}

SlipTrial slip_trial(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                     double angle_deg, std::shared_ptr<Simulation>* final_state) {
  auto sim = std::make_shared<Simulation>(settled);
  const double t0 = sim->time();
  GravitySchedule g;
  if (setup.trial_rate_deg_per_s > 0.0) {
    g.initial = down_g;
    g.tilt_axis = Vec3::UnitY();
    g.tilt_rate = setup.trial_rate_deg_per_s * degree;
    g.tilt_start = t0;
    g.tilt_max = angle_deg * degree;
  } else {
    g.initial = tilted(angle_deg);
  }
  sim->set_gravity(g);
  const double dt = sim->timestep();
  const double tilt_time = setup.trial_rate_deg_per_s > 0.0 ? angle_deg / setup.trial_rate_deg_per_s : 0.0;
  const Vec3 dir = down_slope();
  const double slip = setup.slip_distance_diameters * mean_diameter;
  LayerTracker tracker(*sim);
  const std::int64_t per_check = steps_for(setup.check_interval, dt);
  // Checks fall on whole multiples of per_check steps; the hold's start, middle and end are the
  // first checks at or after tilt_time, tilt_time + hold / 2 and tilt_time + hold.
  const auto checks_until = [&](double t) {
    return static_cast<std::int64_t>(std::ceil(t / (per_check * dt) - 1e-9));
  };
  const std::int64_t c_start = checks_until(tilt_time);
  const std::int64_t c_mid = std::max(c_start + 1, checks_until(tilt_time + 0.5 * setup.hold_time));
  const std::int64_t c_end = std::max(c_mid + 1, checks_until(tilt_time + setup.hold_time));
  SlipTrial t;
  t.angle_deg = angle_deg;
  double d_start = 0.0, d_mid = 0.0;
  for (std::int64_t c = 1; c <= c_end; ++c) {
    t.particle_steps += static_cast<double>(sim->particles().size()) * static_cast<double>(per_check);
    sim->run(per_check);
    tracker.update(*sim);
    t.median_displacement = tracker.median_displacement(*sim, dir);
    const double angle_now = setup.trial_rate_deg_per_s > 0.0 ? g.tilt_angle(sim->time()) / degree : angle_deg;
    t.history.push_back({sim->time() - t0, angle_now, t.median_displacement, mean_velocity(*sim, dir)});
    if (c == c_start) d_start = t.median_displacement;
    if (c == c_mid) d_mid = t.median_displacement;
    if (t.median_displacement > slip) {
      t.slipped = t.plain_slip = true;
      break;
    }
  }
  if (!t.plain_slip) {
    t.first_half = d_mid - d_start;
    t.second_half = t.median_displacement - d_mid;
    const double second_duration = (c_end - c_mid) * per_check * dt;
    t.slipped = t.second_half >= t.first_half && t.second_half >= setup.slip_velocity * second_duration;
  }
  t.time = sim->time() - t0;
  t.mean_velocity = mean_velocity(*sim, dir);
  if (final_state) *final_state = sim;
  return t;
}

SlipResult run_slip(const PowderSpec& powder, const SlipSetup& setup, std::uint64_t seed,
                    const ProgressFn& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  powder.validate();
  validate(setup);
  SlipResult out;
  out.seed = seed;
  std::string dt_warning;
  const double dt = resolve_timestep(powder, &dt_warning);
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
  {
    // Mean top surface over cells of one mean diameter.
    const int nx = std::max(1, static_cast<int>(std::floor(Lx / d))), ny = std::max(1, static_cast<int>(std::floor(Ly / d)));
    std::vector<double> top(static_cast<std::size_t>(nx) * ny, 0.0);
    std::vector<char> filled(top.size(), 0);
    const Particles& P = sim->particles();
    double volume = 0.0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const int cx = std::clamp(static_cast<int>(P.position[i].x() / Lx * nx), 0, nx - 1);
      const int cy = std::clamp(static_cast<int>(P.position[i].y() / Ly * ny), 0, ny - 1);
      const std::size_t c = static_cast<std::size_t>(cy) * nx + cx;
      top[c] = std::max(top[c], P.position[i].z() + P.radius[i]);
      filled[c] = 1;
      volume += 4.0 / 3.0 * std::numbers::pi * std::pow(P.radius[i], 3);
    }
    double sum = 0.0;
    for (std::size_t c = 0; c < top.size(); ++c) sum += top[c];  // empty cells count as bare plate
    out.layer_thickness = sum / static_cast<double>(top.size());
    out.layer_packing = out.layer_thickness > 0.0 ? volume / (Lx * Ly * out.layer_thickness) : 0.0;
  }
  out.settled_state = sim;
  double simulated = sim->time();
  std::int64_t steps = sim->step_count();
  double particle_steps = settle.particle_steps;

  if (setup.method == SlipSetup::Method::bisection) {
    double lo = setup.low_deg, hi = setup.high_deg;
    std::shared_ptr<Simulation> last;
    SlipTrial top = slip_trial(*sim, setup, d, hi, &last);
    out.trials.push_back(top);
    simulated += top.time;
    particle_steps += top.particle_steps;
    steps += last->step_count() - sim->step_count();
    if (!top.slipped) {
      out.found = false;
      out.angle_deg = hi;
      lo = hi;
      out.warnings.push_back("the layer held at high_deg: the slipping angle is above it");
    } else {
      while (hi - lo > setup.tolerance_deg) {
        const double mid = 0.5 * (lo + hi);
        SlipTrial t = slip_trial(*sim, setup, d, mid, &last);
        out.trials.push_back(t);
        simulated += t.time;
        particle_steps += t.particle_steps;
        steps += last->step_count() - sim->step_count();
        (t.slipped ? hi : lo) = mid;
        if (progress) progress(*last, simulated, last->kinetic_energy() / std::max<std::size_t>(1, last->particles().size()));
      }
      out.found = true;
      out.angle_deg = 0.5 * (lo + hi);
    }
    out.bracket_low_deg = lo;
    out.bracket_high_deg = hi;
    out.final_state = last;
  } else {
    auto ramp = std::make_shared<Simulation>(*sim);
    const double t0 = ramp->time();
    GravitySchedule g;
    g.initial = tilted(setup.ramp_start_deg);
    g.tilt_axis = Vec3::UnitY();
    g.tilt_rate = setup.ramp_rate_deg_per_s * degree;
    g.tilt_start = t0;
    g.tilt_max = (setup.ramp_max_deg - setup.ramp_start_deg) * degree;
    ramp->set_gravity(g);
    const double duration = (setup.ramp_max_deg - setup.ramp_start_deg) / setup.ramp_rate_deg_per_s;
    const Vec3 dir = down_slope();
    const double slip = setup.slip_distance_diameters * d;
    LayerTracker tracker(*ramp);
    const std::int64_t per_check = steps_for(setup.check_interval, dt);
    double above_since = -1.0;
    bool displaced = false;
    auto angle_at = [&](double t) { return setup.ramp_start_deg + g.tilt_angle(t) / degree; };
    while (ramp->time() - t0 < duration + setup.velocity_window) {
      particle_steps += static_cast<double>(ramp->particles().size()) * static_cast<double>(per_check);
      ramp->run(per_check);
      tracker.update(*ramp);
      const double t = ramp->time();
      const double median = tracker.median_displacement(*ramp, dir), velocity = mean_velocity(*ramp, dir);
      out.ramp_history.push_back({t - t0, angle_at(t), median, velocity});
      if (!displaced && median > slip) {
        displaced = true;
        out.displacement_onset_deg = angle_at(t);
      }
      if (velocity > setup.velocity_threshold) {
        if (above_since < 0.0) above_since = t;
        if (t - above_since >= setup.velocity_window - 0.5 * dt) {
          out.found = true;
          out.angle_deg = angle_at(above_since);
        }
      } else {
        above_since = -1.0;
      }
      if (progress) progress(*ramp, simulated + t - t0, ramp->kinetic_energy() / std::max<std::size_t>(1, ramp->particles().size()));
      if (out.found && displaced) break;
    }
    if (!out.found) {
      out.angle_deg = setup.ramp_max_deg;
      out.warnings.push_back("no slip onset up to ramp_max_deg");
    }
    if (!displaced) out.displacement_onset_deg = setup.ramp_max_deg;
    simulated += ramp->time() - t0;
    steps += ramp->step_count() - sim->step_count();
    out.final_state = ramp;
  }
  out.simulated_time = simulated;
  out.steps = steps;
  out.particle_steps = particle_steps;
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

}  // namespace pb::calibration
