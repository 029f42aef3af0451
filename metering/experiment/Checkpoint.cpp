#include "metering/experiment/Checkpoint.hpp"

#include "dem/BinaryIO.hpp"
#include "dem/Types.hpp"
#include "metering/Version.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

namespace seeddem::metering::experiment {

using dem::InputError;

void writeCheckpoint(const std::filesystem::path& file, const std::string& magic, const std::string& run_key,
                     double wall_time, const std::function<void(std::ostream&)>& body) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    if (!o) throw InputError(tmp.string() + ": cannot write the checkpoint: " + std::strerror(errno));
    dem::bin::putString(o, magic);
    dem::bin::putString(o, codeVersion());
    dem::bin::putString(o, run_key);
    dem::bin::put(o, wall_time);
    body(o);
    o.flush();
    if (!o) throw InputError(tmp.string() + ": writing the checkpoint failed (disk full?)");
  }
  // On disk before it replaces the previous checkpoint (a crash right after
  // the rename must not leave an empty file in its place).
  if (const int fd = ::open(tmp.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw InputError(file.string() + ": cannot replace the checkpoint: " + ec.message());
}

std::string keyDifference(const std::string& written, const std::string& ours) {
  const auto a = nlohmann::json::parse(written, nullptr, false), b = nlohmann::json::parse(ours, nullptr, false);
  std::string diff;
  if (a.is_object() && b.is_object()) {
    for (const auto& [name, value] : b.items())
      if (!a.contains(name) || a[name] != value) diff += (diff.empty() ? "" : ", ") + name;
    for (const auto& [name, value] : a.items())
      if (!b.contains(name)) diff += (diff.empty() ? "" : ", ") + name;
  }
  return diff.empty() ? std::string("keys differ") : diff;
}

double readCheckpointHeader(std::istream& in, const std::string& magic, const std::string& what,
                            const std::string& run_key) {
  std::string head;
  try {
    head = dem::bin::getString(in, "the header", 64);
  } catch (const InputError&) {  // too short, or no length a restart file starts with
    head.clear();
  }
  if (head != magic) throw InputError("not a seeddem " + what + " checkpoint");
  const std::string version = dem::bin::getString(in, "the header", 4096);
  if (version != codeVersion())
    throw InputError("written by " + version + ", this is " + codeVersion() +
                     ": a checkpoint continues only with the build that wrote it");
  const std::string key = dem::bin::getString(in, "the run settings");
  if (key != run_key)
    throw InputError("written by a run with other settings (" + keyDifference(key, run_key) +
                     "): resume with the options of that run");
  double wall = 0.0;
  dem::bin::get(in, wall, "the wall time");
  if (!(wall >= 0.0)) throw InputError("damaged header (wall time)");
  return wall;
}

}  // namespace seeddem::metering::experiment
