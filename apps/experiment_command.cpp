#include "apps/experiment_command.hpp"

#include <omp.h>

#include <filesystem>

#include "apps/cli_options.hpp"
#include "apps/command_log.hpp"
#include "apps/machine_load.hpp"

namespace pb::app {

void add_experiment_options(CLI::App* cmd, ExperimentOptions& o, const std::string& what, const std::string& example) {
  cmd->add_option("config", o.config, what + " config (YAML, SI units), e.g. " + example)->required();
  add_out_option(cmd, o.out, "Output directory (created after the config is validated)");
  add_set_option(cmd, o.overrides, "materials.powder.sliding_friction=0.5");
  add_threads_option(cmd, o.threads);
  add_progress_options(cmd, o.quiet, o.progress_interval);
}

void open_experiment_output(const ExperimentOptions& o) {
  check_output_dir(o.out);
  start_command_log(o.out, o.progress_interval);
  std::filesystem::create_directories(o.out);
  omp_set_num_threads(threads_to_use(o.threads));
}

ProgressPace::ProgressPace(const ExperimentOptions& o)
    : o_(o), start_(std::chrono::steady_clock::now()), next_(o.progress_interval) {}

bool ProgressPace::due() {
  if (o_.quiet) return false;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (wall < next_) return false;
  next_ = wall + o_.progress_interval;
  return true;
}

}  // namespace pb::app
