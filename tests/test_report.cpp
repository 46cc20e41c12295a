// `powderbed report` and `powderbed pipeline` end to end with the real binary. The report runs on
// fixture folders written here in the schema the code writes: a calibration made by calibrate()
// itself (an analytic stand-in for the experiments, real evaluation files and summary), and a
// spreading study whose result.h5 files come from the real writer and whose summary.json comes from
// write_spread_summary(). The pipeline's input checks: a bad file gives exit 2, one line, nothing run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "support/files.hpp"
#include "apps/pipeline_command.hpp"
#include "apps/report_command.hpp"
#include "calibration/calibrate_config.hpp"
#include "io/json_writer.hpp"
#include "io/snapshot_file.hpp"
#include "studies/spread_study.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using pbtest::read_text;

int count_lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

bool have_matplotlib() {
  return std::system("/usr/bin/python3 -c 'import matplotlib, h5py, numpy' > /dev/null 2>&1") == 0;
}

// ---------------------------------------------------------------- fixtures

// A calibration folder as `powderbed calibrate` writes it, with linear stand-in angles.
void write_calibration(const fs::path& dir) {
  pb::calibration::CalibrateSettings s;
  s.parameters = {{"sliding_friction", 0.1, 1.0, 0.3}, {"cohesion_energy_density", 0.0, 2.0e5, 2.0e4}};
  s.fixed = {{"rolling_friction", 0.15}};
  s.grid_points = {3, 3};
  s.max_evaluations = 3;
  s.experiment_hash = "fixture";
  const auto angles = [](const std::vector<double>& x, std::uint64_t) {
    return std::array<double, 2>{15.0 + 15.0 * x[0] + 4.0e-5 * x[1], 25.0 + 20.0 * x[0] + 6.0e-5 * x[1]};
  };
  const auto r = pb::calibration::calibrate(s, angles, dir.string());
  json j = pb::calibration::calibration_summary(s, r);
  j["config"] = "search: {tolerance_rel: 0.04}\n";
  pb::io::write_json_file((dir / "summary.json").string(), j);
}

pb::io::ParticleState bed_state(const pb::studies::SpreadConfig& cfg, std::uint64_t seed, double shift) {
  pb::io::ParticleState st;
  const auto& g = cfg.geometry;
  for (int k = 0; k < 300; ++k) {
    const double x = g.accumulation_start + std::fmod(k * 7.3e-6 * (1.0 + 0.01 * seed) + shift, g.length_x * 0.8);
    st.position.push_back({x, std::fmod(k * 13.1e-6, g.width_y), 20e-6 + std::fmod(k * 3.7e-6, 200e-6)});
    st.velocity.push_back({0.0, 0.0, 0.0});
    st.angular_velocity.push_back({0.0, 0.0, 0.0});
    st.diameter.push_back(cfg.diameters.at(k % cfg.diameters.size()));
    st.id.push_back(k);
    st.material.push_back(0);
  }
  st.seeds = {seed};
  st.config = cfg.resolved_yaml;
  return st;
}

json heap_series(double speed) {
  json s = {{"time_s", json::array()}, {"blade_front_x_m", json::array()}, {"angle_deg", json::array()},
            {"mass_kg", json::array()}, {"particles", json::array()}, {"residual_rms_m", json::array()},
            {"fit_points_x_m", json::array()}, {"fit_points_z_m", json::array()}};
  for (int k = 0; k < 20; ++k) {
    const double x = 150e-6 + k * 40e-6;
    s["time_s"].push_back(0.04 + x / speed);
    s["blade_front_x_m"].push_back(x);
    s["angle_deg"].push_back(k < 2 ? json(nullptr) : json(30.0 + 10.0 * speed + 0.2 * k));
    s["mass_kg"].push_back(1e-9 * k);
    s["particles"].push_back(10 * k);
    s["residual_rms_m"].push_back(k < 2 ? json(nullptr) : json(1e-6));
    s["fit_points_x_m"].push_back(k < 2 ? json::array() : json({x + 10e-6, x + 20e-6, x + 30e-6, x + 40e-6, x + 50e-6}));
    s["fit_points_z_m"].push_back(k < 2 ? json::array() : json({160e-6, 150e-6, 140e-6, 130e-6, 120e-6}));
  }
  return s;
}

