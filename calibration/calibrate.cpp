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
  }
  return "?";
}

double calibration_objective(const CalibrateSettings& s, const std::array<double, 2>& angles) {
  double f = 0.0;
  for (int a = 0; a < 2; ++a) {
    const double rel = (angles[a] - s.targets[a].angle_deg) / s.targets[a].angle_deg;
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

namespace {

// Jacobian (deg per unit of x) of the surfaces at the best point, its scaled condition number and
// the parameters' standard deviations from (J^T S^-1 J)^-1, S the angles' variance (replicate
// variance of the mean plus measurement uncertainty squared).
void estimate_uncertainty(const detail::EvaluationStore& store, CalibrateResult& r) {
  const auto& s = store.settings();
  const std::size_t p = s.parameters.size();
  const Evaluation& best = store.best();
  const detail::Surfaces surf = detail::fit_surfaces(store.history(), store);
  const auto u = store.to_u(best.x);
  r.jacobian.assign(2, std::vector<double>(p, 0.0));
  std::vector<std::vector<double>> scaled(2, std::vector<double>(p, 0.0));
  for (int a = 0; a < 2; ++a) {
    const auto g = surf.angle[a].gradient(u);
    for (std::size_t j = 0; j < p; ++j) {
      const double range = s.parameters[j].upper - s.parameters[j].lower;
      r.jacobian[a][j] = g[j] / range;
      scaled[a][j] = g[j] / s.targets[a].angle_deg;
    }
  }
  // Singular values of the scaled Jacobian from the eigenvalues of its smaller Gram matrix.
  double m00 = 0, m01 = 0, m11 = 0;
  if (p >= 2) {
    for (std::size_t j = 0; j < p; ++j)
      m00 += scaled[0][j] * scaled[0][j], m01 += scaled[0][j] * scaled[1][j], m11 += scaled[1][j] * scaled[1][j];
  } else {
    m00 = scaled[0][0] * scaled[0][0] + scaled[1][0] * scaled[1][0];
  }
  const double tr = m00 + m11, det = m00 * m11 - m01 * m01;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double lmax = tr / 2 + disc, lmin = p >= 2 ? std::max(0.0, tr / 2 - disc) : lmax;
  r.condition_number = lmin > 0 ? std::sqrt(lmax / lmin) : HUGE_VAL;
  r.determined = p <= 2 && r.condition_number < 1e3 && lmax > 0;
  if (p > 2) r.notes.push_back("more free parameters than targets: the two angles cannot pin them all");
  if (r.condition_number >= 1e3 || lmax == 0)
    r.notes.push_back("the Jacobian is degenerate (condition number " + std::to_string(r.condition_number) +
                      "): the two targets do not pin both parameters; a flat direction remains");
  std::vector<std::vector<double>> a(p, std::vector<double>(p, 0.0));
  for (int k = 0; k < 2; ++k) {
    const double var = best.std[k] * best.std[k] / best.seeds.size() + std::pow(s.targets[k].uncertainty_deg, 2);
    for (std::size_t i = 0; i < p; ++i)
      for (std::size_t j = 0; j < p; ++j) a[i][j] += r.jacobian[k][i] * r.jacobian[k][j] / var;
  }
  const bool ok = r.determined && detail::invert(a);
  for (std::size_t j = 0; j < p; ++j) r.parameters[j].std = ok && a[j][j] >= 0 ? std::sqrt(a[j][j]) : HUGE_VAL;
  const int rms = surf.angle[0].terms();
  if (rms < 1 + static_cast<int>(p)) r.notes.push_back("too few evaluations for a response surface");
}

}  // namespace

CalibrateResult calibrate(const CalibrateSettings& s, const AnglesFn& angles, const std::string& out_dir) {
  validate(s);
  const auto start = std::chrono::steady_clock::now();
  detail::EvaluationStore store(s, angles, out_dir);
  CalibrateResult r;
  switch (s.strategy) {
    case Strategy::grid: detail::run_grid(store, r); break;
    case Strategy::nlopt: detail::run_nlopt(store, r); break;
    case Strategy::surrogate: detail::run_surrogate(store, r); break;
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
  estimate_uncertainty(store, r);
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace pb::calibration
