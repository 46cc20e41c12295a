#pragma once
// The options every command spells the same way: --out, --set, --threads, --quiet and
// --progress-interval, each with one help text and one check; and the output folder made and
// tried before any computing starts.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "io/yaml_reader.hpp"

namespace pb::app {

inline constexpr const char* progress_interval_help =
    "Wall seconds between progress lines when stderr is not a terminal (on a terminal, between the "
    "in-place lines DIR/log.txt keeps)";

void add_out_option(CLI::App* cmd, std::string& out, const std::string& help);
void add_set_option(CLI::App* cmd, std::vector<std::string>& overrides, const std::string& example);
void add_threads_option(CLI::App* cmd, int& threads, const std::string& help = "OpenMP threads (default: all)");
// --quiet and --progress-interval; `interval_help` for a command whose progress is not timed.
// A stage's settings: the file's `set:` entries, then the --set values.
std::vector<io::Assignment> stage_then_flags(const std::vector<io::Assignment>& stage,
                                             const std::vector<std::string>& flags);

void add_progress_options(CLI::App* cmd, bool& quiet, double& progress_interval,
                          const std::string& interval_help = progress_interval_help);

// Tries OUT: creates it if needed, writes and removes a probe file in it, and removes again what
// it created, so a command that cannot write its results fails before it computes them, and one
// that fails later on its input leaves nothing behind. Throws io::InputError naming --out, the
// path and the reason.
void check_output_dir(const std::string& out);

// What is wrong with DIR as a folder to write into, tried as check_output_dir tries it (and
// leaving nothing behind): {expected, got} for the message, or two empty strings when DIR will do.
struct DirProblem {
  std::string expected, got;
  explicit operator bool() const { return !expected.empty(); }
};
DirProblem dir_problem(const std::string& dir);

// Throws io::InputError at `path` (labelled `flag`) unless `path` is absent or a regular file:
// a file that a command writes (or replaces) later must not be a folder, a device or a socket.
// `what` names the file for the message, e.g. "the run's final state".
void check_writable_file_path(const std::string& path, const std::string& flag, const std::string& what);

}  // namespace pb::app
