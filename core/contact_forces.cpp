// The force pass of one step: every contact's force and torque, gathered per particle in a fixed
// order (own pairs, pairs as partner, walls, gravity), so results do not depend on thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <ranges>

#include "contact_batch.hpp"
#include "simulation.hpp"

namespace pb {

namespace {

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

// Start of thread t's contiguous share of particles [0, n), split so that each thread gets about
// the same work: particles plus list entries (pair_offsets), with wall candidates (wall_offsets)
// counted thrice. A static split by particle count leaves one thread idle at every step where the
// bed is denser (the bottom of the box sorts first). Results do not depend on the split.
std::size_t work_split(const std::uint32_t* pair_offsets, const std::uint32_t* wall_offsets,
                       std::size_t n, int t, int threads) {
  auto work = [&](std::size_t i) {
    return static_cast<double>(i) + pair_offsets[i] + (wall_offsets ? 3.0 * wall_offsets[i] : 0.0);
  };
  if (t >= threads) return n;
  const double target = work(n) * t / threads;
  const auto indices = std::views::iota(std::size_t{0}, n);  // work(i) rises with i
  const auto first = std::ranges::partition_point(indices, [&](std::size_t i) { return work(i) < target; });
  return static_cast<std::size_t>(first - indices.begin());
}

struct WorstOverlap {
  double ratio = 0.0;
  std::int64_t a = -1, b = -1;
  void offer(double r, std::int64_t ia, std::int64_t ib) {
    if (r > ratio) { ratio = r; a = ia; b = ib; }
  }
  // overlap / radius, divided only when it may be the largest: the margin is far above rounding.
  void offer(double overlap, double radius, std::int64_t ia, std::int64_t ib) {
    if (overlap >= ratio * radius * (1.0 - 1e-9)) offer(overlap / radius, ia, ib);
  }
};

}  // namespace

void Simulation::compute_forces(bool update_history, double final_kick) {
  Particles& P = particles_;
  ContactLists& L = lists_;
  const std::size_t n = P.size();
  const double dt = update_history ? settings_.timestep : 0.0;
  const Vec3 gravity = settings_.gravity.at(time_);
  std::vector<Vec3>& wall_offsets = wall_offsets_now_;  // member scratch: no allocation per step
  std::vector<Vec3>& wall_velocities = wall_velocities_now_;
  wall_offsets.resize(walls_.size());
  wall_velocities.resize(walls_.size());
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
  const PairConstants* __restrict constants = L.pair_constants.data();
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
    // Pass 1: every pair once, grouped by its lower index i. The touching pairs of consecutive
    // particles are gathered into a batch, evaluated by one vectorised loop (contact_batch.hpp)
    // and written back in pair order: force[i] sums its pairs in the same order as one loop would.
    // The force on the partner is stored for pass 2.
    PairBatch batch;
    auto flush = [&] {
      evaluate_pair_batch(batch, dt);
      for (int c = 0; c < batch.size; ++c) {
        const std::uint32_t p = batch.pair[c], i = batch.particle[c];
        const Vec3 f(batch.fx[c], batch.fy[c], batch.fz[c]);
        spring[p] = Vec3(batch.sx[c], batch.sy[c], batch.sz[c]);
        touching[p] = 1;
        pair_force[p] = f;
        partner_torque[p] = Vec3(batch.tjx[c], batch.tjy[c], batch.tjz[c]);
        force[i] += f;
        torque[i] += Vec3(batch.tix[c], batch.tiy[c], batch.tiz[c]);
        mine.offer(batch.overlap[c], std::min(batch.radius_i[c], batch.radius_j[c]), id[i],
                   id[partner[p]]);
      }
      batch.size = 0;
    };
    constexpr std::uint32_t chunk = 64;  // candidates scanned at once; fits the batch after a flush
    static_assert(chunk <= PairBatch::capacity);
    const int thread = omp_get_thread_num(), threads = omp_get_num_threads();
    const std::size_t pass1_end = work_split(pair_begin, nullptr, n, thread + 1, threads);
    for (std::size_t i = work_split(pair_begin, nullptr, n, thread, threads); i < pass1_end; ++i) {
      force[i].setZero();
      torque[i].setZero();
      const Vec3 x_i = x[i];
      const double r_i = radius[i];
      for (std::uint32_t start = pair_begin[i]; start < pair_begin[i + 1]; start += chunk) {
        const std::uint32_t end = std::min(pair_begin[i + 1], start + chunk);
        if (batch.size + static_cast<int>(end - start) > PairBatch::capacity) flush();
        // The candidates that touch are appended without a branch per candidate: whether one
        // touches is close to a coin toss, and a branch on it would often be mispredicted.
        int m = batch.size;
        for (std::uint32_t p = start; p < end; ++p) {
          const std::uint32_t j = partner[p];
          Vec3 d = x_i - x[j];
          domain.minimum_image(d);
          const double sum = r_i + radius[j];
          const bool touches = d.squaredNorm() < sum * sum;
          batch.dx[m] = d.x();
          batch.dy[m] = d.y();
          batch.dz[m] = d.z();
          batch.pair[m] = p;
          m += touches;
          if (!touches & (touching[p] != 0)) {  // the contact opened: drop its history (rare)
            touching[p] = 0;
            spring[p].setZero();
            pair_force[p].setZero();  // the gather adds every pair's stored force
            partner_torque[p].setZero();
          }
        }
        for (int c = batch.size; c < m; ++c) {
          const std::uint32_t p = batch.pair[c], j = partner[p];
          const Vec3 dv = v[i] - v[j];
          batch.particle[c] = static_cast<std::uint32_t>(i);
          batch.params[c] = &table.pair(material[i], material[j]);
          batch.radius_i[c] = r_i;
          batch.radius_j[c] = radius[j];
          batch.effective_radius[c] = constants[p].effective_radius;
          batch.effective_mass[c] = constants[p].effective_mass;
          batch.vx[c] = dv.x();
          batch.vy[c] = dv.y();
          batch.vz[c] = dv.z();
          batch.wix[c] = w[i].x();
          batch.wiy[c] = w[i].y();
          batch.wiz[c] = w[i].z();
          batch.wjx[c] = w[j].x();
          batch.wjy[c] = w[j].y();
          batch.wjz[c] = w[j].z();
          batch.sx[c] = spring[p].x();
          batch.sy[c] = spring[p].y();
          batch.sz[c] = spring[p].z();
        }
        batch.size = m;
      }
    }
    flush();
#pragma omp barrier  // pass 2 reads the partner forces of pairs that other threads own
    // Pass 2: per particle, pairs as partner, walls, gravity.
    const std::size_t pass2_end = work_split(reverse_begin, wall_begin, n, thread + 1, threads);
    for (std::size_t i = work_split(reverse_begin, wall_begin, n, thread, threads); i < pass2_end; ++i) {
      Vec3 f = force[i], t = torque[i];
      for (std::uint32_t k = reverse_begin[i]; k < reverse_begin[i + 1]; ++k) {
        // Pairs that do not touch hold zero force and torque (set when the contact opens).
        const std::uint32_t p = reverse_pair[k];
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
        mine.offer(kin.geometry.overlap, radius[i], id[i], -1);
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
