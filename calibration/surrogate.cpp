// Surrogate strategy: quadratic least-squares response surfaces of both angles in the normalised
// parameters, fitted to every evaluation so far; NLopt minimises the objective of the surfaces,
// the proposed point is evaluated, the surfaces refitted; stops when both relative errors are
// below tolerance_rel, on the budget, or when the surfaces propose an evaluated point again.
#include <algorithm>
#include <cmath>
#include <nlopt.hpp>

#include "calibration/search.hpp"

namespace pb::calibration::detail {

bool solve(std::vector<std::vector<double>> a, std::vector<double>& b) {
  const std::size_t n = b.size();
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t piv = c;
    for (std::size_t r = c + 1; r < n; ++r)
      if (std::abs(a[r][c]) > std::abs(a[piv][c])) piv = r;
    if (std::abs(a[piv][c]) < 1e-300) return false;
    std::swap(a[c], a[piv]);
    std::swap(b[c], b[piv]);
    for (std::size_t r = 0; r < n; ++r) {
      if (r == c) continue;
      const double f = a[r][c] / a[c][c];
      for (std::size_t k = c; k < n; ++k) a[r][k] -= f * a[c][k];
      b[r] -= f * b[c];
    }
  }
  for (std::size_t c = 0; c < n; ++c) b[c] /= a[c][c];
  return true;
}

bool invert(std::vector<std::vector<double>>& a) {
  const std::size_t n = a.size();
  std::vector<std::vector<double>> inv(n, std::vector<double>(n, 0.0));
  for (std::size_t c = 0; c < n; ++c) {
    std::vector<double> e(n, 0.0);
    e[c] = 1.0;
    if (!solve(a, e)) return false;
    for (std::size_t r = 0; r < n; ++r) inv[r][c] = e[r];
  }
  a = inv;
  return true;
}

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
  const std::size_t m = basis(std::vector<double>(p_, 0.0)).size();
  std::vector<std::vector<double>> ata(m, std::vector<double>(m, 0.0));
  std::vector<double> aty(m, 0.0);
  for (int i = 0; i < n; ++i) {
    const auto b = basis(u[i]);
    for (std::size_t r = 0; r < m; ++r) {
      aty[r] += b[r] * y[i];
      for (std::size_t c = 0; c < m; ++c) ata[r][c] += b[r] * b[c];
    }
  }
  for (std::size_t r = 0; r < m; ++r) ata[r][r] += 1e-9 * (1.0 + ata[r][r]);  // tiny ridge
  coef_ = aty;
  if (!solve(ata, coef_)) coef_.assign(m, 0.0);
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
