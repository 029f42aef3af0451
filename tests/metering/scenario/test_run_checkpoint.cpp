// Checkpoint and resume of `seeddem run` (issue 23, item 4): a run killed
// with SIGKILL at a moment the test chooses, then resumed from its restart
// file, ends with the same output, value for value, as the same run left
// alone; restart files of another scenario, another build or cut short are
// refused with a message that names the file.
#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;

/// 60 sampled seeds falling into a box of plane walls: about 40 000 steps,
/// a few seconds on one thread, 31 frames with contacts.
std::string scenario(double duration) {
  return R"([simulation]
duration = )" + std::to_string(duration) +
         R"(
output_interval = 0.005
output_contacts = true
progress_interval = 0
seed = 4
[materials.seed]
density = 1197.0
shear_modulus = 1.37e8
poisson_ratio = 0.4
[materials.plexiglass]
density = 2700.0
shear_modulus = 2.5e10
poisson_ratio = 0.4
[[pairs]]
materials = ["seed", "seed"]
restitution = 0.37
static_friction = 0.2
rolling_friction = 0.0042
rolling_model = "standard"
[[pairs]]
materials = ["seed", "plexiglass"]
restitution = 0.709
static_friction = 0.459
rolling_friction = 0.0931
rolling_model = "standard"
[[fill]]
shape = ["horse-tooth", "prism", "spherical"]
ratio = [43, 12, 10]
sizes = "sampled"
count = 60
material = "seed"
box_min = [-0.03, -0.03, 0.005]
box_max = [0.03, 0.03, 0.2]
velocity = [0.0, 0.0, -0.5]
[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "plexiglass"
[[walls]]
type = "plane"
point = [-0.03, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
material = "plexiglass"
[[walls]]
type = "plane"
point = [0.03, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
material = "plexiglass"
[[walls]]
type = "plane"
point = [0.0, -0.03, 0.0]
normal = [0.0, 1.0, 0.0]
material = "plexiglass"
[[walls]]
type = "plane"
point = [0.0, 0.03, 0.0]
normal = [0.0, -1.0, 0.0]
material = "plexiglass"
)";
}

class RunCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("seeddem_runckpt_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  /// Starts seeddem with `args`, stdout and stderr to `log`; returns the pid.
  pid_t spawn(const std::vector<std::string>& args, const std::string& log) const {
    std::vector<std::string> all{SEEDDEM_SEEDDEM_EXE};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    EXPECT_EQ(rc, 0) << "cannot start " << argv[0];
    return pid;
  }
  /// Runs seeddem to the end; returns its exit status and what it printed.
  std::pair<int, std::string> run(const std::vector<std::string>& args) const {
    const std::string log = path("log.txt");
    const pid_t pid = spawn(args, log);
    int status = 0;
    waitpid(pid, &status, 0);
    std::ifstream in(log);
    std::stringstream s;
    s << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
  }

  fs::path dir_;
};

std::vector<double> doubles(const H5::H5File& f, const std::string& name) {
  const H5::DataSet ds = f.openDataSet(name);
  const H5::DataSpace sp = ds.getSpace();
  std::vector<hsize_t> dims(static_cast<size_t>(sp.getSimpleExtentNdims()));
  sp.getSimpleExtentDims(dims.data());
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  std::vector<double> v(n);
  if (n) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

long long complete(const H5::H5File& f) {
  long long v = -1;
  f.openAttribute("complete").read(H5::PredType::NATIVE_LLONG, &v);
  return v;
}

}  // namespace

TEST_F(RunCheckpoint, AKilledRunResumedFromItsCheckpointEndsBitwiseAsTheUninterruptedOne) {
  const std::string scen = write("fall.toml", scenario(0.15));
  const std::string ref = path("ref.h5"), cut = path("cut.h5"), ckpt = path("cut.ckpt");
  auto [rc, text] = run({"run", scen, "-o", ref, "-t", "1", "-q"});
  ASSERT_EQ(rc, 0) << text;

  // The interrupted run: killed a drawn moment (0-400 ms, fixed test seed)
  // after its first restart file appears.
  const pid_t pid = spawn({"run", scen, "-o", cut, "-t", "1", "-q", "--checkpoint", ckpt, "--checkpoint-every", "0.01"},
                          path("cut.log"));
  const auto start = std::chrono::steady_clock::now();
  while (!fs::exists(ckpt) && std::chrono::steady_clock::now() - start < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_TRUE(fs::exists(ckpt)) << "no checkpoint within 120 s";
  std::mt19937_64 g(23004);
  const int delay_ms = std::uniform_int_distribution<int>(0, 400)(g);
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before the kill (" << delay_ms << " ms after its first checkpoint)";
  EXPECT_FALSE(fs::exists(cut)) << "a killed run must not leave a file under the final name";
  {
    const H5::H5File part(path("cut.partial.h5"), H5F_ACC_RDONLY);
    EXPECT_EQ(complete(part), 0);
    const auto frames = doubles(part, "/time").size();
    EXPECT_GE(frames, 2u);
    EXPECT_LT(frames, 31u);
    std::printf("[checkpoint] killed %d ms after the first checkpoint, %zu frames on disk\n", delay_ms, frames);
  }

  // Resumed on two threads (results do not depend on the thread count).
  std::tie(rc, text) = run({"run", scen, "-o", cut, "-t", "2", "-q", "--checkpoint", ckpt, "--checkpoint-every", "0.01",
                            "--resume", ckpt});
  ASSERT_EQ(rc, 0) << text;
  EXPECT_FALSE(fs::exists(path("cut.partial.h5")));
  const H5::H5File a(ref, H5F_ACC_RDONLY), b(cut, H5F_ACC_RDONLY);
  EXPECT_EQ(complete(a), 1);
  EXPECT_EQ(complete(b), 1);
  for (const char* d : {"/time", "/bodies/position", "/bodies/velocity", "/bodies/angular_velocity",
                        "/bodies/orientation", "/energy/kinetic", "/energy/potential", "/contacts/overlap",
                        "/contacts/normal_force", "/contacts/tangential_force"}) {
    const auto va = doubles(a, d), vb = doubles(b, d);
    ASSERT_EQ(va.size(), vb.size()) << d;
    EXPECT_TRUE(va == vb) << d << " differs";
  }
  EXPECT_GE(doubles(a, "/time").size(), 31u);  // every 0.005 s from 0, and the last step
  EXPECT_GT(doubles(a, "/contacts/overlap").size(), 100u) << "the comparison needs contacts to mean something";
}

TEST_F(RunCheckpoint, RestartFilesOfAnotherRunAnotherBuildOrCutShortAreRefused) {
  const std::string scen = write("fall.toml", scenario(0.03));
  const std::string out = path("a.h5"), ckpt = path("a.ckpt");
  auto [rc, text] = run({"run", scen, "-o", out, "-t", "1", "-q", "--checkpoint", ckpt, "--checkpoint-every", "0.01"});
  ASSERT_EQ(rc, 0) << text;
  ASSERT_TRUE(fs::exists(ckpt));
  std::string bytes;
  {
    std::ifstream in(ckpt, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  const auto expectRefused = [&](const std::vector<std::string>& args, const std::string& part) {
    const auto [code, msg] = run(args);
    EXPECT_EQ(code, 2) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << msg;
  };
  // Another scenario: a longer duration.
  const std::string other = write("other.toml", scenario(0.04));
  expectRefused({"run", other, "-o", out, "-q", "--resume", ckpt}, "scenario");
  // Another output file.
  expectRefused({"run", scen, "-o", path("b.h5"), "-q", "--resume", ckpt}, "output");
  // Cut short: half of the file.
  const std::string half = path("half.ckpt");
  std::ofstream(half, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expectRefused({"run", scen, "-o", out, "-q", "--resume", half}, half);
  // Another build: one character of the code version changed.
  const auto at = bytes.find("seeddem 0.");
  ASSERT_NE(at, std::string::npos);
  std::string other_build = bytes;
  other_build[at + 8] = '9';
  const std::string vers = path("vers.ckpt");
  std::ofstream(vers, std::ios::binary) << other_build;
  expectRefused({"run", scen, "-o", out, "-q", "--resume", vers}, "continues only with the build that wrote it");
  // Not a run checkpoint at all.
  expectRefused({"run", scen, "-o", out, "-q", "--resume", scen}, "not a seeddem run checkpoint");
}
