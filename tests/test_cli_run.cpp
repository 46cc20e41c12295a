// `powderbed run` end to end: the real binary on a tiny scene, on broken scenes (exit 2, one line
// on stderr, nothing written) and on a blow-up (exit 1); and the state file round trip.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "support/files.hpp"
#include "support/scenes.hpp"
#include "io/hdf5_writer.hpp"
#include "io/json_writer.hpp"
#include "io/scene.hpp"
#include "io/yaml_reader.hpp"

namespace fs = std::filesystem;

namespace {

using pbtest::tiny_scene;

using pbtest::read_text;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Suite names are lower case so that `ctest -R 'scene|cli'` selects them.
class cli_run : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("pb_test_cli_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

  // Runs `powderbed ARGS`; returns the exit code, with stdout and stderr kept in out_ / err_.
  int run(const std::string& args) {
    const std::string cmd = std::string("'") + POWDERBED_BINARY + "' " + args + " > '" +
                            (dir_ / "stdout.txt").string() + "' 2> '" + (dir_ / "stderr.txt").string() + "'";
    const int status = std::system(cmd.c_str());
    out_ = read_text(dir_ / "stdout.txt");
    err_ = read_text(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(cli_run, TinySceneWritesStateAndSummary) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1"), 0) << err_;
  ASSERT_TRUE(fs::exists(out / "final.h5"));
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "final.h5.tmp"));
  EXPECT_FALSE(fs::exists(out / "summary.json.tmp"));
  EXPECT_EQ(err_, "") << "--quiet and no warning for 15 % of T_R";
  EXPECT_NE(out_.find("particles"), std::string::npos);
  EXPECT_NE(out_.find((out / "final.h5").string()), std::string::npos);

  const pb::io::ParticleState state = pb::io::read_particle_state((out / "final.h5").string());
  ASSERT_EQ(state.size(), 20u);
  EXPECT_EQ(state.position.size(), 20u);
  EXPECT_EQ(state.velocity.size(), 20u);
  EXPECT_EQ(state.angular_velocity.size(), 20u);
  EXPECT_EQ(state.diameter.size(), 20u);
  EXPECT_EQ(state.material.size(), 20u);
  for (std::size_t k = 0; k < state.size(); ++k) {
    EXPECT_EQ(state.id[k], static_cast<std::int64_t>(k));  // sorted by id
    EXPECT_TRUE(state.diameter[k] == 2.0e-5 || state.diameter[k] == 3.0e-5);
    EXPECT_EQ(state.material[k], 0);
    EXPECT_TRUE(state.position[k].allFinite());
  }
  EXPECT_EQ(state.seeds, std::vector<std::uint64_t>{3});
  EXPECT_FALSE(state.powderbed_version.empty());
  EXPECT_FALSE(state.git_revision.empty());

  const nlohmann::json s = pb::io::read_json_file((out / "summary.json").string());
  const double dt = s["timestep_s"].get<double>();
  const auto steps = s["steps"].get<std::int64_t>();
  EXPECT_EQ(s["particles"].get<int>(), 20);
  EXPECT_EQ(steps, static_cast<std::int64_t>(std::ceil(2.0e-4 / dt * (1.0 - 1e-12))));
  EXPECT_NEAR(steps * dt, s["simulated_time_s"].get<double>(), 1e-9 * steps * dt);
  EXPECT_NEAR(state.time_s, s["simulated_time_s"].get<double>(), 1e-15);
  EXPECT_EQ(state.step, steps);
  EXPECT_NEAR(dt / s["rayleigh_time_s"].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(s["threads"].get<int>(), 1);
  EXPECT_EQ(s["removed_particles"].get<int>(), 0);
  EXPECT_GE(s["kinetic_energy_J"].get<double>(), 0.0);
  EXPECT_GE(s["wall_time_s"].get<double>(), 0.0);
  EXPECT_GT(s["particle_steps_per_s"].get<double>(), 0.0);
  EXPECT_EQ(s["cohesion_models"], nlohmann::json::array({"sjkr"}));
  EXPECT_EQ(s["scene"].get<std::string>(), scene);
  for (const char* key : {"max_overlap_ratio", "contacts_per_particle", "powderbed_version",
                          "git_revision", "config"})
    EXPECT_TRUE(s.contains(key)) << key;

  // The stored config reruns: it parses to the same scene.
  const auto again = pb::io::parse_scene(pb::io::parse_yaml_text(state.config, "stored config"));
  EXPECT_EQ(again.insertions.at(0).count, 20u);
  EXPECT_DOUBLE_EQ(again.settings.timestep, dt);
}

// output.snapshot_interval_s: /snapshots/NNNNNN in final.h5 at each multiple of the interval (taken
// at the first check after it; checks come every 100 steps), and final.xmf for ParaView.
TEST_F(cli_run, SnapshotsAtTheIntervalAndAnXdmfFile) {
  const std::string scene = write("tiny.yaml", std::string(tiny_scene) + "output: {snapshot_interval_s: 5.0e-5}\n");
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1"),
            0)
      << err_;
  EXPECT_TRUE(fs::exists(out / "final.xmf"));
  const nlohmann::json s = pb::io::read_json_file((out / "summary.json").string());
  const double dt = s["timestep_s"].get<double>(), interval = 5e-5;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen((out / "final.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  int found = 0;
  for (int k = 0; k < 10; ++k) {
    char name[40];
    std::snprintf(name, sizeof name, "/snapshots/%06d", k);
    if (H5Lexists(file, "/snapshots", H5P_DEFAULT) <= 0 || H5Lexists(file, name, H5P_DEFAULT) <= 0) break;
    ++found;
    const hid_t group = H5Gopen2(file, name, H5P_DEFAULT);
    double t = -1.0;
    const hid_t attr = H5Aopen(group, "time_s", H5P_DEFAULT);
    H5Aread(attr, H5T_NATIVE_DOUBLE, &t);
    H5Aclose(attr);
    EXPECT_GE(t, k * interval - 0.5 * dt) << name;
    EXPECT_LE(t, k * interval + 100.5 * dt) << name;
    const hid_t set = H5Dopen2(group, "position", H5P_DEFAULT);
    const hid_t space = H5Dget_space(set);
    hsize_t dims[2] = {0, 0};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    EXPECT_EQ(dims[0], 20u);
    EXPECT_EQ(dims[1], 3u);
    H5Sclose(space);
    H5Dclose(set);
    H5Gclose(group);
  }
  H5Fclose(file);
  // t = 0, 5e-5, 1e-4, 1.5e-4 for a 2e-4 s run (2e-4 itself only if a check lands on it).
  EXPECT_GE(found, 4);
  EXPECT_LE(found, 5);
}

TEST_F(cli_run, OverridesReachTheRun) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() +
                "' --quiet --threads 1 --set duration=1e-4 --set 'insert[0].count=5'"),
            0)
      << err_;
  const nlohmann::json s = pb::io::read_json_file((out / "summary.json").string());
  EXPECT_EQ(s["particles"].get<int>(), 5);
  EXPECT_NEAR(s["simulated_time_s"].get<double>(), 1e-4, 1e-6);
  EXPECT_EQ(s["overrides"].size(), 2u);
}

