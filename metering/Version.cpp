#include "metering/Version.hpp"

#include "seeddem_git.hpp"  // generated at build time (cmake/WriteGitVersion.cmake)

namespace seeddem::metering {

const char* projectVersion() { return SEEDDEM_VERSION; }
const char* gitDescribe() { return SEEDDEM_GIT_DESCRIBE; }
std::string codeVersion() { return std::string("seeddem ") + projectVersion() + " (git " + gitDescribe() + ")"; }

}  // namespace seeddem::metering
