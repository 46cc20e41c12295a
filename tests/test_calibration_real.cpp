// A real (small) calibration on the quick presets: from the far start, the Newton design (the
// start and a step along each parameter) and one Newton step must lower the objective, store the
// evaluations, and a rerun must reuse all of them.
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
      src + "/data/quick/calibrate.yaml", pb::io::command_line_assignments(
      {"strategy=newton", "search.max_evaluations=1", "parallel.evaluations=2", "parallel.threads=2",
       // Smaller experiments than the quick preset's, read the same way: a 0.3 mm pile (its height
       // angle: too small for five points) and an 8 x 8 d layer tilted in one fast ramp.
       "experiments.repose.set=[base.diameter=0.3e-3,settle.max_time=0.02,settle.rest_window=0.5e-3,"
       "settle.rest_energy_per_particle=1.0e-15,extractor.angle=height]",
       "experiments.slip.set=[layer.thickness_diameters=3,layer.length_diameters=8,layer.width_diameters=8,"
       "settle.max_time=0.01,settle.rest_window=0.5e-3,onset.creep_onset.enabled=false,"
       "onset.uniform_slip.approach_rate_deg_per_s=0,onset.uniform_slip.rate_deg_per_s=1000]"}));
  const fs::path dir = fs::temp_directory_path() / ("pb-calib-real-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrateResult r = calibrate(c.settings, make_experiment_angles(c), dir.string());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.evaluations.size(), 4u);
  const Evaluation& start = r.evaluations.front();
  std::printf("start mu_s %.3g k %.3g: repose %.2f slip %.2f (objective %.4f)\n", start.x[0], start.x[1],
              start.mean[0], start.mean[1], start.objective);
  for (const auto& e : r.evaluations)
    std::printf("  eval %d: mu_s %.3g k %.3g -> repose %.2f slip %.2f objective %.4f (%.1f s)\n", e.index, e.x[0],
                e.x[1], e.mean[0], e.mean[1], e.objective, e.wall_time);
  std::printf("best objective %.4f, %.1f s wall\n", r.objective, wall);
  EXPECT_LT(r.objective, start.objective);
  EXPECT_EQ(r.evaluations.back().phase, "newton");
  EXPECT_TRUE(fs::exists(dir / "evaluations" / "0000.json"));

  const CalibrateResult again = calibrate(c.settings, make_experiment_angles(c), dir.string());
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.reused, 4);
  EXPECT_EQ(again.parameters[0].value, r.parameters[0].value);
  EXPECT_EQ(again.objective, r.objective);
  fs::remove_all(dir);
}
