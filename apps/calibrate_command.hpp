#pragma once
// powderbed calibrate FILE.yaml --out DIR [--set KEY=VALUE]... [--threads N] [--parallel N]
// (calibration/calibrate_config.hpp, docs/calibration.md).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "io/yaml_reader.hpp"

namespace pb::app {

struct CalibrateOptions {
  std::string config, out;
  std::vector<std::string> overrides;  // --set
  // Entries of a pipeline file's `set:` list for this stage, applied before `overrides`; their
  // errors name the pipeline file and line.
  std::vector<io::Assignment> stage_settings;
  int threads = 0, parallel = 0;
  bool quiet = false;  // no line per evaluation
  // Accepted like every long command's (a pipeline passes its own on): calibrate's progress is one
  // line per finished evaluation and its virtual experiments print none, so nothing it prints is timed.
  double progress_interval = 10.0;
};

// Loads and checks the config (InputError), runs the search, writes OUT/summary.json, prints the table.
void run_calibrate(const CalibrateOptions& o);

void add_calibrate_command(CLI::App& app);

}  // namespace pb::app
