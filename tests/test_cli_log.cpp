// DIR/log.txt (apps/command_log.hpp), with the real binary: the lines a command prints, as printed,
// between a header (the command line) and a closing line (the exit code), appended per
// invocation; the error line of a command that fails once its folder exists; the in-place
// progress of a terminal, which the terminal still gets; a child's lines (the report script);
// one log per MPI rank; and the progress options every long command takes.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/scenes.hpp"
#include "support/spread_micro.hpp"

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

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// One invocation's part of a log: its header, the lines between, its closing line.
struct Section {
  std::string header, footer;
  std::vector<std::string> body;
};

// The sections of a log, each from a header line ("powderbed log: <time>, powderbed ...") to its
// closing line ("powderbed log: exit code ...").
std::vector<Section> sections_of(const std::string& log) {
  std::vector<Section> out;
  for (const std::string& line : lines_of(log)) {
    if (starts_with(line, "powderbed log: ") && line.find(", powderbed ") != std::string::npos) {
      out.push_back({line, "", {}});
    } else if (out.empty()) {
      out.push_back({"(no header)", "", {line}});
    } else if (starts_with(line, "powderbed log: exit code ")) {
      out.back().footer = line;
    } else {
      out.back().body.push_back(line);
    }
  }
  return out;
}

// The lines of `lines` that start with `prefix`, in their order.
std::vector<std::string> starting_with(const std::vector<std::string>& lines, const std::string& prefix) {
  std::vector<std::string> out;
  for (const std::string& l : lines)
    if (starts_with(l, prefix)) out.push_back(l);
  return out;
}

// True when `merged` is `a` and `b` interleaved, each in its own order: stdout and stderr reach the
// log through separate pipes when they go to separate files, so each keeps its order, but the
// two need not keep each other's.
bool interleaves(const std::vector<std::string>& merged, const std::vector<std::string>& a,
                 const std::vector<std::string>& b) {
  std::size_t i = 0, j = 0;
  for (const std::string& line : merged) {
    if (i < a.size() && a[i] == line)
      ++i;
    else if (j < b.size() && b[j] == line)
      ++j;
    else
      return false;
  }
  return i == a.size() && j == b.size();
}

