#include "studies/spread_study.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "core/fnv1a.hpp"
#include "core/simulation.hpp"
#include "io/hdf5_writer.hpp"
#include "io/snapshot_file.hpp"
#include "io/json_writer.hpp"
#include "io/progress.hpp"
#include "io/version.hpp"
#include "studies/bed_analysis.hpp"
#include "studies/bed_fill.hpp"
#include "studies/format_text.hpp"
#include "studies/spread_checkpoint.hpp"
#include "studies/spread_log.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace pb::studies {

namespace detail {

namespace {
std::mutex log_mutex;
}

void log_line(const CaseRunOptions& o, const std::string& text) {
  if (o.quiet) return;
  std::lock_guard<std::mutex> lock(log_mutex);
  std::fprintf(stderr, "%spowderbed spread: %s\n", o.log_prefix.c_str(), text.c_str());
  std::fflush(stderr);
}


}  // namespace detail

namespace {

using detail::log_line;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---------------------------------------------------------------- particle arrays

struct Arrays {
  std::vector<Vec3> position;
  std::vector<double> radius, mass;
  std::vector<std::int64_t> id;
};

Arrays arrays_of(const Simulation& sim) {
  const Particles& P = sim.particles();
  return {P.position, P.radius, P.mass, P.id};
}

// ---------------------------------------------------------------- result files

using io::SnapshotRecorder;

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

struct StageStats {
  std::int64_t steps = 0;
  double simulated_time = 0.0;
  double wall_time = 0.0;
  double particle_steps = 0.0;
  bool settled = false;
  json to_json() const {
    return {{"steps", steps},
            {"simulated_time_s", simulated_time},
            {"wall_time_s", wall_time},
            {"particle_steps_per_s", wall_time > 0.0 ? particle_steps / wall_time : 0.0}};
  }
};

// Progress reporting of one stage.
class StageClock {
 public:
  StageClock(const Simulation& sim, const CaseRunOptions& o)
      : o_(o), start_(Clock::now()), t0_(sim.time()), s0_(sim.step_count()) {
    next_report_ = o.progress_interval_s;
  }
  void advanced(std::int64_t steps, std::size_t particles) {
    particle_steps_ += static_cast<double>(steps) * static_cast<double>(particles);
  }
  bool report_due() {
    const double wall = seconds_since(start_);
    if (o_.quiet || wall < next_report_) return false;
    next_report_ = wall + o_.progress_interval_s;
    return true;
  }
  double rate() const {
    const double wall = seconds_since(start_);
    return wall > 0.0 ? particle_steps_ / wall : 0.0;
  }
  // Wall time left at this pace when `fraction` of the stage is done, as text.
  std::string eta(double fraction) const {
    return fraction > 0.0 ? io::format_duration(seconds_since(start_) * (1.0 - fraction) / fraction) : "--";
  }
  StageStats finish(const Simulation& sim, bool settled) const {
    StageStats s;
    s.steps = sim.step_count() - s0_;
    s.simulated_time = sim.time() - t0_;
    s.wall_time = seconds_since(start_);
    s.particle_steps = particle_steps_;
    s.settled = settled;
    return s;
  }

 private:
  const CaseRunOptions& o_;
  Clock::time_point start_;
  double t0_;
  std::int64_t s0_;
  double particle_steps_ = 0.0;
  double next_report_;
};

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

struct Crushed {
  std::int64_t id = 0;
  double diameter = 0.0, mass = 0.0, time = 0.0, blade_front = 0.0;
  Vec3 position = Vec3::Zero();
  std::string wall;              // the wall it overlaps most ("" if none)
  std::int64_t partner_id = -1;  // the particle it was crushed against (-1: a wall)
};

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

json sample_json(const PowderSample& s) {
  return {{"particles", s.particles}, {"mass_kg", s.mass}, {"mean_diameter_m", s.mean_diameter}};
}

}  // namespace

