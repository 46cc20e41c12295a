#include "simulation.hpp"

#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>


namespace pb {

double GravitySchedule::tilt_angle(double t) const {
  if (tilt_rate == 0.0 || t <= tilt_start) return 0.0;
  return std::min((t - tilt_start) * tilt_rate, tilt_max);
}

Vec3 GravitySchedule::at(double t) const {
  const double angle = tilt_angle(t);
  if (angle == 0.0) return initial;
  return Eigen::AngleAxisd(angle, tilt_axis) * initial;
}

Simulation::Simulation(std::vector<Material> materials, std::vector<Wall> walls,
                       SimulationSettings settings)
    : materials_(std::move(materials)), walls_(std::move(walls)), settings_(settings) {
  if (materials_.empty()) throw std::invalid_argument("simulation needs at least one material");
  if (!(settings_.timestep > 0.0)) throw std::invalid_argument("simulation time step must be positive");
  if (walls_.size() > 65535) throw std::invalid_argument("at most 65535 walls");
  std::vector<int> wall_materials;
  for (const Wall& w : walls_) {
    validate_wall(w);
    if (w.material < 0 || w.material >= static_cast<int>(materials_.size()))
      throw std::invalid_argument("wall '" + w.name + "' has an unknown material");
    wall_materials.push_back(w.material);
  }
  table_ = ContactTable(materials_, wall_materials);
  wall_base_.assign(walls_.size(), Vec3::Zero());
  material_in_use_.assign(materials_.size(), false);
}

std::int64_t Simulation::add_particle(const Vec3& position, double diameter, int material,
                                      const Vec3& velocity, const Vec3& spin) {
  if (material < 0 || material >= static_cast<int>(materials_.size()))
    throw std::invalid_argument("particle has an unknown material");
  if (materials_[material].rigid) throw std::invalid_argument("a rigid material cannot be a particle");
  for (std::size_t used = 0; used < materials_.size(); ++used)
    if (material_in_use_[used] && materials_[used].cohesion_model != materials_[material].cohesion_model)
      (void)particle_pair_parameters(materials_[used], materials_[material]);  // throws, names both
  material_in_use_[material] = true;
  needs_rebuild_ = true;
  prepared_ = false;
  return particles_.add(position, diameter, materials_[material].density, material, velocity, spin);
}

void Simulation::set_wall_velocity(std::size_t w, const Vec3& velocity, double stop_time) {
  wall_base_[w] += walls_[w].motion.displacement(time_);
  walls_[w].motion = WallMotion{velocity, time_, stop_time};
}

double Simulation::max_cutoff_radius() const {
  double r = 0.0;
  for (double x : particles_.radius) r = std::max(r, x);
  return r;
}

void Simulation::prepare() {
  if (settings_.skin <= 0.0) {
    double r_min = std::numeric_limits<double>::infinity();
    for (double x : particles_.radius) r_min = std::min(r_min, x);
    if (std::isfinite(r_min)) settings_.skin = default_skin(r_min);
  }
  rebuild();
  compute_forces(false);  // like LIGGGHTS setup: no history increment
  prepared_ = true;
}

void Simulation::rebuild() {
  const std::size_t n = particles_.size();
  std::vector<std::uint32_t> old_index;
  old_index.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3& x = particles_.position[i];
    if (settings_.domain.outside(x)) continue;
    settings_.domain.wrap(x);
    old_index.push_back(static_cast<std::uint32_t>(i));
  }
  removed_ += static_cast<std::int64_t>(n - old_index.size());

  const double r_max = max_cutoff_radius();
  if (grid_radius_ != r_max || grid_.count() == 1) {
    const double cell = neighbour_cell_size(r_max, settings_.skin);
    if (const int a = short_periodic_axis(settings_.domain, r_max, settings_.skin); a >= 0) {
      std::ostringstream msg;
      msg << "periodic length " << settings_.domain.length()[a] << " m along axis " << a
          << " is shorter than twice the neighbour cell " << cell << " m";
      throw std::invalid_argument(msg.str());
    }
    grid_ = make_cell_grid(settings_.domain, cell);
    grid_radius_ = r_max;
  }
  // Spatial sort every sort_interval rebuilds keeps neighbours close in memory.
  if (settings_.sort_interval > 0 && rebuilds_ % settings_.sort_interval == 0) {
    std::vector<std::int64_t> cell(n);
    for (auto i : old_index) cell[i] = grid_.memory_order(particles_.position[i]);
    std::stable_sort(old_index.begin(), old_index.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return cell[a] < cell[b]; });
  }
  std::vector<std::int64_t> old_to_new(n, -1);
  bool identity = old_index.size() == n;
  for (std::size_t k = 0; k < old_index.size(); ++k) {
    old_to_new[old_index[k]] = static_cast<std::int64_t>(k);
    identity = identity && old_index[k] == k;
  }
  if (!identity) particles_.reorder(old_index);

  std::vector<Vec3> offsets(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) offsets[w] = wall_offset(w);
  ContactLists fresh;
  const int threads = team_size();
  build_contact_lists(particles_, settings_.domain, grid_, walls_, offsets, settings_.skin, lists_,
                      old_to_new, fresh, threads);
  lists_ = std::move(fresh);
  position_at_build_ = particles_.position;
  wall_offset_at_build_ = offsets;
  needs_rebuild_ = false;
  ++rebuilds_;
}

