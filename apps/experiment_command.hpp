#pragma once
// What `powderbed repose` and `powderbed slip` share: their options, the output folder made and
// logged before the experiment runs, and the rate-limited progress line of a settle or a ramp.
#include <CLI/CLI.hpp>
#include <chrono>
#include <string>
#include <vector>

namespace pb::app {

struct ExperimentOptions {
  std::string config, out;
  std::vector<std::string> overrides;
  int threads = 0;
  bool quiet = false;
  double progress_interval = 10.0;
};

// The config argument (`what` names it in the help), --out, --set, --threads, --quiet and
// --progress-interval.
void add_experiment_options(CLI::App* cmd, ExperimentOptions& o, const std::string& what, const std::string& example);

// After the config has been read: tries DIR, starts DIR/log.txt, makes DIR (so that the log
// follows the experiment as it runs) and sets the threads the free cores allow.
void open_experiment_output(const ExperimentOptions& o);

// True at most once per --progress-interval of wall time, never with --quiet.
class ProgressPace {
 public:
  explicit ProgressPace(const ExperimentOptions& o);
  bool due();

 private:
  const ExperimentOptions& o_;
  std::chrono::steady_clock::time_point start_;
  double next_;
};

}  // namespace pb::app