// The checks' and the chord's keys over the series (a result without them is one of an older
// build, which the scripts still draw): the first two samples too small, one fit too rough.
void add_checks(json& s) {
  for (std::size_t k = 0; k < s["time_s"].size(); ++k) {
    const bool small = k < 2, rough = k == 10;
    const double x = s["blade_front_x_m"][k].get<double>();
    const json fit = small ? json(nullptr) : s["angle_deg"][k];
    s["verdict"].push_back(small ? "too_small" : rough ? "rough_fit" : "valid");
    s["problem"].push_back(small ? "heap too small: 10 particles" : rough ? "the fit's residual is large" : "");
    s["unchecked_angle_deg"].push_back(fit);
    if (rough) s["angle_deg"][k] = nullptr;
    s["chord_angle_deg"].push_back(small ? json(nullptr) : json(fit.get<double>() - 3.0));
    s["crest_x_m"].push_back(x + 5e-6);
    s["crest_z_m"].push_back(165e-6);
    s["toe_x_m"].push_back(x + 60e-6);
    s["toe_z_m"].push_back(115e-6);
  }
}

// One case's result.json with the keys the scripts read, in the layout run_spread_case writes.
json case_result(const pb::studies::SpreadConfig& cfg, const pb::studies::SpreadCase& c) {
  const int n = cfg.analysis.sub_regions;
  json bed = {{"sub_regions", n}, {"x_centre_m", json::array()}, {"relative_density", json::array()},
              {"layer_thickness_m", json::array()}, {"mean_diameter_m", json::array()},
              {"particles", json::array()}, {"total_particles", 200}, {"total_mass_kg", 1e-8}};
  for (int k = 0; k < n; ++k) {
    bed["x_centre_m"].push_back(600e-6 + k * 27e-6);
    bed["relative_density"].push_back(0.4 + 0.01 * k + 0.01 * c.seed);
    bed["layer_thickness_m"].push_back(40e-6 + 2e-6 * k);
    bed["mean_diameter_m"].push_back(k == 0 ? 0.0 : 24e-6 + 0.1e-6 * k);
    bed["particles"].push_back(k == 0 ? 0 : 12);
  }
  json r;
  r["case"] = c.name;
  r["group"] = c.group;
  r["blade_speed_m_s"] = c.blade_speed;
  r["layer_gap_m"] = c.layer_gap;
  r["seed"] = c.seed;
  r["case_key"] = pb::studies::case_key(cfg, c);
  r["layout"] = {{"accumulation_x_m", {150e-6, 500e-6}}, {"deposition_x_m", {600e-6, 1000e-6}},
                 {"table_height_m", 250e-6}, {"blade_bottom_m", 292e-6}, {"build_plate_height_m", 192e-6},
                 {"blade_front_start_x_m", 125e-6}, {"blade_front_stop_x_m", 1125e-6}, {"width_y_m", 100e-6}};
  r["bed"] = bed;
  r["reservoir"] = {{"mass_fraction", 0.6 + 0.01 * c.seed}, {"pocket_mass_fraction", 0.9},
                    {"mean_diameter_before_m", 25e-6}, {"mean_diameter_after_m", 24.5e-6}};
  r["heap"] = {{"series", heap_series(c.blade_speed)}, {"steady_window_x_m", {400e-6, 800e-6}},
               {"steady_angle_deg", 31.0 + c.seed}, {"steady_angle_std_deg", 0.5}, {"steady_samples", 10},
               {"mass_at_deposition_start_kg", 5e-9}};
  if (c.seed == 1) {  // the second seed keeps an older build's layout
    add_checks(r["heap"]["series"]);
    r["heap"]["plateau_found"] = true;
    r["heap"]["plateau_reason"] = "";
    r["heap"]["steady_chord_angle_deg"] = 28.0;
    r["heap"]["mean_diameter_m"] = 25e-6;
    r["heap"]["face_margin_diameters"] = 1.0;
  }
  r["crushed"] = {{"count", 0}, {"mass_kg", 0.0}, {"particles", json::array()}};
  r["wall_time_s"] = 60.0;
  return r;
}

