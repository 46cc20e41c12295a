// `mpirun -np 2 powderbed calibrate` gives the serial run's result: the same fitted parameters,
// angles, evaluations (files and values) and stop reason, with the batches shared between the two
// ranks. The experiments are the quick presets shrunk to about a second of CPU per run (the angles
// are far from converged, and need only be deterministic; the two seeds' repose angles differ, so
// results given to the wrong seed or point would show). Measured: 8 s CPU per calibrate run, 24 s
// wall for the serial one on two cores shared with other jobs (load average 10).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "io/json_writer.hpp"
#include "parallel/mpi_world.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

using pbtest::read_text;

// The quick calibration, shrunk: the Newton design (the start point and a step along each
// parameter) as the first batch (3 points), then one Newton step that depends on all three
// results; seeds 1 and 2, so that one point of the first batch and the last evaluation are split
// between the ranks.
std::string calibrate_command(const fs::path& out) {
  const std::string src = POWDERBED_SOURCE_DIR;
  std::string cmd = std::string(POWDERBED_BINARY) + " calibrate " + src + "/data/quick/calibrate.yaml --out " +
                    out.string() + " --threads 1 --parallel 1";
  for (const char* set : {"seeds=[1,2]", "strategy=newton", "search.max_evaluations=1",
                          "experiments.repose.set=[base.diameter=0.2e-3,settle.max_time=0.003,"
                          "settle.rest_window=0.5e-3,settle.rest_energy_per_particle=1.0e-15,extractor.angle=height]",
                          "experiments.slip.set=[layer.thickness_diameters=2,layer.length_diameters=6,"
                          "layer.width_diameters=6,settle.max_time=0.002,settle.rest_window=0.5e-3,"
                          "onset.creep_onset.enabled=false,onset.uniform_slip.approach_rate_deg_per_s=0,"
                          "onset.uniform_slip.rate_deg_per_s=2000]"})
    cmd += std::string(" --set '") + set + "'";
  return cmd;
}

// DIR/evaluations/0000.json, 0001.json, ... in order, up to the first missing number.
std::vector<json> evaluation_files(const fs::path& out) {
  std::vector<json> files;
  for (int i = 0;; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d.json", i);
    if (!fs::exists(out / "evaluations" / name)) return files;
    files.push_back(pb::io::read_json_file((out / "evaluations" / name).string()));
  }
}

TEST(CalibrationMpi, TwoRanksGiveTheSerialSummary) {
  if (!pb::parallel::mpi_built()) GTEST_SKIP() << "built without MPI";
  const fs::path dir = fs::temp_directory_path() / ("pb-calib-mpi-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(run(calibrate_command(dir / "serial") + " > " + (dir / "serial.log").string() + " 2>&1"), 0)
      << read_text(dir / "serial.log");
  ASSERT_EQ(run("OMPI_MCA_plm_rsh_agent= mpirun --allow-run-as-root --oversubscribe -np 2 " +
                calibrate_command(dir / "mpi") + " > " + (dir / "mpi.log").string() + " 2>&1"),
            0)
      << read_text(dir / "mpi.log");
  const json serial = pb::io::read_json_file((dir / "serial" / "summary.json").string());
  const json ranks = pb::io::read_json_file((dir / "mpi" / "summary.json").string());
  EXPECT_EQ(serial["mpi_ranks"], 1);
  EXPECT_EQ(ranks["mpi_ranks"], 2);
  ASSERT_EQ(serial["evaluations"], 4) << serial.dump(1);
  for (const char* key : {"parameters", "predicted", "relative_error", "objective", "evaluations",
                          "evaluations_computed", "best_evaluation", "stop_reason", "converged",
                          "jacobian_deg_per_unit", "notes"})
    EXPECT_EQ(ranks[key], serial[key]) << key;

  // The same evaluations, each stored once, the first batch's shared between the ranks: 3 points
  // x 2 seeds = 6 tasks, rank 0 runs tasks 0-2 (point 0 whole, point 1's first seed), rank 1 the rest.
  const auto a = evaluation_files(dir / "serial"), b = evaluation_files(dir / "mpi");
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b[i]["parameters"], a[i]["parameters"]) << i;
    EXPECT_EQ(b[i]["angles_per_seed_deg"], a[i]["angles_per_seed_deg"]) << i;
    EXPECT_EQ(b[i]["phase"], a[i]["phase"]) << i;
    EXPECT_EQ(a[i]["mpi_rank"], 0) << i;
  }
  EXPECT_EQ(b[0]["mpi_rank"], 0);
  EXPECT_EQ(b[1]["mpi_rank"], 0);  // split: stored after the sum by the rank of its first seed
  EXPECT_EQ(b[2]["mpi_rank"], 1);  // whole on rank 1: stored by it as soon as it finished
  // Only rank 0 reports.
  const std::string log = read_text(dir / "mpi.log");
  EXPECT_NE(log.find("powderbed calibrate:"), std::string::npos) << log;
  EXPECT_EQ(log.find("powderbed calibrate:"), log.rfind("powderbed calibrate:")) << log;

  // A rerun under MPI reads the stored evaluations on both ranks and reuses all of them.
  ASSERT_EQ(run("OMPI_MCA_plm_rsh_agent= mpirun --allow-run-as-root --oversubscribe -np 2 " +
                calibrate_command(dir / "mpi") + " > " + (dir / "again.log").string() + " 2>&1"),
            0)
      << read_text(dir / "again.log");
  const json again = pb::io::read_json_file((dir / "mpi" / "summary.json").string());
  EXPECT_EQ(again["evaluations_computed"], 0);
  EXPECT_EQ(again["evaluations_reused"], 4);
  EXPECT_EQ(again["parameters"], serial["parameters"]);
  EXPECT_EQ(evaluation_files(dir / "mpi").size(), 4u);
  fs::remove_all(dir);
}

}  // namespace
