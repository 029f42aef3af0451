#include "metering/io/DataPath.hpp"

#include "dem/Types.hpp"

#include <algorithm>
#include <cstdlib>
#include <system_error>

#ifndef SEEDDEM_SOURCE_DIR
#error "SEEDDEM_SOURCE_DIR must name the source tree (metering/CMakeLists.txt)"
#endif
#ifndef SEEDDEM_INSTALL_DATA_REL
#define SEEDDEM_INSTALL_DATA_REL "../share/seeddem"
#endif
#ifndef SEEDDEM_BUILD_DIR
#error "SEEDDEM_BUILD_DIR must name the build tree (metering/CMakeLists.txt)"
#endif

namespace seeddem::metering {

namespace fs = std::filesystem;

namespace {

fs::path canonicalOrSelf(const fs::path& p) {
  std::error_code ec;
  const auto c = fs::weakly_canonical(p, ec);
  return ec ? p.lexically_normal() : c;
}

bool isDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

/// Whether `p` lies inside the folder `dir` (both canonical).
bool isInside(const fs::path& p, const fs::path& dir) {
  auto pi = p.begin();
  for (auto di = dir.begin(); di != dir.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return true;
}

}  // namespace

fs::path executablePath() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p;
}

std::vector<DataDirCandidate> dataDirCandidates() {
  std::vector<DataDirCandidate> out;
  if (const char* env = std::getenv("SEEDDEM_DATA_DIR"); env != nullptr && *env != '\0') {
    DataDirCandidate c{"SEEDDEM_DATA_DIR", fs::path(env), isDirectory(env), ""};
    if (!c.usable) c.note = "no such directory";
    out.push_back(c);
    return out;  // an explicit choice: no fall-back
  }
  const fs::path exe = executablePath();
  if (!exe.empty()) {
    const fs::path share = (exe.parent_path() / SEEDDEM_INSTALL_DATA_REL).lexically_normal();
    DataDirCandidate c{"install prefix", share, isDirectory(share), ""};
    if (!c.usable) c.note = "does not exist";
    out.push_back(c);
  } else {
    out.push_back({"install prefix", fs::path(), false, "/proc/self/exe cannot be read"});
  }
  const fs::path src = fs::path(SEEDDEM_SOURCE_DIR);
  DataDirCandidate c{"source tree", src, false, ""};
  if (exe.empty() || !isInside(canonicalOrSelf(exe), canonicalOrSelf(fs::path(SEEDDEM_BUILD_DIR))))
    c.note = "not used: this executable is not in its build tree";
  else if (!isDirectory(src))
    c.note = "does not exist";
  else
    c.usable = true;
  out.push_back(c);
  return out;
}

std::optional<fs::path> findDataDir() {
  for (const auto& c : dataDirCandidates())
    if (c.usable) return c.dir;
  return std::nullopt;
}

std::string describeDataDirSearch() {
  std::string s;
  bool chosen = false;
  for (const auto& c : dataDirCandidates()) {
    s += "  " + c.origin + ": " + (c.dir.empty() ? std::string("(none)") : c.dir.string());
    if (c.usable && !chosen) {
      s += " (used)";
      chosen = true;
    } else if (c.usable) {
      s += " (not searched: an earlier one is used)";
    } else {
      s += " (" + c.note + ")";
    }
    s += "\n";
  }
  if (!chosen) s += "  set SEEDDEM_DATA_DIR to the folder that holds metering/params, metering/scenarios and meshes\n";
  return s;
}

namespace {
std::string searchText() {
  std::string s = describeDataDirSearch();
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}
}  // namespace

fs::path dataFile(const fs::path& relative) {
  const auto dir = findDataDir();
  if (!dir)
    throw dem::InputError(relative.string() + ": no seeddem data directory found; looked in:\n" +
                          searchText());
  const fs::path file = *dir / relative;
  std::error_code ec;
  if (!fs::exists(file, ec))
    throw dem::InputError(file.string() + ": data file not found (" + relative.string() +
                          " in the data directory); the data directory was chosen from:\n" + searchText());
  return file;
}

}  // namespace seeddem::metering
