// The calibration search on an analytic stand-in of the two experiments (known optimum
// mu_s = 0.7, k = 9e4 J/m3): strategies, resume, parallel evaluations, uncertainty, bad configs.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "calibration/calibrate.hpp"
#include "calibration/calibrate_config.hpp"
#include "io/input_error.hpp"

namespace fs = std::filesystem;
using namespace pb::calibration;

namespace {

// Smooth, mildly nonlinear angles; the seed adds +-0.2 deg so that seeds {1, 2} average it out.
std::array<double, 2> model(const std::vector<double>& x, std::uint64_t seed) {
  const double mu = x[0], kk = x[1] / 1e5, noise = seed % 2 ? 0.2 : -0.2;
  return {18.0 + 10.0 * mu + 5.0 * kk + 2.0 * mu * kk + noise, 20.0 + 12.0 * mu + 20.0 * kk - 3.0 * mu * mu + noise};
}

CalibrateSettings analytic_settings(Strategy strategy) {
  CalibrateSettings s;
  const auto t = model({0.7, 9e4}, 1), u = model({0.7, 9e4}, 2);
  s.targets[0].angle_deg = 0.5 * (t[0] + u[0]);
  s.targets[1].angle_deg = 0.5 * (t[1] + u[1]);
  s.parameters = {{"sliding_friction", 0.1, 1.0}, {"cohesion_energy_density", 0.0, 2e5}};
  s.seeds = {1, 2};
  s.strategy = strategy;
  s.max_evaluations = 40;
  s.tolerance_rel = 1e-3;
  s.experiment_hash = "analytic";
  return s;
}

double s_target(const CalibrateResult&, int angle) {
  return analytic_settings(Strategy::surrogate).targets[angle].angle_deg;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pb-calib-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(CalibrationSearch, SurrogateFindsTheKnownOptimum) {
  const auto r = calibrate(analytic_settings(Strategy::surrogate), model, "");
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_NEAR(r.parameters[0].value, 0.7, 0.01);
  EXPECT_NEAR(r.parameters[1].value, 9e4, 2e3);
  EXPECT_LT(std::abs(r.relative_error[0]), 1e-3);
  EXPECT_LT(std::abs(r.relative_error[1]), 1e-3);
  EXPECT_LE(r.evaluations.size(), 15u);  // 9 grid points + a few proposals
  EXPECT_NEAR(r.angles_std[0], 0.2 * std::sqrt(2.0), 1e-9);  // replicate std over the two seeds
  EXPECT_TRUE(r.determined);
  EXPECT_TRUE(std::isfinite(r.parameters[0].std) && r.parameters[0].std > 0);
}

TEST(CalibrationSearch, NloptBobyqaFromTheBestGridPoint) {
  auto s = analytic_settings(Strategy::nlopt);
  s.xtol_rel = 1e-6;
  s.ftol_abs = 1e-12;
  const auto r = calibrate(s, model, "");
  EXPECT_NEAR(r.parameters[0].value, 0.7, 0.01);
  EXPECT_NEAR(r.parameters[1].value, 9e4, 2e3);
  EXPECT_LT(r.objective, 1e-6);
  EXPECT_LE(r.evaluations.size(), 9u + 40u);
}

TEST(CalibrationSearch, NloptGlobalDirectWithinBudget) {
  auto s = analytic_settings(Strategy::nlopt);
  s.nlopt_algorithm = "GN_DIRECT_L";
  s.max_evaluations = 60;
  const auto r = calibrate(s, model, "");
  EXPECT_EQ(r.evaluations.size(), 60u);  // no initial grid for a global algorithm
  EXPECT_LT(r.objective, 1e-3);
}

TEST(CalibrationSearch, GridGivesTheBestDesignPoint) {
  auto s = analytic_settings(Strategy::grid);
  s.grid_points = {4, 3};
  const auto r = calibrate(s, model, "");
  ASSERT_EQ(r.evaluations.size(), 12u);
  for (const auto& e : r.evaluations) EXPECT_GE(e.objective, r.objective);
  EXPECT_EQ(r.evaluations[0].x[0], 0.1);
  EXPECT_EQ(r.evaluations.back().x[1], 2e5);
}

TEST(CalibrationSearch, ResumeReusesStoredEvaluations) {
  const fs::path dir = temp_dir("resume");
  std::atomic<int> calls{0};
  const AnglesFn counted = [&](const std::vector<double>& x, std::uint64_t seed) { ++calls; return model(x, seed); };
  auto s = analytic_settings(Strategy::surrogate);
  s.max_evaluations = 1;  // a run cut short
  calibrate(s, counted, dir.string());
  const int first = calls;
  EXPECT_EQ(first, 2 * 10);
  s.max_evaluations = 40;
  const auto full = calibrate(s, counted, dir.string());
  EXPECT_EQ(full.reused, 10);
  const auto fresh = calibrate(s, model, "");
  EXPECT_EQ(full.parameters[0].value, fresh.parameters[0].value);  // resuming does not change the path
  EXPECT_EQ(full.evaluations.size(), fresh.evaluations.size());
  calls = 0;
  const auto again = calibrate(s, counted, dir.string());
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.parameters[1].value, full.parameters[1].value);
  std::size_t files = 0;
  for (const auto& f : fs::directory_iterator(dir / "evaluations")) files += f.path().extension() == ".json";
  EXPECT_EQ(files, full.evaluations.size());
  s.experiment_hash = "other";  // another experiment config: nothing reused
  calls = 0;
  calibrate(s, counted, dir.string());
  EXPECT_GT(calls, 0);
  fs::remove_all(dir);
}

TEST(CalibrationSearch, ParallelEvaluationsGiveTheSameResult) {
  auto s = analytic_settings(Strategy::surrogate);
  const auto serial = calibrate(s, model, "");
  s.parallel_evaluations = 3;
  const auto parallel = calibrate(s, model, "");
  ASSERT_EQ(serial.evaluations.size(), parallel.evaluations.size());
  for (std::size_t i = 0; i < serial.evaluations.size(); ++i) {
    EXPECT_EQ(serial.evaluations[i].x, parallel.evaluations[i].x);
    EXPECT_EQ(serial.evaluations[i].mean, parallel.evaluations[i].mean);
    // File numbers are given in point order before a batch runs, not as the threads finish.
    EXPECT_EQ(serial.evaluations[i].index, parallel.evaluations[i].index);
  }
}

TEST(CalibrationSearch, DegenerateTargetsAreReported) {
  // Both angles depend on mu_s + k/1e5 only: a flat direction.
  const AnglesFn flat = [](const std::vector<double>& x, std::uint64_t) -> std::array<double, 2> {
    const double c = x[0] + x[1] / 1e5;
    return {15.0 + 8.0 * c, 20.0 + 13.0 * c};
  };
  auto s = analytic_settings(Strategy::grid);
  s.seeds = {1};
  const auto r = calibrate(s, flat, "");
  EXPECT_FALSE(r.determined);
  EXPECT_GT(r.condition_number, 1e3);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_FALSE(std::isfinite(r.parameters[0].std));
}

TEST(CalibrationSearch, UncertaintyFollowsTheLinearModel) {
  // Linear angles: std of the parameters is exactly J^-1 (measurement noise) J^-T.
  const AnglesFn linear = [](const std::vector<double>& x, std::uint64_t) -> std::array<double, 2> {
    return {10.0 + 20.0 * x[0], 30.0 + 10.0 * x[1]};
  };
  auto s = analytic_settings(Strategy::grid);
  s.parameters = {{"mu_s", 0.0, 1.0}, {"mu_r", 0.0, 1.0}};
  s.seeds = {1};
  s.targets[0].uncertainty_deg = 2.0;
  s.targets[1].uncertainty_deg = 0.5;
  const auto r = calibrate(s, linear, "");
  EXPECT_NEAR(r.parameters[0].std, 2.0 / 20.0, 1e-6);
  EXPECT_NEAR(r.parameters[1].std, 0.5 / 10.0, 1e-6);
}

TEST(CalibrationSearch, NewtonFromAFarStartInFewEvaluations) {
  auto s = analytic_settings(Strategy::newton);
  s.initial_grid = false;
  s.parameters[0].start = 0.3;
  s.parameters[1].start = 2e4;
  const auto r = calibrate(s, model, "");
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_NEAR(r.parameters[0].value, 0.7, 0.01);
  EXPECT_NEAR(r.parameters[1].value, 9e4, 2e3);
  // The start, one step along each parameter, then Newton steps on a mildly nonlinear model.
  EXPECT_LE(r.evaluations.size(), 8u);
  EXPECT_EQ(r.evaluations[0].phase, "design");
  EXPECT_TRUE(r.determined);
  EXPECT_EQ(r.jacobian_source.rfind("local linear model", 0), 0u) << r.jacobian_source;
}

// An angle an experiment cannot measure (NaN) is a poor point: the search goes on around it and
// the evaluation records it as not measured.
TEST(CalibrationSearch, AnUnmeasurableAngleIsAPoorPointNotAStop) {
  const AnglesFn flat_corner = [](const std::vector<double>& x, std::uint64_t seed) -> std::array<double, 2> {
    auto a = model(x, seed);
    if (x[0] < 0.2 && x[1] < 5e4) a[0] = std::numeric_limits<double>::quiet_NaN();  // a pile too flat to read
    return a;
  };
  const fs::path out = temp_dir("unmeasurable");
  const auto r = calibrate(analytic_settings(Strategy::surrogate), flat_corner, out.string());
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_NEAR(r.parameters[0].value, 0.7, 0.02);
  const auto& corner = r.evaluations[0];  // the grid's first point: (0.1, 0)
  ASSERT_EQ(corner.x[0], 0.1);
  ASSERT_EQ(corner.x[1], 0.0);
  EXPECT_TRUE(std::isnan(corner.mean[0]));
  EXPECT_EQ(corner.measured[0], 0u);
  EXPECT_EQ(corner.measured[1], 2u);
  // The unmeasurable repose counts as a relative error of -1.
  EXPECT_NEAR(corner.objective, 1.0 + std::pow((corner.mean[1] - s_target(r, 1)) / s_target(r, 1), 2), 1e-12);
  // Stored as null and read back as not measured on a rerun.
  const auto again = calibrate(analytic_settings(Strategy::surrogate), flat_corner, out.string());
  EXPECT_EQ(again.computed, 0);
  EXPECT_TRUE(std::isnan(again.evaluations[0].mean[0]));
  fs::remove_all(out);
}

// The slipping angle depends on k alone here: the notes say that it does not respond to mu_s,
// and mu_s is pinned by the repose angle with k taken from the slip.
TEST(CalibrationSearch, NotesSayWhichTargetPinsWhichParameter) {
  const AnglesFn slip_by_k = [](const std::vector<double>& x, std::uint64_t) -> std::array<double, 2> {
    return {15.0 + 10.0 * x[0] + 3.0 * x[1] / 1e5, 20.0 + 15.0 * x[1] / 1e5};
  };
  auto s = analytic_settings(Strategy::grid);
  s.seeds = {1};
  s.targets[0].angle_deg = 15.0 + 10.0 * 0.5 + 3.0;
  s.targets[1].angle_deg = 35.0;
  const auto r = calibrate(s, slip_by_k, "");
  ASSERT_TRUE(r.determined);
  ASSERT_EQ(r.determined_by.size(), 2u);
  EXPECT_EQ(r.determined_by[1], (std::vector<std::string>{"slip"}));  // k from the slip alone
  EXPECT_EQ(r.determined_by[0].front(), "repose");
  const auto has = [&](const std::string& text) {
    return std::any_of(r.notes.begin(), r.notes.end(), [&](const std::string& n) { return n.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("the slip angle does not respond to sliding_friction")) << ::testing::PrintToString(r.notes);
  EXPECT_FALSE(has("the repose angle does not respond"));
  // k = 1e5 is the grid's middle, mu_s 0.55 too: no bound note.
  EXPECT_FALSE(has("bound"));
}

TEST(CalibrationSearch, AParameterAtItsBoundIsFlagged) {
  auto s = analytic_settings(Strategy::newton);
  s.initial_grid = false;
  s.targets[1].angle_deg = 75.0;  // above the 69 deg the model reaches at the bounds' corner
  s.max_evaluations = 10;
  const auto r = calibrate(s, model, "");
  EXPECT_FALSE(r.converged);
  const auto has = [&](const std::string& text) {
    return std::any_of(r.notes.begin(), r.notes.end(), [&](const std::string& n) { return n.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("bound")) << ::testing::PrintToString(r.notes);
  EXPECT_TRUE(has("did not converge")) << ::testing::PrintToString(r.notes);
}

// Three free parameters and two targets: a curve of solutions, each point meeting both targets.
TEST(CalibrationSearch, MoreParametersThanTargetsGiveAFamilyOfSolutions) {
  const AnglesFn three = [](const std::vector<double>& x, std::uint64_t) -> std::array<double, 2> {
    return {18.0 + 10.0 * x[0] + 5.0 * x[1] / 1e5 + 8.0 * x[2], 20.0 + 2.0 * x[0] + 20.0 * x[1] / 1e5 + 10.0 * x[2]};
  };
  auto s = analytic_settings(Strategy::surrogate);
  s.parameters.push_back({"rolling_friction", 0.0, 0.5});
  s.grid_points = {3, 3, 3};
  s.seeds = {1};
  s.targets[0].angle_deg = 18.0 + 7.0 + 4.5 + 1.2;
  s.targets[1].angle_deg = 20.0 + 1.4 + 18.0 + 1.5;
  s.tolerance_rel = 1e-4;
  const auto r = calibrate(s, three, "");
  EXPECT_FALSE(r.determined);
  ASSERT_GE(r.solution_family.size(), 5u);
  for (const auto& x : r.solution_family) {
    const auto a = three(x, 1);
    EXPECT_NEAR(a[0], s.targets[0].angle_deg, 0.01);
    EXPECT_NEAR(a[1], s.targets[1].angle_deg, 0.01);
  }
  const auto& first = r.solution_family.front();
  const auto& last = r.solution_family.back();
  EXPECT_GT(std::abs(last[2] - first[2]), 0.1);  // it spans a good part of mu_r's range
}

namespace {

std::string quick_config(const std::string& extra) {
  const std::string src = POWDERBED_SOURCE_DIR;
  return "experiments:\n  repose: {file: " + src + "/data/quick/repose.yaml}\n  slip: {file: " + src +
         "/data/quick/slip.yaml}\n" + extra;
}

std::string error_of(const std::string& text) {
  try {
    parse_calibrate_config(pb::io::parse_yaml_text(text, "bad.yaml"));
  } catch (const pb::io::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CalibrationConfig, DefaultsAndParameters) {
  const auto c = parse_calibrate_config(pb::io::parse_yaml_text(
      quick_config("parameters:\n  mu_s: {lower: 0.2, upper: 0.9, start: 0.3}\n  k: {lower: 0, upper: 1e5}\n"
                   "  mu_r: {fixed: 0.1}\nseeds: [3, 4]\nstrategy: nlopt\nnlopt: {algorithm: GN_DIRECT_L}\n"),
      "ok.yaml"));
  ASSERT_EQ(c.settings.parameters.size(), 2u);
  EXPECT_EQ(c.settings.parameters[0].name, "sliding_friction");
  EXPECT_EQ(c.settings.parameters[1].name, "cohesion_energy_density");
  EXPECT_EQ(c.settings.fixed.at(0).name, "rolling_friction");
  EXPECT_EQ(c.settings.targets[0].angle_deg, 28.7);
  EXPECT_EQ(c.settings.targets[1].angle_deg, 41.6);
  EXPECT_EQ(c.settings.seeds, (std::vector<std::uint64_t>{3, 4}));
  EXPECT_EQ(c.settings.strategy, Strategy::nlopt);
  const auto d = parse_calibrate_config(pb::io::parse_yaml_text(quick_config(""), "d.yaml"));
  EXPECT_EQ(d.settings.strategy, Strategy::surrogate);
  EXPECT_EQ(d.settings.parameters.at(1).upper, 2e5);
  EXPECT_NE(d.settings.experiment_hash, c.settings.experiment_hash);  // the fixed mu_r changes it
}

TEST(CalibrationConfig, BadConfigsGiveOneLineErrors) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {quick_config("strategy: simplex\n"), "strategy"},
      {quick_config("parameters:\n  friction: {lower: 0, upper: 1}\n"), "friction"},
      {quick_config("parameters:\n  mu_s: {lower: 0.5, upper: 0.2}\n"), "upper"},
      {quick_config("nlopt: {algorithm: LN_FOO}\n"), "algorithm"},
      {quick_config("targets: {repose: {angle_deg: -3}}\n"), "angle_deg"},
      {quick_config("grid: {points: [3]}\n"), "points"},
      {quick_config("seeds: [1.5]\n"), "seeds"},
      {quick_config("budget: 3\n"), "budget"},
      {"experiments:\n  repose: {file: /nonexistent.yaml}\n  slip: {file: x.yaml}\n", "file"},
  };
  for (const auto& [text, key] : cases) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(e.rfind("bad.yaml", 0), 0u) << e;
  }
}

// A calibration without its targets uses the paper's angles, and says so; one with both says nothing.
TEST(CalibrationConfig, TargetsLeftOutAreThePapersAndAreNamed) {
  const auto none = parse_calibrate_config(pb::io::parse_yaml_text(quick_config(""), "c.yaml"));
  ASSERT_EQ(none.notices.size(), 1u);
  EXPECT_NE(none.notices[0].find("no targets in c.yaml"), std::string::npos) << none.notices[0];
  EXPECT_NE(none.notices[0].find("repose 28.7 deg, slip 41.6 deg"), std::string::npos) << none.notices[0];
  const auto one = parse_calibrate_config(
      pb::io::parse_yaml_text(quick_config("targets: {repose: {angle_deg: 30}}\n"), "c.yaml"));
  ASSERT_EQ(one.notices.size(), 1u);
  EXPECT_NE(one.notices[0].find("targets.slip.angle_deg"), std::string::npos) << one.notices[0];
  EXPECT_EQ(one.settings.targets[0].angle_deg, 30.0);
  const auto both = parse_calibrate_config(pb::io::parse_yaml_text(
      quick_config("targets: {repose: {angle_deg: 30}, slip: {angle_deg: 40}}\n"), "c.yaml"));
  EXPECT_TRUE(both.notices.empty());
}

// An experiment's `set:` must be a list of KEY=VALUE strings; a map in it is named, not a raw
// conversion error of the YAML library.
TEST(CalibrationConfig, ANonScalarInAnExperimentsSetListIsNamed) {
  const std::string src = POWDERBED_SOURCE_DIR;
  const std::string e = error_of("experiments:\n  repose: {file: " + src + "/data/quick/repose.yaml, set: [{a: 1}]}\n"
                                 "  slip: {file: " + src + "/data/quick/slip.yaml}\n");
  EXPECT_NE(e.find("bad.yaml:2: experiments.repose.set[0]: expected a KEY=VALUE string, got a map"), std::string::npos) << e;
  EXPECT_EQ(e.find("yaml-cpp"), std::string::npos) << e;
}

// Two equal keys in one map: the second would silently be dropped by the YAML parser. Both
// lines are named.
TEST(CalibrationConfig, ADuplicateKeyAnywhereNamesBothLines) {
  const std::string e = error_of(quick_config("seeds: [1]\nsearch: {tolerance_rel: 0.04}\nseeds: [2]\n"));
  EXPECT_NE(e.find("bad.yaml:6: seeds: expected each key once in a map, got 'seeds' again (first at line 4)"),
            std::string::npos)
      << e;
  const std::string m = error_of(quick_config("targets:\n  repose: {angle_deg: 30}\n  repose: {angle_deg: 31}\n"));
  EXPECT_NE(m.find("bad.yaml:6: targets.repose: expected each key once in a map, got 'repose' again (first at line 5)"), std::string::npos) << m;
}
