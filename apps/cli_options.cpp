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

void add_progress_options(CLI::App* cmd, bool& quiet, double& progress_interval) {
  cmd->add_flag("--quiet", quiet, "No progress lines on stderr");
  cmd->add_option("--progress-interval", progress_interval, progress_interval_help)
      ->check(positive_number())
      ->capture_default_str()
      ->type_name("SECONDS");
}

namespace {
std::string recorded_command_line;

std::string shell_quoted(const std::string& a) {
  if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+@%") ==
                        std::string::npos)
    return a;
  std::string q = "'";
  for (char ch : a) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}
}  // namespace

void set_command_line(int argc, char** argv) {
  recorded_command_line.clear();
  for (int i = 0; i < argc; ++i) recorded_command_line += (i ? " " : "") + shell_quoted(argv[i]);
}

const std::string& command_line() { return recorded_command_line; }

namespace {
[[noreturn]] void refuse(const std::string& out, const std::string& expected, const std::string& got) {
  throw io::InputError(io::Location{out, "--out", 0}, expected, got);
}
}  // namespace

void check_output_dir(const std::string& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) refuse(out, "a directory", "an existing file");
  // The folders this check creates, from the deepest up, removed again afterwards: a command
  // that then fails on its input leaves nothing behind.
  std::vector<fs::path> created;
  for (fs::path p = fs::absolute(out, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(out, ec);
  if (ec) refuse(out, "a directory that can be created", "cannot create it: " + ec.message());
  const fs::path probe = fs::path(out) / ".powderbed-write-probe";
  std::ofstream f(probe);
  f << "probe\n";
  f.close();
  const bool written = static_cast<bool>(f);
  const int error = errno;
  fs::remove(probe, ec);
  for (const fs::path& p : created) fs::remove(p, ec);
  if (!written) refuse(out, "a directory that can be written", std::string("cannot write in it: ") + std::strerror(error));
}

}  // namespace pb::app
