// The spreading study: config (presets, one-line errors, --set, --calibration), aggregation on
// synthetic results, scheduling, and a micro case end to end (files, rerun skip, the same result
// on 1 and 2 threads, the CLI).
#include <gtest/gtest.h>
#include <omp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "support/checkpoint_label.hpp"
#include "support/files.hpp"
#include "support/spread_micro.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/version.hpp"
#include "io/yaml_reader.hpp"
#include "parallel/mpi_world.hpp"
#include "studies/spread_config.hpp"
#include "studies/spread_study.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace pb::studies;

namespace {

const char* const micro = pbtest::micro_spread_study;

fs::path temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("powderbed-test-spread-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

using pbtest::read_text;

SpreadConfig parse(const std::string& text, const std::vector<std::string>& sets = {}) {
  pb::io::YamlDocument doc = pb::io::parse_yaml_text(text, "micro.yaml");
  pb::io::apply_overrides(doc, sets);
  return parse_spread_config(doc);
}

// The message of the InputError thrown by parsing `text` (with an edit applied).
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse(text, sets);
  } catch (const pb::io::InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// ---------------------------------------------------------------- config

TEST(SpreadConfig, PaperPresetIsTheTable1StudyAt20And100mmPerSecond) {
  const SpreadConfig c = load_spread_config(std::string(POWDERBED_SOURCE_DIR) + "/data/paper/spreading.yaml");
  EXPECT_EQ(c.particles, 4500u);
  EXPECT_DOUBLE_EQ(c.geometry.length_x, 3250e-6);
  EXPECT_DOUBLE_EQ(c.geometry.width_y, 175e-6);
  EXPECT_DOUBLE_EQ(c.geometry.height_z, 1125e-6);
  EXPECT_DOUBLE_EQ(c.geometry.accumulation_length, 1250e-6);
  EXPECT_DOUBLE_EQ(c.geometry.zone_gap, 150e-6);
  EXPECT_DOUBLE_EQ(c.geometry.deposition_length, 1250e-6);
  EXPECT_DOUBLE_EQ(c.geometry.blade_width, 250e-6);
  EXPECT_EQ(c.layer_gaps, std::vector<double>{100e-6});
  EXPECT_EQ(c.blade_speeds, (std::vector<double>{0.02, 0.1}));
  EXPECT_EQ(c.seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(c.timestep.timestep, 4e-8);
  EXPECT_EQ(c.analysis.sub_regions, 15);
  EXPECT_NEAR(c.mean_diameter(), 25e-6, 1e-12);
  EXPECT_DOUBLE_EQ(c.powder.sliding_friction, 0.7);
  EXPECT_DOUBLE_EQ(c.powder.cohesion_energy_density, 9e4);
  EXPECT_TRUE(c.wall_is_powder);
  const auto cases = c.cases();
  ASSERT_EQ(cases.size(), 6u);
  EXPECT_EQ(cases.front().name, "speed20mm_s-gap100um-seed1");
  EXPECT_EQ(cases.back().name, "speed100mm_s-gap100um-seed3");
  // The case identity leaves out the sweep, so adding a speed keeps the finished cases.
  EXPECT_EQ(c.case_yaml.find("sweep"), std::string::npos);
  EXPECT_NE(c.resolved_yaml.find("sweep"), std::string::npos);
}

TEST(SpreadConfig, QuickPresetParsesAndIsSmall) {
  const SpreadConfig c = load_spread_config(std::string(POWDERBED_SOURCE_DIR) + "/data/quick/spreading.yaml");
  EXPECT_LT(c.particles, 1500u);
  EXPECT_DOUBLE_EQ(c.timestep.timestep, 4e-8);
  EXPECT_GE(c.cases().size(), 4u);
  EXPECT_EQ(c.analysis.sub_regions, 15);
}

TEST(SpreadConfig, MistakesAreOneLineErrorsNamingFileLineAndKey) {
  const std::regex one_line(R"(^micro\.yaml:[0-9]+: [a-z_.\[\]0-9]+: .+)");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {replaced(micro, "  blade_width: 50.0e-6\n", "  blade_width: 50.0e-6\n  layer_gap: 1.0e-4\n"),
       "geometry.layer_gap"},
      {replaced(micro, "  zone_gap: 60.0e-6", "  zone_gapp: 60.0e-6"), "geometry.zone_gapp"},
      {replaced(micro, "number_fractions: [0.5, 0.5]", "number_fractions: [0.5, 0.6]"),
       "distribution.number_fractions"},
      {replaced(micro, "seeds: 1}", "seeds: [3, 3]}"), "sweep.seeds"},
      {replaced(micro, "width_y: 70.0e-6", "width_y: 50.0e-6"), "geometry.width_y"},
      {replaced(micro, "blade_overrun: 60.0e-6", "blade_overrun: 200.0e-6"), "geometry.length_x"},
      {replaced(micro, "layer_gaps_m: [80.0e-6]", "layer_gaps_m: [20.0e-6]"), "sweep.layer_gaps_m"},
      {replaced(micro, "blade_speeds_m_s: [1.0]", "blade_speeds_m_s: [-1.0]"), "sweep.blade_speeds_m_s[0]"},
      {replaced(micro, "timestep: 4.0e-8", "timestep: 4.0e-6"), "timestep"},
      {replaced(micro, "particles: 60,", "particles: 60000,"), "fill.particles"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}", "heap_sample_distance_m: 20.0e-6, heap_min_particles: -1}"),
       "analysis.heap_min_particles"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}", "heap_sample_distance_m: 20.0e-6, heap_min_mass_kg: -1}"),
       "analysis.heap_min_mass_kg"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}",
                "heap_sample_distance_m: 20.0e-6, heap_max_residual_diameters: 0}"),
       "analysis.heap_max_residual_diameters"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}",
                "heap_sample_distance_m: 20.0e-6, heap_face_margin_diameters: -1}"),
       "analysis.heap_face_margin_diameters"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}",
                "heap_sample_distance_m: 20.0e-6, plateau_tolerance_deg: 0}"),
       "analysis.plateau_tolerance_deg"},
      {replaced(micro, "heap_sample_distance_m: 20.0e-6}", "heap_sample_distance_m: 20.0e-6, plateau_travel_m: 0}"),
       "analysis.plateau_travel_m"},
  };
  for (const auto& [text, key] : cases) {
    const std::string message = error_of(text);
    EXPECT_TRUE(std::regex_search(message, one_line)) << message;
    EXPECT_NE(message.find(": " + key + ": "), std::string::npos) << key << " / " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(SpreadConfig, HeapChecksAndPlateauHaveDefaultsAndAreSet) {
  const SpreadConfig defaults = parse(micro);
  const pb::studies::HeapChecks& c = defaults.analysis.heap_checks;
  EXPECT_EQ(c.min_particles, 50u);
  EXPECT_EQ(c.min_mass, 0.0);
  EXPECT_DOUBLE_EQ(c.max_residual_diameters, 0.75);
  EXPECT_DOUBLE_EQ(c.face_margin_diameters, 1.0);
  EXPECT_DOUBLE_EQ(defaults.analysis.plateau.tolerance_deg, 2.0);
  EXPECT_DOUBLE_EQ(defaults.analysis.plateau.travel, 250e-6);
  const SpreadConfig set = parse(micro, {"analysis.heap_min_particles=20", "analysis.heap_min_mass_kg=1e-9",
                                         "analysis.heap_max_residual_diameters=0.8",
                                         "analysis.heap_face_margin_diameters=2", "analysis.plateau_tolerance_deg=3",
                                         "analysis.plateau_travel_m=1e-4"});
  EXPECT_EQ(set.analysis.heap_checks.min_particles, 20u);
  EXPECT_DOUBLE_EQ(set.analysis.heap_checks.min_mass, 1e-9);
  EXPECT_DOUBLE_EQ(set.analysis.heap_checks.max_residual_diameters, 0.8);
  EXPECT_DOUBLE_EQ(set.analysis.heap_checks.face_margin_diameters, 2.0);
  EXPECT_DOUBLE_EQ(set.analysis.plateau.tolerance_deg, 3.0);
  EXPECT_DOUBLE_EQ(set.analysis.plateau.travel, 1e-4);
}

TEST(SpreadConfig, SetOverridesAndSeedLists) {
  const SpreadConfig c = parse(
      micro, {"sweep.seeds=[5, 9]", "sweep.blade_speeds_m_s=[0.02, 0.1]", "geometry.fillet_radius=4e-6"});
  EXPECT_EQ(c.seeds, (std::vector<std::uint64_t>{5, 9}));
  EXPECT_EQ(c.cases().size(), 4u);
  EXPECT_DOUBLE_EQ(c.geometry.fillet_radius, 4e-6);
  EXPECT_NE(c.resolved_yaml.find("4e-6"), std::string::npos);
  const SpreadConfig counted = parse(micro, {"sweep.seeds=3", "sweep.first_seed=10"});
  EXPECT_EQ(counted.seeds, (std::vector<std::uint64_t>{10, 11, 12}));
  const std::string message = error_of(micro, {"geometry.nonsense=1"});
  EXPECT_NE(message.find("geometry.nonsense"), std::string::npos) << message;
}

TEST(SpreadConfig, CalibrationParametersSetThePowderAndTheWallsThatShareIt) {
  const fs::path dir = temp_dir("calibration");
  write_text(dir / "micro.yaml", micro);
  write_text(dir / "summary.json",
             R"({"parameters": {"sliding_friction": 0.55, "cohesion_energy_density": 50000}})");
  const SpreadConfig c = load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
  EXPECT_DOUBLE_EQ(c.powder.sliding_friction, 0.55);
  EXPECT_DOUBLE_EQ(c.powder.cohesion_energy_density, 5e4);
  EXPECT_DOUBLE_EQ(c.wall.sliding_friction, 0.55);
  EXPECT_EQ(c.calibration_keys.size(), 2u);
  EXPECT_EQ(c.calibration_source, (dir / "summary.json").string());
  EXPECT_NE(c.resolved_yaml.find("0.55"), std::string::npos);  // a rerun of the config reproduces it

  // The layout `powderbed calibrate` writes: value with its uncertainty and bounds.
  write_text(dir / "summary.json",
             R"({"parameters": {"sliding_friction": {"value": 0.45, "std": 0.02, "lower": 0.1, "upper": 1.0}}})");
  const SpreadConfig fitted = load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
  EXPECT_DOUBLE_EQ(fitted.powder.sliding_friction, 0.45);
  // The parameters the calibration held fixed are the study's too.
  write_text(dir / "summary.json",
             R"({"parameters": {"sliding_friction": {"value": 0.45}}, "fixed_parameters": {"rolling_friction": 0.07}})");
  const SpreadConfig with_fixed = load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
  EXPECT_DOUBLE_EQ(with_fixed.powder.rolling_friction, 0.07);
  EXPECT_DOUBLE_EQ(with_fixed.powder.sliding_friction, 0.45);
  EXPECT_TRUE(with_fixed.calibration_warnings.empty());
  // The calibration's warnings travel with its set.
  write_text(dir / "summary.json", R"j({"parameters": {"sliding_friction": {"value": 0.1}}, "converged": false,
      "notes": ["sliding_friction ended at its lower bound (0.1 in [0.1, 1])"]})j");
  const SpreadConfig warned = load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
  ASSERT_EQ(warned.calibration_warnings.size(), 2u);
  EXPECT_NE(warned.calibration_warnings[0].find("did not converge"), std::string::npos);
  EXPECT_NE(warned.calibration_warnings[1].find("lower bound"), std::string::npos);
  write_text(dir / "summary.json", R"({"parameters": {"sliding_friction": {"std": 0.02}}})");
  EXPECT_THROW(load_spread_config((dir / "micro.yaml").string(), {}, dir.string()), pb::io::InputError);

  write_text(dir / "summary.json", R"({"parameters": {"stickiness": 1}})");
  try {
    load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
    ADD_FAILURE() << "an unknown parameter was accepted";
  } catch (const pb::io::InputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("summary.json: parameters.stickiness: expected a material parameter"),
        std::string::npos)
        << e.what();
  }
  // A value the schema refuses is blamed on the calibration's file, not on the study or --set.
  write_text(dir / "summary.json", R"({"parameters": {"sliding_friction": -0.2}})");
  try {
    load_spread_config((dir / "micro.yaml").string(), {}, dir.string());
    ADD_FAILURE() << "a negative friction was accepted";
  } catch (const pb::io::InputError& e) {
    EXPECT_EQ(e.file(), (dir / "summary.json").string()) << e.what();
    EXPECT_EQ(e.key(), "materials.powder.sliding_friction");
    EXPECT_EQ(std::string(e.what()).find("--set"), std::string::npos) << e.what();
  }
  write_text(dir / "summary.json", R"({"angle_deg": 30})");
  EXPECT_THROW(load_spread_config((dir / "micro.yaml").string(), {}, dir.string()), pb::io::InputError);
  EXPECT_THROW(load_spread_config((dir / "micro.yaml").string(), {}, (dir / "none").string()),
               pb::io::InputError);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- aggregation