TEST_F(cli_run, BrokenSceneExits2WithOneLineAndWritesNothing) {
  std::string text = tiny_scene;
  text.replace(text.find("poisson_ratio: 0.3"), 18, "poisson_ratio: 0.5");
  const std::string scene = write("broken.yaml", text);
  const fs::path out = dir_ / "never";
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "'"), 2);
  const auto lines = lines_of(err_);
  ASSERT_EQ(lines.size(), 1u) << err_;
  EXPECT_EQ(lines[0].rfind("powderbed: error: ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(scene + ":6: materials.powder.poisson_ratio: "), std::string::npos) << lines[0];
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(cli_run, BrokenSceneLeavesExistingResultsUntouched) {
  const fs::path out = dir_ / "results";
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "{\"previous\": true}\n";
  const auto before = fs::last_write_time(out / "summary.json");
  std::string text = tiny_scene;
  text.replace(text.find("count: 20"), 9, "count: 0");
  const std::string scene = write("broken.yaml", text);
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "'"), 2);
  EXPECT_NE(err_.find("insert[0].count"), std::string::npos) << err_;
  EXPECT_EQ(read_text(out / "summary.json"), "{\"previous\": true}\n");
  EXPECT_EQ(fs::last_write_time(out / "summary.json"), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
}

TEST_F(cli_run, BadOverrideAndCommandLineErrorsExit2) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "never";
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --set materials.steel.density=1"), 2);
  EXPECT_EQ(lines_of(err_).size(), 1u) << err_;
  EXPECT_NE(err_.find("materials.steel"), std::string::npos) << err_;
  EXPECT_EQ(run("run '" + scene + "'"), 2);  // no --out
  EXPECT_EQ(lines_of(err_).size(), 1u) << err_;
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --frobnicate"), 2);
  EXPECT_EQ(run("run '" + (dir_ / "missing.yaml").string() + "' --out '" + out.string() + "'"), 2);
  EXPECT_NE(err_.find("missing.yaml"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run("--version"), 0);
  EXPECT_NE(out_.find("powderbed"), std::string::npos);
}

TEST_F(cli_run, HelpAndVersionExit0OnStdout) {
  ASSERT_EQ(run("--version"), 0);
  EXPECT_EQ(out_.rfind("powderbed 0.", 0), 0u) << out_;
  EXPECT_EQ(lines_of(out_).size(), 1u) << out_;
  EXPECT_EQ(err_, "");
  ASSERT_EQ(run("--help"), 0);
  EXPECT_EQ(err_, "");
  const std::string help = out_;
  EXPECT_NE(help.find("Exit codes: 0 success, 2 bad input"), std::string::npos) << help;
  for (const char* cmd : {"run", "bench", "spread", "repose", "slip", "calibrate"}) {
    EXPECT_NE(help.find(std::string("\n  ") + cmd + " "), std::string::npos) << cmd << " missing in\n" << help;
    EXPECT_EQ(run(std::string(cmd) + " --help"), 0) << cmd;
    EXPECT_NE(out_.find("Usage: powderbed " + std::string(cmd)), std::string::npos) << out_;
    EXPECT_EQ(err_, "") << cmd;
  }
  ASSERT_EQ(run("run --help"), 0);
  for (const char* flag : {"--out", "--resume", "--checkpoint-every", "--progress-interval", "--quiet"})
    EXPECT_NE(out_.find(flag), std::string::npos) << flag;
}

TEST_F(cli_run, UnknownCommandsOptionsAndValuesExit2WithOneLine) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const std::string out = (dir_ / "never").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "a command is required"},
      {"frobnicate", "unknown command 'frobnicate'"},
      {"--frobnicate", "unknown option '--frobnicate'"},
      {"run '" + scene + "' --out '" + out + "' --frobnicate", "--frobnicate"},
      {"run '" + scene + "' --out '" + out + "' --checkpoint-every -1", "--checkpoint-every"},
      {"spread '" + scene + "' --out '" + out + "' --threads 0", "--threads"},
      {"bench --frobnicate", "--frobnicate"},
  };
  for (const auto& [args, says] : cases) {
    EXPECT_EQ(run(args), 2) << args;
    const auto lines = lines_of(err_);
    ASSERT_EQ(lines.size(), 1u) << args << ": " << err_;
    EXPECT_EQ(lines[0].rfind("powderbed: error: ", 0), 0u) << lines[0];
    EXPECT_NE(lines[0].find(says), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find("--help"), std::string::npos) << lines[0];
    EXPECT_EQ(out_, "") << args;
  }
  EXPECT_FALSE(fs::exists(out));
}

