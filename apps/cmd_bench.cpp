// powderbed bench: speed of the engine on the paper's spreading bed.
// Builds the Table 1 geometry, fills it with 4500 particles of the paper's distribution and
// settles them once (cached beside the executable), then times N steps at dt 4e-8 s of
// (a) the settled bed at rest and (b) the blade moving at 100 mm/s, for each thread count.
// --replicas K lays K copies of the settled bed side by side along the periodic width (a bed K
// times as wide, with the same packing and contacts), to time and size large beds.
// --per-cpu also times one thread pinned to each CPU, states each thread count's rate against the
// sum of those cores' own rates, and measures the cache-line round trip between the CPUs before
// and after (on a shared VM the cores, and their distance, can differ; bench_cpus.hpp).
// Each run ends with a fingerprint of the final state: equal fingerprints mean bit-identical
// trajectories (across thread counts, or before and after a change to the engine).
// The results go to --json FILE, or with --out DIR to DIR/bench.json beside DIR/log.txt.
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <type_traits>
#include <nlohmann/json.hpp>

#include "apps/bench_bed.hpp"
#include "apps/bench_cpus.hpp"
#include "apps/cli_checks.hpp"
#include "apps/cli_options.hpp"
#include "apps/machine_load.hpp"
#include "io/json_writer.hpp"
#include "io/material_schema.hpp"
#include "apps/command_log.hpp"
#include "apps/commands.hpp"
#include "core/fnv1a.hpp"
#include "core/simulation.hpp"
#include "io/input_error.hpp"
#include "io/job_size.hpp"
#include "io/version.hpp"
#include "powder/powder.hpp"
#include "studies/bed_fill.hpp"
#include "studies/spreading_geometry.hpp"

namespace fs = std::filesystem;

