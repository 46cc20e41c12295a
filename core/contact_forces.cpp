// The force pass of one step: every contact's force and torque, summed per particle in a fixed
// order (own pairs, pairs as partner with the lower particle falling, walls, gravity), so results
// do not depend on thread count.
// A step that needs no list rebuild runs its integration and both passes in one parallel region;
// inside run(), that region also does the next step's kick and drift after the final kick.
#include <omp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cmath>
#include <limits>
#include <ranges>

#include "candidate_scan.hpp"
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

// First particle of the range that starts at `fraction` of the estimated work of particles
// [0, n): particles plus list entries (pair_offsets), with wall candidates (wall_offsets) counted
// thrice. AdaptiveSplit (load_balance.hpp) moves the fractions by measured time.
std::size_t work_split(const std::uint32_t* pair_offsets, const std::uint32_t* wall_offsets,
                       std::size_t n, double fraction) {
  auto work = [&](std::size_t i) {
    return static_cast<double>(i) + pair_offsets[i] + (wall_offsets ? 3.0 * wall_offsets[i] : 0.0);
  };
  if (fraction >= 1.0) return n;
  const double target = work(n) * fraction;
  const auto indices = std::views::iota(std::size_t{0}, n);  // work(i) rises with i
  const auto first = std::ranges::partition_point(indices, [&](std::size_t i) { return work(i) < target; });
  return static_cast<std::size_t>(first - indices.begin());
}

// The deepest overlap seen, as a fraction of the smaller radius. Ties go to the lower particle
// ids, so the report does not depend on how the particles were split among threads.
struct WorstOverlap {
  double ratio = 0.0;
  std::int64_t a = -1, b = -1;
  bool beats(double r, std::int64_t ia, std::int64_t ib) const {
    return r > ratio || (r == ratio && r > 0.0 && (ia < a || (ia == a && ib < b)));
  }
  void offer(double r, std::int64_t ia, std::int64_t ib) {
    if (beats(r, ia, ib)) { ratio = r; a = ia; b = ib; }
  }
  // overlap / radius of slots i and j (j < 0: a wall), divided and looked up only when it may be
  // the largest: the margin is far above rounding.
  void offer(double overlap, double radius, std::size_t i, std::int64_t j, const std::int64_t* id) {
    if (overlap >= ratio * radius * (1.0 - 1e-9)) offer(overlap / radius, id[i], j < 0 ? -1 : id[j]);
  }
  void merge(const WorstOverlap& other) { offer(other.ratio, other.a, other.b); }
};

}  // namespace

// Raw views of the particles and lists for one force evaluation: the loops must not reload
// vector data pointers on every access.
struct ForceViews {
  const Vec3* __restrict x;
  // Velocities are read by pass 1 and updated only by pass 2 (after the barrier between them).
  Vec3* velocity;
  Vec3* spin;
  const double* __restrict inverse_mass;
  const double* __restrict inverse_inertia;
  const double* __restrict radius;
  const double* __restrict mass;
  const int* __restrict material;
  const std::int64_t* __restrict id;
  Vec3* __restrict force;
  Vec3* __restrict torque;
  const std::uint32_t* __restrict pair_begin;
  const std::uint32_t* __restrict partner;
  Vec3* __restrict spring;
  std::uint8_t* __restrict touching;
  const std::uint8_t* __restrict image;  // the partner's periodic image (Domain::image_code)
  std::uint32_t* __restrict reaction_slot;
  const std::uint32_t* __restrict reverse_begin;
  const std::uint32_t* __restrict reverse_pair;
  const std::uint32_t* __restrict wall_begin;
  const std::uint16_t* __restrict wall_id;
  Vec3* __restrict wall_spring;
  std::uint8_t* __restrict wall_touching;
  Domain domain;
  std::array<Vec3, Domain::image_codes> image_shift;  // domain.image_shifts(), once per step
  const ContactTable* table;
  const std::vector<Wall>* walls;
  const Vec3* wall_offsets;
  const Vec3* wall_velocities;
  Vec3 gravity;
  double dt;          // 0: no history increment
  double final_kick;  // > 0: also v += final_kick F / m
  // > 0: after the final kick, also the next step's first half kick and drift (its time step),
  // which needs nothing from the other threads: each range's largest squared displacement since
  // the build (NaN if not finite) goes to next_max_disp2[range], its busy time to drift_busy.
  double next_drift_dt;
  Vec3* position;  // the same array as x, written only by the drift, after all reads of x
  const Vec3* position_at_build;
  double* next_max_disp2;
  double* drift_busy;
  // The particles cut into `ranges` contiguous ranges per pass (one per planned thread), and the
  // busy time of each range.
  int ranges;
  const std::size_t* pair_bounds;
  const std::size_t* gather_bounds;
  double* pair_busy;
  double* gather_busy;
  RangeReactions* reactions;  // one buffer per range
  // Per particle: 1 if pass 1 stored a reaction for it (a touching pair whose lower particle is
  // in a lower range), set by pass 1 and cleared by the gather that adds them; all 0 between
  // steps. The gather skips the search of the others' reverse pairs.
  std::uint8_t* stored_for;
};

