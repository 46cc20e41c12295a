#pragma once
// Sub-commands of the `powderbed` executable. Each adds itself to the CLI11 app; its callback
// runs the command. Bad input throws pb::io::InputError (exit code 2); other failures exit 1.
#include <CLI/CLI.hpp>
#include <exception>

namespace pb::app {

// Ends the program with `code` and no further message (whoever throws it has reported already,
// e.g. the report script on stderr).
class ExitCode : public std::exception {
 public:
  explicit ExitCode(int code) : code_(code) {}
  int code() const { return code_; }
  const char* what() const noexcept override { return "exit"; }

 private:
  int code_;
};

void add_run_command(CLI::App& app);    // powderbed run SCENE.yaml --out DIR
void add_bench_command(CLI::App& app);  // powderbed bench [--steps N] [--threads 1,2] [--json FILE | --out DIR]

}  // namespace pb::app
