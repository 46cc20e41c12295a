// powderbed run SCENE.yaml --out DIR: runs a scene file and writes DIR/final.h5, DIR/summary.json.
// Everything is read, validated and placed before DIR is created, so bad input writes nothing.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "io/hdf5_writer.hpp"
#include "io/snapshot_file.hpp"
#include "io/json_writer.hpp"
#include "io/scene.hpp"
#include "io/version.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace pb::app {
namespace {

struct RunOptions {
  std::string scene;
  std::string out;
  std::vector<std::string> overrides;
  int threads = 0;  // 0: OpenMP's default
  bool quiet = false;
};

struct RunStats {
  std::int64_t steps = 0;
  double wall_time_s = 0.0;
  double particle_steps = 0.0;  // sum over steps of the particle count
  double setup_wall_time_s = 0.0;
  std::size_t initial_particles = 0;
  int threads = 1;
};

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void print_progress(const Simulation& sim, double duration, double particle_steps, double wall) {
  const double fraction = sim.time() / duration;
  const double rate = wall > 0.0 ? particle_steps / wall : 0.0;
  const double remaining = fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0;
  std::fprintf(stderr, "powderbed: run: t = %.4g s of %.4g s (%.0f %%), %.3g particle-steps/s, %.0f s left\n",
               sim.time(), duration, 100.0 * fraction, rate, remaining);
}

// Steps the simulation in chunks, reporting progress to stderr every few seconds.
RunStats run_steps(Simulation& sim, const io::SceneConfig& scene, bool quiet, io::SnapshotRecorder& snaps) {
  constexpr double report_every_s = 5.0;
  constexpr std::int64_t chunk = 100;
  RunStats stats;
  stats.steps = scene.step_count();
  const Clock::time_point start = Clock::now();
  double next_report = report_every_s;
  snaps.offer(sim, "run");
  for (std::int64_t done = 0; done < stats.steps;) {
    const std::int64_t n = std::min(chunk, stats.steps - done);
    const double particles = static_cast<double>(sim.particles().size());
    sim.run(n);
    done += n;
    stats.particle_steps += particles * static_cast<double>(n);
    snaps.offer(sim, "run");
    const double wall = seconds_since(start);
    if (!quiet && wall >= next_report) {
      print_progress(sim, scene.duration, stats.particle_steps, wall);
      next_report = wall + report_every_s;
    }
  }
  stats.wall_time_s = seconds_since(start);
  return stats;
}

double per_particle(std::size_t count, std::size_t particles) {
  return particles > 0 ? static_cast<double>(count) / static_cast<double>(particles) : 0.0;
}

nlohmann::json make_summary(const RunOptions& opts, const io::SceneConfig& scene,
                            const Simulation& sim, const RunStats& stats) {
  const std::size_t n = sim.particles().size();
  nlohmann::json j;
  j["scene"] = opts.scene;
  j["overrides"] = opts.overrides;
  j["particles"] = n;
  j["initial_particles"] = stats.initial_particles;
  j["removed_particles"] = sim.removed_count();
  j["steps"] = sim.step_count();
  j["simulated_time_s"] = sim.time();
  j["duration_s"] = scene.duration;
  j["timestep_s"] = sim.timestep();
  j["rayleigh_time_s"] = scene.timestep.rayleigh_time;
  j["timestep_rayleigh_fraction"] = scene.timestep.fraction;
  j["timestep_warning"] = scene.timestep.warning;
  j["wall_time_s"] = stats.wall_time_s;
  j["setup_wall_time_s"] = stats.setup_wall_time_s;
  j["particle_steps_per_s"] = stats.wall_time_s > 0.0 ? stats.particle_steps / stats.wall_time_s : 0.0;
  j["threads"] = stats.threads;
  j["kinetic_energy_J"] = sim.kinetic_energy();
  j["elastic_energy_J"] = sim.elastic_energy();
  j["max_overlap_ratio"] = sim.max_overlap_ratio();
  j["contacts"] = sim.contact_count();
  j["wall_contacts"] = sim.wall_contact_count();
  j["contacts_per_particle"] = per_particle(2 * sim.contact_count(), n);
  j["wall_contacts_per_particle"] = per_particle(sim.wall_contact_count(), n);
  j["cohesion_models"] = scene.cohesion_models();
  j["seeds"] = scene.seeds();
  j["powderbed_version"] = version();
  j["git_revision"] = git_revision();
  j["state_file"] = "final.h5";
  j["xdmf_file"] = "final.xmf";
  j["config"] = scene.resolved_yaml;
  return j;
}

void print_report(const nlohmann::json& s, const fs::path& out) {
  std::printf("powderbed run: %s\n", s["scene"].get<std::string>().c_str());
  std::printf("  particles  %zu (%lld removed)\n", s["particles"].get<std::size_t>(),
              static_cast<long long>(s["removed_particles"].get<std::int64_t>()));
  std::printf("  steps      %lld x %.4g s = %.4g s simulated\n",
              static_cast<long long>(s["steps"].get<std::int64_t>()), s["timestep_s"].get<double>(),
              s["simulated_time_s"].get<double>());
  std::printf("  wall time  %.3g s on %d thread(s), %.3g particle-steps/s\n",
              s["wall_time_s"].get<double>(), s["threads"].get<int>(),
              s["particle_steps_per_s"].get<double>());
  std::printf("  state      kinetic energy %.4g J, %.2f contacts per particle (+%.2f wall), "
              "max overlap %.3g of the smaller radius\n",
              s["kinetic_energy_J"].get<double>(), s["contacts_per_particle"].get<double>(),
              s["wall_contacts_per_particle"].get<double>(), s["max_overlap_ratio"].get<double>());
  std::printf("  results    %s, %s\n", (out / "final.h5").string().c_str(),
              (out / "summary.json").string().c_str());
}

// The output directory may exist (results are replaced atomically) but must not be a file.
void check_output_dir(const RunOptions& opts) {
  if (fs::exists(opts.out) && !fs::is_directory(opts.out))
    throw io::InputError(io::Location{opts.out, "--out", 0}, "a directory", "an existing file");
}

void print_warnings(const io::SceneConfig& scene) {
  if (!scene.timestep.warning.empty())
    std::fprintf(stderr, "powderbed: warning: %s\n", scene.timestep.warning.c_str());
}

void run_scene(const RunOptions& opts) {
  const Clock::time_point setup_start = Clock::now();
  const io::SceneConfig scene = io::load_scene(opts.scene, opts.overrides);
  check_output_dir(opts);
  if (opts.threads > 0) omp_set_num_threads(opts.threads);
  std::unique_ptr<Simulation> sim = io::build_simulation(scene);
  sim->prepare();  // an initial blow-up stops here, before anything is written
  print_warnings(scene);
  const std::size_t initial_particles = sim->particles().size();
  const double setup_wall_time = seconds_since(setup_start);

  fs::create_directories(opts.out);
  io::SnapshotRecorder snaps(scene.output.snapshot_interval);
  RunStats stats = run_steps(*sim, scene, opts.quiet, snaps);
  stats.initial_particles = initial_particles;
  stats.setup_wall_time_s = setup_wall_time;
  stats.threads = omp_get_max_threads();

  const fs::path out(opts.out);
  // final.h5 (with /snapshots when output.snapshot_interval_s is set) and final.xmf for ParaView.
  io::write_result_files((out / "final.h5").string(), *sim,
                         io::capture_state(*sim, scene.resolved_yaml, scene.seeds()), snaps, {});
  const nlohmann::json summary = make_summary(opts, scene, *sim, stats);
  io::write_json_file((out / "summary.json").string(), summary);
  print_report(summary, out);
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scene file; write DIR/final.h5 and DIR/summary.json");
  cmd->add_option("scene", opts->scene, "Scene file (YAML, SI units)")->required();
  cmd->add_option("--out", opts->out, "Output directory (created after the scene is validated)")
      ->required();
  cmd->add_option("--set", opts->overrides,
                  "Override a scene value before validation, e.g. --set duration=0.01 "
                  "(repeatable; KEY is a dotted path such as walls[0].velocity)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
  cmd->add_option("--threads", opts->threads, "OpenMP threads (default: all)")
      ->check(CLI::Range(1, 4096));
  cmd->add_flag("--quiet", opts->quiet, "No progress lines on stderr");
  cmd->callback([opts] { run_scene(*opts); });
}

}  // namespace pb::app