json synthetic_result(double speed, double gap, std::uint64_t seed, double scale) {
  json r;
  r["blade_speed_m_s"] = speed;
  r["layer_gap_m"] = gap;
  r["seed"] = seed;
  r["wall_time_s"] = 10.0 * scale;
  json rd = json::array(), lt = json::array(), md = json::array(), np = json::array();
  for (int k = 0; k < 15; ++k) {
    rd.push_back(0.5 * scale);
    lt.push_back(1e-4 * scale);
    md.push_back(k == 0 && seed == 2 ? 0.0 : 25e-6 * scale);
    np.push_back(k == 0 && seed == 2 ? 0 : 10);
  }
  r["bed"] = {
      {"relative_density", rd}, {"layer_thickness_m", lt}, {"mean_diameter_m", md}, {"particles", np}};
  r["reservoir"] = {{"mass_fraction", 0.6 * scale},
                    {"mean_diameter_before_m", 25e-6},
                    {"mean_diameter_after_m", 23e-6 * scale}};
  r["heap"] = {{"steady_angle_deg", 30.0 * scale}, {"mass_at_deposition_start_kg", 1e-8}};
  return r;
}

TEST(SpreadAggregation, MeanAndSampleStdOverTheSeedsFound) {
  SpreadConfig c = parse(micro, {"sweep.seeds=3", "sweep.blade_speeds_m_s=[0.02, 0.1]"});
  const std::vector<json> results = {synthetic_result(0.02, 80e-6, 1, 1.0),
                                     synthetic_result(0.02, 80e-6, 2, 1.2),
                                     synthetic_result(0.1, 80e-6, 3, 1.0)};
  const json cases = aggregate_spread(c, results);
  ASSERT_EQ(cases.size(), 2u);
  const json& slow = cases[0];
  EXPECT_EQ(slow["blade_speed_m_s"], 0.02);
  EXPECT_EQ(slow["seeds"], json({1, 2}));
  EXPECT_EQ(slow["missing_seeds"], json({3}));
  ASSERT_EQ(slow["relative_density"]["mean"].size(), 15u);
  EXPECT_NEAR(slow["relative_density"]["mean"][3].get<double>(), 0.55, 1e-12);
  EXPECT_NEAR(slow["relative_density"]["std"][3].get<double>(), 0.1 / std::sqrt(2.0), 1e-12);
  // Seed 2 has no particle in sub-region 0: its mean diameter is left out there.
  EXPECT_NEAR(slow["mean_diameter_m"]["mean"][0].get<double>(), 25e-6, 1e-15);
  EXPECT_EQ(slow["mean_diameter_m"]["n"][0], 1);
  EXPECT_NEAR(slow["mean_diameter_m"]["mean"][1].get<double>(), 27.5e-6, 1e-15);
  EXPECT_NEAR(slow["reservoir_mass_fraction"]["mean"].get<double>(), 0.66, 1e-12);
  EXPECT_NEAR(slow["reservoir_mean_diameter_m"]["before"].get<double>(), 25e-6, 1e-15);
  EXPECT_NEAR(slow["reservoir_mean_diameter_m"]["after"].get<double>(), 25.3e-6, 1e-15);
  EXPECT_NEAR(slow["dynamic_repose_deg"]["mean"].get<double>(), 33.0, 1e-12);
  EXPECT_NEAR(slow["wall_time_s"].get<double>(), 22.0, 1e-12);
  EXPECT_EQ(slow["layer_thickness_m"]["mean"].size(), 15u);
  EXPECT_EQ(slow["sub_region_x_centre_m"].size(), 15u);
  EXPECT_EQ(cases[1]["seeds"], json({3}));
  EXPECT_EQ(cases[1]["dynamic_repose_deg"]["std"], 0.0);
}

