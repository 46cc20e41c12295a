#pragma once
// Version of this build, written into every result so that it can be traced and rerun.
namespace pb {

const char* version();       // PROJECT_VERSION, e.g. "0.1.0"
const char* git_revision();  // short git hash at build time, "-dirty" if tracked files were edited, "unknown" outside a checkout

}  // namespace pb