namespace pb::app {
namespace {

struct BenchOptions {
  std::size_t particles = 4500;
  std::int64_t steps = 20000;
  std::vector<int> threads{1, 2};
  int repeats = 3;
  double timestep = 4e-8;
  double blade_speed = 0.1;
  std::uint64_t seed = 1;
  int replicas = 1;
  std::string json_path = "results/bench.json";
  std::string out;  // --out DIR: DIR/bench.json and DIR/log.txt instead of json_path
  std::string cache_dir;
  bool per_cpu = false;
  int busy_cores = 0;  // processes that spin beside the timed runs
};

BedSpec bed_spec(const BenchOptions& o) { return {o.particles, o.seed, o.timestep, o.cache_dir}; }

struct Timing {
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
  double contacts_per_particle = 0.0;
  std::size_t particles = 0;
  double bytes_per_particle = 0.0;
  std::string fingerprint;
  StepProfile profile;
  std::int64_t rebuilds = 0;
};

// Shares of the wall time by phase and the threads' balance in each force pass.
nlohmann::json profile_json(const StepProfile& p) {
  return {{"integrate_fraction", p.share(p.integrate_s)},
          {"rebuild_fraction", p.share(p.rebuild_s)},
          {"force_fraction", p.share(p.force_s)},
          {"pair_pass_busy_s_by_thread", p.pair_pass_s},
          {"gather_pass_busy_s_by_thread", p.gather_pass_s},
          {"pair_pass_imbalance", StepProfile::imbalance(p.pair_pass_s)},
          {"gather_pass_imbalance", StepProfile::imbalance(p.gather_pass_s)}};
}

// FNV-1a over the bits of every particle's id, position, velocity and spin.
std::string state_fingerprint(const Particles& p) {
  Fnv1a h;
  for (std::size_t i = 0; i < p.size(); ++i) {
    h.add(&p.id[i], sizeof p.id[i]);
    h.add(p.position[i].data(), sizeof(Vec3));
    h.add(p.velocity[i].data(), sizeof(Vec3));
    h.add(p.angular_velocity[i].data(), sizeof(Vec3));
  }
  return h.hex();
}

Timing time_case(const BenchOptions& o, const studies::SpreadingLayout& layout, const SavedState& s,
                 bool blade_moving, int threads) {
  omp_set_num_threads(threads);
  Simulation sim = make_bed(bed_spec(o), layout);
  const double width = studies::SpreadingGeometry{}.width_y;  // of the cached bed
  for (int copy = 0; copy < o.replicas; ++copy)
    for (std::size_t i = 0; i < s.position.size(); ++i)
      sim.add_particle(s.position[i] + Vec3(0.0, copy * width, 0.0), s.diameter[i], 0, s.velocity[i],
                       s.spin[i]);
  if (blade_moving) sim.set_wall_velocity(layout.blade, Vec3(o.blade_speed, 0.0, 0.0));
  sim.prepare();
  sim.reset_profile();
  const std::int64_t rebuilds_before = sim.rebuild_count();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(o.steps);
  Timing t;
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.particles = sim.particles().size();
  t.particle_steps_per_s = static_cast<double>(t.particles) * o.steps / t.wall_s;
  t.contacts_per_particle =
      (2.0 * sim.contact_count() + sim.wall_contact_count()) / std::max<std::size_t>(1, t.particles);
  t.bytes_per_particle = static_cast<double>(sim.memory_bytes()) / std::max<std::size_t>(1, t.particles);
  t.fingerprint = state_fingerprint(sim.particles());
  t.profile = sim.profile();
  t.rebuilds = sim.rebuild_count() - rebuilds_before;
  return t;
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1024.0 * static_cast<double>(u.ru_maxrss);  // Linux reports KiB
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

double load_average() {
  double load = -1.0;
  std::ifstream("/proc/loadavg") >> load;
  return load;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The repeats of one case on one thread count: the runs' wall times and rates, the last run.
struct CaseRuns {
  std::vector<double> walls, speeds;
  Timing last;
  double median_speed() const { return median(speeds); }
};

CaseRuns measure(const BenchOptions& o, const studies::SpreadingLayout& layout, const SavedState& state,
                 bool blade, int threads) {
  CaseRuns runs;
  for (int r = 0; r < o.repeats; ++r) {
    runs.last = time_case(o, layout, state, blade, threads);
    runs.walls.push_back(runs.last.wall_s);
    runs.speeds.push_back(runs.last.particle_steps_per_s);
  }
  return runs;
}

// One line of the table and its JSON entry; `cpu` >= 0 for a run pinned to that CPU.
nlohmann::json report_case(const BenchOptions& o, const char* name, int threads, int cpu, const CaseRuns& runs) {
  const Timing& last = runs.last;
  const std::string label = cpu >= 0 ? "1@cpu" + std::to_string(cpu) : std::to_string(threads);
  std::printf("%-12s %8s %9zu %8ld %10.3f %16.4g %10.2f %8.0f %16s\n", name, label.c_str(), last.particles,
              static_cast<long>(o.steps), median(runs.walls), runs.median_speed(), last.contacts_per_particle,
              last.bytes_per_particle, last.fingerprint.c_str());
  const StepProfile& prof = last.profile;
  std::printf("  last run: integrate %.1f %%, rebuild %.1f %% (%ld rebuilds), forces %.1f %%; "
              "slowest thread / mean: pairs %.3f, gather %.3f\n",
              100.0 * prof.share(prof.integrate_s), 100.0 * prof.share(prof.rebuild_s),
              static_cast<long>(last.rebuilds), 100.0 * prof.share(prof.force_s),
              StepProfile::imbalance(prof.pair_pass_s), StepProfile::imbalance(prof.gather_pass_s));
  nlohmann::json entry = {{"case", name},
                          {"threads", threads},
                          {"particles", last.particles},
                          {"steps", o.steps},
                          {"timestep_s", o.timestep},
                          {"repeats", o.repeats},
                          {"wall_s_runs", runs.walls},
                          {"wall_s", median(runs.walls)},
                          {"particle_steps_per_s_runs", runs.speeds},
                          {"particle_steps_per_s", runs.median_speed()},
                          {"contacts_per_particle", last.contacts_per_particle},
                          {"bytes_per_particle", last.bytes_per_particle},
                          {"final_state_fingerprint", last.fingerprint},
                          {"rebuilds", last.rebuilds},
                          {"profile_of_last_run", profile_json(last.profile)}};
  if (cpu >= 0) entry["pinned_cpu"] = cpu;
  return entry;
}

// --per-cpu: one thread pinned to each CPU in turn, then every multi-thread rate of the case
// against those cores' own rates (bench_cpus.hpp).
void report_core_scaling(const BenchOptions& o, const studies::SpreadingLayout& layout,
                         const SavedState& state, bool blade, const char* name,
                         nlohmann::json& cases, const std::vector<std::size_t>& entries_of_case) {
  std::vector<double> cpu_rates;
  for (int cpu : allowed_cpus()) {
    CaseRuns runs;
    {
      const PinnedToCpu pin(cpu);
      runs = measure(o, layout, state, blade, 1);
    }
    cpu_rates.push_back(runs.median_speed());
    cases.push_back(report_case(o, name, 1, cpu, runs));
  }
  for (std::size_t k : entries_of_case) {
    nlohmann::json& entry = cases[k];
    const int threads = entry["threads"].get<int>();
    if (threads < 2) continue;
    const CoreScaling s = core_scaling(entry["particle_steps_per_s"].get<double>(), threads, cpu_rates);
    std::printf("  %s, %d threads: %.2fx the fastest single CPU; the %d fastest CPU(s) alone sum to "
                "%.2fx; efficiency %.2f\n",
                name, threads, s.over_fastest_cpu, std::min<int>(threads, cpu_rates.size()), s.bound,
                s.efficiency);
    entry["core_scaling"] = {{"over_fastest_single_cpu", s.over_fastest_cpu},
                             {"bound_by_single_cpu_rates", s.bound},
                             {"efficiency", s.efficiency}};
  }
}

// --per-cpu: the cache-line round trip between the first CPU and each other one, ns.
nlohmann::json round_trips(const char* when) {
  nlohmann::json out = nlohmann::json::array();
  const std::vector<int> cpus = allowed_cpus();
  for (std::size_t k = 1; k < cpus.size(); ++k) {
    const double ns = round_trip_ns(cpus[0], cpus[k]);
    std::printf("cache-line round trip CPU %d <-> CPU %d (%s): %.0f ns\n", cpus[0], cpus[k], when, ns);
    out.push_back({{"cpus", {cpus[0], cpus[k]}}, {"ns", ns}});
  }
  return out;
}

// --replicas K: the timed bed holds K copies of the settled one; refused when the machine's memory
// cannot hold it (io/job_size.hpp), before the bed is settled.
void check_replicas(const BenchOptions& o) {
  const double particles = static_cast<double>(o.particles) * o.replicas;
  io::check_particle_memory(particles, io::Location{"--replicas", "", 0},
                            std::to_string(o.replicas) + " copies of a bed of " + std::to_string(o.particles) +
                                " (--particles)");
}

// --cache DIR: a cached bed there is read; without one (or with one cut short) the bed is settled
// and saved there, so DIR must then be a folder that can be written, tried before the settling.
void check_cache(const BenchOptions& o) {
  const std::string file = cache_file(bed_spec(o));
  if (cached_count(file)) return;
  if (const DirProblem p = dir_problem(o.cache_dir))
    throw io::InputError(io::Location{o.cache_dir, "--cache", 0}, p.expected + " for the settled bed", p.got);
  check_writable_file_path(file, "--cache", "the settled bed");
  check_writable_file_path(file + ".tmp", "--cache", "the settled bed while it is written");
}

// --json FILE: written only after the timing, so its folder is tried (and left as it was) first.
void check_json_path(const std::string& json) {
  check_writable_file_path(json, "--json", "the results");
  check_writable_file_path(json + ".tmp", "--json", "the results while they are written");
  const fs::path parent = fs::path(json).parent_path();
  if (const DirProblem p = dir_problem(parent.empty() ? "." : parent.string()))
    throw io::InputError(io::Location{json, "--json", 0}, "a file in " + p.expected,
                         (parent.empty() ? "." : parent.string()) + ": " + p.got);
}

// Every option checked, and --out tried, before anything is written or printed: a bench that
// cannot write its results fails before it settles and times the bed.
void check_bench(BenchOptions& o) {
  check_replicas(o);
  if (o.cache_dir.empty()) o.cache_dir = (fs::canonical("/proc/self/exe").parent_path() / "bench-cache").string();
  check_cache(o);
  if (o.out.empty()) {
    if (!o.json_path.empty()) check_json_path(o.json_path);
    return;
  }
  check_output_dir(o.out);
  const std::string json = (fs::path(o.out) / "bench.json").string();
  check_writable_file_path(json, "--out", "the results");
  check_writable_file_path(json + ".tmp", "--out", "the results while they are written");
}

// --out DIR: made before the timing starts (bench reads no file that could fail later).
void use_output_dir(BenchOptions& o) {
  fs::create_directories(o.out);
  start_command_log(o.out);
  o.json_path = (fs::path(o.out) / "bench.json").string();
}

void run_bench(BenchOptions o) {
  check_bench(o);
  if (!o.out.empty()) use_output_dir(o);
  const SavedState state = settled_bed(bed_spec(o), studies::build_spreading_layout(studies::SpreadingGeometry{}, 0));
  studies::SpreadingGeometry wide;
  wide.width_y *= o.replicas;
  const auto layout = studies::build_spreading_layout(wide, 0);
  nlohmann::json cases = nlohmann::json::array();
  const nlohmann::json trips_before = o.per_cpu ? round_trips("before") : nlohmann::json();
  // Another user's jobs: the thread counts are timed as given, beside the count a command would take.
  const BusyCores busy(o.busy_cores);
  int command_threads = 0;
  if (o.busy_cores > 0) {
    const std::vector<double> fractions = cpu_busy_fractions(0.25);
    command_threads = free_thread_count(0, static_cast<int>(allowed_cpus().size()), fractions);
    std::printf("bench: %d busy process(es) beside the runs; a command would run on %d thread(s) here\n",
                o.busy_cores, command_threads);
  }
  std::printf("%-12s %8s %9s %8s %10s %16s %10s %8s %16s\n", "case", "threads", "particles", "steps",
              "wall_s", "particle_steps/s", "contacts/p", "bytes/p", "final state");
  for (bool blade : {false, true}) {
    const char* name = blade ? "blade_100mm" : "bed_at_rest";
    std::vector<std::size_t> entries_of_case;
    for (int threads : o.threads) {
      entries_of_case.push_back(cases.size());
      cases.push_back(report_case(o, name, threads, -1, measure(o, layout, state, blade, threads)));
    }
    if (o.per_cpu) report_core_scaling(o, layout, state, blade, name, cases, entries_of_case);
  }
  const nlohmann::json trips_after = o.per_cpu ? round_trips("after") : nlohmann::json();
  nlohmann::json doc = {{"benchmark", "paper spreading bed (Table 1)"},
                        {"blade_speed_m_s", o.blade_speed},
                        {"seed", o.seed},
                        {"replicas_along_width", o.replicas},
                        {"version", version()},
                        {"git_revision", git_revision()},
                        {"command_line", command_line()},
                        {"written_at", utc_time_now()},
                        {"compiler_flags", POWDERBED_COMPILE_FLAGS},
                        {"cpu", cpu_model()},
                        {"load_average_1min_at_end", load_average()},
                        {"peak_rss_bytes", peak_rss_bytes()},
                        {"cases", cases}};
  if (o.per_cpu) doc["cpu_round_trip_ns"] = {{"before", trips_before}, {"after", trips_after}};
  if (o.busy_cores > 0) doc["busy_cores"] = {{"processes", o.busy_cores}, {"threads_a_command_takes", command_threads}};
  std::printf("peak resident memory %.1f MiB\n", peak_rss_bytes() / (1024.0 * 1024.0));
  if (!o.json_path.empty()) {
    const fs::path p(o.json_path);
    if (p.has_parent_path()) fs::create_directories(p.parent_path());
    io::write_json_file(o.json_path, doc);  // through path.tmp, as every result
    std::cout << "bench: wrote " << o.json_path << "\n";
  }
}

// The counts of particles the bench bed can be filled with: the fill cloud over the reservoir
// (studies::insert_fill_cloud: FillSettings' cloud packing over the reservoir's footprint) must be
// at least one largest diameter high, or random insertion cannot place a sphere of it, and must
// stay below the domain's top by one largest diameter (as a spreading study's fill.particles).
struct CountRange {
  long long lo = 1, hi = 1;
};

CountRange bed_particle_range() {
  const studies::SpreadingLayout layout = studies::build_spreading_layout(studies::SpreadingGeometry{}, 0);
  const studies::FillSettings fill;
  double mean_volume = 0.0;
  for (std::size_t k = 0; k < fill.diameters.size(); ++k)
    mean_volume += fill.number_fractions[k] * std::numbers::pi / 6.0 * std::pow(fill.diameters[k], 3);
  const double d_max = *std::max_element(fill.diameters.begin(), fill.diameters.end());
  const double area = (layout.accumulation_end - layout.accumulation_begin) *
                      (layout.domain.max.y() - layout.domain.min.y());
  const auto height = [&](long long n) { return static_cast<double>(n) * mean_volume / (fill.cloud_packing * area); };
  // As insert_fill_cloud and random_insertion compute it: the region must hold a sphere of d_max.
  const auto holds_largest = [&](long long n) {
    const double top = std::min(layout.feed_floor + height(n), layout.domain.max.z());
    return !(top - 0.5 * d_max < layout.feed_floor + 0.5 * d_max);
  };
  CountRange r;
  r.lo = std::max(1LL, static_cast<long long>(std::ceil(d_max * fill.cloud_packing * area / mean_volume)));
  while (!holds_largest(r.lo)) ++r.lo;
  while (r.lo > 1 && holds_largest(r.lo - 1)) --r.lo;
  const double room = layout.domain.max.z() - d_max - layout.feed_floor;
  r.hi = static_cast<long long>(std::floor(room * fill.cloud_packing * area / mean_volume));
  while (layout.feed_floor + height(r.hi) > layout.domain.max.z() - d_max) --r.hi;
  return r;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto opts = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Time the engine on the paper's settled spreading bed");
  // Bounds: a bed the reservoir can be filled with (bed_particle_range), a run that ends, a thread
  // count the OpenMP runtime accepts; --replicas is checked against the memory (check_replicas).
  const CountRange bed = bed_particle_range();
  cmd->add_option("--particles", opts->particles, "Particles in the bed (as many as its reservoir can be filled with)")
      ->check(count_in(bed.lo, bed.hi,
                       "the reservoir's fill cloud must be at least one largest diameter high and stay one "
                       "below the domain's top"))
      ->capture_default_str();
  cmd->add_option("--steps", opts->steps, "Timed steps per run")->check(count_in(1, 1'000'000'000))->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Thread counts to time")->check(count_in(1, 4096))->capture_default_str();
  cmd->add_option("--repeats", opts->repeats, "Runs per case (the median is reported)")
      ->check(count_in(1, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Seed of the fill")->capture_default_str();
  cmd->add_option("--replicas", opts->replicas,
                  "Copies of the settled bed side by side along the periodic width (a wider bed; at most as "
                  "many as the memory holds)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  CLI::Option* json = cmd->add_option("--json", opts->json_path, "Where to write the JSON results")->capture_default_str();
  cmd->add_option("--out", opts->out, "Output directory: DIR/bench.json (instead of --json) and DIR/log.txt")
      ->type_name("DIR")
      ->excludes(json);
  cmd->add_flag("--per-cpu", opts->per_cpu,
                "Also time one thread pinned to each CPU, judge the thread counts against the sum "
                "of those cores' own rates, and measure the cache-line round trip between the CPUs "
                "(the cores of a shared VM can differ, and so can their distance)");
  cmd->add_option("--busy-cores", opts->busy_cores,
                  "Processes that spin beside the timed runs, as another user's jobs would; also prints the "
                  "thread count a command would take on the cores left free")
      ->check(count_in(0, std::max<int>(1, static_cast<int>(allowed_cpus().size())) - 1,
                       "at least one CPU of the process's mask must stay free"))
      ->capture_default_str();
  cmd->add_option("--cache", opts->cache_dir, "Folder for the cached settled bed (default: beside the executable)");
  cmd->callback([opts] { run_bench(*opts); });
}

}  // namespace pb::app
