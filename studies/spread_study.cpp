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
#include "studies/case_json.hpp"
#include "studies/case_stages.hpp"
#include "studies/spread_checkpoint.hpp"
#include "studies/spread_log.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace pb::studies {

// The stages' parts (studies/case_stages.hpp), in this file only.
using namespace detail;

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

namespace {

// The world a case runs in: its point's config, the layout, the simulation and its snapshots.
struct CaseWorld {
  const SpreadConfig& cfg;
  SpreadingLayout layout;
  Simulation sim;
  io::SnapshotRecorder snaps;
  const char* stage = "fill";  // for the blow-up's message

  double blade_front() const { return layout.blade_front_start + sim.wall_offset(layout.blade).x(); }
};

// The reservoir: what lies below the blade's path over the accumulation zone.
ReservoirRegion reservoir_of(const SpreadingLayout& l) {
  return {l.accumulation_begin, l.accumulation_end, l.blade_bottom};
}

SimulationSettings case_settings(const SpreadConfig& cfg, const SpreadingLayout& layout, int threads) {
  SimulationSettings settings;
  settings.domain = layout.domain;
  settings.timestep = cfg.timestep.timestep;
  settings.skin = cfg.skin;
  settings.max_overlap_fraction = cfg.max_overlap_fraction;
  settings.threads = threads;
  return settings;
}

// The filled bed the spread starts from, and what was measured on it.
struct FilledBed {
  FillRecord record;
  json reused_from = nullptr;  // the checkpoint it came from, null if this run filled it
  StageStats stats;
  Arrays arrays;
  PowderSample feedstock, pocket_before;
  std::size_t spilled = 0;     // fill particles already past the reservoir (on the middle table or beyond)
  std::vector<double> start_x;  // by particle id
  double level = 0.0;          // the settled feedstock's level
};

// Fills the bed, or takes the filled bed of an earlier, interrupted run of this case, or the one
// a case at another blade speed left in the shared fill folder.
FilledBed fill_or_reuse(CaseWorld& w, const SpreadConfig& study, const SpreadCase& c, const std::string& case_dir,
                        const CaseRunOptions& o) {
  FilledBed f;
  const std::string checkpoint = (fs::path(case_dir) / "checkpoint.h5").string();
  const std::string key = fill_key(study, c).dump();
  const std::string shared = o.fill_dir.empty() ? std::string() : shared_fill_path(o.fill_dir, study, c);
  if (read_fill_checkpoint(checkpoint, key, w.sim, f.record, w.snaps)) {
    log_line(o, format_text("%s: resuming from the filled bed in %s", c.name.c_str(), checkpoint.c_str()));
    f.reused_from = checkpoint;
  } else if (!shared.empty() && read_fill_checkpoint(shared, key, w.sim, f.record, w.snaps)) {
    log_line(o, format_text("%s: starting from the shared filled bed %s", c.name.c_str(), shared.c_str()));
    f.reused_from = shared;
  } else {
    f.record = fill_stage(w.sim, w.cfg, w.layout, c, o, w.snaps, w.blade_front());
    fs::create_directories(case_dir);
    write_fill_checkpoint(checkpoint, w.sim, key, f.record, w.snaps);
    if (!shared.empty()) publish_shared_fill(checkpoint, shared, c, o);
  }
  if (f.record.git_revision != git_revision())
    log_line(o, format_text("%s: warning: the filled bed was made by revision %s, this build is %s", c.name.c_str(),
                            f.record.git_revision.c_str(), git_revision()));
  f.stats.steps = f.record.steps;
  f.stats.simulated_time = f.record.simulated_time;
  f.stats.wall_time = f.record.wall_time;
  f.stats.particle_steps = f.record.particle_steps;
  f.stats.settled = f.record.settled;
  const SpreadingLayout& l = w.layout;
  f.arrays = arrays_of(w.sim);
  f.feedstock = analyze_powder(f.arrays.radius, f.arrays.mass);
  const ReservoirRegion reservoir = reservoir_of(l);
  f.pocket_before = analyze_reservoir(f.arrays.position, f.arrays.radius, f.arrays.mass, reservoir);
  for (const Vec3& x : f.arrays.position)
    if (x.x() >= l.accumulation_end || x.x() < l.accumulation_begin) ++f.spilled;
  f.start_x.assign(static_cast<std::size_t>(w.sim.particles().next_id), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < f.arrays.id.size(); ++i) f.start_x[f.arrays.id[i]] = f.arrays.position[i].x();
  // The level is read in columns two largest diameters wide.
  const double level_column = 2.0 * *std::max_element(w.cfg.diameters.begin(), w.cfg.diameters.end());
  f.level = surface_level(f.arrays.position, f.arrays.radius, l.accumulation_begin, l.accumulation_end, level_column,
                          l.feed_floor);
  return f;
}

// The blade's pass: its stage statistics, the heap sampled ahead of it, the particles crushed.
struct SpreadPass {
  StageStats stats;
  std::vector<HeapState> heap;
  std::vector<double> heap_time;  // since the blade started
  std::vector<Crushed> crushed;
  double travel = 0.0, duration = 0.0;
};

HeapRegion heap_region_of(const SpreadConfig& cfg, const SpreadingLayout& layout) {
  HeapRegion r;
  r.blade_bottom = layout.blade_bottom;
  r.window = cfg.analysis.heap_window;
  r.min_displacement = cfg.analysis.heap_min_displacement;
  r.mean_diameter = cfg.mean_diameter();
  r.checks = cfg.analysis.heap_checks;
  r.extractor = cfg.analysis.extractor;
  return r;
}

SpreadPass spread_pass(CaseWorld& w, const SpreadCase& c, const CaseRunOptions& o, const std::vector<double>& start_x) {
  SpreadPass p;
  Simulation& sim = w.sim;
  const double speed = c.blade_speed;
  p.travel = w.layout.blade_front_stop - w.layout.blade_front_start;
  p.duration = p.travel / speed;
  const double dt = sim.timestep();
  const double t0 = sim.time();
  sim.set_wall_velocity(w.layout.blade, Vec3(speed, 0.0, 0.0), t0 + p.duration);
  const auto steps = static_cast<std::int64_t>(std::ceil(p.duration / dt * (1.0 - 1e-12)));
  const std::int64_t sample_every =
      std::max<std::int64_t>(1, std::llround(w.cfg.analysis.heap_sample_distance / (speed * dt)));
  HeapRegion region = heap_region_of(w.cfg, w.layout);
  auto sample_heap = [&] {
    const Arrays a = arrays_of(sim);
    std::vector<double> moved(a.id.size());
    for (std::size_t i = 0; i < a.id.size(); ++i) moved[i] = a.position[i].x() - start_x[a.id[i]];
    region.blade_front = w.blade_front();
    p.heap.push_back(analyze_heap(a.position, a.radius, a.mass, moved, region));
    p.heap_time.push_back(sim.time() - t0);
  };
  StageClock clock(sim, o);
  sample_heap();
  w.snaps.offer(sim, "spread", {{"blade_front_x_m", w.blade_front()}});
  for (std::int64_t done = 0; done < steps;) {
    const std::int64_t n = std::min({steps - done, sample_every - done % sample_every, std::int64_t{2000}});
    const std::size_t particles = sim.particles().size();
    run_with_crush(sim, n, w.cfg.crush, w.blade_front(), p.crushed);
    done += n;
    clock.advanced(n, particles);
    if (done % sample_every == 0 || done == steps) sample_heap();
    w.snaps.offer(sim, "spread", {{"blade_front_x_m", w.blade_front()}});
    const double fraction = static_cast<double>(done) / static_cast<double>(steps);
    if (clock.report_due())
      log_line(o, format_text("%s: spread t = %.4g s of %.4g s (%.0f %%), blade at x = %.4g m, "
                              "%.3g particle-steps/s, ETA %s",
                              c.name.c_str(), sim.time() - t0, p.duration, 100.0 * fraction, w.blade_front(),
                              clock.rate(), clock.eta(fraction).c_str()));
  }
  p.stats = clock.finish(sim, true);
  return p;
}

StageStats relax_stage(CaseWorld& w, const SpreadCase& c, const CaseRunOptions& o) {
  const StageStats s = settle_stage(w.sim, w.cfg.relax_rest, "relax", c, o, w.snaps, w.blade_front());
  if (!s.settled)
    log_line(o, format_text("%s: warning: the bed did not come to rest within %.3g s after the blade stopped",
                            c.name.c_str(), w.cfg.relax_rest.max_time));
  return s;
}

// The spread layer, the reservoir and the heap after the relax.
struct CaseAnalysis {
  Arrays final_arrays;
  BedProfile bed;
  PowderSample pocket_after, remaining;
  SteadyHeap steady;
  double heap_mass_accumulated = 0.0;  // when the blade leaves the reservoir
  double wall_time = 0.0;
};

CaseAnalysis analyse(const CaseWorld& w, const SpreadPass& pass) {
  const auto start = Clock::now();
  const SpreadingLayout& l = w.layout;
  CaseAnalysis a;
  a.final_arrays = arrays_of(w.sim);
  const Arrays& fin = a.final_arrays;
  BedRegion region;
  region.x_begin = l.deposition_begin;
  region.x_end = l.deposition_end;
  region.y_min = l.domain.min.y();
  region.y_max = l.domain.max.y();
  region.plate_height = l.build_plate_height;
  region.sub_regions = w.cfg.analysis.sub_regions;
  region.bulk_density = w.cfg.powder.density;
  region.surface_cell = w.cfg.analysis.surface_cell;
  a.bed = analyze_bed(fin.position, fin.radius, fin.mass, region);
  const ReservoirRegion reservoir = reservoir_of(l);
  a.pocket_after = analyze_reservoir(fin.position, fin.radius, fin.mass, reservoir);
  a.remaining = analyze_powder(fin.radius, fin.mass);
  a.steady = steady_heap(pass.heap, w.cfg.analysis.plateau);
  for (const HeapState& h : pass.heap)  // the last sample with the front inside the reservoir
    if (h.blade_front <= l.accumulation_end) a.heap_mass_accumulated = h.mass;
  a.wall_time = seconds_since(start);
  return a;
}





// Mass balance of the feedstock (the particles after the fill): reservoir + bed + the rest still
// in the domain (on the tables, in the heap) + crushed + left the domain.
json particles_json(const FilledBed& f, const SpreadPass& p, const CaseAnalysis& a) {
  const std::size_t after_fill = f.arrays.id.size(), final_count = a.final_arrays.id.size();
  return {{"inserted", f.record.inserted},
          {"spill_removed", f.record.spill},
          {"spill_removed_mass_kg", f.record.spill_mass},
          {"after_fill", after_fill},
          {"after_fill_outside_reservoir_x", f.spilled},
          {"final", final_count},
          {"crushed", p.crushed.size()},
          {"left_domain", after_fill - final_count - p.crushed.size()},
          {"left_domain_mass_kg", f.feedstock.mass - a.remaining.mass - crushed_mass(p.crushed)},
          {"elsewhere_mass_kg", a.remaining.mass - a.bed.mass - a.pocket_after.mass}};
}

json stages_json(const FilledBed& f, const SpreadPass& p, const StageStats& relax, double analysis_wall) {
  json fill = f.stats.to_json();
  fill["settled"] = f.stats.settled;
  json relax_json = relax.to_json();
  relax_json["settled"] = relax.settled;
  json spread = p.stats.to_json();
  spread["blade_travel_m"] = p.travel;
  spread["duration_s"] = p.duration;
  return {{"fill", fill}, {"spread", spread}, {"relax", relax_json}, {"analysis_wall_time_s", analysis_wall}};
}

json reservoir_json(const FilledBed& f, const CaseAnalysis& a, const SpreadingLayout& l) {
  return {{"feedstock", sample_json(f.feedstock)},
          {"pocket_before", sample_json(f.pocket_before)},
          {"pocket_after", sample_json(a.pocket_after)},
          {"mass_fraction", f.feedstock.mass > 0.0 ? a.pocket_after.mass / f.feedstock.mass : 0.0},
          {"pocket_mass_fraction", f.pocket_before.mass > 0.0 ? a.pocket_after.mass / f.pocket_before.mass : 0.0},
          {"mean_diameter_before_m", f.feedstock.mean_diameter},
          {"feedstock_level_m", f.level},
          {"feed_floor_m", l.feed_floor},
          {"mean_diameter_after_m", a.pocket_after.mean_diameter}};
}

// The case, its point and the build and config that made it.
json case_header_json(const SpreadConfig& study, const SpreadCase& c, const SpreadConfig& cfg, double dt,
                      int threads) {
  const SpreadPoint& point = study.points.at(c.point);
  json r;
  r["case"] = c.name;
  r["group"] = c.group;
  r["blade_speed_m_s"] = c.blade_speed;
  r["layer_gap_m"] = c.layer_gap;
  r["seed"] = c.seed;
  r["case_key"] = case_key(study, c);
  r["point"] = point.label;
  r["variant"] = point.variant;
  r["swept"] = swept_json(point);
  r["sweep_keys"] = point.keys;
  r["powderbed_version"] = version();
  r["git_revision"] = git_revision();
  r["command_line"] = command_line();
  r["written_at"] = utc_time_now();
  r["config_file"] = cfg.file;
  r["calibration"] = cfg.calibration_source;
  r["config"] = cfg.resolved_yaml;
  r["timestep_s"] = dt;
  r["timestep_rayleigh_fraction"] = cfg.timestep.fraction;
  r["timestep_warning"] = cfg.timestep.warning;
  r["threads"] = threads;
  return r;
}

// The blow-up's message with the particle, the wall it was pressed into, the blade and the stage,
// and the state kept in DIR/blowup.h5 for inspection.
std::string blowup_forensics(const CaseWorld& w, const BlowUpError& e, const SpreadCase& c,
                             const std::string& case_dir) {
  std::string where;
  const Particles& P = w.sim.particles();
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.id[i] != e.particle_a) continue;
    const Vec3 x = P.position[i];
    where = format_text(" (particle %lld: d = %.3g um at x = %.4g, z = %.4g um", static_cast<long long>(e.particle_a),
                        2e6 * P.radius[i], 1e6 * x.x(), 1e6 * x.z());
    if (e.particle_b < 0) {
      const std::string wall = deepest_wall(w.sim, x, P.radius[i]);
      if (!wall.empty()) where += ", wall '" + wall + "'";
    }
    where += format_text("; blade front at x = %.4g um, stage %s)", 1e6 * w.blade_front(), w.stage);
  }
  try {
    fs::create_directories(case_dir);
    io::write_particle_state((fs::path(case_dir) / "blowup.h5").string(),
                             io::capture_state(w.sim, w.cfg.resolved_yaml, {c.seed}));
    where += "; state in " + (fs::path(case_dir) / "blowup.h5").string();
  } catch (const std::exception&) {
  }
  return where;
}

}  // namespace