TEST(SpreadAggregation, ACaseWithoutAPlateauHasNoSteadyAngleToAverage) {
  SpreadConfig c = parse(micro, {"sweep.seeds=3"});
  std::vector<json> results = {synthetic_result(1.0, 80e-6, 1, 1.0), synthetic_result(1.0, 80e-6, 2, 1.2),
                               synthetic_result(1.0, 80e-6, 3, 1.0)};
  results[0]["heap"]["steady_chord_angle_deg"] = 25.0;
  results[1]["heap"]["steady_angle_deg"] = nullptr;  // no plateau
  results[1]["heap"]["steady_chord_angle_deg"] = nullptr;
  results[2]["heap"]["steady_chord_angle_deg"] = 27.0;
  const json cases = aggregate_spread(c, results);
  ASSERT_EQ(cases.size(), 1u);
  EXPECT_EQ(cases[0]["seeds"], json({1, 2, 3}));
  EXPECT_EQ(cases[0]["dynamic_repose_deg"]["n"], 2);
  EXPECT_NEAR(cases[0]["dynamic_repose_deg"]["mean"].get<double>(), 30.0, 1e-12);
  EXPECT_EQ(cases[0]["dynamic_repose_chord_deg"]["n"], 2);
  EXPECT_NEAR(cases[0]["dynamic_repose_chord_deg"]["mean"].get<double>(), 26.0, 1e-12);
  // No seed with a plateau: no mean.
  for (json& r : results) r["heap"]["steady_angle_deg"] = nullptr;
  EXPECT_TRUE(aggregate_spread(c, results)[0]["dynamic_repose_deg"]["mean"].is_null());
}

