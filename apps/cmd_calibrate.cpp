// powderbed calibrate FILE.yaml --out DIR: searches the free material parameters so that the
// virtual angle of repose and slipping angle match the targets. Every evaluation is stored in
// DIR/evaluations/ and reused on a rerun; DIR/summary.json is the report. Under mpirun every rank
// runs the same search and the ranks share each batch of evaluations (calibration/search.hpp);
// rank 0 alone reports.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "apps/calibrate_command.hpp"
#include "calibration/calibrate_config.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "parallel/mpi_world.hpp"

namespace fs = std::filesystem;

namespace pb::app {

void run_calibrate(const CalibrateOptions& o) {
  calibration::CalibrateConfig c = calibration::load_calibrate_config(o.config, o.overrides);
  if (fs::exists(o.out) && !fs::is_directory(o.out))
    throw io::InputError(io::Location{o.out, "--out", 0}, "a directory", "an existing file");
  if (o.threads > 0) c.settings.threads = o.threads;
  if (o.parallel > 0) c.settings.parallel_evaluations = o.parallel;
  fs::create_directories(o.out);
  const parallel::World world = parallel::world();
  const std::string ranks = world.size > 1 ? " on each of " + std::to_string(world.size) + " MPI ranks" : "";
  if (world.rank == 0)
    std::fprintf(stderr, "powderbed: calibrate: %s, %zu free parameter(s), %zu seed(s), %d evaluation(s) at once%s\n",
                 calibration::to_string(c.settings.strategy), c.settings.parameters.size(), c.settings.seeds.size(),
                 c.settings.parallel_evaluations, ranks.c_str());
  const auto r = calibration::calibrate(c.settings, calibration::make_experiment_angles(c), o.out);
  if (world.rank != 0) return;
  nlohmann::json j = calibration::calibration_summary(c.settings, r);
  j["mpi_ranks"] = world.size;
  j["config_file"] = o.config;
  j["overrides"] = o.overrides;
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
  cmd->add_option("--out", o->out, "Output directory (evaluations are reused from it on a rerun)")->required();
  cmd->add_option("--set", o->overrides, "Override a config value, e.g. --set search.max_evaluations=5")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
  cmd->add_option("--threads", o->threads, "OpenMP threads in all (default: all)")->check(CLI::Range(1, 4096));
  cmd->add_option("--parallel", o->parallel, "Experiment runs at once (threads are shared among them)")
      ->check(CLI::Range(1, 4096));
  cmd->callback([o] { run_calibrate(*o); });
}

}  // namespace pb::app