// A spreading study folder (two speeds x two seeds of the quick preset).
void write_spreading(const fs::path& dir) {
  const auto cfg = pb::studies::load_spread_config(std::string(POWDERBED_SOURCE_DIR) + "/data/quick/spreading.yaml");
  for (const auto& c : cfg.cases()) {
    const fs::path cd = pb::studies::case_directory(dir.string(), c);
    fs::create_directories(cd);
    std::vector<pb::io::StateSnapshot> snaps;
    for (int k = 0; k < 3; ++k) {
      pb::io::StateSnapshot s;
      s.time = 0.04 + 0.002 * k;
      s.step = 1000 * k;
      s.stage = "spread";
      s.numbers = {{"blade_front_x_m", 200e-6 + 200e-6 * k}};
      s.state = bed_state(cfg, c.seed, 100e-6 * k);
      snaps.push_back(s);
    }
    pb::io::ResultAttributes attributes;
    attributes.strings = {{"case", c.name}};
    pb::io::write_state_with_snapshots((cd / "result.h5").string(), bed_state(cfg, c.seed, 0.0), snaps, 0.002,
                                       attributes);
    pb::io::write_json_file((cd / "result.json").string(), case_result(cfg, c));
  }
  pb::studies::write_spread_summary(cfg, dir.string());
}

