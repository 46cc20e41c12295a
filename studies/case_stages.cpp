#include "studies/case_stages.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/version.hpp"
#include "studies/bed_fill.hpp"
#include "studies/spread_log.hpp"

namespace fs = std::filesystem;

namespace pb::studies::detail {

using io::SnapshotRecorder;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---------------------------------------------------------------- particle arrays


Arrays arrays_of(const Simulation& sim) {
  const Particles& P = sim.particles();
  return {P.position, P.radius, P.mass, P.id};
}

// ---------------------------------------------------------------- result files


// The final state, the snapshots and the case's parameters (io/snapshot_file.hpp), and the XDMF
// description beside them.
void write_case_h5(const std::string& path, const Simulation& sim, const io::ParticleState& final_state,
                   const SnapshotRecorder& snaps, const SpreadCase& c) {
  io::ResultAttributes attributes;
  attributes.strings = {{"case", c.name}};
  attributes.numbers = {{"blade_speed_m_s", c.blade_speed}, {"layer_gap_m", c.layer_gap}};
  io::write_result_files(path, sim, final_state, snaps, attributes);
}

// ---------------------------------------------------------------- stages



StageStats settle_stage(Simulation& sim, const RestCriterion& rest, const char* stage, const SpreadCase& c,
                        const CaseRunOptions& o, SnapshotRecorder& snaps, double blade_front) {
  StageClock clock(sim, o);
  std::int64_t last_step = sim.step_count();
  const double t0 = sim.time();
  const SettleResult r =
      settle(sim, rest.energy_per_particle, rest.window, rest.max_time, [&](const SettleResult& s) {
        clock.advanced(sim.step_count() - last_step, sim.particles().size());
        last_step = sim.step_count();
        snaps.offer(sim, stage, {{"blade_front_x_m", blade_front}});
        if (clock.report_due())
          log_line(o,
                   format_text("%s: %s t = %.4g s (%.0f %% of at most %.3g s), "
                          "KE/particle %.3g J, %.3g particle-steps/s, ETA at most %s",
                          c.name.c_str(), stage, sim.time() - t0, 100.0 * (sim.time() - t0) / rest.max_time,
                          rest.max_time, s.kinetic_energy_per_particle, clock.rate(),
                          clock.eta((sim.time() - t0) / rest.max_time).c_str()));
      });
  return clock.finish(sim, r.settled);
}


// The wall a particle overlaps most (empty if none).
std::string deepest_wall(const Simulation& sim, const Vec3& x, double radius) {
  double worst = 0.0;
  std::string name;
  for (std::size_t w = 0; w < sim.walls().size(); ++w) {
    const double overlap = radius - wall_proximity(sim.walls()[w], sim.wall_offset(w), x).distance;
    if (overlap > worst) {
      worst = overlap;
      name = sim.walls()[w].name;
    }
  }
  return name;
}

// Runs `steps` steps; a particle whose overlap with a wall reaches the limit is removed (moved
// out of the domain, dropped at the next list rebuild) and logged, if the settings allow.
void run_with_crush(Simulation& sim, std::int64_t steps, const CrushSettings& crush, double blade_front,
                    std::vector<Crushed>& crushed) {
  const std::int64_t target = sim.step_count() + steps;
  while (sim.step_count() < target) {
    try {
      sim.run(target - sim.step_count());
    } catch (const BlowUpError& e) {
      if (!crush.remove || crushed.size() >= crush.max_particles) throw;
      // A wall overlap names one particle. A pair overlap this deep while the rigid blade moves is
      // a particle pressed through a neighbour against the blade or a table (the far table's top
      // under the blade's edge): the smaller of the two goes, as a wedged one against a wall does.
      Particles& P = sim.particles();
      auto index_of = [&P](std::int64_t id) {
        std::size_t k = 0;
        while (k < P.size() && P.id[k] != id) ++k;
        return k;
      };
      std::size_t i = index_of(e.particle_a);
      if (i == P.size()) throw;
      std::int64_t partner = -1;
      if (e.particle_b >= 0) {
        std::size_t j = index_of(e.particle_b);
        if (j == P.size()) throw;
        if (P.radius[j] < P.radius[i]) std::swap(i, j);
        partner = P.id[j];
      }
      Crushed c;
      c.id = P.id[i];
      c.diameter = 2.0 * P.radius[i];
      c.mass = P.mass[i];
      c.time = sim.time();
      c.position = P.position[i];  // already drifted by run() for the next step (v dt, ~nm)
      c.blade_front = blade_front;
      c.wall = deepest_wall(sim, P.position[i], P.radius[i]);
      c.partner_id = partner;
      crushed.push_back(c);
      P.position[i].z() = sim.settings().domain.max.z() + 1.0;  // outside: removed at the rebuild
      P.velocity[i].setZero();
      P.angular_velocity[i].setZero();
      sim.request_rebuild();
    }
  }
}

// The fill: the seeded cloud above the reservoir, settled until at rest, then the spill removed.
FillRecord fill_stage(Simulation& sim, const SpreadConfig& cfg, const SpreadingLayout& layout, const SpreadCase& c,
                      const CaseRunOptions& o, SnapshotRecorder& snaps, double blade_front) {
  FillSettings fill;
  fill.count = cfg.particles;
  fill.seed = c.seed;
  fill.diameters = cfg.diameters;
  fill.number_fractions = cfg.number_fractions;
  fill.material = 0;
  fill.cloud_packing = cfg.cloud_packing;
  insert_fill_cloud(sim, layout, fill);
  FillRecord r;
  r.git_revision = git_revision();
  r.inserted = sim.particles().size();
  sim.prepare();
  const StageStats stats = settle_stage(sim, cfg.fill_rest, "fill", c, o, snaps, blade_front);
  if (!stats.settled)
    log_line(o, format_text("%s: warning: the fill did not come to rest within %.3g s", c.name.c_str(),
                       cfg.fill_rest.max_time));
  r.steps = stats.steps;
  r.simulated_time = stats.simulated_time;
  r.wall_time = stats.wall_time;
  r.particle_steps = stats.particle_steps;
  r.settled = stats.settled;
  // Powder that slumped off the pile over the tables (or into the deposition pocket) is not
  // feedstock of the reservoir: it is removed so that the bed holds only spread powder.
  if (cfg.remove_spill) {
    Particles& P = sim.particles();
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double x = P.position[i].x();
      if (x >= layout.accumulation_begin && x < layout.accumulation_end) continue;
      ++r.spill;
      r.spill_mass += P.mass[i];
      P.position[i].z() = layout.domain.max.z() + 1.0;  // outside: dropped by the rebuild
    }
    if (r.spill > 0) sim.prepare();
  }
  return r;
}

// Copies a case's fill checkpoint to the shared fill folder: to a temporary name of this case,
// then renamed, so a reader never sees half a file and two cases publishing at once do not mix.
// Sharing only saves time, so a failure is logged and the case goes on.
void publish_shared_fill(const std::string& checkpoint, const std::string& shared, const SpreadCase& c,
                         const CaseRunOptions& o) {
  const std::string temporary = shared + "." + c.name + ".tmp";
  std::error_code error;
  fs::create_directories(fs::path(shared).parent_path(), error);
  if (!error) fs::copy_file(checkpoint, temporary, fs::copy_options::overwrite_existing, error);
  if (!error) fs::rename(temporary, shared, error);
  if (error) {
    fs::remove(temporary, error);
    log_line(o, format_text("%s: warning: could not share the filled bed as %s", c.name.c_str(), shared.c_str()));
  }
}

}  // namespace pb::studies::detail
