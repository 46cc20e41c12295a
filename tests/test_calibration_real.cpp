// A real (small) calibration on the quick presets, shrunk further: the search must lower the
// objective from its far start, store its evaluations, and a rerun must reuse all of them.
// (LN_BOBYQA moves a start closer than its initial step, 0.15 of the range, to a bound inward:
// mu_s 0.15 is evaluated at 0.235.) Measured: objective 0.848 -> 0.532 in 3 evaluations, 56 s.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "calibration/calibrate_config.hpp"

namespace fs = std::filesystem;
using namespace pb::calibration;

TEST(CalibrationReal, QuickSearchLowersTheErrorAndResumes) {
  const std::string src = POWDERBED_SOURCE_DIR;
  const CalibrateConfig c = load_calibrate_config(
      src + "/data/quick/calibrate.yaml",
      {"strategy=nlopt", "search.initial_grid=false", "search.max_evaluations=3",
       "parameters.sliding_friction.start=0.15", "parameters.cohesion_energy_density.start=0",
       "parallel.evaluations=2", "parallel.threads=2"});
  const fs::path dir = fs::temp_directory_path() / ("pb-calib-real-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrateResult r = calibrate(c.settings, make_experiment_angles(c), dir.string());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.evaluations.size(), 3u);
  const Evaluation& start = r.evaluations.front();
  std::printf("start mu_s %.3g k %.3g: repose %.2f slip %.2f (objective %.4f)\n", start.x[0], start.x[1],
              start.mean[0], start.mean[1], start.objective);
  for (const auto& e : r.evaluations)
    std::printf("  eval %d: mu_s %.3g k %.3g -> repose %.2f slip %.2f objective %.4f (%.1f s)\n", e.index, e.x[0],
                e.x[1], e.mean[0], e.mean[1], e.objective, e.wall_time);
  std::printf("best objective %.4f, %.1f s wall\n", r.objective, wall);
  EXPECT_LT(r.objective, start.objective);
  EXPECT_TRUE(fs::exists(dir / "evaluations" / "0000.json"));

  const CalibrateResult again = calibrate(c.settings, make_experiment_angles(c), dir.string());
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.reused, 3);
  EXPECT_EQ(again.parameters[0].value, r.parameters[0].value);
  EXPECT_EQ(again.objective, r.objective);
  fs::remove_all(dir);
}
