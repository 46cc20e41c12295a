// calibrate(): runs the chosen strategy through the evaluation store, then estimates the
// uncertainty of the fitted parameters from the local Jacobian of the response surfaces.
#include "calibration/calibrate.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "calibration/search.hpp"

namespace pb::calibration {

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::grid: return "grid";
    case Strategy::nlopt: return "nlopt";
    case Strategy::surrogate: return "surrogate";
    case Strategy::newton: return "newton";
  }
  return "?";
}

double calibration_objective(const CalibrateSettings& s, const std::array<double, 2>& angles) {
  double f = 0.0;
  for (int a = 0; a < 2; ++a) {
    const double rel = std::isfinite(angles[a]) ? (angles[a] - s.targets[a].angle_deg) / s.targets[a].angle_deg : -1.0;
    f += s.targets[a].weight * rel * rel;
  }
  return f;
}

void validate(const CalibrateSettings& s) {
  if (s.parameters.empty()) throw std::invalid_argument("calibration: no free parameter");
  for (const auto& p : s.parameters)
    if (!(p.upper > p.lower)) throw std::invalid_argument("calibration: parameter " + p.name + ": upper <= lower");
  for (const auto& t : s.targets)
    if (!(t.angle_deg > 0.0) || !(t.uncertainty_deg > 0.0) || t.weight < 0.0)
      throw std::invalid_argument("calibration: target " + t.name + ": angle and uncertainty must be > 0");
  if (s.seeds.empty()) throw std::invalid_argument("calibration: no seed");
  if (s.parallel_evaluations < 1) throw std::invalid_argument("calibration: parallel evaluations < 1");
}

CalibrateResult calibrate(const CalibrateSettings& s, const AnglesFn& angles, const std::string& out_dir,
                          const EvaluationObserver& on_evaluation) {
  validate(s);
  const auto start = std::chrono::steady_clock::now();
  detail::EvaluationStore store(s, angles, out_dir, on_evaluation);
  CalibrateResult r;
  switch (s.strategy) {
    case Strategy::grid: detail::run_grid(store, r); break;
    case Strategy::nlopt: detail::run_nlopt(store, r); break;
    case Strategy::surrogate: detail::run_surrogate(store, r); break;
    case Strategy::newton: detail::run_newton(store, r); break;
  }
  const Evaluation& best = store.best();
  r.evaluations = store.history();
  r.computed = store.computed();
  r.reused = store.reused();
  r.best_index = best.index;
  r.angles = best.mean;
  r.angles_std = best.std;
  r.objective = best.objective;
  for (int a = 0; a < 2; ++a)
    r.relative_error[a] = (best.mean[a] - s.targets[a].angle_deg) / s.targets[a].angle_deg;
  for (std::size_t j = 0; j < s.parameters.size(); ++j)
    r.parameters.push_back({s.parameters[j].name, best.x[j], 0.0, s.parameters[j].lower, s.parameters[j].upper});
  detail::assess_identifiability(store, r);
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace pb::calibration