TEST(SpreadScheduling, SlowCasesFirstAndRanksBalanced) {
  const SpreadConfig c = parse(micro, {"sweep.seeds=2", "sweep.blade_speeds_m_s=[0.1, 0.02]"});
  const auto order = schedule_order(c);
  ASSERT_EQ(order.size(), 4u);
  EXPECT_EQ(order[0].blade_speed, 0.02);
  EXPECT_EQ(order[3].blade_speed, 0.1);
  const auto ranks = assign_ranks(c, order, 2);
  EXPECT_EQ(ranks, (std::vector<int>{0, 1, 0, 1}));
  EXPECT_EQ(assign_ranks(c, order, 1), (std::vector<int>{0, 0, 0, 0}));
}

// ---------------------------------------------------------------- a micro case end to end

TEST(SpreadStudy, MicroCaseWritesItsFilesSkipsWhenFinishedAndIsThreadIndependent) {
  const fs::path dir = temp_dir("micro");
  const SpreadConfig c = parse(micro);
  SweepOptions so;
  so.out_dir = (dir / "one").string();
  so.threads = 1;
  so.quiet = true;
  const SweepOutcome first = run_spread_sweep(c, so);
  EXPECT_TRUE(first.failures.empty()) << (first.failures.empty() ? "" : first.failures.front());
  EXPECT_EQ(first.ran, 1u);
  const SpreadCase k = c.cases().front();
  const fs::path case_dir = case_directory(so.out_dir, k);
  ASSERT_TRUE(fs::exists(case_dir / "result.json"));
  ASSERT_TRUE(fs::exists(case_dir / "result.h5"));
  EXPECT_FALSE(fs::exists(case_dir / "result.h5.partial"));
  ASSERT_TRUE(fs::exists(fs::path(so.out_dir) / "summary.json"));

  const json r = pb::io::read_json_file((case_dir / "result.json").string());
  EXPECT_EQ(r["seed"], 1);
  EXPECT_EQ(r["bed"]["relative_density"].size(), 15u);
  EXPECT_FALSE(r["powderbed_version"].get<std::string>().empty());
  EXPECT_NE(r["config"].get<std::string>().find("deposition_length"), std::string::npos);
  EXPECT_GT(r["heap"]["series"]["time_s"].size(), 10u);
  // Every sample has both angles (or null), its verdict and the reason it failed.
  const json& series = r["heap"]["series"];
  for (const char* key : {"angle_deg", "chord_angle_deg", "unchecked_angle_deg", "verdict", "problem", "crest_x_m",
                          "toe_x_m"})
    EXPECT_EQ(series[key].size(), series["time_s"].size()) << key;
  for (std::size_t k = 0; k < series["time_s"].size(); ++k) {
    EXPECT_EQ(series["angle_deg"][k].is_number(), series["verdict"][k] == "valid") << k;
    EXPECT_EQ(series["problem"][k].get<std::string>().empty(), series["verdict"][k] == "valid") << k;
  }
  EXPECT_TRUE(r["heap"]["plateau_found"].is_boolean());
  EXPECT_EQ(r["heap"]["plateau_found"].get<bool>(), r["heap"]["steady_angle_deg"].is_number());
  EXPECT_EQ(r["heap"]["plateau_found"].get<bool>(), r["heap"]["plateau_reason"].get<std::string>().empty());
  EXPECT_GT(r["reservoir"]["feedstock"]["particles"].get<std::size_t>(), 40u);
  EXPECT_GT(r["snapshots"].get<std::size_t>(), 0u);
  EXPECT_TRUE(fs::exists(case_dir / "result.xmf"));  // ParaView's view of result.h5
  // Every particle of the feedstock is accounted for.
  const json& p = r["particles"];
  EXPECT_EQ(p["inserted"].get<std::size_t>(), 60u);
  EXPECT_EQ(
      p["after_fill"].get<std::size_t>(),
      p["final"].get<std::size_t>() + p["crushed"].get<std::size_t>() + p["left_domain"].get<std::size_t>());

  const pb::io::ParticleState final_state = pb::io::read_particle_state((case_dir / "result.h5").string());
  EXPECT_EQ(final_state.size(), p["final"].get<std::size_t>());
  EXPECT_EQ(final_state.seeds, std::vector<std::uint64_t>{1});

  const json summary = pb::io::read_json_file((fs::path(so.out_dir) / "summary.json").string());
  ASSERT_EQ(summary["cases"].size(), 1u);
  EXPECT_EQ(summary["cases"][0]["seeds"], json({1}));
  EXPECT_EQ(summary["cases"][0]["relative_density"]["mean"].size(), 15u);

  // Rerun: nothing to do.
  const SweepOutcome again = run_spread_sweep(c, so);
  EXPECT_EQ(again.skipped, 1u);
  EXPECT_EQ(again.ran, 0u);
  // A changed config makes the case stale.
  EXPECT_FALSE(case_finished(parse(micro, {"fill.cloud_packing=0.2"}), k, case_dir.string()));

  // The same case on two threads gives the same particles, bit for bit.
  CaseRunOptions two;
  two.threads = 2;
  two.quiet = true;
  const json r2 = run_spread_case(c, k, (dir / "two").string(), two);
  omp_set_num_threads(1);
  const pb::io::ParticleState s2 = pb::io::read_particle_state((dir / "two" / "result.h5").string());
  ASSERT_EQ(s2.size(), final_state.size());
  for (std::size_t i = 0; i < s2.size(); ++i) {
    EXPECT_EQ(s2.id[i], final_state.id[i]);
    EXPECT_EQ(s2.position[i], final_state.position[i]) << i;
  }
  EXPECT_EQ(r2["bed"], r["bed"]);
  EXPECT_EQ(r2["reservoir"], r["reservoir"]);
  EXPECT_EQ(r2["heap"]["series"]["angle_deg"], r["heap"]["series"]["angle_deg"]);
  fs::remove_all(dir);
}

