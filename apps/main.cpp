// powderbed: the command-line entry point. Exit codes: 0 success, 2 bad input (scene errors,
// command-line errors), 1 any other failure (including a blow-up). Errors go to stderr as one
// line starting with "powderbed: error: ".
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>

#include "apps/calibrate_command.hpp"
#include "apps/cli_options.hpp"
#include "apps/command_log.hpp"
#include "apps/calibration_commands.hpp"
#include "apps/commands.hpp"
#include "apps/pipeline_command.hpp"
#include "apps/report_command.hpp"
#include "apps/spread_command.hpp"
#include "core/simulation.hpp"
#include "io/input_error.hpp"
#include "io/version.hpp"

namespace {

constexpr int exit_bad_input = 2;
constexpr int exit_failure = 1;

int report_error(const std::string& message, int code) {
  std::string line = message;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  std::cerr << "powderbed: error: " << line << std::endl;
  return code;
}

// CLI11 says "A subcommand is required" both when none is given and when the first word is not a
// command; name the word and the commands instead, and point at the help that fits.
std::string explain(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
  const auto parsed = app.get_subcommands();
  if (!parsed.empty())
    return std::string(e.what()) + " (see powderbed " + parsed.front()->get_name() + " --help)";
  std::string commands;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    commands += (commands.empty() ? "" : ", ") + sub->get_name();
  if (argc < 2) return "a command is required: " + commands + " (see powderbed --help)";
  const std::string first = argv[1];
  if (first.rfind('-', 0) == 0)
    return "unknown option '" + first + "' before the command; the commands are " + commands +
           " (see powderbed --help)";
  return "unknown command '" + first + "'; the commands are " + commands + " (see powderbed --help)";
}

// Parses the command line, which runs the command; returns the exit code, the error reported.
int run_command(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const pb::app::ExitCode& e) {
    return e.code();
  } catch (const CLI::ParseError& e) {
    return report_error(explain(app, e, argc, argv), exit_bad_input);
  } catch (const pb::io::InputError& e) {
    return report_error(e.what(), exit_bad_input);
  } catch (const pb::BlowUpError& e) {
    return report_error(e.what(), exit_failure);
  } catch (const std::exception& e) {
    return report_error(e.what(), exit_failure);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"PowderBed: discrete element simulation of metal powder spreading", "powderbed"};
  app.set_version_flag("--version", std::string("powderbed ") + pb::version() + " (git " +
                                        pb::git_revision() + ")");
  app.require_subcommand(1);
  app.footer("Exit codes: 0 success, 2 bad input (a bad file, option or value), 1 failure. Errors go to "
             "stderr, results to stdout and to files. 'powderbed CMD --help' describes a command.");
  // In --help's order: the main job first, then its stages, then the tools.
  pb::app::add_pipeline_command(app);
  pb::app::add_calibrate_command(app);
  pb::app::add_repose_command(app);
  pb::app::add_slip_command(app);
  pb::app::add_spread_command(app);
  pb::app::add_report_command(app);
  pb::app::add_run_command(app);
  pb::app::add_bench_command(app);
  pb::set_command_line(argc, argv);
  const int code = run_command(app, argc, argv);
  pb::app::finish_command_log(code);  // after the error line, which DIR/log.txt holds too
  return code;
}
