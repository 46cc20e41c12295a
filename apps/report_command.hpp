#pragma once
// powderbed report DIR: PNG figures and DIR/report/index.html from the results in DIR (a
// calibration, a spreading study or a pipeline folder). The figures are drawn by
// studies/scripts/report.py (matplotlib, Debian's python3-matplotlib and python3-h5py), which
// this command finds and runs as `/usr/bin/python3 report.py DIR`; no plotting code in C++.
#include <CLI/CLI.hpp>
#include <string>

namespace pb::app {

// The report script: next to an installed binary (BIN/../share/powderbed/scripts/report.py), else
// in the source tree the binary was built from (a path CMake writes into the binary). Throws
// std::runtime_error naming both places when neither exists.
std::string find_report_script();

// Runs the script on dir, logging into DIR/log.txt; returns its exit code (0 written, 2 nothing
// recognisable in dir).
int run_report(const std::string& dir);

void add_report_command(CLI::App& app);

}  // namespace pb::app