// Suite names are lower case so that `ctest -R cli` selects them.
class cli_log : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("pb_test_cli_log_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

  // Runs `powderbed ARGS` (or `PREFIX powderbed ARGS`); returns the exit code, with stdout and
  // stderr kept in out_ / err_.
  int run(const std::string& args, const std::string& prefix = "") {
    const std::string cmd = prefix + "'" + POWDERBED_BINARY + "' " + args + " > '" + (dir_ / "stdout.txt").string() +
                            "' 2> '" + (dir_ / "stderr.txt").string() + "'";
    const int status = std::system(cmd.c_str());
    out_ = read_text(dir_ / "stdout.txt");
    err_ = read_text(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(cli_log, RunLogsWhatItPrintsBetweenItsCommandLineAndItsExitCode) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const std::string out = (dir_ / "results").string();
  const std::string args = "run " + scene + " --out " + out + " --threads 1";
  ASSERT_EQ(run(args + " --progress-interval 1e-6"), 0) << err_;
  std::vector<Section> log = sections_of(read_text(fs::path(out) / "log.txt"));
  ASSERT_EQ(log.size(), 1u) << read_text(fs::path(out) / "log.txt");
  EXPECT_NE(log[0].header.find(" " + args + " --progress-interval 1e-6"), std::string::npos) << log[0].header;
  EXPECT_NE(log[0].header.find("(git "), std::string::npos) << log[0].header;
  EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 0 after ", 0), 0u) << log[0].footer;
  // Every line as printed: the progress lines (stderr) and the report (stdout).
  EXPECT_GE(starting_with(lines_of(err_), "powderbed run: t = ").size(), 2u) << err_;
  EXPECT_NE(out_.find("particles"), std::string::npos) << out_;
  EXPECT_TRUE(interleaves(log[0].body, lines_of(out_), lines_of(err_))) << read_text(fs::path(out) / "log.txt");

  // A second invocation appends its own section; --quiet leaves the progress lines out of both.
  ASSERT_EQ(run(args + " --quiet"), 0) << err_;
  EXPECT_EQ(err_, "");
  log = sections_of(read_text(fs::path(out) / "log.txt"));
  ASSERT_EQ(log.size(), 2u);
  EXPECT_NE(log[1].header.find(" " + args + " --quiet"), std::string::npos) << log[1].header;
  EXPECT_EQ(log[1].body, lines_of(out_));
  EXPECT_EQ(log[1].footer.rfind("powderbed log: exit code 0 after ", 0), 0u) << log[1].footer;
}

// A warning is printed, and logged, under --quiet too.
TEST_F(cli_log, QuietStillPrintsAndLogsWarnings) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const fs::path out = dir_ / "results";
  ASSERT_EQ(run("run " + scene + " --out " + out.string() + " --quiet --threads 1 --set timestep_rayleigh_fraction=0.2"), 0)
      << err_;
  const auto printed = lines_of(err_);
  ASSERT_EQ(printed.size(), 1u) << err_;
  EXPECT_EQ(printed[0].rfind("powderbed: warning: time step ", 0), 0u) << printed[0];
  const auto log = sections_of(read_text(out / "log.txt"));
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(starting_with(log[0].body, "powderbed: warning: "), printed);
}

// A failure once DIR exists ends its log with the error line and the exit code: 2 for bad input
// (a region random insertion cannot fill, found as the run builds; a checkpoint that is not one,
// named with the flag that asked for it). The same bad input into a new folder leaves no folder,
// and so no log, behind.
TEST_F(cli_log, AFailureIntoAnExistingFolderEndsItsLogWithTheError) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  const std::string overfull = " --set insert[0].count=1000";  // below the densest packing, above random insertion's
  const fs::path out = dir_ / "existing";
  fs::create_directories(out);
  const std::vector<std::pair<std::string, int>> failures = {{overfull, 2}, {" --resume", 2}};
  std::ofstream(out / "checkpoint.h5") << "not a checkpoint\n";
  for (std::size_t k = 0; k < failures.size(); ++k) {
    const auto& [args, code] = failures[k];
    EXPECT_EQ(run("run " + scene + " --out " + out.string() + " --quiet" + args), code) << args;
    const auto printed = lines_of(err_);
    ASSERT_EQ(printed.size(), 1u) << err_;
    EXPECT_EQ(printed[0].rfind("powderbed: error: ", 0), 0u) << printed[0];
    if (args == " --resume")
      EXPECT_NE(printed[0].find((out / "checkpoint.h5").string() + ": --resume: expected a checkpoint"),
                std::string::npos)
          << printed[0];
    const auto log = sections_of(read_text(out / "log.txt"));
    ASSERT_EQ(log.size(), k + 1) << read_text(out / "log.txt");
    EXPECT_EQ(log[k].body, printed);
    EXPECT_EQ(log[k].footer.rfind("powderbed log: exit code " + std::to_string(code) + " after ", 0), 0u) << log[k].footer;
  }
  const fs::path fresh = dir_ / "fresh";
  EXPECT_EQ(run("run " + scene + " --out " + fresh.string() + " --quiet" + overfull), 2);
  EXPECT_FALSE(fs::exists(fresh));
}

// Cases on two threads at once print concurrently: each line reaches the log whole and in the
// order stderr got it, beside the study's table (stdout).
TEST_F(cli_log, LinesOfConcurrentCasesReachTheLogWhole) {
  std::string study = pbtest::micro_spread_study;
  study.replace(study.find("seeds: 1}"), 9, "seeds: 2}");
  const fs::path out = dir_ / "study";
  ASSERT_EQ(run("spread " + write("micro.yaml", study) + " --out " + out.string() +
                " --threads 2 --jobs 2 --progress-interval 0.01"),
            0)
      << err_;
  EXPECT_EQ(starting_with(lines_of(err_), "powderbed spread: start ").size(), 2u) << err_;
  const auto log = sections_of(read_text(out / "log.txt"));
  ASSERT_EQ(log.size(), 1u) << read_text(out / "log.txt");
  EXPECT_TRUE(interleaves(log[0].body, lines_of(out_), lines_of(err_))) << read_text(out / "log.txt");
  EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 0 after ", 0), 0u) << log[0].footer;
}

