// powderbed run SCENE.yaml --out DIR: runs a scene file and writes DIR/final.h5, DIR/summary.json.
// Everything is read, validated and placed before DIR is created, so bad input writes nothing.
// Every --checkpoint-every wall seconds the run writes DIR/checkpoint.h5 (io/checkpoint_file.hpp);
// --resume continues from it, bit for bit as the uninterrupted run (tests/test_checkpoint.cpp).
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <nlohmann/json.hpp>

#include "apps/cli_checks.hpp"
#include "apps/cli_options.hpp"
#include "apps/machine_load.hpp"
#include "apps/command_log.hpp"
#include "apps/commands.hpp"
#include "io/checkpoint_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/progress.hpp"
#include "io/snapshot_file.hpp"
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
  double progress_interval = 10.0;  // wall s between progress lines when stderr is not a terminal
  double checkpoint_every = 300.0;  // wall s between checkpoints; 0: none
  bool resume = false;
  bool force = false;  // overwrite another scene's finished result in DIR
};

// A resumed run adds its time and work to what the checkpoint recorded, so the summary describes
// the whole run (the work lost since the last checkpoint is not counted).
struct RunStats {
  std::int64_t steps = 0;
  double wall_time_s = 0.0;
  double particle_steps = 0.0;  // sum over steps of the particle count
  double setup_wall_time_s = 0.0;
  std::size_t initial_particles = 0;
  int threads = 1;
  std::string resumed_from_git_revision;  // of the build that wrote the checkpoint resumed from
};

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

io::Checkpoint make_checkpoint(const Simulation& sim, const io::SceneConfig& scene, const RunStats& stats,
                               const io::SnapshotRecorder& snaps) {
  io::Checkpoint c;
  c.state = sim.save_state();
  c.scene = scene.resolved_yaml;
  c.counters = {{"particle_steps", stats.particle_steps},
                {"wall_time_s", stats.wall_time_s},
                {"setup_wall_time_s", stats.setup_wall_time_s},
                {"initial_particles", static_cast<double>(stats.initial_particles)}};
  c.snapshot_next = snaps.next_time();
  c.snapshots = snaps.snapshots();
  return c;
}

