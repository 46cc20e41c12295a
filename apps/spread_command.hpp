#pragma once
// powderbed spread FILE.yaml --out DIR: the spreading study, see studies/spread_study.hpp.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "io/yaml_reader.hpp"

namespace pb::app {

struct SpreadOptions {
  std::string config;
  std::string out;
  std::vector<std::string> overrides;  // --set
  // Entries of a pipeline file's `set:` list for this stage, applied before `overrides`; their
  // errors name the pipeline file and line.
  std::vector<io::Assignment> stage_settings;
  std::string calibration;  // a calibration result folder, or ""
  int threads = 0;
  int jobs = 0;
  bool quiet = false;
  bool aggregate_only = false;
  double progress_interval = 10.0;
};

// Loads and checks the config (InputError), runs the unfinished cases, writes DIR/summary.json,
// prints the table; throws std::runtime_error when a case failed.
void run_spread(const SpreadOptions& opts);

void add_spread_command(CLI::App& app);

}  // namespace pb::app
