#pragma once
// Where seeddem's shipped data lives: the parameter files (metering/params/),
// the example scenarios (metering/scenarios/) and the device meshes and
// descriptions (meshes/), in one folder with that layout (docs/usage.md,
// "Data files"). Every default data file is found through dataFile().
//
// The data directory is the first of, in order:
//   1. $SEEDDEM_DATA_DIR, when it is set (then it alone: a file missing
//      there is an error, there is no fall-back);
//   2. <directory of the running executable>/../share/seeddem, when it
//      exists (an installed seeddem: PREFIX/bin/seeddem finds
//      PREFIX/share/seeddem; `cmake --install` puts the data there);
//   3. the source tree, only for an executable inside the build tree it was
//      built in (seeddem, seeddem_bench and the tests run from build/).
// An installed executable never reads the source tree.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace seeddem::metering {

/// One place the data directory may be, in the order searched.
struct DataDirCandidate {
  std::string origin;          ///< "SEEDDEM_DATA_DIR", "install prefix", "source tree"
  std::filesystem::path dir;   ///< the folder
  bool usable = false;         ///< exists (and, for the source tree, the executable is in its build tree)
  std::string note;            ///< why it is not usable, when it is not
};

/// The running executable (/proc/self/exe); empty if it cannot be read.
std::filesystem::path executablePath();

/// The candidates in search order (SEEDDEM_DATA_DIR alone when it is set).
std::vector<DataDirCandidate> dataDirCandidates();

/// The data directory: the first usable candidate, or nullopt.
std::optional<std::filesystem::path> findDataDir();

/// How the data directory was chosen, one line per candidate (for messages
/// and `seeddem data-dir`).
std::string describeDataDirSearch();

/// A shipped data file by its path relative to the data directory, e.g.
/// dataFile("metering/params/paper.toml"). Throws dem::InputError saying
/// where it looked when there is no data directory or the file is not in it.
std::filesystem::path dataFile(const std::filesystem::path& relative);

}  // namespace seeddem::metering
