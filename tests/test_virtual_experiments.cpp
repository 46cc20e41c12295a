// The virtual calibration experiments (calibration/): configs, the repose pile and the slipping
// layer on small systems, and the `powderbed repose` / `powderbed slip` commands.
// Real-pile tests use tiny systems (a few hundred particles) so that the file runs in about a minute.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <omp.h>
#include <sstream>
#include <string>

#include "calibration/config.hpp"
#include "calibration/repose.hpp"
#include "calibration/slip.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/yaml_reader.hpp"

namespace fs = std::filesystem;
using namespace pb::calibration;
using namespace pb::powder;

namespace {

constexpr double degree = std::numbers::pi / 180.0;
const std::string source_dir = POWDERBED_SOURCE_DIR;

// ---- Configs ----

std::string quick_text(const std::string& name) {
  std::ifstream in(source_dir + "/data/quick/" + name);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The InputError of parsing `text` after `overrides`, as one line.
template <class Parse>
std::string error_of(const std::string& text, const std::vector<std::string>& overrides, Parse parse) {
  try {
    pb::io::YamlDocument doc = pb::io::parse_yaml_text(text, "exp.yaml");
    pb::io::apply_overrides(doc, overrides);
    parse(doc);
  } catch (const pb::io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  ADD_FAILURE() << "no error";
  return "";
}

std::string repose_error(const std::vector<std::string>& overrides, const std::string& text = quick_text("repose.yaml")) {
  return error_of(text, overrides, [](const pb::io::YamlDocument& d) { parse_repose_config(d); });
}
std::string slip_error(const std::vector<std::string>& overrides, const std::string& text = quick_text("slip.yaml")) {
  return error_of(text, overrides, [](const pb::io::YamlDocument& d) { parse_slip_config(d); });
}

TEST(ExperimentConfig, PresetsParse) {
  for (const char* dir : {"quick", "paper"}) {
    const std::string base = source_dir + "/data/" + dir + "/";
    const ReposeConfig r = load_repose_config(base + "repose.yaml");
    EXPECT_GT(r.setup.base_diameter, 0.0);
    EXPECT_NEAR(r.powder.mean_diameter(), 25e-6, 1e-9);
    EXPECT_EQ(r.powder.powder.sliding_friction, 0.7);
    EXPECT_EQ(r.powder.powder.cohesion_energy_density, 9e4);
    const SlipConfig s = load_slip_config(base + "slip.yaml");
    EXPECT_GT(s.setup.layer.thickness_diameters, 0.0);
    EXPECT_EQ(s.powder.wall.sliding_friction, 0.7);  // the plate has the powder's material
  }
}

TEST(ExperimentConfig, OverridesReachTheMaterialsAndTheWall) {
  pb::io::YamlDocument doc = pb::io::parse_yaml_text(quick_text("repose.yaml"), "exp.yaml");
  pb::io::apply_overrides(doc, {"materials.powder.sliding_friction=0.5", "seed=7", "base.diameter=0.5e-3"});
  const ReposeConfig c = parse_repose_config(doc);
  EXPECT_EQ(c.powder.powder.sliding_friction, 0.5);
  EXPECT_EQ(c.powder.wall.sliding_friction, 0.5);  // base.material: powder
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.setup.base_diameter, 0.5e-3);
  EXPECT_NE(c.resolved_yaml.find("0.5"), std::string::npos);
}

TEST(ExperimentConfig, BadValuesGiveOneLineErrors) {
  std::string e = repose_error({"base.diameter=-1"});
  EXPECT_NE(e.find("exp.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("base.diameter"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number > 0"), std::string::npos) << e;
  EXPECT_NE(repose_error({"cloud.shape=pyramid"}).find("cloud.shape (from --set): expected one of cone, cylinder"), std::string::npos);
  EXPECT_NE(repose_error({"cloud.packing=0.6"}).find("cloud.packing"), std::string::npos);
  EXPECT_NE(repose_error({"base.material=steel"}).find("base.material (from --set): expected the name of a material"), std::string::npos);
  EXPECT_NE(repose_error({"powder.number_fractions=[0.5, 0.5, 0.5, 0.5]"}).find("powder.number_fractions"), std::string::npos);
  EXPECT_NE(repose_error({"powder.diameters=[13e-6, 21e-6]"}).find("as many entries as diameters"), std::string::npos);
  EXPECT_NE(repose_error({"settle.max_time=1e-4"}).find("settle.max_time"), std::string::npos);
  EXPECT_NE(repose_error({"extractor.band_high=0.1"}).find("extractor.band_high"), std::string::npos);
  EXPECT_NE(repose_error({"timestep=1e-6"}).find("timestep (from --set): time step"), std::string::npos);
  EXPECT_NE(repose_error({"materials.powder.restitution=0"}).find("materials.powder.restitution"), std::string::npos);
  EXPECT_NE(slip_error({"layer.length_diameters=2"}).find("layer.length_diameters (from --set): expected at least"), std::string::npos);
  EXPECT_NE(slip_error({"plate.surface=sandpaper"}).find("plate.surface (from --set): expected one of smooth, glued_layer"),
            std::string::npos);
  EXPECT_NE(slip_error({"onset.uniform_slip.rate_deg_per_s=0"}).find("onset.uniform_slip.rate_deg_per_s"), std::string::npos);
  EXPECT_NE(slip_error({"onset.uniform_slip.max_deg=95"}).find("onset.uniform_slip.max_deg"), std::string::npos);
  EXPECT_NE(slip_error({"onset.uniform_slip.moved_fraction=1.5"}).find("onset.uniform_slip.moved_fraction"), std::string::npos);
  EXPECT_NE(slip_error({"onset.creep_onset.high_deg=95"}).find("onset.creep_onset.high_deg"), std::string::npos);
  EXPECT_NE(slip_error({"layer.periodic=[true]"}).find("layer.periodic (from --set): expected a list of 2 booleans"), std::string::npos);
  EXPECT_NE(slip_error({"plate.material=glass"}).find("plate.material"), std::string::npos);
  // Misspelt keys in the file name the line.
  std::string text = quick_text("slip.yaml");
  text.replace(text.find("hold_time"), 9, "hold_tme");
  e = slip_error({}, text);
  EXPECT_NE(e.find("onset.creep_onset.hold_tme: expected one of"), std::string::npos) << e;
  EXPECT_NE(e.find("exp.yaml:"), std::string::npos) << e;
  // An override of a key that does not exist anywhere.
  e = repose_error({"nonsense.key=1"});
  EXPECT_NE(e.find("nonsense"), std::string::npos) << e;
}

// ---- Repose: a tiny real pile ----

PowderSpec tiny_powder(double mu_s, double mu_r, double k) {
  PowderSpec p = paper_powder_spec();
  p.powder.sliding_friction = mu_s;
  p.powder.rolling_friction = mu_r;
  p.powder.cohesion_energy_density = k;
  p.wall = p.powder;
  return p;
}

ReposeSetup tiny_pile() {
  ReposeSetup s;
  s.base_diameter = 0.3e-3;  // 12 mean diameters
  s.cloud.angle_deg = 55.0;
  s.cloud.packing = 0.40;
  s.settle.rest_energy_per_particle = 1e-15;
  s.settle.rest_window = 0.5e-3;
  s.settle.max_time = 0.05;  // the mu_s 0.8 pile of seed 1 comes to rest after 0.022-0.031 s
  return s;
}

// On a 12-diameter base a low-friction pile is only two or three diameters high: too low for a
// five-point slope (the extractor reports "no slope" rather than inventing one). The trend is
// asserted on the height angle atan(H / R) (the lab's reading of the same pile), which any pile has;
// the five-point angle of the steeper pile must agree with it to a few degrees.
TEST(ReposeExperiment, AngleRisesWithSlidingFriction) {
  const ReposeResult low = run_repose(tiny_powder(0.2, 0.15, 0.0), tiny_pile(), 1);
  const ReposeResult high = run_repose(tiny_powder(0.8, 0.15, 0.0), tiny_pile(), 1);
  std::printf("repose mu_s 0.2: %.2f deg (height %.2f, settled %d after %.4f s), mu_s 0.8: %.2f deg (height %.2f, "
              "settled %d after %.4f s); %.1f + %.1f s\n",
              low.angle_deg, low.height_angle_deg, low.settled, low.settle_time, high.angle_deg, high.height_angle_deg,
              high.settled, high.settle_time, low.wall_time, high.wall_time);
  EXPECT_EQ(low.particles_inserted, high.particles_inserted);  // the same cloud
  EXPECT_TRUE(low.settled && high.settled);
  EXPECT_GT(high.height_angle_deg, low.height_angle_deg + 4.0);
  EXPECT_GT(high.particles, low.particles);  // more of the cloud stays on the base
}

// A 12-diameter pile is a handful of particles on its flanks: its five-point angle moves by several
// degrees from one cloud to the next (seeds 1-4 differed from the height angle by 0.5-7.3 deg).
// One flank can also be too short for a five-point fit; the extractor then says so rather than
// inventing a slope (seeds 2 and 3 after the force sums' order changed, 2026-12-16). The trend is
// asserted on the height angle over three seeds, and the five-point angle, where there is one,
// must agree with the height angle of its pile within that seed-to-seed spread.
TEST(ReposeExperiment, AngleRisesWithRollingFriction) {
  double low_height = 0.0, high_height = 0.0, high_fit = 0.0, fitted_height = 0.0;
  int fits = 0;
  const int seeds = 3;
  for (int seed = 1; seed <= seeds; ++seed) {
    const ReposeResult low = run_repose(tiny_powder(0.5, 0.02, 0.0), tiny_pile(), seed);
    const ReposeResult high = run_repose(tiny_powder(0.5, 0.4, 0.0), tiny_pile(), seed);
    std::printf("seed %d: repose mu_r 0.02: %.2f deg (height %.2f), mu_r 0.4: %.2f deg (height %.2f); %.1f + %.1f s\n",
                seed, low.angle_deg, low.height_angle_deg, high.angle_deg, high.height_angle_deg, low.wall_time,
                high.wall_time);
    if (!high.angle_valid) std::printf("seed %d: no five-point angle: %s\n", seed, high.extraction.problem.c_str());
    low_height += low.height_angle_deg / seeds;
    high_height += high.height_angle_deg / seeds;
    if (high.angle_valid) high_fit += high.angle_deg, fitted_height += high.height_angle_deg, ++fits;
  }
  EXPECT_GT(high_height, low_height + 4.0);
  ASSERT_GE(fits, 1);
  EXPECT_NEAR(high_fit / fits, fitted_height / fits, 8.0);
}

TEST(ReposeExperiment, DeterministicForASeedAndAnyThreadCount) {
  ReposeSetup s = tiny_pile();
  s.settle.max_time = 2e-3;  // the first part of the fall is enough to compare
  omp_set_num_threads(1);
  const ReposeResult a = run_repose(tiny_powder(0.7, 0.15, 9e4), s, 3);
  omp_set_num_threads(2);
  const ReposeResult b = run_repose(tiny_powder(0.7, 0.15, 9e4), s, 3);
  const ReposeResult c = run_repose(tiny_powder(0.3, 0.15, 9e4), s, 3);  // other material, same seed
  omp_set_num_threads(1);
  ASSERT_EQ(a.final_state->particles().size(), b.final_state->particles().size());
  const auto& pa = a.final_state->particles();
  const auto& pb_ = b.final_state->particles();
  for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(pa.position[i], pb_.position[i]);
  EXPECT_EQ(a.angle_deg, b.angle_deg);
  EXPECT_EQ(a.particles_inserted, c.particles_inserted);
  const ReposeResult other_seed = run_repose(tiny_powder(0.7, 0.15, 9e4), s, 4);
  EXPECT_NE(other_seed.final_state->particles().position[0], pa.position[0]);
}

// ---- Slip: small layers against statics ----
//
// Without cohesion a layer on a smooth plate has two ways to go down: its bottom particles slide on
// the plate, which needs tan(theta) > mu_plate, or they roll, which against the constant
// directional torque model (M = mu_r R F_n, R* = R_i on a wall) needs tan(theta) > mu_r. With
// mu_r 1.0 (rolling at 45 deg) a layer on a plate of friction 0.3 can only slide, as one block, at
// atan(0.3) = 16.70 deg.
//
// Ramped at a rate r, a block that starts to slide at theta_c accelerates at g r t / cos(theta_c)
// (to first order in the tilt past theta_c), so its mass-mean velocity reaches the criterion's
// threshold v a time sqrt(2 v cos(theta_c) / (g r)) later: the reading lies above theta_c by at
// most sqrt(2 v r cos(theta_c) / g) (1.67 deg at 250 deg/s for 1 mm/s), and that lag falls as
// sqrt(r). Reading at two rates and extrapolating a + b sqrt(r) to r = 0 gives theta_c itself.

PowderSpec block_powder(double mu_plate, double k) {
  PowderSpec p = tiny_powder(0.5, 1.0, k);
  p.wall.name = "plate";
  p.wall.sliding_friction = mu_plate;
  return p;
}

SlipSetup small_layer(double thickness_diameters, double rate_deg_per_s) {
  SlipSetup s;
  s.plate_surface = PlateSurface::smooth;  // the statics of a bare plate
  s.layer.thickness_diameters = thickness_diameters;
  s.layer.length_diameters = 8.0;
  s.layer.width_diameters = 8.0;
  s.settle.rest_energy_per_particle = 1e-16;
  s.settle.rest_window = 0.5e-3;
  s.settle.max_time = 0.03;
  s.creep.enabled = false;
  s.uniform.rate_deg_per_s = rate_deg_per_s;
  s.uniform.approach_rate_deg_per_s = 2000.0;
  s.uniform.approach_margin_deg = 4.0;
  return s;
}

double limit_deg(double mu) { return std::atan(mu) / degree; }

double lag_bound_deg(double rate_deg_per_s, double theta_deg, double velocity) {
  return std::sqrt(2.0 * velocity * rate_deg_per_s * degree * std::cos(theta_deg * degree) / 9.81) / degree;
}

TEST(SlipExperiment, ALayerThatCannotRollSlidesAtThePlateFriction) {
  const double theta_c = limit_deg(0.3);
  double reading[2];
  const double rates[2] = {250.0, 125.0};
  for (int i = 0; i < 2; ++i) {
    const SlipResult r = run_slip(block_powder(0.3, 0.0), small_layer(2.0, rates[i]), 1);
    std::printf("block on mu 0.3 at %.0f deg/s: %.2f deg (statics %.2f, lag bound %.2f); %zu particles, %.1f s\n",
                rates[i], r.angle_deg, theta_c, lag_bound_deg(rates[i], theta_c, 1e-3), r.particles, r.wall_time);
    ASSERT_TRUE(r.found);
    reading[i] = r.angle_deg;
    EXPECT_GE(r.angle_deg, theta_c - 0.3);  // statics: no slip below atan(mu), within the 0.3 deg of elastic creep
    EXPECT_LE(r.angle_deg, theta_c + lag_bound_deg(rates[i], theta_c, 1e-3) + 0.1);  // 0.1 deg: the layer is not rigid
  }
  // Halving the rate moves the reading by less than the 0.5 deg the preset's rate is chosen for
  // (the theory's bound: 1.67 - 1.18 = 0.49 deg).
  EXPECT_LE(std::abs(reading[0] - reading[1]), 0.5);
  // a + b sqrt(r) through both readings, at r = 0.
  const double b = (reading[0] - reading[1]) / (std::sqrt(rates[0]) - std::sqrt(rates[1]));
  const double quasi_static = reading[0] - b * std::sqrt(rates[0]);
  std::printf("extrapolated to rate 0: %.2f deg\n", quasi_static);
  EXPECT_NEAR(quasi_static, theta_c, 0.4);
}

// On a rough plate (its contact layer glued) the layer cannot slide at the plate: it holds far past
// the plate's friction limit, which on a smooth plate sets the angle (plus the ramp's lag).
TEST(SlipExperiment, OnARoughPlateTheLayerDoesNotSlideAtThePlate) {
  double smooth[2], glued[2];
  const double plate_mu[2] = {0.1, 0.3};
  for (int i = 0; i < 2; ++i) {
    SlipSetup s = small_layer(3.0, 250.0);
    smooth[i] = run_slip(block_powder(plate_mu[i], 0.0), s, 1).angle_deg;
    s.plate_surface = PlateSurface::glued_layer;
    s.uniform.rate_deg_per_s = 1000.0;  // only "far above" is asserted
    const SlipResult g = run_slip(block_powder(plate_mu[i], 0.0), s, 1);
    ASSERT_TRUE(g.found);
    ASSERT_GT(g.glued_particles, 0u);
    glued[i] = g.angle_deg;
    std::printf("plate mu %.1f: smooth %.2f deg, glued %.2f deg (%zu of %zu glued)\n", plate_mu[i], smooth[i], glued[i],
                g.glued_particles, g.particles);
  }
  for (int i = 0; i < 2; ++i) {
    const double limit = limit_deg(plate_mu[i]);
    EXPECT_GE(smooth[i], limit - 0.3);
    EXPECT_LE(smooth[i], limit + lag_bound_deg(250.0, limit, 1e-3) + 0.1);  // 0.1 deg: the layer is not rigid
    EXPECT_GT(glued[i], limit + 15.0);
  }
}

// The creep onset (bisection over static holds) of a non-cohesive layer that can roll: with the
// constant directional torque a sphere rolls once tan(theta) > mu_r, so with mu_r 0.15 the layer
// creeps from about atan(0.15) = 8.53 deg, far below the sliding limit atan(0.8) = 38.7 deg. A
// layer's particles hold each other, so the onset sits above atan(mu_r) and moves with the
// arrangement (9.5-15.8 deg over seeds 1-3): asserted are no onset below atan(mu_r) less the
// bracket and the mean of three seeds nearer atan(mu_r) than the sliding limit.
TEST(SlipExperiment, RollingSetsTheCreepOnsetWhenItIsTheWeakerMode) {
  double mean = 0.0;
  const int seeds = 3;
  for (int seed = 1; seed <= seeds; ++seed) {
    SlipSetup s = small_layer(2.0, 2000.0);
    s.uniform.approach_rate_deg_per_s = 0.0;  // the creep onset is asserted, not the slip
    s.creep.enabled = true;
    s.creep.tolerance_deg = 1.0;
    s.creep.hold_time = 3e-3;
    PowderSpec p = tiny_powder(0.5, 0.15, 0.0);
    p.wall.sliding_friction = 0.8;
    const SlipResult r = run_slip(p, s, seed);
    std::printf("seed %d: creep onset (wall mu 0.8, mu_r 0.15): %.2f deg, uniform slip %.2f deg; %.1f s\n", seed,
                r.creep_onset_deg, r.angle_deg, r.wall_time);
    ASSERT_TRUE(r.creep_measured && r.creep_found);
    EXPECT_GE(r.creep_onset_deg, limit_deg(0.15) - s.creep.tolerance_deg) << "seed " << seed;
    mean += r.creep_onset_deg / seeds;
  }
  EXPECT_LT(mean, 0.5 * (limit_deg(0.15) + limit_deg(0.8)));
}

// ---- Commands ----

int run_command(const std::string& args, std::string* stderr_text = nullptr) {
  const fs::path err = fs::temp_directory_path() / ("pb_virtual_experiments_" + std::to_string(::getpid()) + ".err");
  const std::string cmd = std::string(POWDERBED_BINARY) + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  if (stderr_text) {
    std::ifstream in(err);
    std::stringstream s;
    s << in.rdbuf();
    *stderr_text = s.str();
  }
  fs::remove(err);
  return WEXITSTATUS(status);
}

TEST(ExperimentCommands, ReposeAndSlipWriteSummaries) {
  const fs::path out = fs::temp_directory_path() / ("pb_ve_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ASSERT_EQ(run_command("repose " + source_dir + "/data/quick/repose.yaml --out " + (out / "repose").string() +
                        " --threads 1 --quiet --set base.diameter=0.25e-3 --set settle.max_time=2e-3"),
            0);
  nlohmann::json r = pb::io::read_json_file((out / "repose" / "summary.json").string());
  for (const char* key : {"angle_deg", "angle_per_direction_deg", "particles", "simulated_time_s", "wall_time_s",
                          "settled", "seed", "config"})
    EXPECT_TRUE(r.contains(key)) << key;
  EXPECT_EQ(r["angle_per_direction_deg"].size(), 4u);
  EXPECT_FALSE(r["settled"].get<bool>());  // 2 ms is too short: reported, not hidden
  EXPECT_TRUE(fs::exists(out / "repose" / "final.h5"));

  ASSERT_EQ(run_command("slip " + source_dir + "/data/quick/slip.yaml --out " + (out / "slip").string() +
                        " --threads 1 --quiet --set layer.thickness_diameters=1.5 --set layer.length_diameters=6"
                        " --set layer.width_diameters=6 --set settle.max_time=3e-3"
                        " --set onset.creep_onset.tolerance_deg=20 --set onset.creep_onset.hold_time=1e-3"
                        " --set onset.uniform_slip.rate_deg_per_s=2000"),
            0);
  nlohmann::json s = pb::io::read_json_file((out / "slip" / "summary.json").string());
  for (const char* key : {"angle_deg", "creep_onset_deg", "creep_trials", "creep_onset_bracket_deg", "ramp_history",
                          "criterion", "particles", "simulated_time_s", "wall_time_s", "settled", "plate_surface"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_TRUE(fs::exists(out / "slip" / "final.h5"));
  fs::remove_all(out);
}

TEST(ExperimentCommands, BadConfigIsExitCodeTwoAndOneLine) {
  const fs::path out = fs::temp_directory_path() / ("pb_ve_bad_" + std::to_string(::getpid()));
  std::string err;
  EXPECT_EQ(run_command("repose " + source_dir + "/data/quick/repose.yaml --out " + out.string() +
                        " --set cloud.angle_deg=95", &err),
            2);
  EXPECT_NE(err.find("cloud.angle_deg"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(out));  // nothing written
  EXPECT_EQ(run_command("slip /nonexistent.yaml --out " + out.string(), &err), 2);
  EXPECT_NE(err.find("/nonexistent.yaml"), std::string::npos) << err;
}

}  // namespace
