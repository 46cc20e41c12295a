#include "studies/spread_study.hpp"

#include <hdf5.h>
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

#ifdef POWDERBED_WITH_MPI
#include <mpi.h>
#endif

#include "core/simulation.hpp"
#include "io/hdf5_handle.hpp"
#include "io/hdf5_writer.hpp"
#include "io/json_writer.hpp"
#include "io/version.hpp"
#include "studies/bed_analysis.hpp"
#include "studies/bed_fill.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace pb::studies {

namespace {

std::mutex log_mutex;

void log_line(const CaseRunOptions& o, const std::string& text) {
  if (o.quiet) return;
  std::lock_guard<std::mutex> lock(log_mutex);
  std::fprintf(stderr, "%spowderbed spread: %s\n", o.log_prefix.c_str(), text.c_str());
  std::fflush(stderr);
}

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  return buffer;
}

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

// ---------------------------------------------------------------- snapshots

struct Snapshot {
  double time = 0.0;
  std::int64_t step = 0;
  std::string stage;
  double blade_front = 0.0;
  io::ParticleState state;  // sorted by id; config and seeds left empty
};

class SnapshotRecorder {
 public:
  explicit SnapshotRecorder(double interval) : interval_(interval) {}
  void offer(const Simulation& sim, const std::string& stage, double blade_front) {
    if (!(interval_ > 0.0)) return;
    const double t = sim.time();
    if (t + 0.5 * sim.timestep() < next_) return;
    Snapshot s;
    s.time = t;
    s.step = sim.step_count();
    s.stage = stage;
    s.blade_front = blade_front;
    s.state = io::capture_state(sim, "", {});
    snapshots_.push_back(std::move(s));
    next_ = (std::floor(t / interval_ + 1e-9) + 1.0) * interval_;
  }
  const std::vector<Snapshot>& snapshots() const { return snapshots_; }

 private:
  double interval_;
  double next_ = 0.0;
  std::vector<Snapshot> snapshots_;
};

// ---------------------------------------------------------------- HDF5 result

using io::detail::h5_check;
using io::detail::H5Handle;

void h5_array(hid_t group, const char* name, hid_t type, const void* data, hsize_t rows, hsize_t columns) {
  const hsize_t dims[2] = {rows, columns};
  H5Handle space(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr), H5Sclose, "create a dataspace");
  H5Handle set(H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
               std::string("create dataset ") + name);
  if (rows > 0)
    h5_check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write ") + name);
}

void h5_vectors(hid_t group, const char* name, const std::vector<Vec3>& v) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& x : v) flat.insert(flat.end(), {x[0], x[1], x[2]});
  h5_array(group, name, H5T_NATIVE_DOUBLE, flat.data(), v.size(), 3);
}

void h5_attribute(hid_t object, const char* name, hid_t type, const void* value) {
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
  H5Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  h5_check(H5Awrite(attr, type, value), std::string("write attribute ") + name);
}

void h5_double(hid_t object, const char* name, double v) {
  h5_attribute(object, name, H5T_NATIVE_DOUBLE, &v);
}

void h5_string(hid_t object, const char* name, const std::string& text) {
  H5Handle type(io::detail::h5_string_type(), H5Tclose, "create a string type");
  const char* data = text.c_str();
  h5_attribute(object, name, type, &data);
}