// A case killed after its fill starts again from CASE/checkpoint.h5 (the filled bed) and gives
// the result of the uninterrupted case bit for bit; the checkpoint goes once the case is done.
TEST(SpreadStudy, CaseResumesFromItsFilledBedBitIdentically) {
  const fs::path dir = temp_dir("resume");
  const SpreadConfig c = parse(micro);
  const SpreadCase k = c.cases().front();
  CaseRunOptions o;
  o.threads = 1;
  o.quiet = true;
  o.keep_checkpoint = true;  // as if killed after the fill: the checkpoint stays
  const json whole = run_spread_case(c, k, (dir / "whole").string(), o);
  ASSERT_TRUE(fs::exists(dir / "whole" / "checkpoint.h5"));

  fs::create_directories(dir / "resumed");
  fs::copy_file(dir / "whole" / "checkpoint.h5", dir / "resumed" / "checkpoint.h5");
  o.keep_checkpoint = false;
  const json resumed = run_spread_case(c, k, (dir / "resumed").string(), o);
  omp_set_num_threads(1);
  EXPECT_FALSE(fs::exists(dir / "resumed" / "checkpoint.h5"));
  // The fill's own record (its wall time too) comes from the checkpoint: it was not run again.
  EXPECT_EQ(resumed["stages"]["fill"], whole["stages"]["fill"]);
  EXPECT_EQ(resumed["particles"], whole["particles"]);
  EXPECT_EQ(resumed["bed"], whole["bed"]);
  EXPECT_EQ(resumed["reservoir"], whole["reservoir"]);
  EXPECT_EQ(resumed["heap"]["series"], whole["heap"]["series"]);
  EXPECT_EQ(resumed["snapshots"], whole["snapshots"]);
  const auto a = pb::io::read_particle_state((dir / "whole" / "result.h5").string());
  const auto b = pb::io::read_particle_state((dir / "resumed" / "result.h5").string());
  ASSERT_EQ(a.id, b.id);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i], b.position[i]) << i;
    EXPECT_EQ(a.velocity[i], b.velocity[i]) << i;
    EXPECT_EQ(a.angular_velocity[i], b.angular_velocity[i]) << i;
  }

  // A checkpoint of another config is not used: the case runs its own fill.
  fs::create_directories(dir / "other");
  fs::copy_file(dir / "whole" / "checkpoint.h5", dir / "other" / "checkpoint.h5");
  const json other = run_spread_case(parse(micro, {"fill.cloud_packing=0.2"}), k, (dir / "other").string(), o);
  EXPECT_NE(other["stages"]["fill"], whole["stages"]["fill"]);
  fs::remove_all(dir);
}

