// Newton strategy: the calibration as root finding, angles(x) = targets. From the start point and
// one step along each parameter, a local linear model of both angles (weighted least squares over
// the evaluations near the best one) gives a Newton step towards the targets; each step is one
// evaluation, and the model is refitted with it. Few evaluations when the angles are smooth in the
// parameters, which is what a calibration of minutes-long experiments needs.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "calibration/search.hpp"

namespace pb::calibration::detail {

namespace {

double distance(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) d += (a[j] - b[j]) * (a[j] - b[j]);
  return std::sqrt(d);
}

}  // namespace

LocalPlane fit_local_plane(const std::vector<Evaluation>& evals, const EvaluationStore& store,
                           const std::vector<double>& centre) {
  const std::size_t p = centre.size();
  std::vector<std::pair<double, const Evaluation*>> near;
  for (const auto& e : evals)
    if (std::isfinite(e.mean[0]) && std::isfinite(e.mean[1])) near.push_back({distance(store.to_u(e.x), centre), &e});
  std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  LocalPlane plane;
  plane.jacobian.assign(2, std::vector<double>(p, 0.0));
  if (near.size() < p + 1) return plane;
  // Gaussian weights over a length that holds at least p + 1 points and never shrinks below 0.1
  // of the range, so that seed noise between close points is not read as a slope.
  const double length = std::max(0.1, near[p].first);
  Eigen::MatrixXd A(near.size(), p + 1);
  Eigen::MatrixXd Y(near.size(), 2);
  for (std::size_t i = 0; i < near.size(); ++i) {
    const double w = std::exp(-0.5 * std::pow(near[i].first / length, 2));
    const auto u = store.to_u(near[i].second->x);
    A(i, 0) = w;
    for (std::size_t j = 0; j < p; ++j) A(i, j + 1) = w * (u[j] - centre[j]);
    for (int a = 0; a < 2; ++a) Y(i, a) = w * near[i].second->mean[a];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < static_cast<Eigen::Index>(p + 1)) return plane;
  const Eigen::MatrixXd c = qr.solve(Y);
  for (int a = 0; a < 2; ++a) {
    plane.value[a] = c(0, a);
    for (std::size_t j = 0; j < p; ++j) plane.jacobian[a][j] = c(j + 1, a);
  }
  plane.points = near.size();
  plane.valid = true;
  return plane;
}

void run_newton(EvaluationStore& store, CalibrateResult& r) {
  const auto& s = store.settings();
  const std::size_t p = s.parameters.size();
  const std::vector<double> u0 = start_point(store);
  std::vector<std::vector<double>> design{u0};
  for (std::size_t j = 0; j < p; ++j) {
    auto u = u0;
    u[j] += u0[j] + s.newton_step <= 1.0 ? s.newton_step : -s.newton_step;
    design.push_back(u);
  }
  if (s.initial_grid)
    for (const auto& g : grid_points(s)) design.push_back(g);
  store.evaluate(design, "design");
  for (int it = 0; it < s.max_evaluations; ++it) {
    const Evaluation& best = store.best();
    if (within_tolerance(s, best)) {
      r.converged = true;
      r.stop_reason = "both angles within tolerance_rel";
      return;
    }
    const auto centre = store.to_u(best.x);
    const LocalPlane plane = fit_local_plane(store.history(), store, centre);
    if (!plane.valid) {
      // Too few points measured both angles (e.g. piles too flat to read near the start): step
      // from the best point towards the middle of the bounds, where the angles are steeper.
      std::vector<double> u(p);
      for (std::size_t j = 0; j < p; ++j) u[j] = centre[j] + std::clamp(0.5 - centre[j], -s.newton_step, s.newton_step);
      if (store.evaluated_near(u)) {
        r.stop_reason = "no local model: too few evaluations measured both angles";
        return;
      }
      store.evaluate_one(u, "newton");
      continue;
    }
    // The step that brings the model's relative errors to zero (least norm if p > 2).
    Eigen::MatrixXd J(2, p);
    Eigen::Vector2d miss;
    for (int a = 0; a < 2; ++a) {
      for (std::size_t j = 0; j < p; ++j) J(a, j) = plane.jacobian[a][j] / s.targets[a].angle_deg;
      miss(a) = (s.targets[a].angle_deg - plane.value[a]) / s.targets[a].angle_deg;
    }
    Eigen::VectorXd step = J.completeOrthogonalDecomposition().solve(miss);
    const double longest = step.cwiseAbs().maxCoeff();
    if (longest > s.newton_trust) step *= s.newton_trust / longest;
    // A step to a point already evaluated (the model did not change, e.g. that point could not
    // measure an angle) is halved, up to three times.
    std::vector<double> u(p);
    bool fresh = false;
    for (int halving = 0; halving < 4 && !fresh; ++halving, step *= 0.5) {
      for (std::size_t j = 0; j < p; ++j) u[j] = std::clamp(centre[j] + step(j), 0.0, 1.0);
      fresh = !store.evaluated_near(u);
    }
    if (!fresh) {
      r.stop_reason = "the Newton step leads to an evaluated point (stalled: a bound, or the targets out of reach)";
      return;
    }
    store.evaluate_one(u, "newton");
  }
  r.converged = within_tolerance(s, store.best());
  r.stop_reason = r.converged ? "both angles within tolerance_rel" : "evaluation budget reached";
}

}  // namespace pb::calibration::detail
