#include "io/version.hpp"

#include "git_revision.h"  // generated at build time: POWDERBED_GIT_REVISION_STRING

#ifndef POWDERBED_VERSION_STRING
#define POWDERBED_VERSION_STRING "unknown"
#endif
#ifndef POWDERBED_GIT_REVISION_STRING
#define POWDERBED_GIT_REVISION_STRING "unknown"
#endif

namespace pb {

const char* version() { return POWDERBED_VERSION_STRING; }
const char* git_revision() { return POWDERBED_GIT_REVISION_STRING; }

}  // namespace pb
