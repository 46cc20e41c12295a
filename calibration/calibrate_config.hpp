#pragma once
// `powderbed calibrate FILE.yaml` config (docs/calibration.md), the real experiment evaluator
// (run_repose + run_slip with the free parameters applied to the powder, and to the wall when it
// is the powder's material) and the report (summary.json, table on stdout).
//
//   experiments: {repose: {file: repose.yaml, set: [KEY=VALUE, ...]}, slip: {file: ..., set: [...]}}
//   targets: {repose: {angle_deg: 28.7, uncertainty_deg: 1, weight: 1}, slip: {angle_deg: 41.6, ...}}
//   parameters: {sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}, cohesion_energy_density:
//                {lower: 0, upper: 2e5}, rolling_friction: {fixed: 0.15}}   (aliases mu_s, k, mu_r)
//   seeds: [1, 2]
//   strategy: grid | nlopt | surrogate
//   grid: {points: [3, 3]}
//   search: {max_evaluations: 20, initial_grid: true, tolerance_rel: 0.04}
//   nlopt: {algorithm: LN_BOBYQA, xtol_rel: 1e-3, ftol_abs: 1e-6}
//   parallel: {evaluations: 1, threads: 0}   (per MPI rank under mpirun)
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibration/calibrate.hpp"
#include "calibration/config.hpp"

namespace pb::calibration {

struct CalibrateConfig {
  std::string file;
  std::string resolved_yaml;
  CalibrateSettings settings;
  ReposeConfig repose;
  SlipConfig slip;
  std::vector<std::string> notices;  // defaults the user should know of (e.g. the paper's targets)
};

CalibrateConfig parse_calibrate_config(const io::YamlDocument& doc);
CalibrateConfig load_calibrate_config(const std::string& path, const std::vector<io::Assignment>& settings = {});

// Sets the material parameter `name` (canonical, e.g. sliding_friction) on the powder (and wall).
void set_material_parameter(powder::PowderSpec& spec, const std::string& wall_material, const std::string& name,
                            double value);
// The real experiments: (x, seed) -> {run_repose angle, run_slip angle}. An angle of repose the
// five-point reading cannot measure (a pile too flat or too small) is NaN, and why goes to stderr.
AnglesFn make_experiment_angles(const CalibrateConfig& c);
// "sliding_friction 0.3, cohesion_energy_density 2e4"
std::string describe_point(const CalibrateSettings& s, const std::vector<double>& x);

nlohmann::json calibration_summary(const CalibrateSettings& s, const CalibrateResult& r);
void print_calibration_table(std::FILE* out, const CalibrateSettings& s, const CalibrateResult& r);

}  // namespace pb::calibration