// The final state in io's particle-state layout (read_particle_state reads it), plus
// /snapshots/NNNNNN groups and the case's parameters as root attributes.
void write_case_h5(const std::string& path, const io::ParticleState& final_state,
                   const std::vector<Snapshot>& snapshots, const SpreadCase& c, double interval) {
  const std::string partial = path + ".partial";
  try {
    io::write_particle_state(partial, final_state);
    io::detail::h5_silence_errors();
    {
      H5Handle file(H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "open " + partial);
      h5_string(file, "case", c.name);
      h5_double(file, "blade_speed_m_s", c.blade_speed);
      h5_double(file, "layer_gap_m", c.layer_gap);
      H5Handle group(H5Gcreate2(file, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                     "create group /snapshots");
      h5_double(group, "interval_s", interval);
      for (std::size_t k = 0; k < snapshots.size(); ++k) {
        const Snapshot& s = snapshots[k];
        char name[32];
        std::snprintf(name, sizeof name, "%06zu", k);
        H5Handle g(H5Gcreate2(group, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   std::string("create group /snapshots/") + name);
        h5_vectors(g, "position", s.state.position);
        h5_vectors(g, "velocity", s.state.velocity);
        h5_array(g, "diameter", H5T_NATIVE_DOUBLE, s.state.diameter.data(), s.state.size(), 1);
        h5_array(g, "id", H5T_NATIVE_INT64, s.state.id.data(), s.state.size(), 1);
        h5_double(g, "time_s", s.time);
        h5_attribute(g, "step", H5T_NATIVE_INT64, &s.step);
        h5_string(g, "stage", s.stage);
        h5_double(g, "blade_front_x_m", s.blade_front);
      }
      h5_check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + partial);
    }
    fs::rename(partial, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw;
  }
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
        snaps.offer(sim, stage, blade_front);
        if (clock.report_due())
          log_line(o,
                   format("%s: %s t = %.4g s (%.0f %% of at most %.3g s), "
                          "KE/particle %.3g J, %.3g particle-steps/s",
                          c.name.c_str(), stage, sim.time() - t0, 100.0 * (sim.time() - t0) / rest.max_time,
                          rest.max_time, s.kinetic_energy_per_particle, clock.rate()));
      });
  return clock.finish(sim, r.settled);
}

struct Crushed {
  std::int64_t id = 0;
  double diameter = 0.0, mass = 0.0, time = 0.0, blade_front = 0.0;
  Vec3 position = Vec3::Zero();
  std::string wall;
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
      if (!crush.remove || e.particle_b >= 0 || crushed.size() >= crush.max_particles) throw;
      Particles& P = sim.particles();
      std::size_t i = 0;
      while (i < P.size() && P.id[i] != e.particle_a) ++i;
      if (i == P.size()) throw;
      Crushed c;
      c.id = P.id[i];
      c.diameter = 2.0 * P.radius[i];
      c.mass = P.mass[i];
      c.time = sim.time();
      c.position = P.position[i];
      c.blade_front = blade_front;
      c.wall = deepest_wall(sim, P.position[i], P.radius[i]);
      crushed.push_back(c);
      P.position[i].z() = sim.settings().domain.max.z() + 1.0;  // outside: removed at the rebuild
      P.velocity[i].setZero();
      P.angular_velocity[i].setZero();
      sim.request_rebuild();
    }
  }
}

json sample_json(const PowderSample& s) {
  return {{"particles", s.particles}, {"mass_kg", s.mass}, {"mean_diameter_m", s.mean_diameter}};
}

}  // namespace

// ---------------------------------------------------------------- cases