class report : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pb_test_report_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // PB_KEEP_TEST_OUTPUT=1 keeps the folders, to look at the figures.
  void TearDown() override {
    if (!std::getenv("PB_KEEP_TEST_OUTPUT")) fs::remove_all(dir_);
  }

  int run(const std::string& args) {
    const std::string cmd = std::string("'") + POWDERBED_BINARY + "' " + args + " > '" +
                            (dir_ / "stdout.txt").string() + "' 2> '" + (dir_ / "stderr.txt").string() + "'";
    const int status = std::system(cmd.c_str());
    out_ = read_text(dir_ / "stdout.txt");
    err_ = read_text(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  // The PNGs of a report folder; checks the page links exactly these, each non-empty.
  std::set<std::string> check_page(const fs::path& report_dir) {
    const std::string page = read_text(report_dir / "index.html");
    EXPECT_NE(page.find("<html"), std::string::npos);
    std::set<std::string> pngs, linked;
    for (const auto& f : fs::directory_iterator(report_dir))
      if (f.path().extension() == ".png") {
        pngs.insert(f.path().filename().string());
        EXPECT_GT(fs::file_size(f.path()), 5000u) << f.path();
      }
    const std::regex img("<img src=\"([^\"]+)\"");
    for (std::sregex_iterator it(page.begin(), page.end(), img), end; it != end; ++it) linked.insert((*it)[1]);
    EXPECT_EQ(linked, pngs) << "the page shows every figure in the folder, by a relative link";
    return pngs;
  }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(report, PipelineFolderGetsEveryFigureAndTable) {
  if (!have_matplotlib()) GTEST_SKIP() << "python3-matplotlib / python3-h5py not installed";
  write_calibration(dir_ / "run" / "calibration");
  write_spreading(dir_ / "run" / "spreading");
  ASSERT_EQ(run("report '" + (dir_ / "run").string() + "'"), 0) << err_;
  const auto pngs = check_page(dir_ / "run" / "report");
  for (const char* f : {"calibration_surfaces.png", "calibration_convergence.png", "spreading_profiles.png",
                        "spreading_side_views.png", "spreading_heap_angle.png",
                        "spreading_heap_speed40mm_s-gap100um.png", "spreading_heap_speed100mm_s-gap100um.png"})
    EXPECT_TRUE(pngs.count(f)) << f;
  const std::string page = read_text(dir_ / "run" / "report" / "index.html");
  for (const char* text : {"Fitted parameters", "sliding_friction", "cohesion_energy_density", "rolling_friction",
                           "Predicted against target", "speed40mm_s-gap100um-seed1", "speed100mm_s-gap100um-seed2",
                           "reservoir mass left"})
    EXPECT_NE(page.find(text), std::string::npos) << text;
  EXPECT_NE(out_.find("index.html"), std::string::npos) << out_;
  // One seed has no spread: "n/a", never "+- 0.00"; the spreading statistics are written with ±.
  EXPECT_NE(page.find("n/a (one seed)"), std::string::npos);
  EXPECT_EQ(page.find("+- "), std::string::npos);
  // Provenance: the build and the resolved configs, written beside the page and linked from it.
  for (const char* text : {"Provenance", "git revision", "href=\"configs/spreading/spreading.yaml\"",
                           "href=\"configs/calibration/calibrate.yaml\""})
    EXPECT_NE(page.find(text), std::string::npos) << text;
  // The dates are the results' own (written_at), not the files' modification times.
  EXPECT_NE(page.find("written "), std::string::npos);
  EXPECT_EQ(page.find("(file time)"), std::string::npos);
  EXPECT_GT(fs::file_size(dir_ / "run" / "report" / "configs" / "spreading" / "spreading.yaml"), 0u);
  EXPECT_NE(read_text(dir_ / "run" / "report" / "configs" / "calibration" / "calibrate.yaml").find("tolerance_rel"),
            std::string::npos);
}

TEST_F(report, CalibrationFolderAloneAndNothingToReport) {
  if (!have_matplotlib()) GTEST_SKIP() << "python3-matplotlib / python3-h5py not installed";
  write_calibration(dir_ / "cal");
  ASSERT_EQ(run("report '" + (dir_ / "cal").string() + "'"), 0) << err_;
  EXPECT_EQ(check_page(dir_ / "cal" / "report"),
            (std::set<std::string>{"calibration_surfaces.png", "calibration_convergence.png"}));

  fs::create_directories(dir_ / "empty");
  EXPECT_EQ(run("report '" + (dir_ / "empty").string() + "'"), 2);
  EXPECT_EQ(count_lines(err_), 1) << err_;
  EXPECT_NE(err_.find("no results to report"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(dir_ / "empty" / "report"));
  EXPECT_EQ(run("report '" + (dir_ / "none").string() + "'"), 2);
  EXPECT_EQ(count_lines(err_), 1) << err_;
}

// ---------------------------------------------------------------- pipeline input checks

class pipeline : public report {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  // Runs a pipeline file that should be refused: exit 2, one line naming the file and `key`, no DIR.
  void expect_refused(const std::string& file, const std::string& key) {
    const fs::path out = dir_ / "out";
    EXPECT_EQ(run("pipeline '" + file + "' --out '" + out.string() + "'"), 2) << err_;
    EXPECT_EQ(count_lines(err_), 1) << err_;
    EXPECT_EQ(err_.rfind("powderbed: error: ", 0), 0u) << err_;
    EXPECT_NE(err_.find(key), std::string::npos) << err_;
    EXPECT_FALSE(fs::exists(out)) << "nothing is written before the input is checked";
  }
  const std::string quick = std::string(POWDERBED_SOURCE_DIR) + "/data/quick/";
};

TEST_F(pipeline, BadFilesAreRefusedBeforeAnythingRuns) {
  const std::string no_cal = write("no_cal.yaml", "calibration: {file: nowhere.yaml}\nspreading: {file: " + quick +
                                                      "spreading.yaml}\n");
  expect_refused(no_cal, "calibration.file");
  expect_refused(no_cal, "no_cal.yaml");
  EXPECT_NE(err_.find("nowhere.yaml"), std::string::npos) << err_;

  expect_refused(write("no_spread.yaml", "calibration: {file: " + quick + "calibrate.yaml}\n"), "spreading");
  expect_refused(write("typo.yaml", "calibration: {file: " + quick + "calibrate.yaml}\nspreading: {file: " + quick +
                                        "spreading.yaml}\nreport: yes\n"),
                 "report");
  expect_refused(write("bad_set.yaml", "calibration: {file: " + quick + "calibrate.yaml}\nspreading: {file: " + quick +
                                           "spreading.yaml, set: [sweep.nonsense=1]}\n"),
                 "sweep.nonsense");
  expect_refused(write("bad_cal.yaml", "calibration: {file: " + quick + "calibrate.yaml, set: [seeds=oops]}\n"
                                           "spreading: {file: " + quick + "spreading.yaml}\n"),
                 "seeds");
  expect_refused(write("set_not_list.yaml", "calibration: {file: " + quick + "calibrate.yaml, set: seeds}\n"
                                                "spreading: {file: " + quick + "spreading.yaml}\n"),
                 "calibration.set");
}

TEST_F(pipeline, PresetsAreValidAndTheReportScriptIsFound) {
  // A build from a clone finds the script in its source tree.
  EXPECT_EQ(fs::canonical(pb::app::find_report_script()),
            fs::canonical(fs::path(POWDERBED_SOURCE_DIR) / "studies" / "scripts" / "report.py"));
  // The shipped pipeline files name existing configs with valid overrides.
  for (const char* preset : {"quick", "paper"}) {
    const auto p = pb::app::load_pipeline_config(std::string(POWDERBED_SOURCE_DIR) + "/data/" + preset +
                                                 "/pipeline.yaml");
    EXPECT_TRUE(fs::exists(p.calibration_file)) << preset;
    EXPECT_TRUE(fs::exists(p.spreading_file)) << preset;
  }
}

}  // namespace