void Simulation::check_overlap_guard(double worst_ratio, std::int64_t a, std::int64_t b) {
  max_overlap_ratio_ = std::max(max_overlap_ratio_, worst_ratio);
  if (worst_ratio <= settings_.max_overlap_fraction) return;
  std::ostringstream msg;
  msg << "blow-up at step " << step_ << ", t = " << time_ << " s: overlap of particle " << a;
  if (b >= 0)
    msg << " and particle " << b;
  else
    msg << " with a wall";
  msg << " is " << worst_ratio << " of the smaller radius (limit " << settings_.max_overlap_fraction
      << "); reduce the time step or check the initial state";
  throw BlowUpError(msg.str(), a, b, step_, time_);
}

void Simulation::step() { advance(false); }

void Simulation::advance(bool drift_next) {
  if (!prepared_) prepare();
  time_ += settings_.timestep;
  ++step_;
  double wall_disp = 0.0;
  for (std::size_t w = 0; w < walls_.size(); ++w)
    wall_disp = std::max(wall_disp, (wall_offset(w) - wall_offset_at_build_[w]).norm());
  if (!integrate_and_compute_forces(wall_disp, drift_next)) {
    const double rebuild_start = omp_get_wtime();
    rebuild();
    profile_.rebuild_s += omp_get_wtime() - rebuild_start;
    compute_forces(true, 0.5 * settings_.timestep, drift_next);
  }
  ++profile_.steps;
}

void Simulation::report_non_finite() const {
  const Particles& P = particles_;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (!P.position[i].allFinite() || !P.angular_velocity[i].allFinite()) {
      std::ostringstream msg;
      msg << "blow-up at step " << step_ << ", t = " << time_ << " s: particle " << P.id[i]
          << " has a non-finite position or spin";
      throw BlowUpError(msg.str(), P.id[i], -1, step_, time_);
    }
  throw BlowUpError("blow-up at step " + std::to_string(step_) + ": a non-finite displacement",
                    -1, -1, step_, time_);
}

void Simulation::run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) advance(s + 1 < steps);
}

void Simulation::forget_tangential_history() {
  std::fill(lists_.pair_spring.begin(), lists_.pair_spring.end(), Vec3::Zero());
  std::fill(lists_.wall_spring.begin(), lists_.wall_spring.end(), Vec3::Zero());
  prepared_ = false;  // the forces of the current state change with them
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  const Particles& P = particles_;
  for (std::size_t i = 0; i < P.size(); ++i) {
    e += 0.5 * P.mass[i] * P.velocity[i].squaredNorm();
    if (P.inverse_inertia[i] > 0.0)  // a fixed particle (Particles::fix) neither moves nor spins
      e += 0.5 / P.inverse_inertia[i] * P.angular_velocity[i].squaredNorm();
  }
  return e;
}

double Simulation::elastic_energy() const {
  const Particles& P = particles_;
  double e = 0.0;
  for (std::size_t i = 0; i + 1 < lists_.pair_begin.size(); ++i)
    for (std::uint32_t p = lists_.pair_begin[i]; p < lists_.pair_begin[i + 1]; ++p) {
      const std::uint32_t j = lists_.pair_partner[p];
      Vec3 d = P.position[i] - P.position[j];
      settings_.domain.minimum_image(d);
      const double overlap = P.radius[i] + P.radius[j] - d.norm();
      if (overlap <= 0.0) continue;
      const double r_eff = P.radius[i] * P.radius[j] / (P.radius[i] + P.radius[j]);
      e += 8.0 / 15.0 * table_.pair(P.material[i], P.material[j]).effective_youngs_modulus *
           std::sqrt(r_eff) * std::pow(overlap, 2.5);
    }
  for (std::size_t i = 0; i + 1 < lists_.wall_begin.size(); ++i)
    for (std::uint32_t e_ = lists_.wall_begin[i]; e_ < lists_.wall_begin[i + 1]; ++e_) {
      const auto w = lists_.wall_id[e_];
      const double overlap =
          P.radius[i] - wall_proximity(walls_[w], wall_offset(w), P.position[i]).distance;
      if (overlap <= 0.0) continue;
      e += 8.0 / 15.0 * table_.wall(P.material[i], w).effective_youngs_modulus *
           std::sqrt(P.radius[i]) * std::pow(overlap, 2.5);
    }
  return e;
}

std::size_t Simulation::contact_count() const {
  return static_cast<std::size_t>(
      std::count(lists_.pair_touching.begin(), lists_.pair_touching.end(), std::uint8_t{1}));
}

std::size_t Simulation::wall_contact_count() const {
  return static_cast<std::size_t>(
      std::count(lists_.wall_touching.begin(), lists_.wall_touching.end(), std::uint8_t{1}));
}

namespace {
template <class T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}
}  // namespace

std::size_t Simulation::memory_bytes() const {
  const Particles& P = particles_;
  const ContactLists& L = lists_;
  std::size_t reaction_bytes = bytes_of(reactions_now_);
  for (const RangeReactions& r : reactions_now_) reaction_bytes += bytes_of(r.items);
  return bytes_of(P.position) + bytes_of(P.velocity) + bytes_of(P.angular_velocity) +
         bytes_of(P.force) + bytes_of(P.torque) + bytes_of(P.radius) + bytes_of(P.mass) +
         bytes_of(P.inverse_mass) + bytes_of(P.inverse_inertia) + bytes_of(P.material) +
         bytes_of(P.id) + bytes_of(position_at_build_) + bytes_of(L.pair_begin) +
         bytes_of(L.pair_partner) + bytes_of(L.pair_spring) + bytes_of(L.pair_touching) + bytes_of(L.pair_image) +
         bytes_of(L.pair_reaction_slot) + reaction_bytes +
         bytes_of(L.reverse_begin) + bytes_of(L.reverse_pair) + bytes_of(L.wall_begin) +
         bytes_of(L.wall_id) + bytes_of(L.wall_spring) + bytes_of(L.wall_touching);
}

}  // namespace pb
