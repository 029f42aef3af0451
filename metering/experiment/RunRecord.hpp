#pragma once
// Run records: the JSON file an experiment writes per run (its settings,
// identity and features). One writer and one reader for every experiment:
//   - `record_format` (an integer) and `experiment` ("seedbox", ...) say
//     what the file is; `complete: true` is written last, so a record of a
//     run that failed or was killed is never read as valid;
//   - the file is written to a temporary name, flushed to disk and renamed,
//     so a crash leaves the old record or the new one, never half of one;
//   - `run_key` is the run's identity (every setting that changes the
//     result, input files by content): two records with the same key are
//     the same run; `test_key` drops the random seed, so records with the
//     same test key are replicates of one test.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace seeddem::metering::experiment {

inline constexpr int kRecordFormat = 1;

/// Adds record_format, experiment, code_version and complete = true to `j`
/// and writes it atomically to `file` (InputError naming the file on failure).
void writeRecord(const std::filesystem::path& file, nlohmann::json j, const std::string& experiment);

/// Reads a record of `experiment`. Throws dem::InputError naming the file
/// and key for a file that is not JSON, another experiment's record, an
/// unknown record_format, or a record without complete = true.
nlohmann::json readRecord(const std::filesystem::path& file, const std::string& experiment);

/// The checks of readRecord on a JSON value already read from `file`
/// (object, experiment, record_format, complete), with the same messages.
void checkRecord(const nlohmann::json& j, const std::filesystem::path& file, const std::string& experiment);

/// FNV-1a 64 of a text, as 16 hex digits.
std::string textDigest(const std::string& text);
/// textDigest of the compact JSON text.
std::string keyDigest(const nlohmann::json& key);

}  // namespace seeddem::metering::experiment
