#pragma once
// Which code made a result: written into every run record (repose JSON,
// calibration summary, HDF5 root attributes) so that records from different
// builds can be told apart.
#include <string>

namespace seeddem::metering {

/// "0.1.0" (CMake project version).
const char* projectVersion();
/// `git describe --always --dirty --abbrev=12` of the source tree at build
/// time, e.g. "6b8b3dd1a2b3", or "6b8b3dd1a2b3-dirty-1f0c9a2e" with a digest of the
/// uncommitted changes; "unknown" without git.
const char* gitDescribe();
/// "seeddem 0.1.0 (git 6b8b3dd1a2b3)".
std::string codeVersion();

}  // namespace seeddem::metering
