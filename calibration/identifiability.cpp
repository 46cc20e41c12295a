// What the two targets determine: the local Jacobian at the best evaluation, the parameters'
// uncertainty, which targets pin which parameter, the family of solutions when there are more
// free parameters than targets, and the plain-language notes (calibrate.hpp, CalibrateResult).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calibration/search.hpp"

namespace pb::calibration::detail {

namespace {

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

// The model the strategy searched with: quadratic response surfaces (grid, surrogate, nlopt) or
// the local plane (newton). Values in deg, gradient in deg per unit u.
struct Model {
  bool plane = false;
  LocalPlane local;
  std::vector<double> centre;
  Surfaces surfaces;
  double value(int a, const std::vector<double>& u) const {
    if (!plane) return surfaces.angle[a].value(u);
    double v = local.value[a];
    for (std::size_t j = 0; j < u.size(); ++j) v += local.jacobian[a][j] * (u[j] - centre[j]);
    return v;
  }
  std::vector<double> gradient(int a, const std::vector<double>& u) const {
    return plane ? local.jacobian[a] : surfaces.angle[a].gradient(u);
  }
};

Model make_model(const EvaluationStore& store, const std::vector<double>& centre) {
  Model m;
  m.centre = centre;
  if (store.settings().strategy == Strategy::newton) {
    m.local = fit_local_plane(store.history(), store, centre);
    m.plane = m.local.valid;
  }
  if (!m.plane) m.surfaces = fit_surfaces(store.history(), store);
  return m;
}

// The curve of parameter sets where the model meets both targets (p > 2 free parameters): from
// the best point along the Jacobian's null direction in both senses, each step corrected back
// onto the targets by Gauss-Newton, until a bound.
std::vector<std::vector<double>> solution_family(const Model& model, const CalibrateSettings& s,
                                                 const std::vector<double>& start, const EvaluationStore& store) {
  const std::size_t p = start.size();
  auto jacobian = [&](const std::vector<double>& u) {
    Eigen::MatrixXd J(2, p);
    for (int a = 0; a < 2; ++a) {
      const auto g = model.gradient(a, u);
      for (std::size_t j = 0; j < p; ++j) J(a, j) = g[j] / s.targets[a].angle_deg;
    }
    return J;
  };
  auto onto_targets = [&](std::vector<double> u) {
    for (int it = 0; it < 20; ++it) {
      Eigen::Vector2d miss;
      for (int a = 0; a < 2; ++a) miss(a) = (s.targets[a].angle_deg - model.value(a, u)) / s.targets[a].angle_deg;
      if (miss.norm() < 1e-6) break;
      const Eigen::VectorXd d = jacobian(u).completeOrthogonalDecomposition().solve(miss);
      for (std::size_t j = 0; j < p; ++j) u[j] += d(j);
    }
    return u;
  };
  auto inside = [](const std::vector<double>& u) {
    return std::all_of(u.begin(), u.end(), [](double v) { return v >= -1e-9 && v <= 1.0 + 1e-9; });
  };
  std::vector<std::vector<double>> backward, forward;
  const double h = 0.02;
  for (int sense : {-1, 1}) {
    std::vector<double> u = onto_targets(start);
    if (!inside(u)) continue;
    Eigen::VectorXd previous = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p));
    for (int k = 0; k < 100; ++k) {
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(jacobian(u));
      const Eigen::MatrixXd null = lu.kernel();
      if (null.cols() < 1 || null.col(0).norm() == 0.0) break;
      Eigen::VectorXd t = null.col(0).normalized();
      if (k == 0 ? t(static_cast<Eigen::Index>(p - 1)) * sense < 0 : t.dot(previous) < 0) t = -t;
      previous = t;
      std::vector<double> next(p);
      for (std::size_t j = 0; j < p; ++j) next[j] = u[j] + h * t(static_cast<Eigen::Index>(j));
      next = onto_targets(next);
      if (!inside(next)) break;
      u = next;
      (sense < 0 ? backward : forward).push_back(store.to_x(u));
    }
  }
  std::reverse(backward.begin(), backward.end());
  backward.push_back(store.to_x(onto_targets(start)));
  backward.insert(backward.end(), forward.begin(), forward.end());
  return backward;
}

}  // namespace

