// The two readings of the slipping-angle experiment (slip.hpp): the creep-onset trial and the
// uniform-slip ramp, with the layer tracker they share.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "calibration/slip.hpp"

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

std::int64_t steps_for(double interval, double dt) {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(interval / dt)));
}

// Unwrapped down-slope displacement of every free particle since the tracker began, by id.
// Particles that leave the domain count as infinitely far down-slope.
class LayerTracker {
 public:
  explicit LayerTracker(const Simulation& sim) : domain_(sim.settings().domain) {
    const Particles& P = sim.particles();
    last_.assign(P.next_id, Vec3::Zero());
    disp_.assign(P.next_id, Vec3::Zero());
    for (std::size_t i = 0; i < P.size(); ++i) {
      last_[P.id[i]] = P.position[i];
      if (P.is_fixed(i)) continue;
      ++free_count_;
      free_mass_ += P.mass[i];
    }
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
  double median_displacement(const Simulation& sim, const Vec3& dir) const {
    const Particles& P = sim.particles();
    std::vector<double> s;
    s.reserve(free_count_);
    for (std::size_t i = 0; i < P.size(); ++i)
      if (!P.is_fixed(i)) s.push_back(disp_[P.id[i]].dot(dir));
    while (s.size() < free_count_) s.push_back(std::numeric_limits<double>::infinity());
    if (s.empty()) return 0.0;
    const std::size_t mid = s.size() / 2;
    std::nth_element(s.begin(), s.begin() + mid, s.end());
    return s[mid];
  }
  // Mass fraction of the free particles that moved at least `distance` along dir.
  double moved_fraction(const Simulation& sim, const Vec3& dir, double distance) const {
    const Particles& P = sim.particles();
    double present = 0.0, moved = 0.0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      if (P.is_fixed(i)) continue;
      present += P.mass[i];
      if (disp_[P.id[i]].dot(dir) >= distance) moved += P.mass[i];
    }
    return free_mass_ > 0.0 ? (moved + (free_mass_ - present)) / free_mass_ : 0.0;
  }

 private:
  Domain domain_;
  std::vector<Vec3> last_, disp_;
  std::size_t free_count_ = 0;
  double free_mass_ = 0.0;
};

double mean_velocity(const Simulation& sim, const Vec3& dir) {
  const Particles& P = sim.particles();
  double mv = 0.0, m = 0.0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.is_fixed(i)) continue;
    mv += P.mass[i] * P.velocity[i].dot(dir);
    m += P.mass[i];
  }
  return m > 0.0 ? mv / m : 0.0;
}

// The down-slope velocity that half the free particles' mass exceeds.
double median_velocity(const Simulation& sim, const Vec3& dir) {
  const Particles& P = sim.particles();
  std::vector<std::pair<double, double>> v;  // (velocity, mass)
  double total = 0.0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.is_fixed(i)) continue;
    v.push_back({P.velocity[i].dot(dir), P.mass[i]});
    total += P.mass[i];
  }
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  double faster = 0.0;
  for (const auto& [velocity, mass] : v) {
    faster += mass;
    if (faster >= 0.5 * total) return velocity;
  }
  return v.back().first;
}

}  // namespace

