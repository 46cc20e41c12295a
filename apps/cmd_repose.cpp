// powderbed repose FILE.yaml --out DIR: the angle-of-repose experiment by the cloud method.
// The config is read and validated before DIR is created, so bad input writes nothing.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/cli_options.hpp"
#include "apps/experiment_command.hpp"
#include "apps/machine_load.hpp"
#include "apps/command_log.hpp"
#include "apps/calibration_commands.hpp"
#include "calibration/config.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/progress.hpp"
#include "io/version.hpp"

namespace fs = std::filesystem;

namespace pb::app {
namespace {

using ReposeOptions = ExperimentOptions;

nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json make_summary(const ReposeOptions& o, const calibration::ReposeConfig& c,
                            const calibration::ReposeResult& r) {
  nlohmann::json j;
  j["experiment"] = "repose";
  j["config_file"] = o.config;
  j["overrides"] = o.overrides;
  j["angle_deg"] = r.angle_deg;
  j["angle_reading"] = c.setup.angle_reading == calibration::ReposeSetup::AngleReading::height ? "height" : "five_point";
  j["angle_per_direction_deg"] = nlohmann::json::array();
  for (double a : r.angle_per_direction_deg) j["angle_per_direction_deg"].push_back(number_or_null(a));
  j["angle_spread_deg"] = r.spread_deg;
  j["angle_valid"] = r.angle_valid;
  j["height_angle_deg"] = r.height_angle_deg;
  j["apex_height_m"] = r.apex_height;
  j["base_diameter_m"] = c.setup.base_diameter;
  j["particles"] = r.particles;
  j["particles_inserted"] = r.particles_inserted;
  j["cloud_height_m"] = r.cloud_height;
  j["settled"] = r.settled;
  j["settle_time_s"] = r.settle_time;
  j["simulated_time_s"] = r.simulated_time;
  j["final_kinetic_energy_per_particle_J"] = r.final_kinetic_energy_per_particle;
  j["steps"] = r.steps;
  j["timestep_s"] = r.timestep;
  j["wall_time_s"] = r.wall_time;
  j["particle_steps"] = r.particle_steps;
  j["particle_steps_per_s"] = r.wall_time > 0.0 ? r.particle_steps / r.wall_time : 0.0;
  j["threads"] = omp_get_max_threads();
  j["seed"] = r.seed;
  j["warnings"] = r.warnings;
  nlohmann::json dirs = nlohmann::json::array();
  for (const auto& d : r.extraction.directions) {
    nlohmann::json e;
    e["azimuth_deg"] = d.azimuth_deg;
    e["valid"] = d.valid;
    if (!d.valid) e["problem"] = d.problem;
    e["angle_deg"] = d.angle_deg;
    e["residual_rms_m"] = d.residual_rms;
    e["slope_from_m"] = d.rho_top;
    e["slope_to_m"] = d.rho_toe;
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : d.points) pts.push_back({p.rho, p.height});
    e["points_rho_z_m"] = pts;
    dirs.push_back(e);
  }
  j["directions"] = dirs;
  j["powderbed_version"] = version();
  j["git_revision"] = git_revision();
  j["state_file"] = "final.h5";
  j["config"] = c.resolved_yaml;
  j["command_line"] = command_line();
  j["written_at"] = utc_time_now();
  return j;
}

void run(const ReposeOptions& o) {
  const calibration::ReposeConfig c = calibration::load_repose_config(o.config, io::command_line_assignments(o.overrides));
  open_experiment_output(o);
  const std::size_t count = calibration::repose_particle_count(c.powder, c.setup);
  if (!o.quiet)
    std::fprintf(stderr, "powderbed: repose: %zu particles over a %.4g mm base, seed %llu, %d thread(s)\n", count,
                 c.setup.base_diameter * 1e3, static_cast<unsigned long long>(c.seed), omp_get_max_threads());
  // The settling stops at rest, at the latest after max_time: the total is an upper bound.
  io::Progress progress("powderbed repose", c.setup.settle.max_time, 0.0, o.quiet, o.progress_interval);
  progress.set_upper_bound();
  std::int64_t last_step = 0;
  const auto on_progress = [&](const Simulation& sim, double t, double ke) {
    const std::int64_t steps = std::max<std::int64_t>(0, sim.step_count() - last_step);
    last_step = sim.step_count();
    char extra[96];
    std::snprintf(extra, sizeof extra, ", %zu particles, KE %.3g J/particle", sim.particles().size(), ke);
    progress.update(t, static_cast<double>(steps) * static_cast<double>(sim.particles().size()), extra);
  };
  const calibration::ReposeResult r = calibration::run_repose(c.powder, c.setup, c.seed, on_progress);
  progress.finish();
  for (const auto& w : r.warnings) std::fprintf(stderr, "powderbed: warning: %s\n", w.c_str());
  const fs::path out(o.out);
  io::write_particle_state((out / "final.h5").string(), io::capture_state(*r.final_state, c.resolved_yaml, {c.seed}));
  io::write_json_file((out / "summary.json").string(), make_summary(o, c, r));
  std::printf("powderbed repose: %s\n", o.config.c_str());
  std::printf("  angle      %.2f deg (spread %.2f; per direction", r.angle_deg, r.spread_deg);
  for (double a : r.angle_per_direction_deg) std::printf(" %.2f", a);
  std::printf("), height angle %.2f deg\n", r.height_angle_deg);
  std::printf("  pile       %zu of %zu particles on a %.4g mm base, apex %.4g um\n", r.particles, r.particles_inserted,
              c.setup.base_diameter * 1e3, r.apex_height * 1e6);
  std::printf("  settled    %s after %.4g s simulated, %.3g s wall\n", r.settled ? "yes" : "NO", r.settle_time, r.wall_time);
  std::printf("  results    %s, %s\n", (out / "final.h5").string().c_str(), (out / "summary.json").string().c_str());
}

}  // namespace

void add_repose_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  CLI::App* cmd = app.add_subcommand("repose", "Angle of repose by the cloud method; write DIR/summary.json, DIR/final.h5");
  add_experiment_options(cmd, *o, "Repose", "data/paper/repose.yaml");
  cmd->callback([o] { run(*o); });
}

}  // namespace pb::app
