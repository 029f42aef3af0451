#pragma once
// The repose test's run record on the experiment layer (experiment/RunRecord):
// one writer and one reader of the file `seeddem repose --json`, a
// calibration's runs folder and a diagnosis's runs folder hold.
//
// Writing: writeReposeRecord = reposeRecord(cfg, r) (ReposeTest.hpp) plus the
// caller's keys (run_key, ...), through experiment::writeRecord (experiment
// "repose": record_format, experiment, code_version, complete = true last;
// temporary file, fsync, rename).
//
// Reading: readReposeRecordFile is the only parser of repose records. Two
// formats:
//   - current: a record that carries any of the experiment layer's keys
//     (record_format, experiment, complete) is checked by the layer
//     (experiment::checkRecord: experiment "repose", record_format 1,
//     complete = true), so the record of a run that did not finish, another
//     experiment's record or an unknown format is refused;
//   - legacy: a JSON object with none of those keys (every record written
//     before 2026-12-20, e.g. the 58 in docs/validation/) is a repose record
//     when it has the repose keys shape, seed, seeds, lift_speed_m_s,
//     settled and angle_deg. Such files were written whole by `seeddem
//     repose` after the run had finished, and calibration runs folders
//     wrote them by rename.
// Both formats then get the same checks of every key a reader uses (type
// and range), with messages "FILE: key 'K': expected ..., got ...".
// Whether a refused file is skipped or an error is the caller's policy:
// ReposeRecordError::kind says why it was refused.
#include "dem/Types.hpp"
#include "metering/repose/ReposeTest.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace seeddem::metering {

inline constexpr const char* kReposeExperiment = "repose";

/// Writes the run record of (cfg, r) with the keys of `extra` added (run_key,
/// diagnosis_label, ...) through experiment::writeRecord. Returns the
/// content written, without the layer's keys. InputError naming the file.
nlohmann::json writeReposeRecord(const std::filesystem::path& file, const ReposeConfig& cfg, const ReposeResult& r,
                                 const nlohmann::json& extra = nlohmann::json::object());

/// Why a file was refused as a repose record.
struct ReposeRecordError : dem::InputError {
  enum class Kind {
    Unreadable,          ///< cannot be opened
    NotJson,             ///< not JSON (a truncated file), or JSON but not an object
    CalibrationSummary,  ///< `calibrate --json` output (it has "sweep")
    NotRepose,           ///< a legacy-format object without the repose keys
    OtherExperiment,     ///< a layer record of another experiment (seedbox, ...)
    Incomplete,          ///< a layer record without complete = true: the run did not finish
    Invalid,             ///< a repose record with a key of the wrong type or range, or an unknown record_format
  };
  Kind kind;
  ReposeRecordError(Kind k, const std::string& message) : dem::InputError(message), kind(k) {}
};

struct ReposeRecordFile {
  nlohmann::json json;  ///< the record as read (keys checked)
  bool legacy = false;  ///< no record_format: written before the experiment layer
};

/// Reads and checks one repose record (rules above). Throws
/// ReposeRecordError, its message naming the file (and the key).
ReposeRecordFile readReposeRecordFile(const std::filesystem::path& file);

}  // namespace seeddem::metering
