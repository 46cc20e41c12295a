#include "apps/cli_options.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

#include "apps/cli_checks.hpp"
#include "io/input_error.hpp"

namespace fs = std::filesystem;

namespace pb::app {

void add_out_option(CLI::App* cmd, std::string& out, const std::string& help) {
  cmd->add_option("--out", out, help)->required()->type_name("DIR");
}

void add_set_option(CLI::App* cmd, std::vector<std::string>& overrides, const std::string& example) {
  cmd->add_option("--set", overrides, "Override a config value, e.g. --set " + example + " (repeatable)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
}

void add_threads_option(CLI::App* cmd, int& threads, const std::string& help) {
  cmd->add_option("--threads", threads, help)->check(count_in(1, 4096))->type_name("N");
}

std::vector<io::Assignment> stage_then_flags(const std::vector<io::Assignment>& stage,
                                             const std::vector<std::string>& flags) {
  std::vector<io::Assignment> all = stage;
  for (io::Assignment& a : io::command_line_assignments(flags)) all.push_back(std::move(a));
  return all;
}

void add_progress_options(CLI::App* cmd, bool& quiet, double& progress_interval, const std::string& interval_help) {
  cmd->add_flag("--quiet", quiet, "No progress lines (warnings and errors are still printed)");
  cmd->add_option("--progress-interval", progress_interval, interval_help)
      ->check(positive_number())
      ->capture_default_str()
      ->type_name("SECONDS");
}


DirProblem dir_problem(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return {"a directory", "an existing file"};
  // The folders this check creates, from the deepest up, removed again afterwards: a command
  // that then fails on its input leaves nothing behind.
  std::vector<fs::path> created;
  for (fs::path p = fs::absolute(dir, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) {
    const std::string why = ec.message();
    for (const fs::path& p : created) fs::remove(p, ec);
    return {"a directory that can be created", "cannot create it: " + why};
  }
  const fs::path probe = fs::path(dir) / ".powderbed-write-probe";
  std::ofstream f(probe);
  f << "probe\n";
  f.close();
  const bool written = static_cast<bool>(f);
  const int error = errno;
  fs::remove(probe, ec);
  for (const fs::path& p : created) fs::remove(p, ec);
  if (!written) return {"a directory that can be written", std::string("cannot write in it: ") + std::strerror(error)};
  return {};
}

void check_output_dir(const std::string& out) {
  if (const DirProblem p = dir_problem(out)) throw io::InputError(io::Location{out, "--out", 0}, p.expected, p.got);
}

namespace {
std::string kind_of(const fs::file_status& s) {
  switch (s.type()) {
    case fs::file_type::directory: return "a directory";
    case fs::file_type::block: case fs::file_type::character: return "a device";
    case fs::file_type::fifo: return "a named pipe";
    case fs::file_type::socket: return "a socket";
    default: return "something that is not a regular file";
  }
}
}  // namespace

void check_writable_file_path(const std::string& path, const std::string& flag, const std::string& what) {
  std::error_code ec;
  const fs::file_status s = fs::status(path, ec);
  if (fs::exists(s) && !fs::is_regular_file(s))
    throw io::InputError(io::Location{path, flag, 0}, "a path for " + what + " (no file, or a regular file to replace)",
                         kind_of(s));
}

}  // namespace pb::app
