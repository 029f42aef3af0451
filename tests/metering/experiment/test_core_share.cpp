// Core share (metering/experiment/CoreShare.hpp): live seeddem runs register
// a locked file in the run directory; a run with an automatic thread count
// takes max(1, (cores - explicit threads) / automatic runs). No wall-clock
// thresholds: counts are taken with census(), which has no rate limit.
#include "metering/experiment/CoreShare.hpp"

#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

using seeddem::metering::experiment::CoreShare;
using seeddem::metering::experiment::runDirectory;
using seeddem::metering::experiment::RunCensus;

namespace {

int runFiles(const std::filesystem::path& dir) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".run") ++n;
  return n;
}

/// A fresh run directory per test, given to the code through SEEDDEM_RUN_DIR.
class CoreShareTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "seeddem-cs-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    const char* old = std::getenv("SEEDDEM_RUN_DIR");
    had_ = old != nullptr;
    if (had_) old_ = old;
    ::setenv("SEEDDEM_RUN_DIR", dir_.c_str(), 1);
  }
  void TearDown() override {
    if (had_)
      ::setenv("SEEDDEM_RUN_DIR", old_.c_str(), 1);
    else
      ::unsetenv("SEEDDEM_RUN_DIR");
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
  bool had_ = false;
  std::string old_;
};

const int kCores = std::max(1, omp_get_num_procs());
const int kAlone = std::min(kCores, std::max(1, omp_get_max_threads()));

}  // namespace

TEST(CoreShareFormula, DividesTheCoresLeftByExplicitRunsAmongTheAutomaticOnes) {
  auto c = [](int cores, int automatic, int explicit_threads) {
    RunCensus r;
    r.cores = cores;
    r.automatic_runs = automatic;
    r.explicit_threads = explicit_threads;
    r.explicit_runs = explicit_threads > 0 ? 1 : 0;
    return r;
  };
  EXPECT_EQ(CoreShare::share(c(2, 1, 0), 64), 2);
  EXPECT_EQ(CoreShare::share(c(2, 2, 0), 64), 1);
  EXPECT_EQ(CoreShare::share(c(2, 3, 0), 64), 1);   // never below one
  EXPECT_EQ(CoreShare::share(c(8, 3, 0), 64), 2);   // integer division
  EXPECT_EQ(CoreShare::share(c(16, 2, 4), 64), 6);  // explicit threads first
  EXPECT_EQ(CoreShare::share(c(2, 1, 2), 64), 1);
  EXPECT_EQ(CoreShare::share(c(2, 1, 5), 64), 1);
  EXPECT_EQ(CoreShare::share(c(16, 1, 0), 4), 4);   // capped at omp_get_max_threads
  // The warning: explicit counts above 1 only, when the runs ask for more than the cores.
  EXPECT_FALSE(CoreShare::oversubscribed(c(2, 0, 2), 2));
  EXPECT_TRUE(CoreShare::oversubscribed(c(2, 1, 2), 2));    // an automatic run takes at least one
  EXPECT_FALSE(CoreShare::oversubscribed(c(2, 1, 2), 1));   // -t 1: nothing better to suggest
  EXPECT_TRUE(CoreShare::oversubscribed(c(2, 0, 3), 3));
  EXPECT_EQ(c(2, 1, 2).demand(), 3);
}

TEST_F(CoreShareTest, TheRunDirectoryComesFromTheEnvironment) { EXPECT_EQ(runDirectory(), dir_); }

TEST_F(CoreShareTest, ALoneRunGetsAllCores) {
  CoreShare a(0);
  ASSERT_TRUE(a.registered());
  EXPECT_TRUE(a.automatic());
  EXPECT_EQ(a.file().parent_path(), dir_);
  EXPECT_EQ(runFiles(dir_), 1);
  const RunCensus c = a.census();
  EXPECT_EQ(c.cores, kCores);
  EXPECT_EQ(c.automatic_runs, 1);
  EXPECT_EQ(c.explicit_runs, 0);
  EXPECT_EQ(a.threads(), kAlone);
}

TEST_F(CoreShareTest, ASecondRunHalvesTheShareAndLeavingRestoresIt) {
  CoreShare a(0);
  {
    // Its own open file description: flock counts it as another holder.
    CoreShare b(0);
    ASSERT_TRUE(b.registered());
    EXPECT_NE(a.file(), b.file());
    const RunCensus c = a.census();
    EXPECT_EQ(c.automatic_runs, 2);
    EXPECT_EQ(CoreShare::share(c, kAlone), std::max(1, std::min(kAlone, kCores / 2)));
    EXPECT_EQ(b.threads(), CoreShare::share(b.census(), kAlone));  // b counted at registration
  }
  EXPECT_EQ(runFiles(dir_), 1);
  EXPECT_EQ(a.census().automatic_runs, 1);
  EXPECT_EQ(CoreShare::share(a.census(), kAlone), kAlone);
}

TEST_F(CoreShareTest, ExplicitRunsRegisterAndKeepTheirCount) {
  CoreShare a(0);
  CoreShare e(3);
  EXPECT_FALSE(e.automatic());
  EXPECT_EQ(e.threads(), 3);  // never changed
  const RunCensus c = a.census();
  EXPECT_EQ(c.automatic_runs, 1);
  EXPECT_EQ(c.explicit_runs, 1);
  EXPECT_EQ(c.explicit_threads, 3);
  EXPECT_EQ(CoreShare::share(c, 64), std::max(1, kCores - 3));
}

TEST_F(CoreShareTest, AStaleFileIsRemovedAndNotCounted) {
  const auto stale = dir_ / "999999-0.run";  // written, never locked: its process is gone
  std::ofstream(stale) << "0\n";
  const auto cut_off = dir_ / ".999999999-0.tmp";  // a registration cut off before its rename, no such pid
  std::ofstream(cut_off) << "0\n";
  CoreShare a(0);
  EXPECT_EQ(a.census().automatic_runs, 1);
  EXPECT_FALSE(std::filesystem::exists(stale));
  EXPECT_FALSE(std::filesystem::exists(cut_off));
  EXPECT_EQ(a.threads(), kAlone);
}

TEST_F(CoreShareTest, AKilledChildsRegistrationDisappears) {
  CoreShare a(0);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child: registers, says so, waits to be killed (never returns into gtest).
    ::close(ready[0]);
    auto* b = new CoreShare(0);
    const char ok = b->registered() ? 'y' : 'n';
    if (::write(ready[1], &ok, 1) != 1) ::_exit(2);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char ok = 0;
  ASSERT_EQ(::read(ready[0], &ok, 1), 1);
  ::close(ready[0]);
  EXPECT_EQ(ok, 'y');
  const RunCensus both = a.census();
  EXPECT_EQ(both.automatic_runs, 2);
  EXPECT_EQ(CoreShare::share(both, kAlone), std::max(1, std::min(kAlone, kCores / 2)));
  EXPECT_EQ(runFiles(dir_), 2);

  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status));
  // The kernel dropped the child's lock: its file is stale, removed at the next count.
  EXPECT_EQ(a.census().automatic_runs, 1);
  EXPECT_EQ(runFiles(dir_), 1);
}

TEST(CoreShareDirectory, AnUnusableDirectoryCountsTheRunAlone) {
  CoreShare a(0, "/proc/seeddem-no-such-dir/runs");
  EXPECT_FALSE(a.registered());
  EXPECT_EQ(a.census().automatic_runs, 1);
  EXPECT_EQ(a.threads(), kAlone);
}