namespace {

ForceViews make_views(Particles& P, ContactLists& L) {
  ForceViews f{};
  f.x = P.position.data();
  f.velocity = P.velocity.data();
  f.spin = P.angular_velocity.data();
  f.inverse_mass = P.inverse_mass.data();
  f.inverse_inertia = P.inverse_inertia.data();
  f.radius = P.radius.data();
  f.mass = P.mass.data();
  f.material = P.material.data();
  f.id = P.id.data();
  f.force = P.force.data();
  f.torque = P.torque.data();
  f.pair_begin = L.pair_begin.data();
  f.partner = L.pair_partner.data();
  f.spring = L.pair_spring.data();
  f.touching = L.pair_touching.data();
  f.image = L.pair_image.data();
  f.reaction_slot = L.pair_reaction_slot.data();
  f.reverse_begin = L.reverse_begin.data();
  f.reverse_pair = L.reverse_pair.data();
  f.wall_begin = L.wall_begin.data();
  f.wall_id = L.wall_id.data();
  f.wall_spring = L.wall_spring.data();
  f.wall_touching = L.wall_touching.data();
  return f;
}

// Out of line: the few pairs across ranges keep the allocation path out of pass 1's loop.
[[gnu::noinline]] void store_reaction(std::vector<PairReaction>& stored, std::uint32_t& slot,
                                      const Vec3& force_on_i, const Vec3& torque_on_partner) {
  slot = static_cast<std::uint32_t>(stored.size());
  stored.push_back({force_on_i, torque_on_partner});
}

// Pass 1 over particles [begin, end), from the last to the first: every pair once, grouped by its
// lower index i. The touching pairs of consecutive particles are gathered into a batch, evaluated
// by one vectorised loop (contact_batch.hpp) and written back in the order they were gathered.
// The reaction on a partner inside the range is added to it at once; for a partner beyond `end`
// (another thread's range) it is stored in `stored`, its index in the pair's reaction slot, and
// pass 2 adds it.
//
// Why backwards: a particle's force then sums its own pairs first and then its pairs as partner
// with i falling, from this range and then (in pass 2) from the ranges below. That order does not
// depend on where the ranges are cut, so the trajectory is the same for any thread count.
void pair_pass(const ForceViews& f, std::size_t begin, std::size_t end,
               std::vector<PairReaction>& stored, WorstOverlap& worst) {
  const std::uint32_t* __restrict partner = f.partner;
  Vec3* __restrict spring = f.spring;
  std::uint8_t* __restrict touching = f.touching;
  std::uint32_t* __restrict reaction_slot = f.reaction_slot;
  Vec3* __restrict force = f.force;
  Vec3* __restrict torque = f.torque;
  PairBatch batch;
  auto flush = [&] {
    evaluate_pair_batch(batch, f.dt);
    for (int c = 0; c < batch.size; ++c) {
      const std::uint32_t p = batch.pair[c], i = batch.particle[c], j = partner[p];
      const Vec3 force_on_i(batch.fx[c], batch.fy[c], batch.fz[c]);
      const Vec3 torque_on_j(batch.tjx[c], batch.tjy[c], batch.tjz[c]);
      spring[p] = Vec3(batch.sx[c], batch.sy[c], batch.sz[c]);
      touching[p] = 1;
      force[i] += force_on_i;
      torque[i] += Vec3(batch.tix[c], batch.tiy[c], batch.tiz[c]);
      if (j < end) {
        force[j] -= force_on_i;
        torque[j] += torque_on_j;
      } else {
        store_reaction(stored, reaction_slot[p], force_on_i, torque_on_j);
        f.stored_for[j] = 1;
      }
      worst.offer(batch.overlap[c], std::min(batch.radius_i[c], batch.radius_j[c]), i, j, f.id);
    }
    batch.size = 0;
  };
  stored.clear();  // keeps its capacity: no allocation once the buffer has grown
  const CandidateInputs in{f.x, f.velocity, f.spin, f.radius, f.mass, f.material, partner, f.image,
                           f.image_shift.data(), spring, touching, f.table};
  for (std::size_t i = end; i-- > begin;) {
    // Nothing has reached i yet: its partners as lower index come later in this loop.
    force[i].setZero();
    torque[i].setZero();
    for (std::uint32_t start = f.pair_begin[i]; start < f.pair_begin[i + 1]; start += scan_chunk) {
      const std::uint32_t stop = std::min(f.pair_begin[i + 1], start + scan_chunk);
      if (batch.size + static_cast<int>(stop - start) > PairBatch::capacity) flush();
      scan_candidates(in, static_cast<std::uint32_t>(i), start, stop, batch);
    }
  }
  flush();
}

// The reactions pass 1 stored for particle i from pairs whose lower particle lies in a range
// below i's own pass-1 range `range`, added with that particle falling.
inline void add_reactions_from_lower_ranges(const ForceViews& f, std::size_t i, int range,
                                            Vec3& force, Vec3& torque) {
  const std::uint32_t first_in_range = f.pair_begin[f.pair_bounds[range]];
  std::uint32_t k = f.reverse_begin[i];  // reverse pairs rise with p, so with their lower index
  while (k < f.reverse_begin[i + 1] && f.reverse_pair[k] < first_in_range) ++k;
  int source = range;  // the pass-1 range of the pair's lower particle, falling with p
  while (k-- > f.reverse_begin[i]) {
    const std::uint32_t p = f.reverse_pair[k];
    if (!f.touching[p]) continue;  // pass 1 stored a reaction for every touching one
    while (p < f.pair_begin[f.pair_bounds[source]]) --source;
    const PairReaction& reaction = f.reactions[source].items[f.reaction_slot[p]];
    force -= reaction.force_on_i;
    torque += reaction.torque_on_partner;
  }
}

// The bits of a double. For doubles >= +0 (and the magnitudes |x|) their order as unsigned
// integers is their order as numbers, with +inf and every NaN above all finite values; an integer
// max reduction vectorises where a floating-point one with a finiteness test does not.
inline std::uint64_t bits_of(double x) { return std::bit_cast<std::uint64_t>(x); }
inline constexpr std::uint64_t infinity_bits = 0x7FF0000000000000ull;
inline constexpr std::uint64_t magnitude_mask = 0x7FFFFFFFFFFFFFFFull;

// The largest squared displacement since the build and the largest spin component of a range,
// as bits (a NaN or infinite value ends at or above infinity_bits).
struct DriftMaxima {
  std::uint64_t disp2_bits = 0;  // bits_of(+0.0)
  std::uint64_t spin_bits = 0;
  // The largest squared displacement, or NaN if a position or spin is not finite.
  double result() const {
    const bool finite = disp2_bits < infinity_bits && spin_bits < infinity_bits;
    return finite ? std::bit_cast<double>(disp2_bits) : std::numeric_limits<double>::quiet_NaN();
  }
};

// First half of velocity Verlet for one particle: kick, drift, and its part of the maxima. The
// one body of both loops below, so that both do the same operations in the same order.
[[gnu::always_inline]] inline void kick_and_drift_one(Vec3& velocity, Vec3& position, Vec3& spin,
                                                      const Vec3& force, const Vec3& torque,
                                                      double inverse_mass, double inverse_inertia,
                                                      const Vec3& position_at_build, double dt,
                                                      DriftMaxima& m) {
  const double half = 0.5 * dt;
  velocity += half * inverse_mass * force;
  position += dt * velocity;
  spin += half * inverse_inertia * torque;
  const double d2 = (position - position_at_build).squaredNorm();  // >= +0 or NaN
  m.disp2_bits = std::max(m.disp2_bits, bits_of(d2));
  m.spin_bits = std::max(m.spin_bits, bits_of(spin.x()) & magnitude_mask);
  m.spin_bits = std::max(m.spin_bits, bits_of(spin.y()) & magnitude_mask);
  m.spin_bits = std::max(m.spin_bits, bits_of(spin.z()) & magnitude_mask);
}

// Gravity and the second half kick of velocity Verlet for one particle whose force and torque
// hold everything else: the one body of both loops below.
[[gnu::always_inline]] inline void add_gravity_and_kick_one(Vec3& force, const Vec3& torque,
                                                            Vec3& velocity, Vec3& spin,
                                                            double mass, double inverse_mass,
                                                            double inverse_inertia,
                                                            const Vec3& gravity, double final_kick) {
  force += mass * gravity;
  velocity += final_kick * inverse_mass * force;
  spin += final_kick * inverse_inertia * torque;
}

// Gravity and the second half kick of velocity Verlet (final_kick > 0) for particles
// [begin, end), whose forces and torques hold everything else: one branch-free loop over restrict
// parameters, which GCC vectorises (out of line: inlined, the restrict qualifiers are lost).
[[gnu::noinline]]
void add_gravity_and_kick(Vec3* __restrict force, const Vec3* __restrict torque,
                          Vec3* __restrict velocity, Vec3* __restrict spin,
                          const double* __restrict mass, const double* __restrict inverse_mass,
                          const double* __restrict inverse_inertia, const Vec3 gravity,
                          double final_kick, std::size_t begin, std::size_t end) {
  if (final_kick > 0.0) {
    for (std::size_t i = begin; i < end; ++i)
      add_gravity_and_kick_one(force[i], torque[i], velocity[i], spin[i], mass[i], inverse_mass[i],
                               inverse_inertia[i], gravity, final_kick);
  } else {
    for (std::size_t i = begin; i < end; ++i) force[i] += mass[i] * gravity;
  }
}

// The same, followed at once by the next step's kick and drift (kick_and_drift_one): one sweep
// over the particles instead of two, with the same operations in the same order. Returns the
// range's largest squared displacement since the build (NaN: not finite).
[[gnu::noinline]]
double add_gravity_kick_and_drift(Vec3* __restrict force, const Vec3* __restrict torque,
                                  Vec3* __restrict velocity, Vec3* __restrict spin,
                                  Vec3* __restrict position, const Vec3* __restrict position_at_build,
                                  const double* __restrict mass,
                                  const double* __restrict inverse_mass,
                                  const double* __restrict inverse_inertia, const Vec3 gravity,
                                  double final_kick, double next_dt, std::size_t begin,
                                  std::size_t end) {
  DriftMaxima m;
  for (std::size_t i = begin; i < end; ++i) {
    add_gravity_and_kick_one(force[i], torque[i], velocity[i], spin[i], mass[i], inverse_mass[i],
                             inverse_inertia[i], gravity, final_kick);
    kick_and_drift_one(velocity[i], position[i], spin[i], force[i], torque[i], inverse_mass[i],
                       inverse_inertia[i], position_at_build[i], next_dt, m);
  }
  return m.result();
}

// Pass 2 over particles [begin, end): the reactions pass 1 stored for partners in a higher range
// (pairs with i below the first particle of the partner's pass-1 range, added with i falling, each
// read from the buffer of the range that holds i), walls, then gravity and the final kick.
void gather_pass(const ForceViews& f, std::size_t begin, std::size_t end, WorstOverlap& worst) {
  const std::vector<Wall>& walls = *f.walls;
  int range = 0;  // pass-1 range of particle i
  for (std::size_t i = begin; i < end; ++i) {
    while (i >= f.pair_bounds[range + 1]) ++range;
    const bool stored = f.stored_for[i] != 0;
    if (!stored && f.wall_begin[i] == f.wall_begin[i + 1]) continue;  // nothing to add here
    Vec3 force = f.force[i], torque = f.torque[i];
    if (stored) {
      add_reactions_from_lower_ranges(f, i, range, force, torque);
      f.stored_for[i] = 0;  // clean for the next step
    }
    for (std::uint32_t e = f.wall_begin[i]; e < f.wall_begin[i + 1]; ++e) {
      const std::uint16_t k = f.wall_id[e];
      const WallProximity prox = wall_proximity(walls[k], f.wall_offsets[k], f.x[i]);
      if (!(prox.distance < f.radius[i])) {
        if (f.wall_touching[e]) {
          f.wall_touching[e] = 0;
          f.wall_spring[e].setZero();
        }
        continue;
      }
      const ContactParameters& params = f.table->wall(f.material[i], k);
      const ContactKinematics kin = wall_kinematics(prox, f.radius[i], f.mass[i], params,
                                                    f.velocity[i] - f.wall_velocities[k], f.spin[i]);
      const ContactResult res = evaluate_contact(kin, params, f.wall_spring[e], f.dt);
      f.wall_spring[e] = res.spring;
      f.wall_touching[e] = 1;
      force += res.force_on_i;
      torque += res.torque_on_i;
      worst.offer(kin.geometry.overlap, f.radius[i], i, -1, f.id);
    }
    f.force[i] = force;
    f.torque[i] = torque;
  }
}

// Gravity and the final kick of particles [begin, end) after their gather, and with
// next_drift_dt > 0 the next step's kick and drift of the same particles.
void finish_range(const ForceViews& f, int range, std::size_t begin, std::size_t end) {
  if (!(f.next_drift_dt > 0.0)) {
    add_gravity_and_kick(f.force, f.torque, f.velocity, f.spin, f.mass, f.inverse_mass,
                         f.inverse_inertia, f.gravity, f.final_kick, begin, end);
    return;
  }
  const double start = omp_get_wtime();
  f.next_max_disp2[range] = add_gravity_kick_and_drift(
      f.force, f.torque, f.velocity, f.spin, f.position, f.position_at_build, f.mass,
      f.inverse_mass, f.inverse_inertia, f.gravity, f.final_kick, f.next_drift_dt, begin, end);
  f.drift_busy[range] = omp_get_wtime() - start;
}

// Both passes for thread `thread` of a team of `threads`; called inside a parallel region by every
// thread. Range r goes to thread r mod threads, so a team smaller than planned (nested regions,
// thread limits) still covers every range.
void force_passes(const ForceViews& f, int thread, int threads, WorstOverlap& mine) {
  for (int r = thread; r < f.ranges; r += threads) {
    const double start = omp_get_wtime();
    pair_pass(f, f.pair_bounds[r], f.pair_bounds[r + 1], f.reactions[r].items, mine);
    f.pair_busy[r] = omp_get_wtime() - start;
  }
#pragma omp barrier  // pass 2 reads the partner forces of pairs that other threads own
  for (int r = thread; r < f.ranges; r += threads) {
    const double start = omp_get_wtime();
    gather_pass(f, f.gather_bounds[r], f.gather_bounds[r + 1], mine);
    finish_range(f, r, f.gather_bounds[r], f.gather_bounds[r + 1]);
    f.gather_busy[r] = omp_get_wtime() - start;
  }
}

// First half of velocity Verlet for particles [begin, end): kick, drift; returns the largest
// squared displacement since the lists were built, or NaN if a position or spin is not finite.
// No branch in the loop, and restrict parameters of a function kept out of line (GCC loses
// restrict on inlining and on local pointers), so that it vectorises.
[[gnu::noinline]]
double kick_and_drift_range(Vec3* __restrict velocity, Vec3* __restrict position,
                            Vec3* __restrict spin, const Vec3* __restrict force,
                            const Vec3* __restrict torque, const double* __restrict inverse_mass,
                            const double* __restrict inverse_inertia,
                            const Vec3* __restrict position_at_build, std::size_t begin,
                            std::size_t end, double dt) {
  DriftMaxima m;
  for (std::size_t i = begin; i < end; ++i)
    kick_and_drift_one(velocity[i], position[i], spin[i], force[i], torque[i], inverse_mass[i],
                       inverse_inertia[i], position_at_build[i], dt, m);
  return m.result();
}

double kick_and_drift(Particles& P, const Vec3* position_at_build, std::size_t begin,
                      std::size_t end, double dt) {
  return kick_and_drift_range(P.velocity.data(), P.position.data(), P.angular_velocity.data(),
                              P.force.data(), P.torque.data(), P.inverse_mass.data(),
                              P.inverse_inertia.data(), position_at_build, begin, end, dt);
}

// What a step does after kick and drift, decided from every thread's largest squared displacement
// since the last build (NaN: a position or spin is not finite). A list is valid while no two
// particles can have closed the skin: 2 max|dx| <= skin, and max|dx| + wall travel <= skin.
struct StepDecision {
  bool finite = true;
  bool rebuild = false;
};

StepDecision decide_step(const double* max_disp2_by_thread, int threads, double skin,
                         double wall_displacement, bool rebuild_requested) {
  StepDecision d;
  double max_disp2 = 0.0;
  for (int t = 0; t < threads; ++t) {
    if (std::isnan(max_disp2_by_thread[t])) d.finite = false;
    else max_disp2 = std::max(max_disp2, max_disp2_by_thread[t]);
  }
  const double max_disp = std::sqrt(max_disp2);
  d.rebuild = rebuild_requested || 2.0 * max_disp > skin || max_disp + wall_displacement > skin;
  return d;
}

}  // namespace

