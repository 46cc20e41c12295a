#pragma once
// Calibration of material parameters: a search over the free parameters (default mu_s
// and k) so that the virtual angle of repose and slipping angle match the measured ones.
//
// The experiment is an injectable function `AnglesFn` (x, seed) -> {repose, slip} so that tests can
// replace run_repose/run_slip by an analytic stand-in. Every evaluation (one parameter set, all
// seeds) is stored in OUT/evaluations/NNNN.json and reused on a rerun with the same OUT (matched
// by parameter values, seeds and the experiments' config hash). Strategies: grid, nlopt, surrogate.
// Evaluations run on threads and, under mpirun, over MPI ranks with the serial result (search.hpp).
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace pb::calibration {

struct CalibrationTarget {
  std::string name;           // "repose" | "slip"
  double angle_deg = 0.0;     // measured
  double uncertainty_deg = 1.0;  // measurement standard uncertainty
  double weight = 1.0;        // of the squared relative error in the objective
};

struct FreeParameter {
  std::string name;  // a material key: sliding_friction, cohesion_energy_density, rolling_friction, ...
  double lower = 0.0, upper = 1.0;
  double start = std::numeric_limits<double>::quiet_NaN();  // optional start point
};

struct FixedParameter {
  std::string name;
  double value = 0.0;
};

enum class Strategy { grid, nlopt, surrogate, newton };
const char* to_string(Strategy s);

struct CalibrateSettings {
  std::array<CalibrationTarget, 2> targets{{{"repose", 28.7, 1.0, 1.0}, {"slip", 41.6, 1.0, 1.0}}};
  std::vector<FreeParameter> parameters;  // at least one
  std::vector<FixedParameter> fixed;      // applied to the materials before every evaluation
  std::vector<std::uint64_t> seeds{1};    // replicates of every evaluation (common random numbers)
  Strategy strategy = Strategy::surrogate;
  std::vector<int> grid_points{3, 3};  // per free parameter (grid strategy; initial design of the others)
  bool initial_grid = true;            // nlopt/surrogate: evaluate the grid first
  std::string nlopt_algorithm = "LN_BOBYQA";
  int max_evaluations = 20;  // nlopt/surrogate: evaluations after the initial grid
  double xtol_rel = 1e-3;    // nlopt: on the normalised parameters
  double ftol_abs = 1e-6;    // nlopt: on the objective
  double tolerance_rel = 0.04;  // surrogate, newton: stop when both relative errors are below
  double newton_step = 0.2;     // newton: the design's step along each parameter, of its range
  double newton_trust = 0.5;    // newton: longest step per parameter, of its range
  int parallel_evaluations = 1;  // tasks (parameter set x seed) at once, per MPI rank
  int threads = 0;               // OpenMP threads per rank (0: all); each task gets threads / parallel
  std::string experiment_hash;   // of the experiments' resolved configs (matches stored evaluations)
};

// The two angles (deg) of one parameter set (values of `parameters`, in order) for one seed.
using AnglesFn = std::function<std::array<double, 2>(const std::vector<double>& x, std::uint64_t seed)>;

struct Evaluation {
  int index = 0;  // file number
  std::vector<double> x;
  std::vector<std::uint64_t> seeds;
  std::vector<std::array<double, 2>> per_seed;
  // Over the seeds that measured the angle (std: sample standard deviation, 0 for one seed); NaN
  // when no seed could (the experiment returned NaN: e.g. a pile too flat for the five-point fit).
  std::array<double, 2> mean{}, std{};
  std::array<std::size_t, 2> measured{};  // seeds that measured each angle
  double objective = 0.0;
  double wall_time = 0.0;  // s, summed over seeds
  bool reused = false;     // read from OUT/evaluations
  std::string phase;       // grid | nlopt | surrogate | start
};

struct ParameterEstimate {
  std::string name;
  double value = 0.0;
  double std = 0.0;  // from the Jacobian, replicate and measurement noise (inf: not determined)
  double lower = 0.0, upper = 0.0;
};

struct CalibrateResult {
  std::vector<ParameterEstimate> parameters;  // at the best evaluation
  std::array<double, 2> angles{}, angles_std{}, relative_error{};
  double objective = 0.0;
  int best_index = -1;
  std::vector<Evaluation> evaluations;  // in order of the search
  int computed = 0, reused = 0;
  double wall_time = 0.0;                   // s of this run
  std::vector<std::vector<double>> jacobian;  // [angle][parameter], deg per unit
  std::string jacobian_source;              // the model it was taken from
  double condition_number = 0.0;            // of the Jacobian scaled by bounds and targets
  bool determined = false;                  // the targets pin every free parameter
  std::vector<std::vector<std::string>> determined_by;  // per parameter: the targets that pin it
  // More free parameters than targets: parameter sets (x) along which the model meets both targets.
  std::vector<std::vector<double>> solution_family;
  // Plain-language warnings: a target that does not respond to a parameter, a parameter at or
  // near a bound, a search that did not converge, an unmeasurable angle.
  std::vector<std::string> notes;
  bool converged = false;
  std::string stop_reason;
};

// Weighted sum of squared relative errors of the angles. An unmeasurable (NaN) angle counts as a
// relative error of -1 (as if it were 0 deg): a poor point, never the best one.
double calibration_objective(const CalibrateSettings& s, const std::array<double, 2>& angles);

// Throws std::invalid_argument on inconsistent settings.
void validate(const CalibrateSettings& s);

// Called once an evaluation is done (computed or reused), on every MPI rank; a progress line.
using EvaluationObserver = std::function<void(const Evaluation&)>;

// Runs the search; out_dir empty: nothing stored, nothing reused.
CalibrateResult calibrate(const CalibrateSettings& s, const AnglesFn& angles, const std::string& out_dir,
                          const EvaluationObserver& on_evaluation = {});

}  // namespace pb::calibration
