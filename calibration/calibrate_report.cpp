// The calibration report: OUT/summary.json and a table on stdout.
#include <cmath>

#include "calibration/calibrate_config.hpp"
#include "io/version.hpp"

namespace pb::calibration {

namespace {
nlohmann::json finite_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json calibration_summary(const CalibrateSettings& s, const CalibrateResult& r) {
  nlohmann::json j;
  j["strategy"] = to_string(s.strategy);
  if (s.strategy == Strategy::nlopt) j["nlopt_algorithm"] = s.nlopt_algorithm;
  nlohmann::json params = nlohmann::json::object();
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    const auto& p = r.parameters[i];
    params[p.name] = {{"value", p.value}, {"std", finite_or_null(p.std)}, {"lower", p.lower}, {"upper", p.upper},
                      {"determined_by", i < r.determined_by.size() ? r.determined_by[i] : std::vector<std::string>{}}};
  }
  j["parameters"] = params;
  nlohmann::json fixed = nlohmann::json::object();
  for (const auto& f : s.fixed) fixed[f.name] = f.value;
  j["fixed_parameters"] = fixed;
  for (int a = 0; a < 2; ++a) {
    const auto& t = s.targets[a];
    j["predicted"][t.name] = {{"angle_deg", finite_or_null(r.angles[a])}, {"replicate_std_deg", r.angles_std[a]}};
    j["targets"][t.name] = {{"angle_deg", t.angle_deg}, {"uncertainty_deg", t.uncertainty_deg}, {"weight", t.weight}};
    j["relative_error"][t.name] = finite_or_null(r.relative_error[a]);
  }
  j["objective"] = r.objective;
  j["seeds"] = s.seeds;
  j["best_evaluation"] = r.best_index;
  j["evaluations"] = r.evaluations.size();
  j["evaluations_computed"] = r.computed;
  j["evaluations_reused"] = r.reused;
  j["wall_time_s"] = r.wall_time;
  j["converged"] = r.converged;
  j["stop_reason"] = r.stop_reason;
  nlohmann::json jac = nlohmann::json::array();
  for (const auto& row : r.jacobian) jac.push_back(row);
  j["jacobian_deg_per_unit"] = jac;
  j["jacobian_source"] = r.jacobian_source;
  j["parameter_names"] = [&] {
    std::vector<std::string> names;
    for (const auto& p : r.parameters) names.push_back(p.name);
    return names;
  }();
  j["solution_family"] = r.solution_family;
  j["condition_number"] = finite_or_null(r.condition_number);
  j["parameters_determined"] = r.determined;
  j["notes"] = r.notes;
  j["experiment_hash"] = s.experiment_hash;
  j["powderbed_version"] = version();
  j["git_revision"] = git_revision();
  j["command_line"] = command_line();
  j["written_at"] = utc_time_now();
  return j;
}

void print_calibration_table(std::FILE* out, const CalibrateSettings& s, const CalibrateResult& r) {
  std::fprintf(out, "powderbed calibrate: %s, %zu evaluations (%d computed, %d reused), %.1f s\n",
               to_string(s.strategy), r.evaluations.size(), r.computed, r.reused, r.wall_time);
  std::fprintf(out, "  %s\n", r.converged ? "converged: both angles within tolerance"
                                         : ("NOT CONVERGED: " + r.stop_reason).c_str());
  for (const auto& n : r.notes) std::fprintf(out, "  warning: %s\n", n.c_str());
  std::fprintf(out, "  %-26s %14s %14s %14s\n", "parameter", "value", "std", "bounds");
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    const auto& p = r.parameters[i];
    std::string by;
    if (i < r.determined_by.size())
      for (const auto& t : r.determined_by[i]) by += (by.empty() ? "" : " + ") + t;
    std::fprintf(out, "  %-26s %14.5g %14.3g   [%g, %g]%s\n", p.name.c_str(), p.value, p.std, p.lower, p.upper,
                 by.empty() ? "" : ("   determined by " + by).c_str());
  }
  std::fprintf(out, "  %-26s %14s %14s %14s\n", "angle", "predicted", "target", "rel. error");
  // With one seed there is no spread over seeds to give: "n/a", not "+- 0.00".
  char spread[32];
  for (int a = 0; a < 2; ++a) {
    if (s.seeds.size() > 1)
      std::snprintf(spread, sizeof spread, "+- %-4.2f", r.angles_std[a]);
    else
      std::snprintf(spread, sizeof spread, "+- n/a");
    std::fprintf(out, "  %-26s %8.2f %-7s %8.2f +- %-4.2f %+10.2f %%\n", s.targets[a].name.c_str(), r.angles[a], spread,
                 s.targets[a].angle_deg, s.targets[a].uncertainty_deg, 100 * r.relative_error[a]);
  }
  std::fprintf(out, "  objective %.4g, condition number %.3g, %s\n", r.objective, r.condition_number,
               r.stop_reason.c_str());
}

}  // namespace pb::calibration