SlipTrial creep_trial(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                      double angle_deg, std::shared_ptr<Simulation>* final_state) {
  const CreepOnsetSpec& c = setup.creep;
  auto sim = std::make_shared<Simulation>(settled);
  const double t0 = sim->time();
  GravitySchedule g;
  if (c.trial_rate_deg_per_s > 0.0) {
    g.initial = down_g;
    g.tilt_axis = Vec3::UnitY();
    g.tilt_rate = c.trial_rate_deg_per_s * degree;
    g.tilt_start = t0;
    g.tilt_max = angle_deg * degree;
  } else {
    g.initial = tilted(angle_deg);
  }
  sim->set_gravity(g);
  const double dt = sim->timestep();
  const double tilt_time = c.trial_rate_deg_per_s > 0.0 ? angle_deg / c.trial_rate_deg_per_s : 0.0;
  const Vec3 dir = down_slope();
  const double slip = c.slip_distance_diameters * mean_diameter;
  LayerTracker tracker(*sim);
  const std::int64_t per_check = steps_for(setup.check_interval, dt);
  // Checks fall on whole multiples of per_check steps; the hold's start, middle and end are the
  // first checks at or after tilt_time, tilt_time + hold / 2 and tilt_time + hold.
  const auto checks_until = [&](double t) {
    return static_cast<std::int64_t>(std::ceil(t / (per_check * dt) - 1e-9));
  };
  const std::int64_t c_start = checks_until(tilt_time);
  const std::int64_t c_mid = std::max(c_start + 1, checks_until(tilt_time + 0.5 * c.hold_time));
  const std::int64_t c_end = std::max(c_mid + 1, checks_until(tilt_time + c.hold_time));
  SlipTrial t;
  t.angle_deg = angle_deg;
  double d_start = 0.0, d_mid = 0.0;
  for (std::int64_t k = 1; k <= c_end; ++k) {
    t.particle_steps += static_cast<double>(sim->particles().size()) * static_cast<double>(per_check);
    sim->run(per_check);
    tracker.update(*sim);
    t.median_displacement = tracker.median_displacement(*sim, dir);
    const double angle_now = c.trial_rate_deg_per_s > 0.0 ? g.tilt_angle(sim->time()) / degree : angle_deg;
    t.history.push_back({sim->time() - t0, angle_now, t.median_displacement, mean_velocity(*sim, dir),
                         median_velocity(*sim, dir), tracker.moved_fraction(*sim, dir, setup.uniform.distance_diameters * mean_diameter)});
    if (k == c_start) d_start = t.median_displacement;
    if (k == c_mid) d_mid = t.median_displacement;
    if (t.median_displacement > slip) {
      t.slipped = t.plain_slip = true;
      break;
    }
  }
  if (!t.plain_slip) {
    t.first_half = d_mid - d_start;
    t.second_half = t.median_displacement - d_mid;
    const double second_duration = (c_end - c_mid) * per_check * dt;
    t.slipped = t.second_half >= t.first_half && t.second_half >= c.slip_velocity * second_duration;
  }
  t.time = sim->time() - t0;
  t.mean_velocity = mean_velocity(*sim, dir);
  if (final_state) *final_state = sim;
  return t;
}

namespace {

struct RampOutcome {
  bool found = false;
  double episode_deg = 0.0, confirmed_deg = 0.0;
  std::shared_ptr<Simulation> final_state;
  double particle_steps = 0.0;
  std::int64_t steps = 0;
};

using Snapshots = std::vector<std::pair<double, std::shared_ptr<Simulation>>>;  // (tilt deg, state)

// One ramp from `from`, tilted at from_deg (from there on at once), at `rate` until the uniform-slip
// criterion holds or max_deg; displacements count from the ramp's start. Every sample goes to
// `history`; `snapshots`, if given, receives a copy of the state at every whole degree.
RampOutcome ramp(const Simulation& from, double from_deg, double rate, const SlipSetup& setup, double mean_diameter,
                 std::vector<SlipSample>* history, Snapshots* snapshots, const ProgressFn& progress,
                 double progress_offset) {
  const UniformSlipSpec& u = setup.uniform;
  RampOutcome out;
  auto sim = std::make_shared<Simulation>(from);
  if (u.forget_contact_history) sim->forget_tangential_history();
  const double dt = sim->timestep();
  const std::int64_t per_check = steps_for(setup.check_interval, dt);
  const double t0 = sim->time();
  GravitySchedule g;
  g.initial = tilted(from_deg);
  g.tilt_axis = Vec3::UnitY();
  g.tilt_rate = rate * degree;
  g.tilt_start = t0;
  g.tilt_max = (u.max_deg - from_deg) * degree;
  sim->set_gravity(g);
  const double duration = (u.max_deg - from_deg) / rate;
  const Vec3 dir = down_slope();
  const double distance = u.distance_diameters * mean_diameter;
  LayerTracker tracker(*sim);
  auto angle_at = [&](double t) { return from_deg + g.tilt_angle(t) / degree; };
  double episode_start = -1.0;  // time the mass-mean velocity last rose above the threshold
  double next_snapshot = std::floor(from_deg) + 1.0;
  while (sim->time() - t0 < duration) {
    out.particle_steps += static_cast<double>(sim->particles().size()) * static_cast<double>(per_check);
    sim->run(per_check);
    out.steps += per_check;
    tracker.update(*sim);
    const double t = sim->time();
    const SlipSample s{t - t0, angle_at(t), tracker.median_displacement(*sim, dir), mean_velocity(*sim, dir),
                       median_velocity(*sim, dir), tracker.moved_fraction(*sim, dir, distance)};
    history->push_back(s);
    if (snapshots && s.angle_deg >= next_snapshot) {
      snapshots->push_back({s.angle_deg, std::make_shared<Simulation>(*sim)});
      next_snapshot = std::floor(s.angle_deg) + 1.0;
    }
    if (progress)
      progress(*sim, progress_offset + t - t0, sim->kinetic_energy() / std::max<std::size_t>(1, sim->particles().size()));
    const double velocity = u.velocity == UniformSlipSpec::Velocity::mean ? s.mean_velocity : s.median_velocity;
    if (velocity <= u.velocity_threshold) {
      episode_start = -1.0;
      continue;
    }
    if (episode_start < 0.0) episode_start = t;
    if (t - episode_start >= u.velocity_window - 0.5 * dt && s.moved_fraction >= u.moved_fraction) {
      out.found = true;
      out.episode_deg = angle_at(episode_start);
      out.confirmed_deg = s.angle_deg;
      break;
    }
  }
  out.final_state = sim;
  return out;
}

}  // namespace