// Progress goes to stderr (plain lines: stderr is a file here), the report to stdout.
TEST_F(cli_run, ProgressLinesOnStderrResultsOnStdout) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --threads 1 --progress-interval 1e-6"), 0)
      << err_;
  const auto lines = lines_of(err_);
  ASSERT_GE(lines.size(), 2u) << err_;
  for (const std::string& line : lines) {
    EXPECT_EQ(line.rfind("powderbed run: t = ", 0), 0u) << line;
    EXPECT_NE(line.find(" particle-steps/s, ETA "), std::string::npos) << line;
  }
  EXPECT_NE(lines.back().find("(100 %)"), std::string::npos) << lines.back();
  EXPECT_EQ(err_.find('\r'), std::string::npos) << "in place only on a terminal";
  EXPECT_EQ(out_.find("ETA"), std::string::npos) << out_;
  EXPECT_NE(out_.find("particles"), std::string::npos) << out_;
}

TEST_F(cli_run, OverlappingInitialParticlesAreRefusedBeforeWriting) {
  std::string text = tiny_scene;
  text.replace(text.find("insert:"), std::string::npos,
               "particles:\n"
               "  - {diameter: 3.0e-5, position: [1.0e-4, 1.0e-4, 1.0e-4], material: powder}\n"
               "  - {diameter: 3.0e-5, position: [1.1e-4, 1.0e-4, 1.0e-4], material: powder}\n");
  const std::string scene = write("overlap.yaml", text);
  const fs::path out = dir_ / "never";
  // 30 um particles 10 um apart overlap by 2/3 of their radius; the engine stops at 0.3.
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet"), 2);
  const auto lines = lines_of(err_);
  ASSERT_EQ(lines.size(), 1u) << err_;
  EXPECT_NE(lines[0].find(scene + ":"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("particles[1].position"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("particles[0]"), std::string::npos) << lines[0];
  EXPECT_FALSE(fs::exists(out));
}

TEST(cli_state_file, RoundTripIncludingAnEmptyState) {
  const fs::path dir = fs::temp_directory_path() / ("pb_test_state_" + std::to_string(getpid()));
  fs::create_directories(dir);
  pb::io::ParticleState s;
  s.time_s = 1.5e-3;
  s.timestep_s = 4e-8;
  s.step = 37500;
  s.powderbed_version = "0.1.0";
  s.git_revision = "abc1234";
  s.config = "duration: 1.5e-3\nname: \"caf\xc3\xa9\"\n";
  const std::string empty = (dir / "empty.h5").string();
  pb::io::write_particle_state(empty, s);
  const auto e = pb::io::read_particle_state(empty);
  EXPECT_EQ(e.size(), 0u);
  EXPECT_TRUE(e.seeds.empty());
  EXPECT_EQ(e.config, s.config);
  EXPECT_EQ(e.step, 37500);

  for (int k = 0; k < 3; ++k) {
    s.position.push_back(pb::Vec3(k, 2.0 * k, 3.0 * k));
    s.velocity.push_back(pb::Vec3(-k, 0.5, 0.25));
    s.angular_velocity.push_back(pb::Vec3(0, 0, k));
    s.diameter.push_back(1e-5 * (k + 1));
    s.id.push_back(10 + k);
    s.material.push_back(k % 2);
  }
  s.seeds = {1, 18446744073709551615ull};
  const std::string full = (dir / "full.h5").string();
  pb::io::write_particle_state(full, s);
  const auto r = pb::io::read_particle_state(full);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.position[2], pb::Vec3(2, 4, 6));
  EXPECT_EQ(r.velocity[1], pb::Vec3(-1, 0.5, 0.25));
  EXPECT_EQ(r.angular_velocity[2], pb::Vec3(0, 0, 2));
  EXPECT_EQ(r.diameter, s.diameter);
  EXPECT_EQ(r.id, s.id);
  EXPECT_EQ(r.material, s.material);
  EXPECT_EQ(r.seeds, s.seeds);
  EXPECT_EQ(r.git_revision, "abc1234");
  EXPECT_DOUBLE_EQ(r.time_s, 1.5e-3);
  EXPECT_FALSE(fs::exists(full + ".tmp"));
  EXPECT_THROW(pb::io::read_particle_state((dir / "missing.h5").string()), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace

// Counts that must be positive are checked on the text before anything runs: an unsigned option
// would take "-5" as 2^64 - 5 and a repeat count of 0 leaves no run to take the median of.
TEST_F(cli_run, BenchRefusesCountsOutOfRangeBeforeItStarts) {
  for (const std::string flag : {"--repeats 0", "--particles -5", "--steps -10", "--threads 0", "--threads 1 0",
                                 "--particles 5x", "--steps 1e3"}) {
    EXPECT_EQ(run("bench " + flag + " --cache '" + dir_.string() + "' --json '" + (dir_ / "b.json").string() + "'"), 2)
        << flag;
    const std::string name = flag.substr(0, flag.find(' '));
    EXPECT_NE(err_.find(name + ": expected a whole number"), std::string::npos) << flag << ": " << err_;
    EXPECT_EQ(lines_of(err_).size(), 1u) << err_;
    EXPECT_FALSE(fs::exists(dir_ / "b.json")) << flag;
  }
}

// A finished result of another scene in DIR is kept: a second run with other values refuses
// (exit 2, nothing overwritten) unless --force; the same scene may run again into its own DIR.
TEST_F(cli_run, RunKeepsAnotherScenesResultUnlessForced) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1"), 0) << err_;
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1"), 0) << err_;
  const std::string first = read_text(out / "summary.json");
  EXPECT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1 --set duration=1.0e-4"), 2);
  EXPECT_NE(err_.find("--force"), std::string::npos) << err_;
  EXPECT_EQ(lines_of(err_).size(), 1u) << err_;
  EXPECT_EQ(read_text(out / "summary.json"), first) << "the first result is left as it was";
  ASSERT_EQ(run("run '" + scene + "' --out '" + out.string() + "' --quiet --threads 1 --set duration=1.0e-4 --force"), 0)
      << err_;
  EXPECT_NE(read_text(out / "summary.json").find("1.0e-4"), std::string::npos);
}

// A misspelt key names the nearest valid one; a key far from every valid one gets no guess.
TEST_F(cli_run, AnUnknownKeySuggestsTheNearestValidOne) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const std::string out = (dir_ / "results").string();
  EXPECT_EQ(run("run '" + scene + "' --out '" + out + "' --set materials.powder.sliding_fricton=0.5"), 2);
  EXPECT_NE(err_.find("did you mean 'sliding_friction'?"), std::string::npos) << err_;
  EXPECT_EQ(run("run '" + scene + "' --out '" + out + "' --set materials.powder.zzz=0.5"), 2);
  EXPECT_EQ(err_.find("did you mean"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(out));
}

// Every command that writes DIR tries it before it computes: an --out that cannot be created
// fails at once, naming --out, the path and the reason.
TEST_F(cli_run, AnOutputFolderThatCannotBeMadeFailsBeforeAnyComputing) {
  const std::string source = POWDERBED_SOURCE_DIR;
  const std::string bad = (dir_ / "a-file" / "sub").string();
  write("a-file", "not a folder\n");
  for (const std::string& cmd : {"slip " + source + "/data/quick/slip.yaml", "repose " + source + "/data/quick/repose.yaml",
                                "calibrate " + source + "/data/quick/calibrate.yaml",
                                "spread " + source + "/data/quick/spreading.yaml",
                                "run '" + write("tiny.yaml", tiny_scene) + "'"}) {
    EXPECT_EQ(run(cmd + " --out '" + bad + "' --quiet"), 2) << cmd;
    EXPECT_NE(err_.find(bad + ": --out: expected a directory that can be created"), std::string::npos) << cmd << ": " << err_;
    EXPECT_EQ(lines_of(err_).size(), 1u) << cmd << ": " << err_;
  }
}

// pipeline --set goes to a stage by its first key: calibration.KEY or spreading.KEY, checked
// against that stage's file before anything runs.
TEST_F(cli_run, PipelineSetGoesToTheStageItNames) {
  const std::string pipeline = std::string(POWDERBED_SOURCE_DIR) + "/data/quick/pipeline.yaml";
  const std::string out = (dir_ / "p").string();
  EXPECT_EQ(run("pipeline " + pipeline + " --out '" + out + "' --set seeds=[2]"), 2);
  EXPECT_NE(err_.find("calibration.KEY=VALUE or spreading.KEY=VALUE"), std::string::npos) << err_;
  EXPECT_EQ(run("pipeline " + pipeline + " --out '" + out + "' --set calibration.search.max_evaluation=3"), 2);
  EXPECT_NE(err_.find("calibrate.yaml: search.max_evaluation (from --set)"), std::string::npos) << err_;
  EXPECT_NE(err_.find("did you mean 'max_evaluations'?"), std::string::npos) << err_;
  EXPECT_EQ(run("pipeline " + pipeline + " --out '" + out + "' --set spreading.sweep.seeds=oops"), 2);
  EXPECT_NE(err_.find("spreading.yaml: sweep.seeds (from --set)"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(out));
}

// The job's size is checked before anything is allocated: a count that cannot fit its region at
// the densest packing of spheres (0.74), and a pile or layer the machine's memory cannot hold, are
// bad input naming the key, refused at once (not after minutes of insertion or a bad_alloc).
TEST_F(cli_run, AJobTooBigForItsRegionOrForTheMemoryIsRefusedAtOnce) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const std::string out = (dir_ / "results").string();
  // The region holds 0.7405 * (3e-4)^2 * 2e-4 m3 / (pi/6 * mean d^3) = 1454 particles of 20 and 30 um.
  EXPECT_EQ(run("run '" + scene + "' --out '" + out + "' --set insert[0].count=1500"), 2);
  EXPECT_NE(err_.find("insert[0].count (from --set): expected at most 1.45e+03 particles"), std::string::npos) << err_;
  EXPECT_EQ(run("run '" + scene + "' --out '" + out + "' --set insert[0].count=1000000000000"), 2);
  EXPECT_NE(err_.find("the densest packing of spheres"), std::string::npos) << err_;
  const std::string src = POWDERBED_SOURCE_DIR;
  EXPECT_EQ(run("repose " + src + "/data/paper/repose.yaml --out '" + out + "' --set base.diameter=0.02"), 2);
  EXPECT_NE(err_.find("expected a job this machine can hold"), std::string::npos) << err_;
  EXPECT_EQ(run("slip " + src + "/data/paper/slip.yaml --out '" + out +
                "' --set layer.length_diameters=100000 --set layer.width_diameters=100000"),
            2);
  EXPECT_NE(err_.find("layer: expected a job this machine can hold"), std::string::npos) << err_;
  EXPECT_EQ(lines_of(err_).size(), 1u) << err_;
  EXPECT_FALSE(fs::exists(out));
}