json run_spread_case(const SpreadConfig& study, const SpreadCase& c, const std::string& case_dir,
                     const CaseRunOptions& o) {
  const auto case_start = Clock::now();
  const SpreadConfig& cfg = study.config_for(c);
  const SpreadingGeometry g = cfg.geometry_for(c);
  validate_geometry(g);
  const SpreadingLayout layout = build_spreading_layout(g, 1);
  CaseWorld w{cfg, layout, Simulation({cfg.powder, cfg.wall}, layout.walls, case_settings(cfg, layout, o.threads)),
              io::SnapshotRecorder(cfg.snapshot_interval)};
  try {
    const FilledBed filled = fill_or_reuse(w, study, c, case_dir, o);
    w.stage = "spread";
    const SpreadPass pass = spread_pass(w, c, o, filled.start_x);
    w.stage = "relax";
    const StageStats relax = relax_stage(w, c, o);
    const CaseAnalysis analysis = analyse(w, pass);
    const double dt = w.sim.timestep();
    json result = case_header_json(study, c, cfg, dt, o.threads > 0 ? o.threads : omp_get_max_threads());
    result["layout"] = layout_json(cfg, layout);
    result["particles"] = particles_json(filled, pass, analysis);
    result["crushed"] = crushed_json(pass.crushed);
    result["stages"] = stages_json(filled, pass, relax, analysis.wall_time);
    result["bed"] = bed_json(analysis.bed);
    result["reservoir"] = reservoir_json(filled, analysis, layout);
    result["heap"] = heap_json(heap_series_json(pass.heap, pass.heap_time), analysis.steady, cfg.analysis,
                               cfg.mean_diameter(), analysis.heap_mass_accumulated);
    result["fill_reused_from"] = filled.reused_from;
    result["fill_git_revision"] = filled.record.git_revision;  // differs from git_revision if reused from another build
    result["state_file"] = "result.h5";
    result["snapshots"] = w.snaps.snapshots().size();

    // The state file first, the JSON (the mark of a finished case) last. The steps this run
    // made over its wall time: a reused fill ran elsewhere.
    fs::create_directories(case_dir);
    const io::ParticleState final_state = io::capture_state(w.sim, cfg.resolved_yaml, {c.seed});
    write_case_h5((fs::path(case_dir) / "result.h5").string(), w.sim, final_state, w.snaps, c);
    const double particle_steps = (filled.reused_from.is_null() ? filled.stats.particle_steps : 0.0) +
                                  pass.stats.particle_steps + relax.particle_steps;
    const double wall = seconds_since(case_start);
    result["wall_time_s"] = wall;
    result["particle_steps_per_s"] = wall > 0.0 ? particle_steps / wall : 0.0;
    io::write_json_file((fs::path(case_dir) / "result.json").string(), result);
    if (!o.keep_checkpoint) {
      const std::string checkpoint = (fs::path(case_dir) / "checkpoint.h5").string();
      std::error_code ignored;
      fs::remove(checkpoint, ignored);
      fs::remove(checkpoint + ".tmp", ignored);
    }
    return result;
  } catch (const BlowUpError& e) {
    throw BlowUpError(e.what() + blowup_forensics(w, e, c, case_dir), e.particle_a, e.particle_b, e.step, e.time);
  }
}

}  // namespace pb::studies
