// `powderbed run --resume`, end to end: a run killed with SIGKILL and resumed from its last
// checkpoint writes the same final.h5 (every particle double and every snapshot) as a run that
// was never interrupted; a checkpoint of another scene is refused; a finished run is left alone.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "support/scenes.hpp"
#include "support/checkpoint_label.hpp"
#include "support/files.hpp"
#include "io/hdf5_writer.hpp"
#include "io/json_writer.hpp"

namespace fs = std::filesystem;

namespace {

// 1000 cohesive particles poured onto a floor (periodic along y) and pushed by a moving wall, with
// snapshots: about five seconds on one thread, so that a kill lands in the middle.
const std::string pour_scene = "materials:\n" + pbtest::paper_powder_entry + R"(domain: {min: [0, 0, 0], max: [6.0e-4, 3.0e-4, 6.0e-4], periodic: [false, true, false]}
gravity: [0, 0, -9.81]
timestep_rayleigh_fraction: 0.15
duration: 3.0e-3
output: {snapshot_interval_s: 5.0e-4}
walls:
  - {type: plane, point: [0, 0, 0], normal: [0, 0, 1]}
  - {type: plane, point: [0, 0, 0], normal: [1, 0, 0]}
  - {type: plane, point: [6.0e-4, 0, 0], normal: [-1, 0, 0], velocity: [-0.05, 0, 0]}
insert:
  - count: 1000
    region: {min: [0, 0, 0], max: [6.0e-4, 3.0e-4, 5.5e-4]}
    diameters: [2.0e-5, 3.0e-5]
    number_fractions: [0.5, 0.5]
    velocity: [0, 0, -0.3]
    seed: 7
    material: powder
)";

using pbtest::read_text;

// The raw doubles of one dataset.
std::vector<double> read_doubles(hid_t file, const std::string& name) {
  const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (set < 0) return {};
  const hid_t space = H5Dget_space(set);
  std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  if (!out.empty()) H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(space);
  H5Dclose(set);
  return out;
}

// Positions and velocities of every snapshot in a result file, in order.
std::vector<std::vector<double>> snapshot_arrays(const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::vector<std::vector<double>> out;
  if (file < 0) return out;
  for (int k = 0;; ++k) {
    char name[40];
    std::snprintf(name, sizeof name, "/snapshots/%06d", k);
    if (H5Lexists(file, name, H5P_DEFAULT) <= 0) break;
    out.push_back(read_doubles(file, std::string(name) + "/position"));
    out.push_back(read_doubles(file, std::string(name) + "/velocity"));
  }
  H5Fclose(file);
  return out;
}