ForceViews Simulation::plan_forces(bool update_history, double final_kick, int team,
                                   bool drift_next) {
  const std::size_t n = particles_.size();
  wall_offsets_now_.resize(walls_.size());  // member scratch: no allocation per step
  wall_velocities_now_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    wall_offsets_now_[w] = wall_offset(w);
    wall_velocities_now_[w] = walls_[w].motion.velocity_at(time_);
  }
  ForceViews f = make_views(particles_, lists_);
  f.domain = settings_.domain;
  f.image_shift = f.domain.image_shifts();
  f.table = &table_;
  f.walls = &walls_;
  f.wall_offsets = wall_offsets_now_.data();
  f.wall_velocities = wall_velocities_now_.data();
  f.gravity = settings_.gravity.at(time_);
  f.dt = update_history ? settings_.timestep : 0.0;
  f.final_kick = final_kick;
  f.next_drift_dt = drift_next && final_kick > 0.0 ? settings_.timestep : 0.0;
  f.position = particles_.position.data();
  f.position_at_build = position_at_build_.data();
  next_max_disp2_.assign(team, 0.0);
  drift_busy_now_.assign(team, 0.0);
  f.next_max_disp2 = next_max_disp2_.data();
  f.drift_busy = drift_busy_now_.data();
  pair_bounds_now_.resize(team + 1);
  gather_bounds_now_.resize(team + 1);
  for (int t = 0; t <= team; ++t) {
    pair_bounds_now_[t] = work_split(f.pair_begin, nullptr, n, pair_split_.bound(t, team));
    gather_bounds_now_[t] = work_split(f.reverse_begin, f.wall_begin, n, gather_split_.bound(t, team));
  }
  if (reactions_now_.size() < static_cast<std::size_t>(team)) reactions_now_.resize(team);
  pair_busy_now_.assign(team, 0.0);
  gather_busy_now_.assign(team, 0.0);
  f.ranges = team;
  f.pair_bounds = pair_bounds_now_.data();
  f.gather_bounds = gather_bounds_now_.data();
  f.pair_busy = pair_busy_now_.data();
  f.gather_busy = gather_busy_now_.data();
  f.reactions = reactions_now_.data();
  if (stored_for_.size() != n) stored_for_.assign(n, 0);
  f.stored_for = stored_for_.data();
  return f;
}

