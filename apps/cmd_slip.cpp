// powderbed slip FILE.yaml --out DIR: the slipping-angle experiment (thin layer, tilted gravity).
// The config is read and validated before DIR is created, so bad input writes nothing.
#include <omp.h>

#include <chrono>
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
#include "io/version.hpp"

namespace fs = std::filesystem;

namespace pb::app {
namespace {

using SlipOptions = ExperimentOptions;

// The ramp's samples as columns (one array per quantity).
nlohmann::json history_columns(const std::vector<calibration::SlipSample>& h) {
  nlohmann::json t = nlohmann::json::array(), a = t, m = t, v = t, w = t, f = t;
  for (const auto& s : h) {
    t.push_back(s.time);
    a.push_back(s.angle_deg);
    m.push_back(s.median_displacement);
    v.push_back(s.mean_velocity);
    w.push_back(s.median_velocity);
    f.push_back(s.moved_fraction);
  }
  return {{"time_s", t}, {"angle_deg", a}, {"median_displacement_m", m}, {"mean_velocity_m_per_s", v},
          {"median_velocity_m_per_s", w}, {"moved_fraction", f}};
}

nlohmann::json make_summary(const SlipOptions& o, const calibration::SlipConfig& c, const calibration::SlipResult& r) {
  nlohmann::json j;
  j["experiment"] = "slip";
  j["config_file"] = o.config;
  j["overrides"] = o.overrides;
  j["angle_deg"] = r.angle_deg;
  j["found"] = r.found;
  j["confirmed_deg"] = r.confirmed_deg;
  j["criterion"] = {{"rate_deg_per_s", c.setup.uniform.rate_deg_per_s},
                    {"velocity", c.setup.uniform.velocity == calibration::UniformSlipSpec::Velocity::mean ? "mean" : "median"},
                    {"velocity_threshold_m_per_s", c.setup.uniform.velocity_threshold},
                    {"velocity_window_s", c.setup.uniform.velocity_window},
                    {"moved_fraction", c.setup.uniform.moved_fraction},
                    {"distance_diameters", c.setup.uniform.distance_diameters},
                    {"check_interval_s", c.setup.check_interval},
                    {"resolution_deg", c.setup.uniform.rate_deg_per_s * c.setup.check_interval}};
  j["plate_surface"] = calibration::to_string(c.setup.plate_surface);
  j["glued_particles"] = r.glued_particles;
  j["ramp_start_deg"] = r.ramp_start_deg;
  j["ramp_time_s"] = r.ramp_time;
  j["ramp_history"] = history_columns(r.ramp_history);
  if (c.setup.uniform.approach_rate_deg_per_s > 0.0) {
    j["approach_deg"] = r.approach_deg;
    j["approach_time_s"] = r.approach_time;
    j["approach_history"] = history_columns(r.approach_history);
  }
  if (r.creep_measured) {
    j["creep_onset_deg"] = r.creep_onset_deg;
    j["creep_onset_found"] = r.creep_found;
    j["creep_onset_bracket_deg"] = {r.creep_low_deg, r.creep_high_deg};
    nlohmann::json trials = nlohmann::json::array();
    for (const auto& t : r.creep_trials)
      trials.push_back({{"angle_deg", t.angle_deg}, {"slipped", t.slipped}, {"plain_slip", t.plain_slip},
                        {"time_s", t.time}, {"median_displacement_m", t.median_displacement},
                        {"first_half_m", t.first_half}, {"second_half_m", t.second_half},
                        {"mean_velocity_m_per_s", t.mean_velocity}});
    j["creep_trials"] = trials;
  } else {
    j["creep_onset_deg"] = nullptr;
  }
  j["particles"] = r.particles;
  j["layer_thickness_m"] = r.layer_thickness;
  j["layer_thickness_diameters"] = r.layer_thickness / c.powder.mean_diameter();
  j["layer_packing"] = r.layer_packing;
  j["settled"] = r.settled;
  j["settle_time_s"] = r.settle_time;
  j["simulated_time_s"] = r.simulated_time;
  j["steps"] = r.steps;
  j["timestep_s"] = r.timestep;
  j["wall_time_s"] = r.wall_time;
  j["particle_steps"] = r.particle_steps;
  j["particle_steps_per_s"] = r.wall_time > 0.0 ? r.particle_steps / r.wall_time : 0.0;
  j["threads"] = omp_get_max_threads();
  j["seed"] = r.seed;
  j["warnings"] = r.warnings;
  j["powderbed_version"] = version();
  j["git_revision"] = git_revision();
  j["state_file"] = "final.h5";
  j["settled_state_file"] = "settled.h5";
  j["config"] = c.resolved_yaml;
  j["command_line"] = command_line();
  j["written_at"] = utc_time_now();
  return j;
}

void run(const SlipOptions& o) {
  const calibration::SlipConfig c = calibration::load_slip_config(o.config, io::command_line_assignments(o.overrides));
  open_experiment_output(o);
  if (!o.quiet)
    std::fprintf(stderr, "powderbed: slip: %zu particles, %.3g mean diameters thick, seed %llu, %d thread(s)\n",
                 calibration::slip_particle_count(c.powder, c.setup), c.setup.layer.thickness_diameters,
                 static_cast<unsigned long long>(c.seed), omp_get_max_threads());
  ProgressPace pace(o);
  const auto progress = [&](const Simulation& sim, double t, double ke) {
    if (!pace.due()) return;
    std::fprintf(stderr, "powderbed: slip: t = %.4g s simulated, %zu particles, kinetic energy %.3g J/particle\n", t,
                 sim.particles().size(), ke);
  };
  const calibration::SlipResult r = calibration::run_slip(c.powder, c.setup, c.seed, progress);
  for (const auto& w : r.warnings) std::fprintf(stderr, "powderbed: warning: %s\n", w.c_str());
  const fs::path out(o.out);
  io::write_particle_state((out / "final.h5").string(), io::capture_state(*r.final_state, c.resolved_yaml, {c.seed}));
  // The settled layer before any tilt: every trial starts from it (and a cross-check with
  // another code can start from it too: bench/liggghts/slip/).
  io::write_particle_state((out / "settled.h5").string(), io::capture_state(*r.settled_state, c.resolved_yaml, {c.seed}));
  io::write_json_file((out / "summary.json").string(), make_summary(o, c, r));
  std::printf("powderbed slip: %s\n", o.config.c_str());
  std::printf("  angle      %.2f deg: the layer slipped as a whole (tilting at %.4g deg/s; confirmed at %.2f deg)%s\n",
              r.angle_deg, c.setup.uniform.rate_deg_per_s, r.confirmed_deg, r.found ? "" : " NOT FOUND");
  if (r.creep_measured)
    std::printf("  creep      onset %.2f deg (bracket %.2f .. %.2f, %zu trials)%s\n", r.creep_onset_deg, r.creep_low_deg,
                r.creep_high_deg, r.creep_trials.size(), r.creep_found ? "" : " NOT FOUND");
  std::printf("  layer      %zu particles (%zu glued to the plate), %.3g mean diameters thick, solid fraction %.3f\n",
              r.particles, r.glued_particles, r.layer_thickness / c.powder.mean_diameter(), r.layer_packing);
  std::printf("  settled    %s after %.4g s; %.4g s simulated in all, %.3g s wall\n", r.settled ? "yes" : "NO",
              r.settle_time, r.simulated_time, r.wall_time);
  std::printf("  results    %s, %s\n", (out / "final.h5").string().c_str(), (out / "summary.json").string().c_str());
}

}  // namespace

void add_slip_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  CLI::App* cmd = app.add_subcommand("slip", "Slipping angle of a thin layer on a tilted plate; write DIR/summary.json, DIR/final.h5");
  add_experiment_options(cmd, *o, "Slip", "data/paper/slip.yaml");
  cmd->callback([o] { run(*o); });
}

}  // namespace pb::app
