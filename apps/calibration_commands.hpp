#pragma once
// The virtual calibration experiments, see calibration/repose.hpp and calibration/slip.hpp:
//   powderbed repose FILE.yaml --out DIR [--set KEY=VALUE]... [--threads N] [--quiet]
//   powderbed slip   FILE.yaml --out DIR [--set KEY=VALUE]... [--threads N] [--quiet]
// Each writes DIR/summary.json (angle_deg, particles, simulated_time_s, wall_time_s, settled, ...)
// and DIR/final.h5 (the settled pile / the layer after the last trial, as `powderbed run` writes).
#include <CLI/CLI.hpp>

namespace pb::app {

void add_repose_command(CLI::App& app);
void add_slip_command(CLI::App& app);

}  // namespace pb::app
