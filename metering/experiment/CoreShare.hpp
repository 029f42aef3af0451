#pragma once
// Core share: the OpenMP thread count of a run with an automatic thread
// count (no -t, or -t 0) follows the number of seeddem runs alive on the
// machine, so that two runs started at once do not ask for twice the cores.
//
// Why: libgomp's default (active) wait spins in every barrier. Two 2-thread
// runs on 2 cores made each 5.6x slower than alone (docs/benchmarks.md, "Two
// runs at once on 2 cores"); one thread each was the fastest pair.
// OMP_WAIT_POLICY=PASSIVE avoids the collapse but costs 29 % for a lone run
// and is read only when the process starts, so the count is changed instead.
//
// How: every run (automatic or not) holds a lock file in the run directory
// for its life: "<pid>-<n>.run", holding the thread count it asked for as
// text (0 = automatic), locked with flock(LOCK_EX). The kernel drops the lock
// when the process ends in any way, so a file whose lock can be taken is
// stale: it is removed and not counted. The run directory is
// $SEEDDEM_RUN_DIR, else $XDG_RUNTIME_DIR/seeddem, else /tmp/seeddem-<uid>
// (created with mode 0700; one that is not a directory of this user is not
// used). Runs of other users and of other programs are not seen.
//
// The share: with C cores (omp_get_num_procs: the processors this process
// may run on), E the threads asked for by the live runs with an explicit
// count, and A the live automatic runs (this one included),
//   share = max(1, (C - E) / A)   (integer division),
// capped at omp_get_max_threads() (OMP_NUM_THREADS, if set, still caps it).
// An explicit count (-t N, N > 0) is never changed. Where the directory
// cannot be used, the run counts itself alone (the behaviour before).
//
// Switching the thread count between steps is safe: the solver's results are
// bitwise identical for any thread count (tests/dem/test_neighbor_determinism
// and the repose/seedbox thread tests), and Simulation::setThreads applies at
// the next step.
#include <chrono>
#include <filesystem>
#include <string>

namespace seeddem::dem {
class Simulation;
}

namespace seeddem::metering::experiment {

/// The live runs in a run directory, this one included.
struct RunCensus {
  int cores = 1;             ///< omp_get_num_procs()
  int automatic_runs = 0;    ///< runs with an automatic thread count
  int explicit_threads = 0;  ///< threads asked for by the runs with an explicit count
  int explicit_runs = 0;
  /// The threads the runs ask for together: the explicit counts plus one
  /// per automatic run (an automatic run takes at least one).
  int demand() const { return explicit_threads + automatic_runs; }
};

/// The run directory: $SEEDDEM_RUN_DIR, else $XDG_RUNTIME_DIR/seeddem, else
/// /tmp/seeddem-<uid>.
std::filesystem::path runDirectory();

class CoreShare {
 public:
  /// Registers this run, asking for `threads` OpenMP threads (0 or less =
  /// automatic), in `dir`, and counts the live runs. A run with an explicit
  /// count above 1 prints one line on stderr, once per process, when the
  /// live runs together ask for more threads than there are cores (spinning
  /// waits then slow every run down): it is a warning, not progress
  /// output, so -q does not silence it. With -t 1 there is nothing better to
  /// suggest, so such runs (the calibration's and the diagnosis's parallel
  /// jobs) never print it.
  explicit CoreShare(int threads, std::filesystem::path dir = runDirectory());
  ~CoreShare();  // unlocks and removes the lock file
  CoreShare(const CoreShare&) = delete;
  CoreShare& operator=(const CoreShare&) = delete;

  bool automatic() const { return asked_ <= 0; }
  /// Whether the lock file is held (false where the directory is unusable).
  bool registered() const { return fd_ >= 0; }
  const std::filesystem::path& file() const { return file_; }

  /// The thread count to use now: the explicit count, or the share,
  /// recounted at most once per wall second (a cached value in between).
  int threads();
  /// Counts the live runs now (no rate limit), removing stale lock files.
  RunCensus census() const;
  /// The share for a census (the formula above).
  static int share(const RunCensus& c, int max_threads);
  /// Whether a run asking for `asked` threads warns: an explicit count above
  /// 1 and the live runs asking for more threads than there are cores.
  static bool oversubscribed(const RunCensus& c, int asked) { return asked > 1 && c.demand() > c.cores; }

  /// For an automatic run, sets `sim`'s thread count to threads() when it
  /// changed; nothing for an explicit one. Call between steps.
  void apply(dem::Simulation& sim);

 private:
  void recount();

  int asked_ = 0;
  int max_threads_ = 1;  ///< omp_get_max_threads() at registration
  int current_ = 1;
  int fd_ = -1;
  std::filesystem::path dir_, file_;
  std::chrono::steady_clock::time_point last_count_;
  static constexpr std::chrono::seconds kRecountInterval{1};
};

}  // namespace seeddem::metering::experiment