json swept_json(const SpreadPoint& p) {
  json out = json::object();
  for (const SweptSetting& s : p.settings) {
    char* end = nullptr;
    const double x = std::strtod(s.value.c_str(), &end);
    const bool number = !s.value.empty() && end == s.value.c_str() + s.value.size();
    out[s.key] = s.value == "~" ? json(nullptr) : number ? json(x) : json(s.value);
  }
  return out;
}

namespace {

json number_or_null(bool valid, double value) { return valid ? json(value) : json(nullptr); }

// The heap samples as parallel arrays: both angles (null where the sample failed a check), the
// fit's angle before the checks, why a sample failed, the crest, the toe and the fitted points.
json heap_series_json(const std::vector<HeapState>& heap, const std::vector<double>& time) {
  json s = {{"time_s", time}};
  for (const char* key : {"blade_front_x_m", "angle_deg", "chord_angle_deg", "unchecked_angle_deg", "verdict",
                          "problem", "mass_kg", "particles", "residual_rms_m", "crest_x_m", "crest_z_m", "toe_x_m",
                          "toe_z_m", "fit_points_x_m", "fit_points_z_m"})
    s[key] = json::array();
  for (const HeapState& h : heap) {
    s["blade_front_x_m"].push_back(h.blade_front);
    s["angle_deg"].push_back(number_or_null(h.angle_valid, h.angle_deg));
    s["chord_angle_deg"].push_back(number_or_null(h.chord_valid, h.chord_angle_deg));
    s["unchecked_angle_deg"].push_back(number_or_null(h.fitted, h.angle_deg));
    s["verdict"].push_back(to_string(h.verdict));
    s["problem"].push_back(h.problem);
    s["mass_kg"].push_back(h.mass);
    s["particles"].push_back(h.particles);
    s["residual_rms_m"].push_back(number_or_null(h.fitted, h.residual_rms));
    s["crest_x_m"].push_back(number_or_null(h.chord_found, h.crest_x));
    s["crest_z_m"].push_back(number_or_null(h.chord_found, h.crest_z));
    s["toe_x_m"].push_back(number_or_null(h.chord_found, h.toe_x));
    s["toe_z_m"].push_back(number_or_null(h.chord_found, h.toe_z));
    s["fit_points_x_m"].push_back(h.point_x);
    s["fit_points_z_m"].push_back(h.point_z);
  }
  return s;
}

// How many samples failed each check.
json rejected_counts(const json& series) {
  json counts = json::object();
  for (HeapVerdict v : {HeapVerdict::too_small, HeapVerdict::no_slope, HeapVerdict::climbs_face,
                        HeapVerdict::rough_fit})
    counts[to_string(v)] = std::count(series["verdict"].begin(), series["verdict"].end(), to_string(v));
  return counts;
}

json heap_json(const json& series, const SteadyHeap& steady, const SpreadAnalysisSettings& a,
               double mean_diameter, double mass_at_deposition_start) {
  const HeapChecks& c = a.heap_checks;
  return {{"series", series},
          {"plateau_found", steady.found},
          {"plateau_reason", steady.reason},
          {"steady_window_x_m", steady.found ? json({steady.x_from, steady.x_to}) : json(nullptr)},
          {"steady_window_samples", steady.found ? json({steady.first, steady.last}) : json(nullptr)},
          {"steady_angle_deg", number_or_null(steady.angle.count > 0, steady.angle.mean)},
          {"steady_angle_std_deg", steady.angle.std},
          {"steady_samples", steady.angle.count},
          {"steady_chord_angle_deg", number_or_null(steady.chord.count > 0, steady.chord.mean)},
          {"steady_chord_angle_std_deg", steady.chord.std},
          {"steady_chord_samples", steady.chord.count},
          {"rejected_samples", rejected_counts(series)},
          {"mass_at_deposition_start_kg", mass_at_deposition_start},
          {"sample_distance_m", a.heap_sample_distance},
          {"window_m", a.heap_window},
          {"min_displacement_m", a.heap_min_displacement},
          {"mean_diameter_m", mean_diameter},
          {"min_particles", c.min_particles},
          {"min_mass_kg", c.min_mass},
          {"max_residual_diameters", c.max_residual_diameters},
          {"face_margin_diameters", c.face_margin_diameters},
          {"plateau_tolerance_deg", a.plateau.tolerance_deg},
          {"plateau_travel_m", a.plateau.travel}};
}

}  // namespace