void Simulation::finish_forces(double start, double ratio, std::int64_t a, std::int64_t b) {
  pair_split_.record(pair_busy_now_);
  gather_split_.record(gather_busy_now_);
  if (profile_.pair_pass_s.size() < pair_busy_now_.size()) {
    profile_.pair_pass_s.resize(pair_busy_now_.size(), 0.0);
    profile_.gather_pass_s.resize(gather_busy_now_.size(), 0.0);
  }
  // The next step's kick and drift, if done after the gather, count as integration: each
  // range's share leaves its gather time, and the least of them (time every thread spent on
  // it) leaves the force time.
  for (std::size_t t = 0; t < pair_busy_now_.size(); ++t) {
    profile_.pair_pass_s[t] += pair_busy_now_[t];
    profile_.gather_pass_s[t] += gather_busy_now_[t] - drift_busy_now_[t];
  }
  const double drift_s =
      drift_busy_now_.empty() ? 0.0 : *std::ranges::min_element(drift_busy_now_);
  profile_.integrate_s += drift_s;
  profile_.force_s += omp_get_wtime() - start - drift_s;
  check_overlap_guard(ratio, a, b);
}

int Simulation::team_size() const {
  if (particles_.size() < settings_.min_particles_for_threads) return 1;
  return settings_.threads > 0 ? settings_.threads : omp_get_max_threads();
}