double uniform_slip_ramp(const Simulation& settled, const SlipSetup& setup, double mean_diameter,
                         SlipResult& out, const ProgressFn& progress, double progress_offset) {
  const UniformSlipSpec& u = setup.uniform;
  double cost = 0.0, offset = progress_offset;
  const Simulation* from = &settled;
  double from_deg = u.start_deg;
  Snapshots snapshots;
  if (u.approach_rate_deg_per_s > 0.0) {
    // A fast ramp finds the slip roughly; the slow one starts approach_margin below it, from the
    // fast ramp's state there (or from the start).
    const RampOutcome fast = ramp(settled, u.start_deg, u.approach_rate_deg_per_s, setup, mean_diameter,
                                  &out.approach_history, &snapshots, progress, offset);
    cost += fast.particle_steps;
    out.steps += fast.steps;
    offset += fast.final_state->time() - settled.time();
    out.approach_time = fast.final_state->time() - settled.time();
    out.approach_deg = fast.found ? fast.episode_deg : u.max_deg;
    if (!fast.found) {
      out.found = false;
      out.angle_deg = out.confirmed_deg = u.max_deg;
      out.ramp_start_deg = u.start_deg;
      out.final_state = fast.final_state;
      out.warnings.push_back("the layer did not slip uniformly up to onset.uniform_slip.max_deg");
      return cost;
    }
    for (const auto& [angle, state] : snapshots)
      if (angle <= fast.episode_deg - u.approach_margin_deg) from = state.get(), from_deg = angle;
  }
  out.ramp_start_deg = from_deg;
  const RampOutcome slow = ramp(*from, from_deg, u.rate_deg_per_s, setup, mean_diameter, &out.ramp_history, nullptr,
                                progress, offset);
  cost += slow.particle_steps;
  out.steps += slow.steps;
  out.ramp_time = slow.final_state->time() - from->time();
  out.found = slow.found;
  out.angle_deg = slow.found ? slow.episode_deg : u.max_deg;
  out.confirmed_deg = slow.found ? slow.confirmed_deg : u.max_deg;
  out.final_state = slow.final_state;
  if (!slow.found) out.warnings.push_back("the layer did not slip uniformly up to onset.uniform_slip.max_deg");
  if (slow.found && from_deg > u.start_deg && out.angle_deg < from_deg + 0.5)
    out.warnings.push_back("the slow ramp began to slip within 0.5 deg of its start: raise "
                           "onset.uniform_slip.approach_margin_deg");
  return cost;
}

}  // namespace pb::calibration
