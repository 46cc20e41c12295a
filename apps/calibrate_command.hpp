#pragma once
// powderbed calibrate FILE.yaml --out DIR [--set KEY=VALUE]... [--threads N] [--parallel N]
// (issue 5, calibration/calibrate_config.hpp, docs/calibration.md).
#include <CLI/CLI.hpp>

namespace pb::app {

void add_calibrate_command(CLI::App& app);

}  // namespace pb::app
