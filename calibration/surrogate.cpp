// Surrogate strategy: quadratic least-squares response surfaces of both angles in the normalised
// parameters, fitted to every evaluation so far; NLopt minimises the objective of the surfaces,
// the proposed point is evaluated, the surfaces refitted; stops when both relative errors are
// below tolerance_rel, on the budget, or when the surfaces propose an evaluated point again.
#include <algorithm>
#include <Eigen/Dense>
#include <cmath>
#include <nlopt.hpp>

#include "calibration/search.hpp"

namespace pb::calibration::detail {

std::vector<double> ResponseSurface::basis(const std::vector<double>& u) const {
  std::vector<double> b{1.0};
  if (order_ >= 1) b.insert(b.end(), u.begin(), u.end());
  if (order_ >= 2)
    for (int j = 0; j < p_; ++j)
      for (int k = j; k < p_; ++k) b.push_back(u[j] * u[k]);
  return b;
}

void ResponseSurface::fit(const std::vector<std::vector<double>>& u, const std::vector<double>& y) {
  p_ = u.empty() ? 0 : static_cast<int>(u[0].size());
  const int n = static_cast<int>(u.size());
  const int quadratic = 1 + p_ + p_ * (p_ + 1) / 2;
  order_ = n >= quadratic ? 2 : (n >= 1 + p_ ? 1 : 0);
  const auto m = static_cast<Eigen::Index>(basis(std::vector<double>(p_, 0.0)).size());
  // Least squares by column-pivoted QR on the design matrix, with m rows of a tiny ridge
  // (sqrt(1e-9 (1 + column's sum of squares)) on the diagonal) so that an underdetermined or
  // degenerate design still gives a finite, smallest surface.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + m, m);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
  for (int i = 0; i < n; ++i) {
    const std::vector<double> b = basis(u[i]);
    a.row(i) = Eigen::Map<const Eigen::RowVectorXd>(b.data(), m);
    rhs(i) = y[i];
  }
  for (Eigen::Index r = 0; r < m; ++r) a(n + r, r) = std::sqrt(1e-9 * (1.0 + a.topRows(n).col(r).squaredNorm()));
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(rhs);
  coef_.assign(c.data(), c.data() + m);
  if (!c.allFinite()) coef_.assign(static_cast<std::size_t>(m), 0.0);
  double sq = 0.0;
  for (int i = 0; i < n; ++i) sq += std::pow(value(u[i]) - y[i], 2);
  rms_ = n > 0 ? std::sqrt(sq / n) : 0.0;
}

double ResponseSurface::value(const std::vector<double>& u) const {
  const auto b = basis(u);
  double v = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) v += coef_[i] * b[i];
  return v;
}

std::vector<double> ResponseSurface::gradient(const std::vector<double>& u) const {
  std::vector<double> g(p_);
  const double h = 1e-6;
  for (int j = 0; j < p_; ++j) {
    auto a = u, b = u;
    a[j] += h;
    b[j] -= h;
    g[j] = (value(a) - value(b)) / (2 * h);
  }
  return g;
}

// Each angle's surface is fitted to the evaluations that measured it.
Surfaces fit_surfaces(const std::vector<Evaluation>& evals, const EvaluationStore& store) {
  Surfaces s;
  for (int a = 0; a < 2; ++a) {
    std::vector<std::vector<double>> u;
    std::vector<double> y;
    for (const auto& e : evals)
      if (std::isfinite(e.mean[a])) {
        u.push_back(store.to_u(e.x));
        y.push_back(e.mean[a]);
      }
    s.angle[a].fit(u, y);
  }
  return s;
}

namespace {

struct SurrogateContext {
  const Surfaces* surfaces;
  const CalibrateSettings* settings;
};

double surrogate_objective(unsigned n, const double* u, double*, void* data) {
  const auto* c = static_cast<SurrogateContext*>(data);
  const std::vector<double> v(u, u + n);
  return calibration_objective(*c->settings, {c->surfaces->angle[0].value(v), c->surfaces->angle[1].value(v)});
}

// The minimum of the surrogate objective, multistart from the five best evaluations and the centre.
std::vector<double> propose(const Surfaces& surfaces, const EvaluationStore& store) {
  const auto& s = store.settings();
  const unsigned p = static_cast<unsigned>(s.parameters.size());
  SurrogateContext c{&surfaces, &s};
  std::vector<Evaluation> sorted = store.history();
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.objective < b.objective; });
  std::vector<std::vector<double>> starts{std::vector<double>(p, 0.5)};
  for (std::size_t i = 0; i < sorted.size() && i < 5; ++i) starts.push_back(store.to_u(sorted[i].x));
  std::vector<double> best;
  double best_f = HUGE_VAL;
  for (auto u : starts) {
    nlopt::opt opt(p >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, p);
    opt.set_lower_bounds(std::vector<double>(p, 0.0));
    opt.set_upper_bounds(std::vector<double>(p, 1.0));
    opt.set_min_objective(surrogate_objective, &c);
    opt.set_xtol_abs(1e-7);
    opt.set_maxeval(3000);
    double f = HUGE_VAL;
    try {
      opt.optimize(u, f);
    } catch (const std::exception&) {
      f = surrogate_objective(p, u.data(), nullptr, &c);
    }
    if (f < best_f) best_f = f, best = u;
  }
  return best;
}

}  // namespace

bool within_tolerance(const CalibrateSettings& s, const Evaluation& e) {
  for (int a = 0; a < 2; ++a)
    if (!(std::abs(e.mean[a] - s.targets[a].angle_deg) <= s.tolerance_rel * std::abs(s.targets[a].angle_deg)))
      return false;  // also an unmeasurable (NaN) angle
  return true;
}

void run_surrogate(EvaluationStore& store, CalibrateResult& r) {
  const auto& s = store.settings();
  std::vector<std::vector<double>> design;
  bool started = true;
  for (const auto& p : s.parameters) started = started && std::isfinite(p.start);
  if (started) design.push_back(start_point(store));
  if (s.initial_grid)
    for (const auto& g : grid_points(s)) design.push_back(g);
  store.evaluate(design, "design");
  for (int it = 0; it < s.max_evaluations; ++it) {
    if (within_tolerance(s, store.best())) {
      r.converged = true;
      r.stop_reason = "both angles within tolerance_rel";
      return;
    }
    const Surfaces surfaces = fit_surfaces(store.history(), store);
    const std::vector<double> u = propose(surfaces, store);
    if (store.evaluated_near(u)) {
      r.stop_reason = "surrogate proposes an evaluated point (stalled)";
      return;
    }
    store.evaluate_one(u, "surrogate");
  }
  r.converged = within_tolerance(s, store.best());
  r.stop_reason = r.converged ? "both angles within tolerance_rel" : "evaluation budget reached";
}

}  // namespace pb::calibration::detail
