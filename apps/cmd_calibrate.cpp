// powderbed calibrate FILE.yaml --out DIR: searches the free material parameters so that the
// virtual angle of repose and slipping angle match the targets. Every evaluation is stored in
// DIR/evaluations/ and reused on a rerun; DIR/summary.json is the report. Under mpirun every rank
// runs the same search and the ranks share each batch of evaluations (calibration/search.hpp);
// rank 0 alone reports.
#include <cstdio>
#include <filesystem>
#include <memory>

#include <chrono>
#include <cmath>
#include <string>

#include "apps/calibrate_command.hpp"
#include "apps/cli_checks.hpp"
#include "apps/cli_options.hpp"
#include "apps/machine_load.hpp"
#include "apps/command_log.hpp"
#include "io/yaml_reader.hpp"
#include "calibration/calibrate_config.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/version.hpp"
#include "parallel/mpi_world.hpp"

namespace fs = std::filesystem;

namespace pb::app {

namespace {
// One line per finished evaluation: "evaluation 3 (newton): sliding_friction 0.4823,
// cohesion_energy_density 7.628e+04 -> repose 26.84, slip 40.65 deg; its runs 324 s, 703 s since the start".
void print_evaluation_line(const calibration::CalibrateSettings& s, const calibration::Evaluation& e, double elapsed) {
  std::string values;
  char number[32];
  for (std::size_t i = 0; i < e.x.size() && i < s.parameters.size(); ++i) {
    std::snprintf(number, sizeof number, "%.4g", e.x[i]);
    values += (i ? ", " : "") + s.parameters[i].name + " " + number;
  }
  const auto angle = [&](double a) {
    if (!std::isfinite(a)) return std::string("not measurable");
    std::snprintf(number, sizeof number, "%.2f", a);
    return std::string(number);
  };
  std::fprintf(stderr,
               "powderbed: calibrate: evaluation %d (%s%s): %s -> repose %s, slip %s deg; its runs %.0f s, %.0f s since "
               "the start\n",
               e.index, e.phase.c_str(), e.reused ? ", reused" : "", values.c_str(), angle(e.mean[0]).c_str(),
               angle(e.mean[1]).c_str(), e.wall_time, elapsed);
}
}  // namespace

void run_calibrate(const CalibrateOptions& o) {
  calibration::CalibrateConfig c = calibration::load_calibrate_config(o.config, stage_then_flags(o.stage_settings, o.overrides));
  check_output_dir(o.out);
  start_command_log(o.out, o.progress_interval);
  c.settings.threads = threads_to_use(o.threads > 0 ? o.threads : c.settings.threads);
  if (o.parallel > 0) c.settings.parallel_evaluations = o.parallel;
  fs::create_directories(o.out);
  const parallel::World world = parallel::world();
  if (world.rank == 0)
    for (const std::string& n : c.notices) std::fprintf(stderr, "powderbed: calibrate: note: %s\n", n.c_str());
  const std::string ranks = world.size > 1 ? " on each of " + std::to_string(world.size) + " MPI ranks" : "";
  if (world.rank == 0 && !o.quiet)
    std::fprintf(stderr, "powderbed: calibrate: %s, %zu free parameter(s), %zu seed(s), %d evaluation(s) at once%s\n",
                 calibration::to_string(c.settings.strategy), c.settings.parameters.size(), c.settings.seeds.size(),
                 c.settings.parallel_evaluations, ranks.c_str());
  const auto start = std::chrono::steady_clock::now();
  const auto on_evaluation = [&](const calibration::Evaluation& e) {
    if (o.quiet || world.rank != 0) return;
    print_evaluation_line(c.settings, e, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  };
  const auto r = calibration::calibrate(c.settings, calibration::make_experiment_angles(c), o.out, on_evaluation);
  if (world.rank != 0) return;
  nlohmann::json j = calibration::calibration_summary(c.settings, r);
  j["mpi_ranks"] = world.size;
  j["config_file"] = o.config;
  j["overrides"] = io::assignment_texts(stage_then_flags(o.stage_settings, o.overrides));
  j["config"] = c.resolved_yaml;
  // The experiments as they ran (their files after the calibration's `set:` overrides).
  j["experiments"] = {{"repose", {{"file", c.repose.file}, {"config", c.repose.resolved_yaml}}},
                      {"slip", {{"file", c.slip.file}, {"config", c.slip.resolved_yaml}}}};
  io::write_json_file((fs::path(o.out) / "summary.json").string(), j);
  calibration::print_calibration_table(stdout, c.settings, r);
  std::printf("  results    %s\n", (fs::path(o.out) / "summary.json").string().c_str());
}

void add_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Fit material parameters to the angles of repose and slipping");
  cmd->add_option("config", o->config, "Calibration config (YAML), e.g. data/quick/calibrate.yaml")->required();
  add_out_option(cmd, o->out, "Output directory (evaluations are reused from it on a rerun)");
  add_set_option(cmd, o->overrides, "search.max_evaluations=5");
  add_threads_option(cmd, o->threads, "OpenMP threads in all (default: all)");
  cmd->add_option("--parallel", o->parallel, "Experiment runs at once (threads are shared among them)")
      ->check(count_in(1, 4096));
  add_progress_options(cmd, o->quiet, o->progress_interval,
                       "Accepted as by the other commands; calibrate prints one progress line per finished "
                       "evaluation, whatever the interval");
  cmd->callback([o] { run_calibrate(*o); });
}

}  // namespace pb::app
