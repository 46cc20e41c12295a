#pragma once
// The options every command spells the same way: --out, --set, --threads, --quiet and
// --progress-interval, each with one help text and one check; and the output folder made and
// tried before any computing starts.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace pb::app {

inline constexpr const char* progress_interval_help =
    "Wall seconds between progress lines when stderr is not a terminal";

void add_out_option(CLI::App* cmd, std::string& out, const std::string& help);
void add_set_option(CLI::App* cmd, std::vector<std::string>& overrides, const std::string& example);
void add_threads_option(CLI::App* cmd, int& threads, const std::string& help = "OpenMP threads (default: all)");
void add_progress_options(CLI::App* cmd, bool& quiet, double& progress_interval);

// The command line as typed (arguments shell-quoted where needed), recorded in the summaries.
void set_command_line(int argc, char** argv);
const std::string& command_line();

// Tries OUT: creates it if needed, writes and removes a probe file in it, and removes again what
// it created, so a command that cannot write its results fails before it computes them, and one
// that fails later on its input leaves nothing behind. Throws io::InputError naming --out, the
// path and the reason.
void check_output_dir(const std::string& out);

}  // namespace pb::app