json case_key(const SpreadConfig& config, const SpreadCase& c) {
  return {{"config", config.case_yaml},
          {"blade_speed_m_s", c.blade_speed},
          {"layer_gap_m", c.layer_gap},
          {"seed", c.seed}};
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

json run_spread_case(const SpreadConfig& cfg, const SpreadCase& c, const std::string& case_dir,
                     const CaseRunOptions& o) {
  const auto case_start = Clock::now();
  if (o.threads > 0) omp_set_num_threads(o.threads);
  const SpreadingGeometry g = cfg.geometry_for(c);
  validate_geometry(g);
  const SpreadingLayout layout = build_spreading_layout(g, 1);
  SimulationSettings settings;
  settings.domain = layout.domain;
  settings.timestep = cfg.timestep.timestep;
  settings.skin = cfg.skin;
  settings.max_overlap_fraction = cfg.max_overlap_fraction;
  Simulation sim({cfg.powder, cfg.wall}, layout.walls, settings);
  const double dt = sim.timestep();
  const double blade_start = layout.blade_front_start;
  auto blade_front = [&] { return blade_start + sim.wall_offset(layout.blade).x(); };
  SnapshotRecorder snaps(cfg.snapshot_interval);
  const char* stage = "fill";

  auto body = [&]() -> json {
    // ---- fill
    FillSettings fill;
    fill.count = cfg.particles;
    fill.seed = c.seed;
    fill.diameters = cfg.diameters;
    fill.number_fractions = cfg.number_fractions;
    fill.material = 0;
    fill.cloud_packing = cfg.cloud_packing;
    insert_fill_cloud(sim, layout, fill);
    const std::size_t inserted = sim.particles().size();
    sim.prepare();
    const StageStats fill_stats = settle_stage(sim, cfg.fill_rest, "fill", c, o, snaps, blade_front());
    if (!fill_stats.settled)
      log_line(o, format("%s: warning: the fill did not come to rest within %.3g s", c.name.c_str(),
                         cfg.fill_rest.max_time));
    // Powder that slumped off the pile over the tables (or into the deposition pocket) is not
    // feedstock of the reservoir: it is removed so that the bed holds only spread powder.
    std::size_t spill = 0;
    double spill_mass = 0.0;
    if (cfg.remove_spill) {
      Particles& P = sim.particles();
      for (std::size_t i = 0; i < P.size(); ++i) {
        const double x = P.position[i].x();
        if (x >= layout.accumulation_begin && x < layout.accumulation_end) continue;
        ++spill;
        spill_mass += P.mass[i];
        P.position[i].z() = layout.domain.max.z() + 1.0;  // outside: dropped by the rebuild
      }
      if (spill > 0) sim.prepare();
    }
    const Arrays filled = arrays_of(sim);
    const PowderSample feedstock = analyze_powder(filled.radius, filled.mass);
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
    snaps.offer(sim, "spread", blade_front());
    for (std::int64_t done = 0; done < spread_steps;) {
      const std::int64_t to_sample = sample_every - done % sample_every;
      const std::int64_t n = std::min({spread_steps - done, to_sample, std::int64_t{2000}});
      const std::size_t particles = sim.particles().size();
      run_with_crush(sim, n, cfg.crush, blade_front(), crushed);
      done += n;
      clock.advanced(n, particles);
      if (done % sample_every == 0 || done == spread_steps) sample_heap();
      snaps.offer(sim, "spread", blade_front());
      if (clock.report_due())
        log_line(o, format("%s: spread t = %.4g s of %.4g s (%.0f %%), blade at x = %.4g m, "
                           "%.3g particle-steps/s",
                           c.name.c_str(), sim.time() - spread_t0, duration,
                           100.0 * static_cast<double>(done) / static_cast<double>(spread_steps),
                           blade_front(), clock.rate()));
    }
    const StageStats spread_stats = clock.finish(sim, true);

    // ---- relax
    stage = "relax";
    const StageStats relax_stats = settle_stage(sim, cfg.relax_rest, "relax", c, o, snaps, blade_front());
    if (!relax_stats.settled)
      log_line(o, format("%s: warning: the bed did not come to rest within %.3g s after the blade stopped",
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
    const double steady_from =
        layout.accumulation_begin + cfg.analysis.steady_from_fraction * g.accumulation_length;
    const double steady_to =
        layout.accumulation_begin + cfg.analysis.steady_to_fraction * g.accumulation_length;
    const MeanStd steady = steady_angle(heap, steady_from, steady_to);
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
    json series = {{"time_s", heap_time},
                   {"blade_front_x_m", json::array()},
                   {"angle_deg", json::array()},
                   {"mass_kg", json::array()},
                   {"particles", json::array()},
                   {"residual_rms_m", json::array()},
                   {"fit_points_x_m", json::array()},
                   {"fit_points_z_m", json::array()}};
    for (const HeapState& h : heap) {
      series["blade_front_x_m"].push_back(h.blade_front);
      series["angle_deg"].push_back(h.angle_valid ? json(h.angle_deg) : json(nullptr));
      series["mass_kg"].push_back(h.mass);
      series["particles"].push_back(h.particles);
      series["residual_rms_m"].push_back(h.angle_valid ? json(h.residual_rms) : json(nullptr));
      series["fit_points_x_m"].push_back(h.point_x);
      series["fit_points_z_m"].push_back(h.point_z);
    }
    const double analysis_wall = seconds_since(analysis_start);
    const double total_particle_steps =
        fill_stats.particle_steps + spread_stats.particle_steps + relax_stats.particle_steps;

    json result;
    result["case"] = c.name;
    result["group"] = c.group;
    result["blade_speed_m_s"] = c.blade_speed;
    result["layer_gap_m"] = c.layer_gap;
    result["seed"] = c.seed;
    result["case_key"] = case_key(cfg, c);
    result["powderbed_version"] = version();
    result["git_revision"] = git_revision();
    result["config_file"] = cfg.file;
    result["calibration"] = cfg.calibration_source;
    result["config"] = cfg.resolved_yaml;
    result["timestep_s"] = dt;
    result["timestep_rayleigh_fraction"] = cfg.timestep.fraction;
    result["timestep_warning"] = cfg.timestep.warning;
    result["threads"] = omp_get_max_threads();
    result["layout"] = {{"accumulation_x_m", {layout.accumulation_begin, layout.accumulation_end}},
                        {"deposition_x_m", {layout.deposition_begin, layout.deposition_end}},
                        {"table_height_m", layout.table_height},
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
                              {"wall", k.wall}});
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
        {"mean_diameter_after_m", pocket_after.mean_diameter}};
    result["heap"] = {{"series", series},
                      {"steady_window_x_m", {steady_from, steady_to}},
                      {"steady_angle_deg", steady.count > 0 ? json(steady.mean) : json(nullptr)},
                      {"steady_angle_std_deg", steady.std},
                      {"steady_samples", steady.count},
                      {"mass_at_deposition_start_kg", heap_mass_accumulated},
                      {"sample_distance_m", cfg.analysis.heap_sample_distance},
                      {"window_m", cfg.analysis.heap_window},
                      {"min_displacement_m", cfg.analysis.heap_min_displacement}};
    result["state_file"] = "result.h5";
    result["snapshots"] = snaps.snapshots().size();

    // ---- write: the state file first, the JSON (the mark of a finished case) last
    fs::create_directories(case_dir);
    io::ParticleState final_state = io::capture_state(sim, cfg.resolved_yaml, {c.seed});
    write_case_h5((fs::path(case_dir) / "result.h5").string(), final_state, snaps.snapshots(), c,
                  cfg.snapshot_interval);
    const double wall = seconds_since(case_start);
    result["wall_time_s"] = wall;
    result["particle_steps_per_s"] = wall > 0.0 ? total_particle_steps / wall : 0.0;
    io::write_json_file((fs::path(case_dir) / "result.json").string(), result);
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
      where = format(" (particle %lld: d = %.3g um at x = %.4g, z = %.4g um",
                     static_cast<long long>(e.particle_a), 2e6 * P.radius[i], 1e6 * x.x(), 1e6 * x.z());
      if (e.particle_b < 0) {
        const std::string wall = deepest_wall(sim, x, P.radius[i]);
        if (!wall.empty()) where += ", wall '" + wall + "'";
      }
      where += format("; blade front at x = %.4g um, stage %s)", 1e6 * blade_front(), stage);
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

// ---------------------------------------------------------------- aggregation

namespace {

json mean_std_json(const std::vector<double>& v) {
  const MeanStd m = mean_std(v);
  return {{"mean", m.count ? json(m.mean) : json(nullptr)}, {"std", m.std}, {"n", m.count}};
}

// Per-sub-region mean and std over the results; `skip_empty` leaves out seeds whose sub-region
// holds no particle (the mean diameter is undefined there; density and thickness are 0).
json per_slice(const std::vector<const json*>& results, const char* key, bool skip_empty, int slices) {
  json mean = json::array(), std = json::array(), n = json::array();
  for (int k = 0; k < slices; ++k) {
    std::vector<double> v;
    for (const json* r : results) {
      const json& bed = (*r)["bed"];
      if (!bed.contains(key) || bed[key].size() <= static_cast<std::size_t>(k)) continue;
      if (skip_empty && bed["particles"][k].get<std::size_t>() == 0) continue;
      v.push_back(bed[key][k].get<double>());
    }
    const MeanStd m = mean_std(v);
    mean.push_back(m.count ? m.mean : 0.0);
    std.push_back(m.std);
    n.push_back(m.count);
  }
  return {{"mean", mean}, {"std", std}, {"n", n}};
}

}  // namespace

json aggregate_spread(const SpreadConfig& cfg, const std::vector<json>& results) {
  json cases = json::array();
  for (double u : cfg.blade_speeds)
    for (double gap : cfg.layer_gaps) {
      std::vector<const json*> mine;
      json seeds = json::array(), missing = json::array(), walls = json::array();
      for (std::uint64_t s : cfg.seeds) {
        const json* found = nullptr;
        for (const json& r : results)
          if (r.value("blade_speed_m_s", -1.0) == u && r.value("layer_gap_m", -1.0) == gap &&
              r.value("seed", std::uint64_t{0}) == s && r.contains("bed"))
            found = &r;
        if (found) {
          mine.push_back(found);
          seeds.push_back(s);
          walls.push_back((*found)["wall_time_s"]);
        } else {
          missing.push_back(s);
        }
      }
      std::vector<double> mass_fraction, d_before, d_after, angle, heap_mass, wall;
      for (const json* r : mine) {
        mass_fraction.push_back((*r)["reservoir"]["mass_fraction"].get<double>());
        d_before.push_back((*r)["reservoir"]["mean_diameter_before_m"].get<double>());
        d_after.push_back((*r)["reservoir"]["mean_diameter_after_m"].get<double>());
        if (!(*r)["heap"]["steady_angle_deg"].is_null())
          angle.push_back((*r)["heap"]["steady_angle_deg"].get<double>());
        heap_mass.push_back((*r)["heap"]["mass_at_deposition_start_kg"].get<double>());
        wall.push_back((*r)["wall_time_s"].get<double>());
      }
      json centres = json::array();
      const double begin =
          cfg.geometry.accumulation_start + cfg.geometry.accumulation_length + cfg.geometry.zone_gap;
      const double dx = cfg.geometry.deposition_length / cfg.analysis.sub_regions;
      for (int k = 0; k < cfg.analysis.sub_regions; ++k) centres.push_back(begin + (k + 0.5) * dx);
      const MeanStd before = mean_std(d_before), after = mean_std(d_after);
      json entry;
      entry["name"] = group_name(u, gap);
      entry["blade_speed_m_s"] = u;
      entry["layer_gap_m"] = gap;
      entry["seeds"] = seeds;
      entry["missing_seeds"] = missing;
      entry["sub_region_x_centre_m"] = centres;
      entry["relative_density"] = per_slice(mine, "relative_density", false, cfg.analysis.sub_regions);
      entry["layer_thickness_m"] = per_slice(mine, "layer_thickness_m", false, cfg.analysis.sub_regions);
      entry["mean_diameter_m"] = per_slice(mine, "mean_diameter_m", true, cfg.analysis.sub_regions);
      entry["reservoir_mass_fraction"] = mean_std_json(mass_fraction);
      entry["reservoir_mean_diameter_m"] = {{"before", before.count ? json(before.mean) : json(nullptr)},
                                            {"after", after.count ? json(after.mean) : json(nullptr)},
                                            {"before_std", before.std},
                                            {"after_std", after.std}};
      entry["dynamic_repose_deg"] = mean_std_json(angle);
      entry["heap_mass_at_deposition_start_kg"] = mean_std_json(heap_mass);
      entry["wall_time_s"] = std::accumulate(wall.begin(), wall.end(), 0.0);
      entry["wall_time_s_per_seed"] = walls;
      cases.push_back(entry);
    }
  return cases;
}

json write_spread_summary(const SpreadConfig& cfg, const std::string& out_dir) {
  std::vector<json> results;
  for (const SpreadCase& c : cfg.cases()) {
    const std::string dir = case_directory(out_dir, c);
    if (!case_finished(cfg, c, dir)) continue;
    results.push_back(io::read_json_file((fs::path(dir) / "result.json").string()));
  }
  json summary;
  summary["study"] = "spreading";
  summary["config_file"] = cfg.file;
  summary["calibration"] = cfg.calibration_source;
  summary["calibration_parameters"] = cfg.calibration_keys;
  summary["powderbed_version"] = version();
  summary["git_revision"] = git_revision();
  summary["config"] = cfg.resolved_yaml;
  summary["statistics"] = "mean and sample standard deviation (n - 1) over the seeds found";
  summary["cases"] = aggregate_spread(cfg, results);
  io::write_json_file((fs::path(out_dir) / "summary.json").string(), summary);
  return summary;
}

// ---------------------------------------------------------------- the sweep

std::vector<SpreadCase> schedule_order(const SpreadConfig& cfg) {
  std::vector<SpreadCase> cases = cfg.cases();
  std::stable_sort(cases.begin(), cases.end(), [](const SpreadCase& a, const SpreadCase& b) {
    if (a.blade_speed != b.blade_speed) return a.blade_speed < b.blade_speed;  // slow = long first
    return false;
  });
  return cases;
}

std::vector<int> assign_ranks(const SpreadConfig& cfg, const std::vector<SpreadCase>& ordered, int ranks) {
  // Cost ~ fill + travel time of the blade; the fill is taken as a fixed 0.02 s.
  const double travel = cfg.geometry.deposition_length + cfg.geometry.zone_gap +
                        cfg.geometry.accumulation_length + cfg.geometry.blade_start_clearance +
                        cfg.geometry.blade_overrun;
  std::vector<double> load(std::max(1, ranks), 0.0);
  std::vector<int> out;
  for (const SpreadCase& c : ordered) {
    const int r = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += 0.02 + travel / c.blade_speed;
    out.push_back(r);
  }
  return out;
}

SweepOutcome run_spread_sweep(const SpreadConfig& cfg, const SweepOptions& so) {
  SweepOutcome out;
#ifdef POWDERBED_WITH_MPI
  // Under mpirun (or another launcher) the ranks share the cases; a plain start runs alone.
  static const bool launched =
      std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
  if (launched) {
    int ready = 0;
    MPI_Initialized(&ready);
    if (!ready) {
      int provided = 0;
      MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      std::atexit([] {
        int finalized = 0;
        MPI_Finalized(&finalized);
        if (!finalized) MPI_Finalize();
      });
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &out.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &out.ranks);
  }
#endif
  CaseRunOptions base;
  base.quiet = so.quiet;
  base.progress_interval_s = so.progress_interval_s;
  if (out.ranks > 1) base.log_prefix = "[rank " + std::to_string(out.rank) + "] ";

  const std::vector<SpreadCase> ordered = schedule_order(cfg);
  const std::vector<int> rank_of = assign_ranks(cfg, ordered, out.ranks);
  out.cases = ordered.size();
  std::vector<SpreadCase> pending;
  for (std::size_t k = 0; k < ordered.size(); ++k) {
    if (rank_of[k] != out.rank) continue;
    const SpreadCase& c = ordered[k];
    std::string why;
    if (case_finished(cfg, c, case_directory(so.out_dir, c), &why)) {
      ++out.skipped;
      log_line(base, format("skip %s (finished)", c.name.c_str()));
      continue;
    }
    if (why.find("different config") != std::string::npos)
      log_line(base, format("rerun %s: %s", c.name.c_str(), why.c_str()));
    pending.push_back(c);
  }

  const int threads = so.threads > 0 ? so.threads : omp_get_max_threads();
  const int jobs =
      std::max(1, std::min<int>(so.jobs > 0 ? so.jobs : threads, static_cast<int>(pending.size())));
  const int per_case = std::max(1, threads / jobs);
  std::atomic<std::size_t> next{0};
  std::mutex failures_mutex;
  std::atomic<std::size_t> started{0};
  auto worker = [&] {
    CaseRunOptions o = base;
    o.threads = per_case;
    omp_set_num_threads(per_case);
    for (std::size_t k = next++; k < pending.size(); k = next++) {
      const SpreadCase& c = pending[k];
      const std::size_t index = ++started;
      log_line(o, format("start %s (%zu of %zu here) on %d thread(s)", c.name.c_str(), index, pending.size(),
                         per_case));
      try {
        const json r = run_spread_case(cfg, c, case_directory(so.out_dir, c), o);
        const json& angle = r["heap"]["steady_angle_deg"];
        log_line(o, format("done %s in %.1f s wall: steady angle %s deg, reservoir mass fraction %.3f, "
                           "%zu particles in the bed, %zu crushed",
                           c.name.c_str(), r["wall_time_s"].get<double>(),
                           angle.is_null() ? "n/a" : format("%.1f", angle.get<double>()).c_str(),
                           r["reservoir"]["mass_fraction"].get<double>(),
                           r["bed"]["total_particles"].get<std::size_t>(),
                           r["crushed"]["count"].get<std::size_t>()));
      } catch (const std::exception& e) {
        log_line(o, format("FAILED %s: %s", c.name.c_str(), e.what()));
        std::lock_guard<std::mutex> lock(failures_mutex);
        out.failures.push_back(c.name + ": " + e.what());
      }
    }
  };
  if (!pending.empty()) {
    log_line(base, format("%zu case(s) to run, %d at a time with %d thread(s) each", pending.size(), jobs,
                          per_case));
    if (jobs == 1) {
      worker();
    } else {
      std::vector<std::thread> pool;
      for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
      for (auto& t : pool) t.join();
    }
  }
  out.ran = pending.size() - out.failures.size();
  std::sort(out.failures.begin(), out.failures.end());
  out.failed = out.failures.size();

#ifdef POWDERBED_WITH_MPI
  if (out.ranks > 1) MPI_Barrier(MPI_COMM_WORLD);
#endif
  if (out.rank == 0) {
    fs::create_directories(so.out_dir);
    out.summary = write_spread_summary(cfg, so.out_dir);
  }
#ifdef POWDERBED_WITH_MPI
  // Every rank learns how many cases failed anywhere, so all exit alike.
  if (out.ranks > 1) {
    long local_failed = static_cast<long>(out.failures.size()), total_failed = 0;
    MPI_Allreduce(&local_failed, &total_failed, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
    out.failed = static_cast<std::size_t>(total_failed);
    long counts[2] = {static_cast<long>(out.ran), static_cast<long>(out.skipped)}, totals[2] = {0, 0};
    MPI_Allreduce(counts, totals, 2, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
    out.ran = static_cast<std::size_t>(totals[0]);
    out.skipped = static_cast<std::size_t>(totals[1]);
  }
#endif
  return out;
}

}  // namespace pb::studies
