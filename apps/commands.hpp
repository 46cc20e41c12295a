#pragma once
// Sub-commands of the `powderbed` executable. Each adds itself to the CLI11 app; its callback
// runs the command. Bad input throws pb::io::InputError (exit code 2); other failures exit 1.
#include <CLI/CLI.hpp>

namespace pb::app {

void add_run_command(CLI::App& app);    // powderbed run SCENE.yaml --out DIR
void add_bench_command(CLI::App& app);  // powderbed bench [--steps N] [--threads 1,2] [--json FILE]

}  // namespace pb::app
