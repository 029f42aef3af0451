#include "metering/experiment/CoreShare.hpp"

#include "dem/Simulation.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <omp.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace seeddem::metering::experiment {

namespace {

std::atomic<int> g_serial{0};        // tells the registrations of one process apart
std::atomic<bool> g_warned{false};   // the oversubscription warning, once per process

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// `dir` exists (created with mode 0700 if not) and is a directory of this
/// user; another user's /tmp/seeddem-<uid> is not used.
bool usableDirectory(const std::filesystem::path& dir) {
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) return false;
  struct stat st {};
  return ::lstat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode) && st.st_uid == ::geteuid();
}

/// The thread count a lock file holds (its text); 0 (automatic) when it
/// cannot be read.
int askedThreads(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return 0;
  char* end = nullptr;
  const long v = std::strtol(buf, &end, 10);
  return end != buf && v > 0 && v < 1'000'000 ? static_cast<int>(v) : 0;
}

}  // namespace

std::filesystem::path runDirectory() {
  if (const char* d = std::getenv("SEEDDEM_RUN_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x && *x) return std::filesystem::path(x) / "seeddem";
  return "/tmp/seeddem-" + std::to_string(::getuid());
}

CoreShare::CoreShare(int threads, std::filesystem::path dir)
    : asked_(std::max(0, threads)), max_threads_(std::max(1, omp_get_max_threads())), dir_(std::move(dir)) {
  current_ = automatic() ? max_threads_ : asked_;
  if (usableDirectory(dir_)) {
    // Created under a temporary name, locked and written, then renamed: a
    // "*.run" file is locked from the moment it appears, so a counter never
    // takes a new registration for a stale one.
    const std::string stem = std::to_string(::getpid()) + "-" + std::to_string(g_serial.fetch_add(1));
    const std::filesystem::path tmp = dir_ / ("." + stem + ".tmp");
    file_ = dir_ / (stem + ".run");
    ::unlink(tmp.c_str());  // left by a dead process of the same pid
    fd_ = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    bool ok = fd_ >= 0 && ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
    if (ok) {
      const std::string text = std::to_string(asked_) + "\n";
      ok = ::write(fd_, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
           ::rename(tmp.c_str(), file_.c_str()) == 0;
    }
    if (!ok) {
      if (fd_ >= 0) ::close(fd_);
      ::unlink(tmp.c_str());
      fd_ = -1;
      file_.clear();
    }
  }
  recount();
}

CoreShare::~CoreShare() {
  if (fd_ < 0) return;
  ::unlink(file_.c_str());  // still locked: nobody takes it for stale meanwhile
  ::close(fd_);
}

RunCensus CoreShare::census() const {
  RunCensus c;
  c.cores = std::max(1, omp_get_num_procs());
  // This run, from its own settings (also where it could not register).
  if (automatic())
    ++c.automatic_runs;
  else {
    ++c.explicit_runs;
    c.explicit_threads += asked_;
  }
  if (!registered()) return c;
  DIR* d = ::opendir(dir_.c_str());
  if (!d) return c;
  const std::string own = file_.filename().string();
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const std::filesystem::path p = dir_ / name;
    if (name.size() > 5 && name[0] == '.' && endsWith(name, ".tmp")) {
      // A registration cut off before its rename: removed once its process is gone.
      const long pid = std::strtol(name.c_str() + 1, nullptr, 10);
      if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) ::unlink(p.c_str());
      continue;
    }
    if (!endsWith(name, ".run") || name == own) continue;
    const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;  // removed meanwhile
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      // Nobody holds it: its process is gone. Removed if the name still
      // refers to this file (not a new registration under a reused pid).
      struct stat a {}, b {};
      if (::fstat(fd, &a) == 0 && ::stat(p.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino)
        ::unlink(p.c_str());
    } else if (const int t = askedThreads(fd); t > 0) {
      ++c.explicit_runs;
      c.explicit_threads += t;
    } else {
      ++c.automatic_runs;
    }
    ::close(fd);
  }
  ::closedir(d);
  return c;
}

int CoreShare::share(const RunCensus& c, int max_threads) {
  const int free_cores = c.cores - c.explicit_threads;
  const int s = std::max(1, free_cores / std::max(1, c.automatic_runs));
  return std::min(s, std::max(1, max_threads));
}

void CoreShare::recount() {
  const RunCensus c = census();
  last_count_ = std::chrono::steady_clock::now();
  current_ = automatic() ? share(c, max_threads_) : asked_;
  if (!automatic() && oversubscribed(c, asked_) && !g_warned.exchange(true))
    std::fprintf(stderr,
                 "seeddem: warning: %d live seeddem runs ask for %d threads on %d cores; OpenMP threads spin while "
                 "they wait, which slows every run down badly (docs/benchmarks.md): use -t 1, or leave -t out "
                 "(runs then share the cores)\n",
                 c.automatic_runs + c.explicit_runs, c.demand(), c.cores);
}

int CoreShare::threads() {
  if (std::chrono::steady_clock::now() - last_count_ >= kRecountInterval) recount();
  return current_;
}

void CoreShare::apply(dem::Simulation& sim) {
  const int t = threads();  // an explicit run recounts too, for the warning
  if (automatic() && t != sim.threads()) sim.setThreads(t);
}

}  // namespace seeddem::metering::experiment
