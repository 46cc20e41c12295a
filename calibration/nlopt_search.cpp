// NLopt strategy: any NLopt algorithm by name (default LN_BOBYQA, started from the start point or
// the best grid point; global ones such as GN_DIRECT_L need no start) on the normalised
// parameters, each objective value one evaluation (its seeds run in parallel). Stops on xtol_rel,
// ftol_abs or the evaluation budget.
#include <nlopt.hpp>
#include <stdexcept>

#include "calibration/search.hpp"

namespace pb::calibration::detail {

namespace {

struct Context {
  EvaluationStore* store;
};

double objective(unsigned n, const double* u, double* grad, void* data) {
  if (grad != nullptr) throw std::invalid_argument("calibration: NLopt algorithm needs gradients");
  auto* c = static_cast<Context*>(data);
  return c->store->evaluate_one(std::vector<double>(u, u + n), "nlopt").objective;
}

std::string describe(nlopt::result res) {
  switch (res) {
    case nlopt::XTOL_REACHED: return "xtol_rel reached";
    case nlopt::FTOL_REACHED: return "ftol_abs reached";
    case nlopt::MAXEVAL_REACHED: return "evaluation budget reached";
    case nlopt::STOPVAL_REACHED: return "objective below stopval";
    case nlopt::SUCCESS: return "success";
    default: return "nlopt result " + std::to_string(static_cast<int>(res));
  }
}

}  // namespace

void run_nlopt(EvaluationStore& store, CalibrateResult& r) {
  const auto& s = store.settings();
  const unsigned p = static_cast<unsigned>(s.parameters.size());
  nlopt::algorithm algorithm;
  try {
    algorithm = static_cast<nlopt::algorithm>(nlopt_algorithm_from_string(s.nlopt_algorithm.c_str()));
    if (static_cast<int>(algorithm) < 0) throw std::invalid_argument("");
  } catch (...) {
    throw std::invalid_argument("unknown NLopt algorithm " + s.nlopt_algorithm);
  }
  if (s.initial_grid && s.nlopt_algorithm.rfind("LN_", 0) == 0) store.evaluate(grid_points(s), "grid");
  // Stochastic algorithms (GN_CRS2_LM, GN_ISRES, ...) would seed from the clock: a fixed seed
  // makes every run, and every MPI rank, follow the same search.
  nlopt::srand(1);
  nlopt::opt opt(algorithm, p);
  opt.set_lower_bounds(std::vector<double>(p, 0.0));
  opt.set_upper_bounds(std::vector<double>(p, 1.0));
  Context c{&store};
  opt.set_min_objective(objective, &c);
  opt.set_xtol_rel(s.xtol_rel);
  opt.set_ftol_abs(s.ftol_abs);
  opt.set_maxeval(s.max_evaluations);
  opt.set_initial_step(std::vector<double>(p, 0.15));
  std::vector<double> u = start_point(store);
  double f = 0.0;
  try {
    r.stop_reason = describe(opt.optimize(u, f));
    r.converged = r.stop_reason.find("budget") == std::string::npos;
  } catch (const nlopt::roundoff_limited&) {
    r.stop_reason = "NLopt: roundoff limited";
  }
}

}  // namespace pb::calibration::detail