// The report script is a child process: its lines reach the log too, and its exit code 2 (nothing
// to report in DIR) stays the command's.
TEST_F(cli_log, AChildProcessesLinesAndExitCodeAreLogged) {
  if (access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3 to run the report script";
  const fs::path empty = dir_ / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(run("report " + empty.string()), 2);
  EXPECT_NE(err_.find("no results to report"), std::string::npos) << err_;
  const auto log = sections_of(read_text(empty / "log.txt"));
  ASSERT_EQ(log.size(), 1u) << read_text(empty / "log.txt");
  EXPECT_NE(log[0].header.find(" report " + empty.string()), std::string::npos) << log[0].header;
  EXPECT_EQ(log[0].body, lines_of(err_));
  EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 2 after ", 0), 0u) << log[0].footer;
}

// Reads everything the far end of a pseudo-terminal writes until it is closed.
std::string read_until_closed(int master) {
  std::string text;
  char buffer[4096];
  for (ssize_t n; (n = read(master, buffer, sizeof buffer)) > 0 || (n < 0 && errno == EINTR);)
    if (n > 0) text.append(buffer, static_cast<std::size_t>(n));
  return text;
}

// Runs `powderbed ARGS...` with stdout and stderr on a fresh pseudo-terminal (raw: bytes as they
// are written); returns what the terminal received.
std::string run_on_a_terminal(const std::vector<std::string>& args) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) return "no pseudo-terminal";
  const int slave = open(ptsname(master), O_RDWR | O_NOCTTY);
  termios mode{};
  tcgetattr(slave, &mode);
  cfmakeraw(&mode);
  tcsetattr(slave, TCSANOW, &mode);
  const pid_t pid = fork();
  if (pid == 0) {
    close(master);
    dup2(slave, STDOUT_FILENO);
    dup2(slave, STDERR_FILENO);
    close(slave);
    std::vector<char*> argv{const_cast<char*>(POWDERBED_BINARY)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(POWDERBED_BINARY, argv.data());
    _exit(127);
  }
  close(slave);
  const std::string text = read_until_closed(master);
  waitpid(pid, nullptr, 0);
  close(master);
  return text;
}

// The in-place lines a terminal received ("\rLINE", blanks that erase a longer line dropped).
std::vector<std::string> in_place_lines(const std::string& terminal) {
  std::vector<std::string> out;
  for (std::size_t at = terminal.find("\rpowderbed run: t = "); at != std::string::npos;
       at = terminal.find("\rpowderbed run: t = ", at + 1)) {
    std::string line = terminal.substr(at + 1, terminal.find_first_of("\r\n", at + 1) - at - 1);
    out.push_back(line.erase(line.find_last_not_of(' ') + 1));
  }
  return out;
}

// On a terminal the progress line is still rewritten in place (the command sees a terminal); the
// log keeps plain lines of it, one per --progress-interval at most, and always the last one shown.
TEST_F(cli_log, ATerminalStillGetsInPlaceProgressAndTheLogPlainLines) {
  const std::string scene = write("tiny.yaml", tiny_scene);
  for (const std::string interval : {"1e-6", "1000"}) {
    const fs::path out = dir_ / ("every-" + interval);
    // About three seconds of stepping: a rewrite every 0.5 s.
    const std::string terminal = run_on_a_terminal({"run", scene, "--out", out.string(), "--threads", "1", "--set",
                                                    "duration=0.03", "--progress-interval", interval});
    const std::vector<std::string> shown = in_place_lines(terminal);
    ASSERT_GE(shown.size(), 2u) << terminal;
    EXPECT_NE(terminal.find("  results    "), std::string::npos) << terminal;
    const std::string text = read_text(out / "log.txt");
    EXPECT_EQ(text.find('\r'), std::string::npos) << text;
    const auto log = sections_of(text);
    ASSERT_EQ(log.size(), 1u) << text;
    const auto logged = starting_with(log[0].body, "powderbed run: t = ");
    EXPECT_EQ(logged, interval == "1000" ? std::vector<std::string>{shown.back()} : shown) << interval;
    EXPECT_EQ(starting_with(log[0].body, "  results    ").size(), 1u) << text;
    EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 0 after ", 0), 0u) << log[0].footer;
  }
}

