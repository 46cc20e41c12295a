// The force pass of one step: every contact's force and torque, gathered per particle in a fixed
// order (own pairs, pairs as partner, walls, gravity), so results do not depend on thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "contact_laws.hpp"
#include "simulation.hpp"

namespace pb {

namespace {

// Geometry of a touching pair, computed once (contact-physics.md "Geometry").
inline ContactKinematics pair_kinematics(const Vec3& d, double r, double radius_i, double radius_j,
                                         double mass_i, double mass_j, const ContactParameters& p,
                                         const Vec3& relative_velocity, const Vec3& spin_i,
                                         const Vec3& spin_j) {
  ContactKinematics kin;
  ContactGeometry& g = kin.geometry;
  const double sum = radius_i + radius_j;
  g.normal = d * (1.0 / r);
  g.overlap = sum - r;
  g.effective_radius = radius_i * radius_j / sum;
  g.effective_mass = mass_i * mass_j / (mass_i + mass_j);
  g.lever_i = radius_i - 0.5 * g.overlap;
  g.lever_j = radius_j - 0.5 * g.overlap;
  g.cohesion_area = p.cohesion_energy_density > 0.0
                        ? pair_cohesion_area(p.cohesion_model, r, radius_i, radius_j,
                                             g.effective_radius, g.overlap)
                        : 0.0;
  kin.relative_velocity = relative_velocity;
  kin.spin_i = spin_i;
  kin.spin_j = spin_j;
  return kin;
}

// A particle-wall contact: the same laws with R* = R_i, m* = m_i, no partner lever or spin.
inline ContactKinematics wall_kinematics(const WallProximity& prox, double radius, double mass,
                                         const ContactParameters& p, const Vec3& relative_velocity,
                                         const Vec3& spin) {
  ContactKinematics kin;
  ContactGeometry& g = kin.geometry;
  g.normal = prox.normal;
  g.overlap = radius - prox.distance;
  g.effective_radius = radius;
  g.effective_mass = mass;
  g.lever_i = radius - 0.5 * g.overlap;
  g.lever_j = 0.0;
  g.cohesion_area = p.cohesion_energy_density > 0.0
                        ? wall_cohesion_area(p.cohesion_model, radius, g.overlap)
                        : 0.0;
  kin.relative_velocity = relative_velocity;
  kin.spin_i = spin;
  kin.spin_j = Vec3::Zero();
  return kin;
}

struct WorstOverlap {
  double ratio = 0.0;
  std::int64_t a = -1, b = -1;
  void offer(double r, std::int64_t ia, std::int64_t ib) {
    if (r > ratio) { ratio = r; a = ia; b = ib; }
  }
};

}  // namespace

void Simulation::compute_forces(bool update_history, double final_kick) {
  Particles& P = particles_;
  ContactLists& L = lists_;
  const std::size_t n = P.size();
  const double dt = update_history ? settings_.timestep : 0.0;
  const Vec3 gravity = settings_.gravity.at(time_);
  std::vector<Vec3> wall_offsets(walls_.size()), wall_velocities(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    wall_offsets[w] = wall_offset(w);
    wall_velocities[w] = walls_[w].motion.velocity_at(time_);
  }
  const Domain domain = settings_.domain;
  // Raw views: the loops below must not reload vector data pointers on every access.
  const Vec3* __restrict x = P.position.data();
  // Velocities are read by pass 1 and updated only by pass 2 (after the barrier between them).
  Vec3* const velocity = P.velocity.data();
  Vec3* const spin = P.angular_velocity.data();
  const Vec3* v = velocity;
  const Vec3* w = spin;
  const double* __restrict inverse_mass = P.inverse_mass.data();
  const double* __restrict inverse_inertia = P.inverse_inertia.data();
  const double* __restrict radius = P.radius.data();
  const double* __restrict mass = P.mass.data();
  const int* __restrict material = P.material.data();
  const std::int64_t* __restrict id = P.id.data();
  Vec3* __restrict force = P.force.data();
  Vec3* __restrict torque = P.torque.data();
  const std::uint32_t* __restrict pair_begin = L.pair_begin.data();
  const std::uint32_t* __restrict partner = L.pair_partner.data();
  Vec3* __restrict spring = L.pair_spring.data();
  std::uint8_t* __restrict touching = L.pair_touching.data();
  Vec3* __restrict pair_force = L.pair_force.data();
  Vec3* __restrict partner_torque = L.pair_partner_torque.data();
  const std::uint32_t* __restrict reverse_begin = L.reverse_begin.data();
  const std::uint32_t* __restrict reverse_pair = L.reverse_pair.data();
  const std::uint32_t* __restrict wall_begin = L.wall_begin.data();
  const std::uint16_t* __restrict wall_id = L.wall_id.data();
  Vec3* __restrict wall_spring = L.wall_spring.data();
  std::uint8_t* __restrict wall_touching = L.wall_touching.data();
  const ContactTable& table = table_;
  const std::vector<Wall>& walls = walls_;
  WorstOverlap worst;

#pragma omp parallel if (n >= settings_.min_particles_for_threads)
  {
    WorstOverlap mine;
    // Pass 1: every pair once, grouped by its lower index; the force on the partner is stored.
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 f_i = Vec3::Zero(), t_i = Vec3::Zero();
      const Vec3 x_i = x[i];
      const double r_i = radius[i];
      for (std::uint32_t p = pair_begin[i]; p < pair_begin[i + 1]; ++p) {
        const std::uint32_t j = partner[p];
        Vec3 d = x_i - x[j];
        domain.minimum_image(d);
        const double sum = r_i + radius[j];
        const double r2 = d.squaredNorm();
        if (r2 >= sum * sum) {
          if (touching[p]) {  // the contact opened: drop its history
            touching[p] = 0;
            spring[p].setZero();
          }
          continue;
        }
        const ContactParameters& params = table.pair(material[i], material[j]);
        const double r = std::sqrt(r2);
        const ContactKinematics kin =
            pair_kinematics(d, r, r_i, radius[j], mass[i], mass[j], params, v[i] - v[j], w[i], w[j]);
        const ContactResult res = evaluate_contact(kin, params, spring[p], dt);
        spring[p] = res.spring;
        touching[p] = 1;
        pair_force[p] = res.force_on_i;
        partner_torque[p] = res.torque_on_j;
        f_i += res.force_on_i;
        t_i += res.torque_on_i;
        mine.offer(kin.geometry.overlap / std::min(r_i, radius[j]), id[i], id[j]);
      }
      force[i] = f_i;
      torque[i] = t_i;
    }
    // Pass 2: per particle, pairs as partner, walls, gravity.
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 f = force[i], t = torque[i];
      for (std::uint32_t k = reverse_begin[i]; k < reverse_begin[i + 1]; ++k) {
        const std::uint32_t p = reverse_pair[k];
        if (!touching[p]) continue;
        f -= pair_force[p];
        t += partner_torque[p];
      }
      for (std::uint32_t e = wall_begin[i]; e < wall_begin[i + 1]; ++e) {
        const std::uint16_t k = wall_id[e];
        const WallProximity prox = wall_proximity(walls[k], wall_offsets[k], x[i]);
        if (!(prox.distance < radius[i])) {
          if (wall_touching[e]) {
            wall_touching[e] = 0;
            wall_spring[e].setZero();
          }
          continue;
        }
        const ContactParameters& params = table.wall(material[i], k);
        const ContactKinematics kin =
            wall_kinematics(prox, radius[i], mass[i], params, v[i] - wall_velocities[k], w[i]);
        const ContactResult res = evaluate_contact(kin, params, wall_spring[e], dt);
        wall_spring[e] = res.spring;
        wall_touching[e] = 1;
        f += res.force_on_i;
        t += res.torque_on_i;
        mine.offer(kin.geometry.overlap / radius[i], id[i], -1);
      }
      f += mass[i] * gravity;
      force[i] = f;
      torque[i] = t;
      if (final_kick > 0.0) {  // second half kick of velocity Verlet, fused into the gather
        velocity[i] += final_kick * inverse_mass[i] * f;
        spin[i] += final_kick * inverse_inertia[i] * t;
      }
    }
#pragma omp critical
    {
      // Ties broken by particle id so the report does not depend on the thread count.
      if (mine.ratio > worst.ratio || (mine.ratio == worst.ratio && mine.ratio > 0.0 && mine.a < worst.a))
        worst = mine;
    }
  }
  check_overlap_guard(worst.ratio, worst.a, worst.b);
}

}  // namespace pb