void assess_identifiability(const EvaluationStore& store, CalibrateResult& r) {
  const auto& s = store.settings();
  const std::size_t p = s.parameters.size();
  const Evaluation& best = store.best();
  const auto centre = store.to_u(best.x);
  const Model model = make_model(store, centre);
  r.jacobian_source = model.plane ? "local linear model (weighted least squares about the best evaluation)"
                                  : "quadratic response surface fitted to all evaluations";
  // Jacobian in deg per unit u (the whole range) and per unit x; scaled by the targets.
  Eigen::MatrixXd Ju(2, p), scaled(2, p);
  r.jacobian.assign(2, std::vector<double>(p, 0.0));
  for (int a = 0; a < 2; ++a) {
    const auto g = model.gradient(a, centre);
    for (std::size_t j = 0; j < p; ++j) {
      Ju(a, j) = g[j];
      r.jacobian[a][j] = g[j] / (s.parameters[j].upper - s.parameters[j].lower);
      scaled(a, j) = g[j] / s.targets[a].angle_deg;
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled);
  const auto sv = svd.singularValues();
  const double smax = sv(0), smin = sv(sv.size() - 1);
  r.condition_number = smin > 0 ? smax / smin : HUGE_VAL;
  r.determined = p <= 2 && smax > 0 && r.condition_number < 1e3;

  // Targets that respond to each parameter: over the parameter's whole range the angle moves by at
  // least twice the target's measurement uncertainty.
  for (std::size_t j = 0; j < p; ++j)
    for (int a = 0; a < 2; ++a) {
      const double change = std::abs(Ju(a, static_cast<Eigen::Index>(j)));
      if (change < 2.0 * s.targets[a].uncertainty_deg)
        r.notes.push_back("the " + s.targets[a].name + " angle does not respond to " + s.parameters[j].name +
                          fmt(": near the fit it changes by %.2g deg over the whole range, less than twice its %.2g deg "
                              "uncertainty",
                              change, s.targets[a].uncertainty_deg));
    }

  // Uncertainty: cov = (J^T S^-1 J)^-1, S = replicate variance of the mean + measurement uncertainty^2.
  Eigen::MatrixXd Jx(2, p);
  Eigen::Vector2d variance;
  for (int a = 0; a < 2; ++a) {
    for (std::size_t j = 0; j < p; ++j) Jx(a, j) = r.jacobian[a][j];
    const double n = std::max<double>(1.0, static_cast<double>(best.measured[a]));
    variance(a) = best.std[a] * best.std[a] / n + std::pow(s.targets[a].uncertainty_deg, 2);
  }
  r.determined_by.assign(p, {});
  if (r.determined) {
    const Eigen::MatrixXd fisher = Jx.transpose() * variance.cwiseInverse().asDiagonal() * Jx;
    const Eigen::MatrixXd cov = fisher.inverse();
    // Which targets pin each parameter: its share of the variance that each target's uncertainty
    // carries through the inverse Jacobian (x = J^-1 angles).
    const Eigen::MatrixXd inv = Jx.completeOrthogonalDecomposition().pseudoInverse();
    for (std::size_t j = 0; j < p; ++j) {
      r.parameters[j].std = std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j))));
      double total = 0.0;
      double share[2];
      for (int a = 0; a < 2; ++a) total += share[a] = std::pow(inv(static_cast<Eigen::Index>(j), a), 2) * variance(a);
      for (int a = 0; a < 2; ++a)
        if (total > 0 && share[a] / total >= 0.2) r.determined_by[j].push_back(s.targets[a].name);
    }
  } else {
    for (auto& e : r.parameters) e.std = HUGE_VAL;
    if (p > 2)
      r.notes.push_back(std::to_string(p) + " free parameters and 2 targets: the result is a family of solutions "
                                            "(solution_family), not one point");
    else
      r.notes.push_back("the two targets do not pin both parameters (condition number " +
                        fmt("%.3g", r.condition_number) + "): a flat direction remains");
  }
  if (p > 2) r.solution_family = solution_family(model, s, centre, store);

  // Parameters at or near a bound: within 5 % of the range, or within one standard deviation.
  for (const auto& e : r.parameters) {
    const double range = e.upper - e.lower;
    const double margin = std::max(0.05 * range, std::isfinite(e.std) ? e.std : 0.0);
    const bool low = e.value - e.lower <= margin, high = e.upper - e.value <= margin;
    if (low || high)
      r.notes.push_back(e.name + " ended " + (std::abs(e.value - (low ? e.lower : e.upper)) < 1e-12 * range ? "at" : "near") +
                        " its " + (low ? "lower" : "upper") + " bound (" + fmt("%.4g", e.value) + " in [" +
                        fmt("%.4g", e.lower) + ", " + fmt("%.4g", e.upper) + "]): the targets may want a value beyond it");
  }
  const std::size_t model_points =
      model.plane ? model.local.points : static_cast<std::size_t>(model.surfaces.angle[0].terms());
  if (model_points < 1 + p) r.notes.push_back("too few evaluations for a model of the angles");
  if (!r.converged) r.notes.push_back("the search did not converge: " + r.stop_reason);
  for (int a = 0; a < 2; ++a)
    if (!std::isfinite(best.mean[a]))
      r.notes.push_back("the best evaluation could not measure the " + s.targets[a].name + " angle");
}

}  // namespace pb::calibration::detail
