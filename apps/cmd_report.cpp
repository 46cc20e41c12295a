// powderbed report DIR (apps/report_command.hpp). The script decides what DIR holds; this
// command only finds it and hands over, so the figures can be redrawn with python3 alone too.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

#include "apps/command_log.hpp"
#include "apps/commands.hpp"
#include "apps/report_command.hpp"
#include "io/input_error.hpp"

#ifndef POWDERBED_SCRIPTS_DIR
#define POWDERBED_SCRIPTS_DIR ""
#endif

namespace fs = std::filesystem;

namespace pb::app {

namespace {
constexpr const char* python = "/usr/bin/python3";
constexpr const char* script_name = "report.py";
}  // namespace

std::string find_report_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path installed = exe.parent_path().parent_path() / "share" / "powderbed" / "scripts" / script_name;
  if (!ec && fs::is_regular_file(installed)) return installed.string();
  const fs::path source = fs::path(POWDERBED_SCRIPTS_DIR) / script_name;
  if (!std::string(POWDERBED_SCRIPTS_DIR).empty() && fs::is_regular_file(source)) return source.string();
  throw std::runtime_error("report script not found: looked for " + installed.string() + " and " +
                           source.string());
}

int run_report(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw io::InputError(io::Location{dir, "DIR", 0}, "a results folder", "no such folder");
  start_command_log(dir);  // the script's lines (it inherits stdout and stderr) go into it too
  const std::string script = find_report_script();
  if (access(python, X_OK) != 0)
    throw std::runtime_error(std::string(python) + " not found (scripts/install-deps.sh installs it)");
  std::fflush(stdout);
  std::fflush(stderr);
  // fork + exec rather than system(): no shell, so any folder name is passed as it is.
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    std::vector<char*> argv{const_cast<char*>(python), const_cast<char*>(script.c_str()),
                            const_cast<char*>(dir.c_str()), nullptr};
    execv(python, argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid failed: ") + std::strerror(errno));
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 1;  // killed by a signal
}

void add_report_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Figures (PNG) and DIR/report/index.html from a calibration, spreading or pipeline folder");
  cmd->add_option("dir", *dir, "Results folder (of calibrate, spread or pipeline)")->required();
  cmd->callback([dir] {
    const int code = run_report(*dir);
    if (code != 0) throw ExitCode(code);  // the script has said why on stderr
  });
}

}  // namespace pb::app
