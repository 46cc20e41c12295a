#pragma once
// powderbed pipeline FILE.yaml --out DIR: the main job end to end:
//   1. calibrate (DIR/calibration), as `powderbed calibrate CAL.yaml --out DIR/calibration`;
//   2. the spreading study with the fitted set (DIR/spreading), as
//      `powderbed spread SPREAD.yaml --out DIR/spreading --calibration DIR/calibration`;
//   3. the report (DIR/report/index.html), as `powderbed report DIR`.
// A rerun with the same DIR reuses the finished evaluations and cases. The file:
//   description: text (optional)
//   calibration: {file: calibrate.yaml, set: [KEY=VALUE, ...]}   # file relative to FILE.yaml
//   spreading:   {file: spreading.yaml, set: [KEY=VALUE, ...]}
// Both named files are read and checked with their overrides before anything runs.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "io/yaml_reader.hpp"

namespace pb::app {

struct PipelineConfig {
  std::string file;
  std::string calibration_file, spreading_file;  // resolved paths
  // Each stage's settings: its `set:` entries (blamed at their lines), then the --set values.
  std::vector<io::Assignment> calibration_settings, spreading_settings;
};

// Reads FILE.yaml and checks it and the two configs it names (InputError: one line, exit 2).
// overrides: --set calibration.KEY=VALUE or spreading.KEY=VALUE, applied after the file's own `set:` lists.
PipelineConfig load_pipeline_config(const std::string& path, const std::vector<std::string>& overrides = {});

void add_pipeline_command(CLI::App& app);

}  // namespace pb::app
