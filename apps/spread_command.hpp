#pragma once
// powderbed spread FILE.yaml --out DIR: the spreading study (issue 6), see studies/spread_study.hpp.
#include <CLI/CLI.hpp>

namespace pb::app {

void add_spread_command(CLI::App& app);

}  // namespace pb::app