// Under an MPI launcher each rank logs into its own file: rank 0 into log.txt, rank 1 into
// log.rank1.txt, each header naming its rank.
TEST_F(cli_log, EachMpiRankHasItsOwnLog) {
  if (access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3 to run the report script";
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not found";
  const fs::path empty = dir_ / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(run("report " + empty.string(), "OMPI_MCA_plm_rsh_agent= mpirun --allow-run-as-root --oversubscribe -np 2 "),
            2)
      << err_;
  for (const auto& [file, rank] : {std::pair<std::string, std::string>{"log.txt", "0"}, {"log.rank1.txt", "1"}}) {
    const auto log = sections_of(read_text(empty / file));
    ASSERT_EQ(log.size(), 1u) << file << ": " << read_text(empty / file);
    EXPECT_NE(log[0].header.find(", MPI rank " + rank + ": "), std::string::npos) << log[0].header;
    ASSERT_EQ(log[0].body.size(), 1u) << file;
    EXPECT_NE(log[0].body[0].find("no results to report"), std::string::npos) << log[0].body[0];
    EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 2 after ", 0), 0u) << log[0].footer;
  }
}

// Every long command takes --quiet and --progress-interval, checked alike.
TEST_F(cli_log, EveryLongCommandTakesTheProgressOptions) {
  const std::string data = std::string(POWDERBED_SOURCE_DIR) + "/data/quick/";
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"run", write("tiny.yaml", tiny_scene)},     {"repose", data + "repose.yaml"},
      {"slip", data + "slip.yaml"},                {"calibrate", data + "calibrate.yaml"},
      {"spread", data + "spreading.yaml"},         {"pipeline", data + "pipeline.yaml"}};
  const std::string out = (dir_ / "never").string();
  for (const auto& [command, file] : commands) {
    ASSERT_EQ(run(command + " --help"), 0) << command;
    EXPECT_NE(out_.find("--quiet"), std::string::npos) << command;
    EXPECT_NE(out_.find("--progress-interval"), std::string::npos) << command;
    EXPECT_EQ(run(command + " " + file + " --out " + out + " --progress-interval 0"), 2) << command;
    EXPECT_NE(err_.find("--progress-interval: expected a number > 0, got '0'"), std::string::npos) << command << ": " << err_;
  }
  EXPECT_FALSE(fs::exists(out));
}

// bench --out DIR: DIR is tried first, and excludes --json; the log holds a failure (a bed of one
// particle cannot be filled) and, once that bed is in the cache (empty), DIR/bench.json is written.
TEST_F(cli_log, BenchWritesItsResultAndLogIntoOut) {
  const std::string cache = (dir_ / "cache").string();
  EXPECT_EQ(run("bench --out " + (dir_ / "b").string() + " --json " + (dir_ / "b.json").string()), 2);
  EXPECT_NE(err_.find("excludes --out"), std::string::npos) << err_;
  const std::string file = write("a-file", "not a folder\n");
  EXPECT_EQ(run("bench --out " + file + "/sub --cache " + cache), 2);
  EXPECT_NE(err_.find(file + "/sub: --out: expected a directory that can be created"), std::string::npos) << err_;

  // A count the bed cannot hold is refused before anything is made: no folder, no log.
  const fs::path refused = dir_ / "refused";
  EXPECT_EQ(run("bench --out " + refused.string() + " --particles 1 --steps 20 --repeats 1 --threads 1 --cache " + cache), 2);
  EXPECT_NE(err_.find("--particles: expected a whole number from"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(refused));

  // The first run settles the smallest bed into the cache and logs what it printed; the second
  // reads the cache.
  const std::string args = " --particles 255 --steps 20 --repeats 1 --threads 1 --cache " + cache;
  const fs::path first = dir_ / "first";
  ASSERT_EQ(run("bench --out " + first.string() + args), 0) << err_;
  auto log = sections_of(read_text(first / "log.txt"));
  ASSERT_EQ(log.size(), 1u) << read_text(first / "log.txt");
  for (const std::string& line : lines_of(out_))
    EXPECT_NE(std::find(log[0].body.begin(), log[0].body.end(), line), log[0].body.end()) << line;
  const fs::path out = dir_ / "bench";
  ASSERT_EQ(run("bench --out " + out.string() + args), 0) << err_;
  EXPECT_NE(read_text(out / "bench.json").find("\"cases\""), std::string::npos);
  log = sections_of(read_text(out / "log.txt"));
  ASSERT_EQ(log.size(), 1u) << read_text(out / "log.txt");
  EXPECT_EQ(log[0].body, lines_of(out_));
  EXPECT_EQ(starting_with(log[0].body, "bench: wrote "), std::vector<std::string>{"bench: wrote " + (out / "bench.json").string()});
  EXPECT_EQ(log[0].footer.rfind("powderbed log: exit code 0 after ", 0), 0u) << log[0].footer;
}

}  // namespace
