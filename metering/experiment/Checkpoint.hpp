#pragma once
// Restart files of the experiments ("--checkpoint F", "--resume F"): one
// header and one atomic write for every test that can stop and continue.
//
// Layout (dem/BinaryIO.hpp, the bytes of this build): the magic string
// (which test wrote the file), the code version (a restart file continues
// only with the build that wrote it), the run key as canonical JSON text (a
// file continues only the run that wrote it; the thread count is not in a
// key), the wall time [s] spent so far, then the test's own loop state and
// Simulation::saveState.
//
// The seed-box and the repose test use it.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <istream>
#include <ostream>
#include <string>

namespace seeddem::metering::experiment {

/// Writes a restart file: the header (magic, code version, run key, wall
/// time so far [s]) and then `body`, first to `file`.tmp, flushed to disk,
/// then renamed over `file`, so that a process killed at any moment leaves
/// the previous checkpoint or the new one, never half of one. InputError
/// naming the file on a failure.
void writeCheckpoint(const std::filesystem::path& file, const std::string& magic, const std::string& run_key,
                     double wall_time, const std::function<void(std::ostream&)>& body);

/// Reads and checks the header of a restart file from `in`; returns the wall
/// time [s] it stores. Throws dem::InputError without the file's name (the
/// caller adds it) for another magic ("not a <what> checkpoint"), another
/// code version, or another run key, naming the settings that differ
/// (keyDifference).
double readCheckpointHeader(std::istream& in, const std::string& magic, const std::string& what,
                            const std::string& run_key);

/// The top-level names whose values differ between two run keys given as
/// JSON text, comma-separated ("keys differ" when the written text is not a
/// JSON object).
std::string keyDifference(const std::string& written, const std::string& ours);

}  // namespace seeddem::metering::experiment