// ---------------------------------------------------------------- cases

json case_key(const SpreadConfig& study, const SpreadCase& c) {
  return {{"config", study.config_for(c).case_yaml},
          {"blade_speed_m_s", c.blade_speed},
          {"layer_gap_m", c.layer_gap},
          {"seed", c.seed}};
}

json fill_key(const SpreadConfig& study, const SpreadCase& c) {
  return {{"config", study.config_for(c).fill_yaml}, {"layer_gap_m", c.layer_gap}, {"seed", c.seed}};
}

std::string shared_fill_path(const std::string& fill_dir, const SpreadConfig& config, const SpreadCase& c) {
  const std::string name = format_text("gap%.4gum-seed%llu-%s.h5", c.layer_gap * 1e6,
                                  static_cast<unsigned long long>(c.seed),
                                  Fnv1a().add(fill_key(config, c).dump()).hex().c_str());
  return (fs::path(fill_dir) / name).string();
}

std::string case_directory(const std::string& out_dir, const SpreadCase& c) {
  return (fs::path(out_dir) / "cases" / c.name).string();
}

bool case_finished(const SpreadConfig& config, const SpreadCase& c, const std::string& case_dir,
                   std::string* reason) {
  auto no = [&](const std::string& why) {
    if (reason) *reason = why;
    return false;
  };
  const fs::path dir(case_dir);
  if (!fs::exists(dir / "result.json")) return no("no result.json");
  if (!fs::exists(dir / "result.h5")) return no("no result.h5");
  json j;
  try {
    j = io::read_json_file((dir / "result.json").string());
  } catch (const std::exception& e) {
    return no(std::string("unreadable result.json: ") + e.what());
  }
  if (!j.contains("case_key") || j["case_key"] != case_key(config, c))
    return no("result.json was made with a different config");
  return true;
}