// Steps the simulation in chunks of 100 steps (from where it is: a resumed run is part-way),
// reporting progress, taking snapshots and writing a checkpoint every opts.checkpoint_every wall
// seconds. A checkpoint is taken between chunks, after the snapshot offer, so a resumed run sees
// the same chunk boundaries and takes the same snapshots.
void run_steps(Simulation& sim, const io::SceneConfig& scene, const RunOptions& opts,
               io::SnapshotRecorder& snaps, RunStats& stats) {
  constexpr std::int64_t chunk = 100;
  stats.steps = scene.step_count();
  const fs::path checkpoint = fs::path(opts.out) / "checkpoint.h5";
  const double previous_wall = stats.wall_time_s;
  const Clock::time_point start = Clock::now();
  Clock::time_point last_checkpoint = start;
  io::Progress progress("powderbed run", scene.duration, sim.time(), opts.quiet, opts.progress_interval);
  snaps.offer(sim, "run");  // a no-op on resume: the checkpoint came after this time's offer
  for (std::int64_t done = sim.step_count(); done < stats.steps;) {
    const std::int64_t n = std::min(chunk, stats.steps - done);
    const double particles = static_cast<double>(sim.particles().size());
    sim.run(n);
    done += n;
    stats.particle_steps += particles * static_cast<double>(n);
    snaps.offer(sim, "run");
    progress.update(sim.time(), particles * static_cast<double>(n));
    if (opts.checkpoint_every > 0.0 && done < stats.steps &&
        seconds_since(last_checkpoint) >= opts.checkpoint_every) {
      stats.wall_time_s = previous_wall + seconds_since(start);
      io::write_checkpoint(checkpoint.string(), make_checkpoint(sim, scene, stats, snaps));
      last_checkpoint = Clock::now();
    }
  }
  progress.finish();
  stats.wall_time_s = previous_wall + seconds_since(start);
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
  j["resumed_from_git_revision"] =  // the run's start came from that build
      stats.resumed_from_git_revision.empty() ? nlohmann::json(nullptr) : nlohmann::json(stats.resumed_from_git_revision);
  j["state_file"] = "final.h5";
  j["xdmf_file"] = "final.xmf";
  j["config"] = scene.resolved_yaml;
  j["command_line"] = command_line();
  j["written_at"] = utc_time_now();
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
bool finished_in(const fs::path& out, const io::SceneConfig& scene);

// DIR must be writable, and every file the run writes into it (each through a .tmp file renamed
// into place, the command log appended to) absent or a regular file: a folder in a result's place
// would fail only at the end of the run. A finished result of another scene in DIR is kept unless
// --force (a rerun of the same scene replaces its own result).
void check_run_output_dir(const RunOptions& opts, const io::SceneConfig& scene) {
  const fs::path out(opts.out);
  const std::pair<std::string, const char*> files[] = {{"final.h5", "the run's final state"},
                                                       {"final.xmf", "the final state's ParaView file"},
                                                       {"summary.json", "the run's summary"},
                                                       {"checkpoint.h5", "the run's checkpoint"}};
  for (const auto& [name, what] : files) {
    check_writable_file_path((out / name).string(), "--out", what);
    check_writable_file_path((out / (name + ".tmp")).string(), "--out", std::string(what) + " while it is written");
  }
  check_writable_file_path((out / command_log_name()).string(), "--out", "the command log");
  if (!opts.force && fs::exists(out / "summary.json") && !finished_in(out, scene))
    throw io::InputError(io::Location{opts.out, "--out", 0}, "a directory without another scene's result",
                         "one that holds the finished result of another scene or other --set values "
                         "(choose another --out, or --force to overwrite it)");
  check_output_dir(opts.out);
}

void print_warnings(const io::SceneConfig& scene) {
  if (!scene.timestep.warning.empty())
    std::fprintf(stderr, "powderbed: warning: %s\n", scene.timestep.warning.c_str());
}

// True when DIR holds the finished result of this very scene (a --resume has nothing to do).
bool finished_in(const fs::path& out, const io::SceneConfig& scene) {
  if (!fs::exists(out / "final.h5") || !fs::exists(out / "summary.json")) return false;
  try {
    const nlohmann::json s = io::read_json_file((out / "summary.json").string());
    return s.contains("config") && s["config"] == scene.resolved_yaml;
  } catch (const std::exception&) {
    return false;
  }
}

// Restores DIR/checkpoint.h5 into `sim`; false if there is none. A checkpoint of another scene
// (an edited file, other --set values) is bad input: resuming it would silently mix two runs.
bool resume_from_checkpoint(const fs::path& path, const io::SceneConfig& scene, Simulation& sim,
                            RunStats& stats, io::SnapshotRecorder& snaps) {
  if (!fs::exists(path)) return false;
  const io::Location where{path.string(), "--resume", 0};
  io::Checkpoint c;
  try {
    c = io::read_checkpoint(path.string());
  } catch (const std::runtime_error& e) {
    // A damaged file (a disk that filled, a copy cut short) or a file of another kind.
    std::string why = e.what();  // "PATH: reason"
    if (why.rfind(path.string() + ": ", 0) == 0) why = why.substr(path.string().size() + 2);
    throw io::InputError(where, "a checkpoint written by powderbed run (delete it, or run without --resume)", why);
  }
  if (c.scene != scene.resolved_yaml)
    throw io::InputError(where, "a checkpoint of this scene",
                         "one written for a different scene or --set values (run without --resume to start afresh)");
  try {
    sim.restore_state(c.state);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(where, e.what());
  }
  stats.particle_steps = c.counter("particle_steps");
  stats.wall_time_s = c.counter("wall_time_s");
  stats.setup_wall_time_s = c.counter("setup_wall_time_s");
  stats.initial_particles = static_cast<std::size_t>(c.counter("initial_particles"));
  stats.resumed_from_git_revision = c.written_by_git_revision;
  snaps.restore(c.snapshot_next, c.snapshots);
  return true;
}

void run_scene(const RunOptions& opts) {
  const Clock::time_point setup_start = Clock::now();
  const io::SceneConfig scene = io::load_scene(opts.scene, opts.overrides);
  check_run_output_dir(opts, scene);
  start_command_log(opts.out, opts.progress_interval);
  const fs::path out(opts.out);
  if (opts.resume && finished_in(out, scene)) {
    if (!opts.quiet) std::fprintf(stderr, "powderbed run: %s is finished; nothing to resume\n", opts.out.c_str());
    print_report(io::read_json_file((out / "summary.json").string()), out);
    return;
  }
  omp_set_num_threads(threads_to_use(opts.threads));
  std::unique_ptr<Simulation> sim = io::build_simulation(scene);
  io::SnapshotRecorder snaps(scene.output.snapshot_interval);
  RunStats stats;
  const fs::path checkpoint = out / "checkpoint.h5";
  const bool resumed = opts.resume && resume_from_checkpoint(checkpoint, scene, *sim, stats, snaps);
  if (!resumed) {
    sim->prepare();  // an initial blow-up stops here, before anything is written
    stats.initial_particles = sim->particles().size();
    stats.setup_wall_time_s = seconds_since(setup_start);
  }
  print_warnings(scene);
  if (!opts.quiet && opts.resume)
    std::fprintf(stderr, resumed ? "powderbed run: resuming from %s at step %lld\n"
                                 : "powderbed run: no checkpoint %s; starting from step %lld\n",
                 checkpoint.string().c_str(), static_cast<long long>(sim->step_count()));
  if (resumed && stats.resumed_from_git_revision != git_revision())
    std::fprintf(stderr, "powderbed run: warning: %s was written by revision %s, this build is %s\n",
                 checkpoint.string().c_str(), stats.resumed_from_git_revision.c_str(), git_revision());

  fs::create_directories(opts.out);
  run_steps(*sim, scene, opts, snaps, stats);
  stats.threads = omp_get_max_threads();

  // final.h5 (with /snapshots when output.snapshot_interval_s is set) and final.xmf for ParaView,
  // each written to a temporary file and renamed; the checkpoint goes only once both are there.
  io::write_result_files((out / "final.h5").string(), *sim,
                         io::capture_state(*sim, scene.resolved_yaml, scene.seeds()), snaps, {});
  const nlohmann::json summary = make_summary(opts, scene, *sim, stats);
  io::write_json_file((out / "summary.json").string(), summary);
  std::error_code ignored;
  fs::remove(checkpoint, ignored);
  fs::remove(checkpoint.string() + ".tmp", ignored);  // left by a kill during a checkpoint write
  print_report(summary, out);
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scene file; write DIR/final.h5 and DIR/summary.json");
  cmd->add_option("scene", opts->scene, "Scene file (YAML, SI units)")->required();
  add_out_option(cmd, opts->out, "Output directory (created after the scene is validated)");
  add_set_option(cmd, opts->overrides, "duration=0.01 (KEY is a dotted path such as walls[0].velocity)");
  add_threads_option(cmd, opts->threads);
  add_progress_options(cmd, opts->quiet, opts->progress_interval);
  cmd->add_option("--checkpoint-every", opts->checkpoint_every,
                  "Wall seconds between checkpoints (DIR/checkpoint.h5, removed when the run "
                  "finishes); 0: none")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_flag("--resume", opts->resume,
                "Continue from DIR/checkpoint.h5 (bit-identical to an uninterrupted run); "
                "without one, start from the beginning");
  cmd->add_flag("--force", opts->force, "Overwrite the finished result of another scene in DIR");
  cmd->callback([opts] { run_scene(*opts); });
}

}  // namespace pb::app
