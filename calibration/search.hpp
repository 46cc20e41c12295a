#pragma once
// Internals of calibrate(): the evaluation store (cache and storage: calibrate_store.cpp; batches
// run on threads and MPI ranks: calibrate_batch.cpp) and the strategies (grid.cpp,
// nlopt_search.cpp, surrogate.cpp). Parameters are searched in normalised coordinates u in [0, 1]^p
// (x = lower + u (upper - lower)).
//
// Under MPI every rank runs the same deterministic search and asks the store for the same batches;
// the store splits each batch's (point, seed) tasks among the ranks and sums the results over
// them, so every rank continues with identical evaluations.
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "calibration/calibrate.hpp"
#include "parallel/mpi_world.hpp"

namespace pb::calibration::detail {

class EvaluationStore {
 public:
  EvaluationStore(const CalibrateSettings& s, AnglesFn fn, std::string out_dir, EvaluationObserver observer = {});
  // Evaluates every point (u coordinates), reusing stored ones; parallel over (point, seed) tasks,
  // on threads and over MPI ranks. Every rank must call it with the same points.
  std::vector<Evaluation> evaluate(const std::vector<std::vector<double>>& u, const std::string& phase);
  Evaluation evaluate_one(const std::vector<double>& u, const std::string& phase);
  const std::vector<Evaluation>& history() const { return history_; }
  const Evaluation& best() const;
  int computed() const { return computed_; }
  int reused() const { return reused_; }
  std::vector<double> to_x(const std::vector<double>& u) const;
  std::vector<double> to_u(const std::vector<double>& x) const;
  // Whether a point within `tolerance` (Euclidean, in u) of u was evaluated already: a search
  // that proposes it again has stalled.
  bool evaluated_near(const std::vector<double>& u, double tolerance = 1e-4) const;
  const CalibrateSettings& settings() const { return s_; }

 private:
  struct Task {
    std::size_t point, seed;
  };
  struct Batch;  // calibrate_batch.cpp
  std::string key(const std::vector<double>& x) const;
  void load();
  void check_ranks_agree(const std::string& what, const std::vector<std::string>& keys) const;
  void store(const Evaluation& e) const;
  void finish(Evaluation& e) const;
  Batch prepare(const std::vector<std::vector<double>>& points, const std::string& phase);
  void run_local(Batch& b);
  void gather(Batch& b);

  const CalibrateSettings& s_;
  parallel::World world_;
  AnglesFn fn_;
  std::string out_;
  EvaluationObserver observer_;
  void notify(const Evaluation& e) const {
    if (observer_) observer_(e);
  }
  std::map<std::string, Evaluation> stored_;
  std::vector<Evaluation> history_;
  int next_index_ = 0, computed_ = 0, reused_ = 0;
  std::mutex mutex_;
};

// Quadratic least-squares response surface of one angle in u (linear or constant if too few points).
class ResponseSurface {
 public:
  void fit(const std::vector<std::vector<double>>& u, const std::vector<double>& y);
  double value(const std::vector<double>& u) const;
  std::vector<double> gradient(const std::vector<double>& u) const;  // d/du
  int terms() const { return static_cast<int>(coef_.size()); }
  double rms_residual() const { return rms_; }

 private:
  std::vector<double> basis(const std::vector<double>& u) const;
  int p_ = 0, order_ = 0;
  std::vector<double> coef_;
  double rms_ = 0.0;
};

struct Surfaces {
  ResponseSurface angle[2];
};
Surfaces fit_surfaces(const std::vector<Evaluation>& evals, const EvaluationStore& store);

// Both angles of `e` within tolerance_rel of their targets (false if one is unmeasurable).
bool within_tolerance(const CalibrateSettings& s, const Evaluation& e);

// A linear model of both angles about `centre` (u coordinates): angle ~ value + jacobian (u - centre),
// weighted least squares over the evaluations that measured both angles, nearest weighing most.
struct LocalPlane {
  bool valid = false;
  double value[2] = {0.0, 0.0};
  std::vector<std::vector<double>> jacobian;  // [angle][parameter], deg per unit u
  std::size_t points = 0;
};
LocalPlane fit_local_plane(const std::vector<Evaluation>& evals, const EvaluationStore& store,
                           const std::vector<double>& centre);

// The u points of the n x m x ... grid over the bounds.
std::vector<std::vector<double>> grid_points(const CalibrateSettings& s);

// Strategies: each runs its evaluations through the store and sets converged / stop_reason.
void run_grid(EvaluationStore& store, CalibrateResult& r);
void run_nlopt(EvaluationStore& store, CalibrateResult& r);
void run_surrogate(EvaluationStore& store, CalibrateResult& r);
void run_newton(EvaluationStore& store, CalibrateResult& r);

// After the search (r.parameters, r.converged, r.stop_reason set): the Jacobian of the strategy's
// model at the best evaluation, the parameters' std, which targets determine each parameter, the
// family of solutions for more parameters than targets, and the notes (identifiability.cpp).
void assess_identifiability(const EvaluationStore& store, CalibrateResult& r);

// The start point in u: the parameters' start values, else the best evaluation, else the centre.
std::vector<double> start_point(const EvaluationStore& store);

}  // namespace pb::calibration::detail