void Simulation::compute_forces(bool update_history, double final_kick, bool drift_next) {
  const int team = team_size();
  const ForceViews f = plan_forces(update_history, final_kick, team, drift_next);
  WorstOverlap worst;
  const double start = omp_get_wtime();
#pragma omp parallel num_threads(team)
  {
    WorstOverlap mine;
    force_passes(f, omp_get_thread_num(), omp_get_num_threads(), mine);
#pragma omp critical
    worst.merge(mine);
  }
  adopt_next_drift(f);
  finish_forces(start, worst.ratio, worst.a, worst.b);
}

// After a force region that also did the next step's kick and drift (and before the overlap
// guard, which may throw): the next step must not do them again.
void Simulation::adopt_next_drift(const ForceViews& f) {
  drifted_ahead_ = f.next_drift_dt > 0.0;
  if (drifted_ahead_) std::swap(thread_max_disp2_, next_max_disp2_);
}

bool Simulation::integrate_and_compute_forces(double wall_displacement, bool drift_next) {
  const std::size_t n = particles_.size();
  const double dt = settings_.timestep, skin = settings_.skin;
  const int team = team_size();
  // Kick and drift were done by the previous step's force region, which left each range's
  // largest displacement in thread_max_disp2_.
  const bool drifted = drifted_ahead_;
  drifted_ahead_ = false;
  const ForceViews f = plan_forces(true, 0.5 * dt, team, drift_next);
  if (!drifted) thread_max_disp2_.assign(team, 0.0);
  WorstOverlap worst;
  const double start = omp_get_wtime();
  double forces_start = start;
  bool finite = true, rebuild = false;
#pragma omp parallel num_threads(team)
  {
    const int thread = omp_get_thread_num(), threads = omp_get_num_threads();
    if (!drifted) {
      thread_max_disp2_[thread] =
          kick_and_drift(particles_, position_at_build_.data(), n * thread / threads,
                         n * (thread + 1) / threads, dt);
#pragma omp barrier
    }
    // Every thread reads all threads' displacements and comes to the same decision, so no thread
    // waits at a second barrier for one thread to decide.
    const StepDecision decision =
        decide_step(thread_max_disp2_.data(), static_cast<int>(thread_max_disp2_.size()), skin,
                    wall_displacement, needs_rebuild_);
    if (thread == 0) {
      finite = decision.finite;
      rebuild = decision.rebuild;
      forces_start = omp_get_wtime();
    }
    WorstOverlap mine;
    if (decision.finite && !decision.rebuild) force_passes(f, thread, threads, mine);
#pragma omp critical
    worst.merge(mine);
  }
  profile_.integrate_s += forces_start - start;
  if (!finite) report_non_finite();
  if (rebuild) return false;
  adopt_next_drift(f);
  finish_forces(forces_start, worst.ratio, worst.a, worst.b);
  return true;
}

}  // namespace pb