class cli_resume : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("pb_test_resume_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "pour.yaml") << pour_scene;
    scene_ = (dir_ / "pour.yaml").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  int run(const std::string& args) {
    const std::string cmd = std::string("'") + POWDERBED_BINARY + "' " + args + " > '" +
                            (dir_ / "stdout.txt").string() + "' 2> '" + (dir_ / "stderr.txt").string() + "'";
    const int status = std::system(cmd.c_str());
    err_ = read_text(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  // Starts `powderbed run` in a child process; returns its pid.
  pid_t start(const fs::path& out, double checkpoint_every) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string every = std::to_string(checkpoint_every);
      const std::string out_s = out.string();
      std::freopen("/dev/null", "w", stdout);
      execl(POWDERBED_BINARY, POWDERBED_BINARY, "run", scene_.c_str(), "--out", out_s.c_str(), "--quiet",
            "--threads", "1", "--checkpoint-every", every.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  }

  fs::path dir_;
  std::string scene_, err_;
};

TEST_F(cli_resume, KilledRunResumesToTheSameFinalState) {
  const fs::path reference = dir_ / "reference", killed = dir_ / "killed";
  ASSERT_EQ(run("run '" + scene_ + "' --out '" + reference.string() +
                "' --quiet --threads 1 --checkpoint-every 0"),
            0)
      << err_;
  EXPECT_FALSE(fs::exists(reference / "checkpoint.h5"));

  // Kill it with SIGKILL some time after its first checkpoint (perhaps while writing another).
  const pid_t pid = start(killed, 0.2);
  ASSERT_GT(pid, 0);
  for (int k = 0; k < 6000 && !fs::exists(killed / "checkpoint.h5"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it was killed: make the scene longer";
  ASSERT_TRUE(fs::exists(killed / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(killed / "final.h5"));
  // As if an older build had run the first part: the resumed run names it.
  pbtest::relabel_git_revision((killed / "checkpoint.h5").string(), "0123abc-elsewhere");

  ASSERT_EQ(run("run '" + scene_ + "' --out '" + killed.string() +
                "' --resume --threads 1 --checkpoint-every 0.2 --progress-interval 1000"),
            0)
      << err_;
  const auto at = err_.find("resuming from ");
  ASSERT_NE(at, std::string::npos) << err_;
  const long long step = std::stoll(err_.substr(err_.find(" at step ", at) + 9));
  EXPECT_GT(step, 0) << err_;
  EXPECT_NE(err_.find("written by revision 0123abc-elsewhere"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(killed / "checkpoint.h5")) << "removed once the result is written";

  const auto a = pb::io::read_particle_state((reference / "final.h5").string());
  const auto b = pb::io::read_particle_state((killed / "final.h5").string());
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time_s, b.time_s);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.position[k], b.position[k]) << "particle " << a.id[k];
    ASSERT_EQ(a.velocity[k], b.velocity[k]) << "particle " << a.id[k];
    ASSERT_EQ(a.angular_velocity[k], b.angular_velocity[k]) << "particle " << a.id[k];
  }
  const auto snaps_a = snapshot_arrays(reference / "final.h5"), snaps_b = snapshot_arrays(killed / "final.h5");
  EXPECT_GE(snaps_a.size(), 12u) << "t = 0, 5e-4, ... 2.5e-3 s: position and velocity each";
  EXPECT_EQ(snaps_a, snaps_b);
  const auto sa = pb::io::read_json_file((reference / "summary.json").string());
  const auto sb = pb::io::read_json_file((killed / "summary.json").string());
  EXPECT_EQ(sa["steps"], sb["steps"]);
  EXPECT_EQ(sa["initial_particles"], sb["initial_particles"]);
  EXPECT_EQ(sa["particle_steps_per_s"] > 0, sb["particle_steps_per_s"] > 0);
  EXPECT_TRUE(sa["resumed_from_git_revision"].is_null());
  EXPECT_EQ(sb["resumed_from_git_revision"], "0123abc-elsewhere");
}

TEST_F(cli_resume, CheckpointOfAnotherSceneIsRefusedAndAFinishedRunIsLeftAlone) {
  const fs::path out = dir_ / "out";
  const pid_t pid = start(out, 0.05);
  ASSERT_GT(pid, 0);
  for (int k = 0; k < 6000 && !fs::exists(out / "checkpoint.h5"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  ASSERT_TRUE(fs::exists(out / "checkpoint.h5"));

  // Another duration is another run: resuming it would mix two runs.
  EXPECT_EQ(run("run '" + scene_ + "' --out '" + out.string() + "' --resume --set duration=5e-4"), 2);
  EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1) << err_;
  EXPECT_NE(err_.find("checkpoint.h5"), std::string::npos) << err_;
  EXPECT_NE(err_.find("different scene"), std::string::npos) << err_;
  EXPECT_TRUE(fs::exists(out / "checkpoint.h5")) << "a refused resume leaves the checkpoint";

  // A fresh run (no --resume) replaces it; then --resume finds a finished run and does nothing.
  const std::string short_run = "' --threads 1 --set duration=1e-4";
  ASSERT_EQ(run("run '" + scene_ + "' --out '" + out.string() + short_run + " --quiet"), 0) << err_;
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5"));
  const auto written = fs::last_write_time(out / "final.h5");
  ASSERT_EQ(run("run '" + scene_ + "' --out '" + out.string() + short_run + " --resume"), 0) << err_;
  EXPECT_NE(err_.find("nothing to resume"), std::string::npos) << err_;
  EXPECT_EQ(fs::last_write_time(out / "final.h5"), written);

  // --resume without a checkpoint starts from the beginning.
  const fs::path fresh = dir_ / "fresh";
  ASSERT_EQ(run("run '" + scene_ + "' --out '" + fresh.string() + short_run + " --resume"), 0) << err_;
  EXPECT_NE(err_.find("starting from step 0"), std::string::npos) << err_;
  EXPECT_TRUE(fs::exists(fresh / "final.h5"));
}

}  // namespace
