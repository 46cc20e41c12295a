// powderbed spread FILE.yaml --out DIR: a sweep of blade speeds x layer gaps x seeds (x any other swept key) of the
// paper's recoater, each case its own simulation (DIR/cases/<case>/result.h5, result.json),
// aggregated into DIR/summary.json. Finished cases are skipped when rerun. The config is read
// and validated before anything runs or is written.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/cli_options.hpp"
#include "apps/machine_load.hpp"
#include "apps/cli_checks.hpp"
#include "apps/command_log.hpp"
#include "apps/spread_command.hpp"
#include "io/input_error.hpp"
#include "studies/spread_study.hpp"

namespace fs = std::filesystem;

namespace pb::app {
namespace {

std::string fmt_or_na(const nlohmann::json& j, double scale, const char* f) {
  if (!j.is_number()) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, j.get<double>() * scale);
  return b;
}

// The spread over the seeds, "n/a" when fewer than two seeds gave a value.
std::string spread_or_na(const nlohmann::json& stat, double scale) {
  const bool enough = stat.contains("n") ? stat["n"].get<std::size_t>() > 1 : true;
  return enough ? fmt_or_na(stat["std"], scale, "%.1f") : std::string("n/a");
}

void print_report(const nlohmann::json& summary, const studies::SweepOutcome& o, const std::string& out) {
  std::printf("powderbed spread: %zu case(s): %zu run, %zu skipped (finished), %zu failed\n", o.cases, o.ran,
              o.skipped, o.failed);
  // The name column is as wide as the longest group name (a sweep point's label lengthens it).
  int width = 28;
  for (const auto& c : summary["cases"]) width = std::max(width, static_cast<int>(c["name"].get<std::string>().size()));
  std::printf("  %-*s %5s %18s %18s %14s %10s\n", width, "group", "seeds", "dyn. repose (deg)", "reservoir mass",
              "D before/after", "wall (s)");
  for (const auto& c : summary["cases"]) {
    const auto& a = c["dynamic_repose_deg"];
    const auto& m = c["reservoir_mass_fraction"];
    const auto& d = c["reservoir_mean_diameter_m"];
    std::printf(
        "  %-*s %5zu %18s %18s %15s %10.0f\n", width, c["name"].get<std::string>().c_str(), c["seeds"].size(),
        (fmt_or_na(a["mean"], 1.0, "%.1f") + " +- " + spread_or_na(a, 1.0)).c_str(),
        (fmt_or_na(m["mean"], 100.0, "%.1f") + " +- " + spread_or_na(m, 100.0) + " %").c_str(),
        (fmt_or_na(d["before"], 1e6, "%.1f") + "/" + fmt_or_na(d["after"], 1e6, "%.1f") + " µm").c_str(),
        c["wall_time_s"].get<double>());
  }
  std::printf("  summary    %s\n", (fs::path(out) / "summary.json").string().c_str());
}

// DIR as the command needs it: writable, or for --aggregate-only an existing study folder.
void check_study_dir(const SpreadOptions& opts) {
  if (fs::exists(opts.out) && !fs::is_directory(opts.out))
    throw io::InputError(io::Location{opts.out, "--out", 0}, "a directory", "an existing file");
  if (!opts.aggregate_only)
    check_output_dir(opts.out);
  else if (!fs::is_directory(opts.out))
    throw io::InputError(io::Location{opts.out, "--out", 0}, "an existing study directory", "none");
}

}  // namespace

void run_spread(const SpreadOptions& opts) {
  const studies::SpreadConfig config =
      studies::load_spread_config(opts.config, stage_then_flags(opts.stage_settings, opts.overrides), opts.calibration);
  check_study_dir(opts);
  start_command_log(opts.out, opts.progress_interval);  // before the warnings, which it must hold
  if (!config.timestep.warning.empty())
    std::fprintf(stderr, "powderbed: warning: %s\n", config.timestep.warning.c_str());
  // The calibration's warnings go with its set, on every run that uses it.
  for (const auto& w : config.calibration_warnings) std::fprintf(stderr, "powderbed: warning: %s\n", w.c_str());
  if (opts.aggregate_only) {
    // Summarise what is there (e.g. cases run by several processes or machines into one DIR).
    const nlohmann::json summary = studies::write_spread_summary(config, opts.out);
    studies::SweepOutcome o;
    o.cases = config.cases().size();
    for (const auto& c : summary["cases"]) o.skipped += c["seeds"].size();
    print_report(summary, o, opts.out);
    return;
  }
  fs::create_directories(opts.out);
  studies::SweepOptions so;
  so.out_dir = opts.out;
  so.threads = threads_to_use(opts.threads);
  so.jobs = opts.jobs;
  so.quiet = opts.quiet;
  so.progress_interval_s = opts.progress_interval;
  const studies::SweepOutcome outcome = studies::run_spread_sweep(config, so);
  if (outcome.rank == 0) print_report(outcome.summary, outcome, opts.out);
  if (outcome.failed > 0) {
    std::string message = std::to_string(outcome.failed) + " case(s) failed";
    if (!outcome.failures.empty()) message += ": " + outcome.failures.front();
    if (outcome.failed > 1 || outcome.failures.empty()) message += " (see the lines above)";
    throw std::runtime_error(message);
  }
}

void add_spread_command(CLI::App& app) {
  auto opts = std::make_shared<SpreadOptions>();
  CLI::App* cmd = app.add_subcommand(
      "spread",
      "Spreading study: blade speeds x layer gaps x seeds; writes DIR/summary.json and DIR/cases/*");
  cmd->add_option("config", opts->config, "Study file (YAML, SI units), e.g. data/quick/spreading.yaml")
      ->required();
  add_out_option(cmd, opts->out, "Output directory (finished cases in it are skipped)");
  add_set_option(cmd, opts->overrides, "sweep.seeds=1");
  cmd->add_option("--calibration", opts->calibration,
                  "Calibration result folder: DIR/summary.json's `parameters` set materials.powder")
      ->check(CLI::Validator(
          [](const std::string& v) { return v.empty() ? std::string("expected a calibration folder, got ''") : std::string(); },
          "DIR"));
  add_threads_option(cmd, opts->threads, "Threads of this process (default: all)");
  cmd->add_option("--jobs", opts->jobs,
                  "Cases run at once, sharing the threads (default: one case per thread)")
      ->check(count_in(1, 4096));
  add_progress_options(cmd, opts->quiet, opts->progress_interval);
  cmd->add_flag("--aggregate-only", opts->aggregate_only,
                "Run nothing: write DIR/summary.json from the finished cases in DIR (missing seeds listed)");
  cmd->callback([opts] { run_spread(*opts); });
}

}  // namespace pb::app
