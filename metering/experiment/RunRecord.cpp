#include "metering/experiment/RunRecord.hpp"

#include "dem/Types.hpp"
#include "metering/Version.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <thread>

namespace seeddem::metering::experiment {

using dem::InputError;

void writeRecord(const std::filesystem::path& file, nlohmann::json j, const std::string& experiment) {
  j["record_format"] = kRecordFormat;
  j["experiment"] = experiment;
  if (!j.contains("code_version")) j["code_version"] = codeVersion();
  j["complete"] = true;
  // A name of its own per writer (process and thread), so that two writers
  // of the same record (two diagnoses sharing a runs folder, MPI ranks)
  // never write into each other's temporary file; the last rename wins and
  // both wrote the same run.
  const std::filesystem::path tmp =
      file.string() + "." + std::to_string(::getpid()) + "." +
      std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()) % 1000000) + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    if (!o) throw InputError(file.string() + ": cannot write the run record: " + std::strerror(errno));
    o << j.dump(2) << '\n';
    o.flush();
    if (!o) throw InputError(file.string() + ": writing the run record failed (disk full?)");
  }
  if (const int fd = ::open(tmp.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw InputError(file.string() + ": cannot replace the run record: " + ec.message());
}

nlohmann::json readRecord(const std::filesystem::path& file, const std::string& experiment) {
  const std::string where = file.string() + ": ";
  std::ifstream in(file);
  if (!in) throw InputError(where + "cannot read: " + std::strerror(errno));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(where + "not a JSON run record: " + e.what());
  }
  checkRecord(j, file, experiment);
  return j;
}

void checkRecord(const nlohmann::json& j, const std::filesystem::path& file, const std::string& experiment) {
  const std::string where = file.string() + ": ";
  if (!j.is_object()) throw InputError(where + "not a JSON run record (expected an object)");
  if (!j.contains("experiment") || !j["experiment"].is_string())
    throw InputError(where + "key 'experiment' missing (expected a `seeddem " + experiment + " --json` record)");
  if (j["experiment"] != experiment)
    throw InputError(where + "key 'experiment': a " + j["experiment"].get<std::string>() + " record, expected " +
                     experiment);
  if (!j.contains("record_format") || !j["record_format"].is_number_integer() ||
      j["record_format"].get<int>() != kRecordFormat)
    throw InputError(where + "key 'record_format': expected " + std::to_string(kRecordFormat) + ", got " +
                     (j.contains("record_format") ? j["record_format"].dump() : std::string("nothing")));
  if (!j.contains("complete") || j["complete"] != true)
    throw InputError(where + "key 'complete': the record of a run that did not finish; not a valid record");
}

std::string keyDigest(const nlohmann::json& key) { return textDigest(key.dump()); }

std::string textDigest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

}  // namespace seeddem::metering::experiment