json run_spread_case(const SpreadConfig& study, const SpreadCase& c, const std::string& case_dir,
                     const CaseRunOptions& o) {
  const auto case_start = Clock::now();
  const SpreadConfig& cfg = study.config_for(c);
  const SpreadingGeometry g = cfg.geometry_for(c);
  validate_geometry(g);
  const SpreadingLayout layout = build_spreading_layout(g, 1);
  SimulationSettings settings;
  settings.domain = layout.domain;
  settings.timestep = cfg.timestep.timestep;
  settings.skin = cfg.skin;
  settings.max_overlap_fraction = cfg.max_overlap_fraction;
  settings.threads = o.threads;
  Simulation sim({cfg.powder, cfg.wall}, layout.walls, settings);
  const double dt = sim.timestep();
  const double blade_start = layout.blade_front_start;
  auto blade_front = [&] { return blade_start + sim.wall_offset(layout.blade).x(); };
  SnapshotRecorder snaps(cfg.snapshot_interval);
  const char* stage = "fill";

  auto body = [&]() -> json {
    // ---- fill, or the filled bed of an earlier, interrupted run of this case, or the one a case
    //      at another blade speed left in the shared fill folder
    const std::string checkpoint = (fs::path(case_dir) / "checkpoint.h5").string();
    const std::string key = fill_key(study, c).dump();
    const std::string shared = o.fill_dir.empty() ? std::string() : shared_fill_path(o.fill_dir, study, c);
    FillRecord filled_record;
    json fill_reused_from = nullptr;
    if (read_fill_checkpoint(checkpoint, key, sim, filled_record, snaps)) {
      log_line(o, format_text("%s: resuming from the filled bed in %s", c.name.c_str(), checkpoint.c_str()));
      fill_reused_from = checkpoint;
    } else if (!shared.empty() && read_fill_checkpoint(shared, key, sim, filled_record, snaps)) {
      log_line(o, format_text("%s: starting from the shared filled bed %s", c.name.c_str(), shared.c_str()));
      fill_reused_from = shared;
    } else {
      filled_record = fill_stage(sim, cfg, layout, c, o, snaps, blade_front());
      fs::create_directories(case_dir);
      write_fill_checkpoint(checkpoint, sim, key, filled_record, snaps);
      if (!shared.empty()) publish_shared_fill(checkpoint, shared, c, o);
    }
    if (filled_record.git_revision != git_revision())
      log_line(o, format_text("%s: warning: the filled bed was made by revision %s, this build is %s",
                         c.name.c_str(), filled_record.git_revision.c_str(), git_revision()));
    const std::size_t inserted = filled_record.inserted, spill = filled_record.spill;
    const double spill_mass = filled_record.spill_mass;
    StageStats fill_stats;
    fill_stats.steps = filled_record.steps;
    fill_stats.simulated_time = filled_record.simulated_time;
    fill_stats.wall_time = filled_record.wall_time;
    fill_stats.particle_steps = filled_record.particle_steps;
    fill_stats.settled = filled_record.settled;
    const Arrays filled = arrays_of(sim);
    const PowderSample feedstock = analyze_powder(filled.radius, filled.mass);
    // The settled feedstock's level, read in columns two largest diameters wide.
    const double level_column = 2.0 * *std::max_element(cfg.diameters.begin(), cfg.diameters.end());
    // The reservoir: what lies below the blade's path over the accumulation zone.
    const ReservoirRegion reservoir{layout.accumulation_begin, layout.accumulation_end, layout.blade_bottom};
    const PowderSample pocket_before =
        analyze_reservoir(filled.position, filled.radius, filled.mass, reservoir);
    std::size_t spilled = 0;  // fill particles already past the reservoir (on the middle table or beyond)
    for (const Vec3& x : filled.position)
      if (x.x() >= layout.accumulation_end || x.x() < layout.accumulation_begin) ++spilled;
    std::vector<double> start_x(static_cast<std::size_t>(sim.particles().next_id),
                                std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < filled.id.size(); ++i) start_x[filled.id[i]] = filled.position[i].x();

    // ---- spread
    stage = "spread";
    const double speed = c.blade_speed;
    const double travel = layout.blade_front_stop - layout.blade_front_start;
    const double duration = travel / speed;
    const double spread_t0 = sim.time();
    sim.set_wall_velocity(layout.blade, Vec3(speed, 0.0, 0.0), spread_t0 + duration);
    const auto spread_steps = static_cast<std::int64_t>(std::ceil(duration / dt * (1.0 - 1e-12)));
    const std::int64_t sample_every =
        std::max<std::int64_t>(1, std::llround(cfg.analysis.heap_sample_distance / (speed * dt)));
    std::vector<HeapState> heap;
    std::vector<double> heap_time;
    std::vector<Crushed> crushed;
    HeapRegion heap_region;
    heap_region.blade_bottom = layout.blade_bottom;
    heap_region.window = cfg.analysis.heap_window;
    heap_region.min_displacement = cfg.analysis.heap_min_displacement;
    heap_region.mean_diameter = cfg.mean_diameter();
    heap_region.checks = cfg.analysis.heap_checks;
    heap_region.extractor = cfg.analysis.extractor;
    auto sample_heap = [&] {
      const Arrays a = arrays_of(sim);
      std::vector<double> moved(a.id.size());
      for (std::size_t i = 0; i < a.id.size(); ++i) moved[i] = a.position[i].x() - start_x[a.id[i]];
      heap_region.blade_front = blade_front();
      heap.push_back(analyze_heap(a.position, a.radius, a.mass, moved, heap_region));
      heap_time.push_back(sim.time() - spread_t0);
    };
    StageClock clock(sim, o);
    sample_heap();
    snaps.offer(sim, "spread", {{"blade_front_x_m", blade_front()}});
    for (std::int64_t done = 0; done < spread_steps;) {
      const std::int64_t to_sample = sample_every - done % sample_every;
      const std::int64_t n = std::min({spread_steps - done, to_sample, std::int64_t{2000}});
      const std::size_t particles = sim.particles().size();
      run_with_crush(sim, n, cfg.crush, blade_front(), crushed);
      done += n;
      clock.advanced(n, particles);
      if (done % sample_every == 0 || done == spread_steps) sample_heap();
      snaps.offer(sim, "spread", {{"blade_front_x_m", blade_front()}});
      if (clock.report_due())
        log_line(o, format_text("%s: spread t = %.4g s of %.4g s (%.0f %%), blade at x = %.4g m, "
                           "%.3g particle-steps/s, ETA %s",
                           c.name.c_str(), sim.time() - spread_t0, duration,
                           100.0 * static_cast<double>(done) / static_cast<double>(spread_steps),
                           blade_front(), clock.rate(),
                           clock.eta(static_cast<double>(done) / static_cast<double>(spread_steps)).c_str()));
    }
    const StageStats spread_stats = clock.finish(sim, true);

    // ---- relax
    stage = "relax";
    const StageStats relax_stats = settle_stage(sim, cfg.relax_rest, "relax", c, o, snaps, blade_front());
    if (!relax_stats.settled)
      log_line(o, format_text("%s: warning: the bed did not come to rest within %.3g s after the blade stopped",
                         c.name.c_str(), cfg.relax_rest.max_time));

    // ---- analysis
    const auto analysis_start = Clock::now();
    const Arrays fin = arrays_of(sim);
    BedRegion bed_region;
    bed_region.x_begin = layout.deposition_begin;
    bed_region.x_end = layout.deposition_end;
    bed_region.y_min = layout.domain.min.y();
    bed_region.y_max = layout.domain.max.y();
    bed_region.plate_height = layout.build_plate_height;
    bed_region.sub_regions = cfg.analysis.sub_regions;
    bed_region.bulk_density = cfg.powder.density;
    bed_region.surface_cell = cfg.analysis.surface_cell;
    const BedProfile bed = analyze_bed(fin.position, fin.radius, fin.mass, bed_region);
    const PowderSample pocket_after = analyze_reservoir(fin.position, fin.radius, fin.mass, reservoir);
    const PowderSample remaining = analyze_powder(fin.radius, fin.mass);
    const SteadyHeap steady = steady_heap(heap, cfg.analysis.plateau);
    // The heap when the blade leaves the reservoir (the last sample with the front inside it).
    double heap_mass_accumulated = 0.0;
    for (const HeapState& h : heap)
      if (h.blade_front <= layout.accumulation_end) heap_mass_accumulated = h.mass;

    json slices = json::array();
    json rd = json::array(), lt = json::array(), md = json::array(), np = json::array(),
         centres = json::array();
    for (const BedSlice& s : bed.slices) {
      slices.push_back({{"x_begin_m", s.x_begin},
                        {"x_end_m", s.x_end},
                        {"particles", s.particles},
                        {"mass_kg", s.mass},
                        {"relative_density", s.relative_density},
                        {"layer_thickness_m", s.layer_thickness},
                        {"coverage", s.coverage},
                        {"surface_particles", s.surface_particles},
                        {"mean_diameter_m", s.mean_diameter}});
      rd.push_back(s.relative_density);
      lt.push_back(s.layer_thickness);
      md.push_back(s.mean_diameter);
      np.push_back(s.particles);
      centres.push_back(0.5 * (s.x_begin + s.x_end));
    }
    const json series = heap_series_json(heap, heap_time);
    const double analysis_wall = seconds_since(analysis_start);
    // The steps this run made, over its wall time: a reused fill ran elsewhere.
    const double total_particle_steps = (fill_reused_from.is_null() ? fill_stats.particle_steps : 0.0) +
                                        spread_stats.particle_steps + relax_stats.particle_steps;

    json result;
    result["case"] = c.name;
    result["group"] = c.group;
    result["blade_speed_m_s"] = c.blade_speed;
    result["layer_gap_m"] = c.layer_gap;
    result["seed"] = c.seed;
    result["case_key"] = case_key(study, c);
    result["point"] = study.points.at(c.point).label;
    result["variant"] = study.points.at(c.point).variant;
    result["swept"] = swept_json(study.points.at(c.point));
    result["sweep_keys"] = study.points.at(c.point).keys;
    result["powderbed_version"] = version();
    result["git_revision"] = git_revision();
    result["command_line"] = command_line();
    result["written_at"] = utc_time_now();
    result["config_file"] = cfg.file;
    result["calibration"] = cfg.calibration_source;
    result["config"] = cfg.resolved_yaml;
    result["timestep_s"] = dt;
    result["timestep_rayleigh_fraction"] = cfg.timestep.fraction;
    result["timestep_warning"] = cfg.timestep.warning;
    result["threads"] = o.threads > 0 ? o.threads : omp_get_max_threads();
    result["layout"] = {{"accumulation_x_m", {layout.accumulation_begin, layout.accumulation_end}},
                        {"deposition_x_m", {layout.deposition_begin, layout.deposition_end}},
                        {"table_height_m", layout.table_height},
                        {"feedstock", cfg.geometry.reservoir == FeedstockReading::heap ? "heap" : "pocket"},
                        {"feed_floor_m", layout.feed_floor},
                        {"blade_bottom_m", layout.blade_bottom},
                        {"build_plate_height_m", layout.build_plate_height},
                        {"blade_front_start_x_m", layout.blade_front_start},
                        {"blade_front_stop_x_m", layout.blade_front_stop},
                        {"width_y_m", layout.width_y}};
    double crushed_mass = 0.0;
    for (const Crushed& k : crushed) crushed_mass += k.mass;
    // Mass balance of the feedstock (the particles after the fill): reservoir + bed + the rest
    // still in the domain (on the tables, in the heap) + crushed + left the domain.
    result["particles"] = {{"inserted", inserted},
                           {"spill_removed", spill},
                           {"spill_removed_mass_kg", spill_mass},
                           {"after_fill", filled.id.size()},
                           {"after_fill_outside_reservoir_x", spilled},
                           {"final", fin.id.size()},
                           {"crushed", crushed.size()},
                           {"left_domain", filled.id.size() - fin.id.size() - crushed.size()},
                           {"left_domain_mass_kg", feedstock.mass - remaining.mass - crushed_mass},
                           {"elsewhere_mass_kg", remaining.mass - bed.mass - pocket_after.mass}};
    json crushed_json = json::array();
    for (const Crushed& k : crushed) {
      crushed_json.push_back({{"id", k.id},
                              {"diameter_m", k.diameter},
                              {"time_s", k.time},
                              {"position_m", {k.position.x(), k.position.y(), k.position.z()}},
                              {"blade_front_x_m", k.blade_front},
                              {"wall", k.wall},
                              {"partner_id", k.partner_id}});
    }
    result["crushed"] = {{"count", crushed.size()}, {"mass_kg", crushed_mass}, {"particles", crushed_json}};
    json fill_json = fill_stats.to_json();
    fill_json["settled"] = fill_stats.settled;
    json relax_json = relax_stats.to_json();
    relax_json["settled"] = relax_stats.settled;
    json spread_json = spread_stats.to_json();
    spread_json["blade_travel_m"] = travel;
    spread_json["duration_s"] = duration;
    result["stages"] = {{"fill", fill_json},
                        {"spread", spread_json},
                        {"relax", relax_json},
                        {"analysis_wall_time_s", analysis_wall}};
    result["bed"] = {{"sub_regions", slices},
                     {"x_centre_m", centres},
                     {"relative_density", rd},
                     {"layer_thickness_m", lt},
                     {"mean_diameter_m", md},
                     {"particles", np},
                     {"total_particles", bed.particles},
                     {"total_mass_kg", bed.mass},
                     {"surface_cell_m", bed.surface_cell}};
    result["reservoir"] = {
        {"feedstock", sample_json(feedstock)},
        {"pocket_before", sample_json(pocket_before)},
        {"pocket_after", sample_json(pocket_after)},
        {"mass_fraction", feedstock.mass > 0.0 ? pocket_after.mass / feedstock.mass : 0.0},
        {"pocket_mass_fraction", pocket_before.mass > 0.0 ? pocket_after.mass / pocket_before.mass : 0.0},
        {"mean_diameter_before_m", feedstock.mean_diameter},
        {"feedstock_level_m", surface_level(filled.position, filled.radius, layout.accumulation_begin,
                                            layout.accumulation_end, level_column, layout.feed_floor)},
        {"feed_floor_m", layout.feed_floor},
        {"mean_diameter_after_m", pocket_after.mean_diameter}};
    result["heap"] = heap_json(series, steady, cfg.analysis, cfg.mean_diameter(), heap_mass_accumulated);
    result["fill_reused_from"] = fill_reused_from;
    result["fill_git_revision"] = filled_record.git_revision;  // differs from git_revision if reused from another build
    result["state_file"] = "result.h5";
    result["snapshots"] = snaps.snapshots().size();

    // ---- write: the state file first, the JSON (the mark of a finished case) last
    fs::create_directories(case_dir);
    io::ParticleState final_state = io::capture_state(sim, cfg.resolved_yaml, {c.seed});
    write_case_h5((fs::path(case_dir) / "result.h5").string(), sim, final_state, snaps, c);
    const double wall = seconds_since(case_start);
    result["wall_time_s"] = wall;
    result["particle_steps_per_s"] = wall > 0.0 ? total_particle_steps / wall : 0.0;
    io::write_json_file((fs::path(case_dir) / "result.json").string(), result);
    if (!o.keep_checkpoint) {
      std::error_code ignored;
      fs::remove(checkpoint, ignored);
      fs::remove(checkpoint + ".tmp", ignored);
    }
    return result;
  };

  try {
    return body();
  } catch (const BlowUpError& e) {
    // Keep the state for inspection and name the wall involved.
    std::string where;
    const Particles& P = sim.particles();
    for (std::size_t i = 0; i < P.size(); ++i) {
      if (P.id[i] != e.particle_a) continue;
      const Vec3 x = P.position[i];
      where = format_text(" (particle %lld: d = %.3g um at x = %.4g, z = %.4g um",
                     static_cast<long long>(e.particle_a), 2e6 * P.radius[i], 1e6 * x.x(), 1e6 * x.z());
      if (e.particle_b < 0) {
        const std::string wall = deepest_wall(sim, x, P.radius[i]);
        if (!wall.empty()) where += ", wall '" + wall + "'";
      }
      where += format_text("; blade front at x = %.4g um, stage %s)", 1e6 * blade_front(), stage);
    }
    try {
      fs::create_directories(case_dir);
      io::write_particle_state((fs::path(case_dir) / "blowup.h5").string(),
                               io::capture_state(sim, cfg.resolved_yaml, {c.seed}));
      where += "; state in " + (fs::path(case_dir) / "blowup.h5").string();
    } catch (const std::exception&) {
    }
    throw BlowUpError(e.what() + where, e.particle_a, e.particle_b, e.step, e.time);
  }
}

}  // namespace pb::studies
