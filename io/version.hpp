#pragma once
// Version of this build and the invocation of this process, written into every result so that it
// can be traced and rerun.
#include <string>

namespace pb {

const char* version();       // PROJECT_VERSION, e.g. "0.1.0"
const char* git_revision();  // short git hash at build time, "-dirty" if tracked files were edited, "unknown" outside a checkout

// The command line as typed (arguments shell-quoted where needed); empty until the entry point
// records it, as in a library test.
void set_command_line(int argc, char** argv);
const std::string& command_line();

// The wall-clock time now in UTC as ISO 8601, e.g. "2026-12-21T23:22:52Z": when a result was written.
std::string utc_time_now();
// The local time now with its offset, e.g. "2026-12-21 23:22:52 +0000": a log's header.
std::string local_time_now();

}  // namespace pb