// The fill does not depend on the blade speed (the blade is parked until the spread), so a sweep
// fills each (gap, seed) once: the case that fills leaves its bed in DIR/fills, the case at the
// other speed starts from it and gives, bit for bit, the result it gives after its own fill.
TEST(SpreadStudy, CasesAtTwoBladeSpeedsShareOneFillBitIdentically) {
  const fs::path dir = temp_dir("share");
  const SpreadConfig c = parse(micro, {"sweep.blade_speeds_m_s=[1.0, 2.0]"});
  ASSERT_EQ(c.cases().size(), 2u);
  SweepOptions so;
  so.out_dir = (dir / "sweep").string();
  so.threads = 1;
  so.jobs = 1;
  so.quiet = true;
  const SweepOutcome out = run_spread_sweep(c, so);
  ASSERT_TRUE(out.failures.empty()) << out.failures.front();
  ASSERT_EQ(out.ran, 2u);

  std::vector<fs::path> fills;
  for (const auto& e : fs::directory_iterator(fs::path(so.out_dir) / "fills")) fills.push_back(e.path());
  ASSERT_EQ(fills.size(), 1u);  // one bed, no temporary left
  const std::string shared = shared_fill_path((fs::path(so.out_dir) / "fills").string(), c, c.cases()[0]);
  EXPECT_EQ(fills[0].string(), shared);
  EXPECT_EQ(shared, shared_fill_path((fs::path(so.out_dir) / "fills").string(), c, c.cases()[1]));

  std::vector<json> results;
  for (const SpreadCase& k : c.cases())
    results.push_back(pb::io::read_json_file((fs::path(case_directory(so.out_dir, k)) / "result.json").string()));
  const int reused = results[0]["fill_reused_from"].is_null() ? 1 : 0;
  ASSERT_TRUE(results[1 - reused]["fill_reused_from"].is_null());
  ASSERT_EQ(results[reused]["fill_reused_from"], shared);
  EXPECT_EQ(results[reused]["stages"]["fill"], results[1 - reused]["stages"]["fill"]);
  EXPECT_NE(results[reused]["heap"]["series"], results[1 - reused]["heap"]["series"]);  // other speed

  // The reusing case on its own, with its own fill.
  const SpreadCase k = c.cases()[static_cast<std::size_t>(reused)];
  CaseRunOptions o;
  o.threads = 1;
  o.quiet = true;
  const json alone = run_spread_case(c, k, (dir / "alone").string(), o);
  omp_set_num_threads(1);
  EXPECT_TRUE(alone["fill_reused_from"].is_null());
  EXPECT_EQ(alone["fill_git_revision"], pb::git_revision());
  EXPECT_EQ(results[reused]["fill_git_revision"], pb::git_revision());
  EXPECT_EQ(alone["particles"], results[reused]["particles"]);
  EXPECT_EQ(alone["bed"], results[reused]["bed"]);
  EXPECT_EQ(alone["reservoir"], results[reused]["reservoir"]);
  EXPECT_EQ(alone["heap"]["series"], results[reused]["heap"]["series"]);
  const auto a = pb::io::read_particle_state((dir / "alone" / "result.h5").string());
  const auto b = pb::io::read_particle_state((fs::path(case_directory(so.out_dir, k)) / "result.h5").string());
  ASSERT_EQ(a.id, b.id);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i], b.position[i]) << i;
    EXPECT_EQ(a.velocity[i], b.velocity[i]) << i;
  }

  // A shared bed filled by another build: the case that starts from it names that build.
  pbtest::relabel_git_revision(shared, "0123abc-elsewhere");
  o.fill_dir = (fs::path(so.out_dir) / "fills").string();
  const json from_other_build = run_spread_case(c, k, (dir / "other-build").string(), o);
  omp_set_num_threads(1);
  EXPECT_EQ(from_other_build["fill_reused_from"], shared);
  EXPECT_EQ(from_other_build["fill_git_revision"], "0123abc-elsewhere");
  EXPECT_EQ(from_other_build["git_revision"], pb::git_revision());

  // Another gap or seed is another fill.
  SpreadCase other_gap = k, other_seed = k;
  other_gap.layer_gap *= 1.5;
  other_seed.seed += 1;
  EXPECT_NE(fill_key(c, other_gap), fill_key(c, k));
  EXPECT_NE(shared_fill_path("f", c, other_gap), shared_fill_path("f", c, k));
  EXPECT_NE(shared_fill_path("f", c, other_seed), shared_fill_path("f", c, k));
  fs::remove_all(dir);
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SpreadCli, RunsAStudyFileAndRejectsBadInputWithExitCode2) {
  const fs::path dir = temp_dir("cli");
  write_text(dir / "micro.yaml", micro);
  const std::string binary = POWDERBED_BINARY;
  const std::string out = (dir / "out").string();
  EXPECT_EQ(run(binary + " spread " + (dir / "micro.yaml").string() + " --out " + out + " --threads 1 > " +
                (dir / "stdout").string() + " 2> " + (dir / "stderr").string()),
            0)
      << read_text(dir / "stderr");
  const json summary = pb::io::read_json_file((fs::path(out) / "summary.json").string());
  EXPECT_EQ(summary["cases"][0]["relative_density"]["mean"].size(), 15u);
  EXPECT_NE(read_text(dir / "stderr").find("powderbed spread: done speed1000mm_s-gap80um-seed1"),
            std::string::npos);
  // --aggregate-only runs nothing: with a second seed asked for, the summary lists it as missing
  // and keeps the finished seed's numbers.
  EXPECT_EQ(run(binary + " spread " + (dir / "micro.yaml").string() + " --out " + out +
                " --set 'sweep.seeds=[1, 2]' --aggregate-only > " + (dir / "stdout2").string() + " 2>&1"),
            0)
      << read_text(dir / "stdout2");
  const json partial = pb::io::read_json_file((fs::path(out) / "summary.json").string());
  EXPECT_EQ(partial["cases"][0]["missing_seeds"], json::array({2}));
  EXPECT_EQ(partial["cases"][0]["relative_density"], summary["cases"][0]["relative_density"]);
  EXPECT_FALSE(fs::exists(fs::path(out) / "cases" / "speed1000mm_s-gap80um-seed2"));

  write_text(dir / "bad.yaml", replaced(micro, "zone_gap: 60.0e-6", "zone_gap: -60.0e-6"));
  EXPECT_EQ(run(binary + " spread " + (dir / "bad.yaml").string() + " --out " + (dir / "bad").string() +
                " 2> " + (dir / "bad-stderr").string()),
            2);
  const std::string message = read_text(dir / "bad-stderr");
  EXPECT_NE(message.find("powderbed: error: " + (dir / "bad.yaml").string() + ":"), std::string::npos)
      << message;
  EXPECT_NE(message.find("geometry.zone_gap: expected a number > 0"), std::string::npos) << message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

// Two MPI ranks share the cases (seeds 1 and 2) and give the serial run's summary. Debian's Open
// MPI is installed by scripts/install-deps.sh; in a build without MPI, or without mpirun on the
// PATH, there is nothing to test.
TEST(SpreadMpi, TwoRanksGiveTheSerialSummary) {
  if (!pb::parallel::mpi_built()) GTEST_SKIP() << "built without MPI";
  if (run("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not found";
  const fs::path dir = temp_dir("mpi");
  write_text(dir / "micro.yaml", replaced(micro, "seeds: 1}", "seeds: 2}"));
  const std::string binary = POWDERBED_BINARY, file = (dir / "micro.yaml").string();
  ASSERT_EQ(run(binary + " spread " + file + " --out " + (dir / "serial").string() + " --threads 1 --quiet > " +
                (dir / "serial.log").string() + " 2>&1"),
            0)
      << read_text(dir / "serial.log");
  ASSERT_EQ(run("OMPI_MCA_plm_rsh_agent= mpirun --allow-run-as-root --oversubscribe -np 2 " + binary + " spread " +
                file + " --out " + (dir / "mpi").string() + " --threads 1 > " + (dir / "mpi.log").string() +
                " 2>&1"),
            0)
      << read_text(dir / "mpi.log");
  const json serial = pb::io::read_json_file((dir / "serial" / "summary.json").string());
  const json ranks = pb::io::read_json_file((dir / "mpi" / "summary.json").string());
  ASSERT_EQ(ranks["cases"].size(), 1u);
  EXPECT_EQ(ranks["cases"][0]["seeds"], json({1, 2}));
  for (const char* key : {"relative_density", "layer_thickness_m", "mean_diameter_m", "reservoir_mass_fraction",
                          "reservoir_mean_diameter_m", "dynamic_repose_deg"})
    EXPECT_EQ(ranks["cases"][0][key], serial["cases"][0][key]) << key;
  // Each rank ran one case of its own.
  const std::string log = read_text(dir / "mpi.log");
  EXPECT_NE(log.find("[rank 0] powderbed spread: start speed1000mm_s-gap80um-seed1"), std::string::npos) << log;
  EXPECT_NE(log.find("[rank 1] powderbed spread: start speed1000mm_s-gap80um-seed2"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir / "mpi" / "cases" / "speed1000mm_s-gap80um-seed1" / "result.json"));
  EXPECT_TRUE(fs::exists(dir / "mpi" / "cases" / "speed1000mm_s-gap80um-seed2" / "result.json"));
  fs::remove_all(dir);
}

}  // namespace
