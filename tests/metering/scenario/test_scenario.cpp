// Scenario files: the shipped examples parse and run; bad input gives a
// clear message (file, line, key, what was expected) and exit status 2.
#include "dem/SeedShapes.hpp"
#include "metering/scenario/Runner.hpp"
#include "metering/scenario/Scenario.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

using namespace seeddem;
namespace fs = std::filesystem;

namespace {

const char* kBase = R"([simulation]
duration = 2e-4
time_step = 1e-8
gravity = [0.0, 0.0, 0.0]
[materials.glass]
density = 2800.0
young_modulus = 4.8e10
poisson_ratio = 0.2
[[pairs]]
materials = ["glass", "glass"]
restitution = 1.0
static_friction = 0.35
[[bodies]]
shape = "sphere"
radius = 0.01
material = "glass"
position = [-0.0101, 0.0, 0.0]
velocity = [10.0, 0.0, 0.0]
[[bodies]]
shape = "sphere"
radius = 0.01
material = "glass"
position = [0.0101, 0.0, 0.0]
velocity = [-10.0, 0.0, 0.0]
)";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

/// Parses `text` and returns the error message ("" if it parsed).
std::string parseError(const std::string& text) {
  try {
    (void)metering::parseScenario(text, "case.toml");
  } catch (const dem::InputError& e) {
    return e.what();
  }
  return "";
}

fs::path tempDir() {
  static int n = 0;
  fs::path d = fs::temp_directory_path() / ("seeddem_scn_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
  fs::create_directories(d);
  return d;
}

struct CliResult {
  int status;
  std::string output;
};

CliResult runCli(const std::string& args) {
  const fs::path out = tempDir() / "cli.txt";
  const std::string cmd = std::string(SEEDDEM_SEEDDEM_EXE) + " " + args + " > " + out.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WEXITSTATUS(rc), ss.str()};
}

}  // namespace

TEST(Scenario, BaseCaseParses) {
  const auto s = metering::parseScenario(kBase, "base.toml");
  EXPECT_EQ(s.bodies.size(), 2u);
  EXPECT_DOUBLE_EQ(s.duration, 2e-4);
  // G = E / (2 (1 + nu))
  EXPECT_NEAR(s.materials.material(0).shear_modulus, 4.8e10 / 2.4, 1.0);
}

TEST(Scenario, BadInputMessagesNameFileLineKeyAndExpectation) {
  struct Case {
    std::string text, must_contain;
  };
  const std::vector<Case> cases = {
      {replaced(kBase, "duration = 2e-4\n", ""), "simulation.duration: missing key"},
      {replaced(kBase, "radius = 0.01\nmaterial = \"glass\"\nposition = [-0.0101", "radius = -0.01\nmaterial = \"glass\"\nposition = [-0.0101"),
       "case.toml:15: bodies[0].radius: expected a radius > 0"},
      {replaced(kBase, "density = 2800.0", "density = nan"), "materials.glass.density: expected a density > 0"},
      {replaced(kBase, "density = 2800.0", "desnity = 2800.0"), "materials.glass.desnity: unknown key"},
      {replaced(kBase, "radius = 0.01\nmaterial = \"glass\"\nposition = [0.0101", "radius = 0.01\nmaterial = \"steel\"\nposition = [0.0101"),
       "bodies[1].material: unknown material 'steel'"},
      {replaced(kBase, "materials = [\"glass\", \"glass\"]", "materials = [\"glass\", \"rubber\"]"), "unknown material 'rubber'"},
      {replaced(kBase, "restitution = 1.0", "restitution = 1.5"), "pairs[0].restitution: expected a restitution coefficient in (0, 1]"},
      {replaced(kBase, "static_friction = 0.35", "static_friction = -0.35"), "pairs[0].static_friction"},
      {replaced(kBase, "[[pairs]]", "[materials.steel]\ndensity = 7800.0\nshear_modulus = 7.9e10\npoisson_ratio = 0.3\n[[pairs]]") +
           "[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"steel\"\n",
       "no [[pairs]] entry for materials [\"glass\", \"steel\"]"},
      {replaced(kBase, "velocity = [10.0, 0.0, 0.0]", "velocity = [10.0, 0.0]"), "bodies[0].velocity: expected an array of 3 numbers"},
      {replaced(kBase, "restitution = 1.0", "restitution = 1.0\nrolling_model = \"magic\""),
       "unknown rolling model 'magic' (expected none | standard | rvd | epsd)"},
      {replaced(kBase, "shape = \"sphere\"", "shape = \"banana\""), "unknown shape 'banana'"},
      {replaced(kBase, "gravity = [0.0, 0.0, 0.0]", "gravity = [0.0, 0.0, 0.0"), "case.toml:5:1: TOML syntax error"},
      {replaced(kBase, "[[bodies]]", "[[walls]]\ntype = \"cone\"\nmaterial = \"glass\"\n[[bodies]]"), "unknown wall type 'cone'"},
  };
  for (const auto& c : cases) {
    const std::string msg = parseError(c.text);
    EXPECT_NE(msg.find(c.must_contain), std::string::npos) << "message: '" << msg << "'\nexpected to contain: '" << c.must_contain << "'";
    EXPECT_EQ(msg.rfind("case.toml", 0), 0u) << msg;
  }
}

TEST(Scenario, CliExitStatusAndMessagesForBadRuns) {
  const fs::path d = tempDir();
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d / name) << text;
    return (d / name).string();
  };
  // Time step above the stability limit: refused, both numbers named.
  auto r = runCli("run -q " + write("dt.toml", replaced(kBase, "time_step = 1e-8", "time_step = 1e-4")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("exceeds the stability limit"), std::string::npos) << r.output;
  // Unwritable output path: refused before stepping.
  r = runCli("run -q " + write("out.toml", replaced(kBase, "gravity = [0.0, 0.0, 0.0]",
                                                   "gravity = [0.0, 0.0, 0.0]\noutput = \"/nonexistent_dir/x.h5\"")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent_dir/x.h5"), std::string::npos) << r.output;
  // Missing file.
  r = runCli("run " + (d / "missing.toml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("cannot open"), std::string::npos) << r.output;
  // Bad key via the CLI: the message reaches the user with file and line.
  r = runCli("run " + write("neg.toml", replaced(kBase, "duration = 2e-4", "duration = -1.0")));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("neg.toml:2: simulation.duration"), std::string::npos) << r.output;
}

TEST(Scenario, ShippedChungOoiScenarioRunsAndWritesOutput) {
  auto s = metering::loadScenario(fs::path(SEEDDEM_SOURCE_DIR) / "metering/scenarios/chung_ooi_test1.toml");
  const fs::path out = tempDir() / "c1.h5";
  metering::RunOptions opt;
  opt.output = out.string();
  opt.quiet = true;
  opt.threads = 1;
  const auto r = metering::runScenario(s, opt);
  EXPECT_EQ(r.frames, 201u);  // t = 0 and every 1e-6 s up to 2e-4 s
  H5::H5File f(out.string(), H5F_ACC_RDONLY);
  H5::DataSet vel = f.openDataSet("/bodies/velocity");
  hsize_t dims[3];
  vel.getSpace().getSimpleExtentDims(dims);
  ASSERT_EQ(dims[0], 201u);
  ASSERT_EQ(dims[1], 2u);
  std::vector<double> v(dims[0] * dims[1] * 3);
  vel.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  // Elastic head-on impact of equal spheres: velocities exchanged (Newton's cradle).
  EXPECT_NEAR(v[(200 * 2 + 0) * 3 + 0], -10.0, 1e-3);
  EXPECT_NEAR(v[(200 * 2 + 1) * 3 + 0], 10.0, 1e-3);
  EXPECT_NEAR(v[0], 10.0, 1e-12);
  // Contacts were recorded during the impact, none at the end.
  H5::DataSet cnt = f.openDataSet("/contacts/count");
  std::vector<long long> c(dims[0]);
  cnt.read(c.data(), H5::PredType::NATIVE_LLONG);
  long long total = 0;
  for (auto k : c) total += k;
  EXPECT_GT(total, 20);
  EXPECT_EQ(c.back(), 0);
}

TEST(Scenario, SeedBodiesTakeTheClumpResolution) {
  // Two horse-tooth bodies, the second at a finer resolution: two templates
  // with the sphere counts of buildSeed at those settings.
  std::string text = replaced(kBase, "shape = \"sphere\"\nradius = 0.01", "shape = \"horse-tooth\"");
  text = replaced(text, "shape = \"sphere\"\nradius = 0.01", "shape = \"horse-tooth\"\nclump_spacing = 0.4\nclump_extra_rows = 1");
  const auto s = metering::parseScenario(text, "clump.toml");
  ASSERT_EQ(s.bodies.size(), 2u);
  const auto& t0 = s.templates[static_cast<size_t>(s.bodies[0].template_id)];
  const auto& t1 = s.templates[static_cast<size_t>(s.bodies[1].template_id)];
  const auto sz = dem::tableOneSizes(dem::SeedShape::HorseTooth);
  EXPECT_EQ(t0.spheres.size(), dem::buildSeed(dem::SeedShape::HorseTooth, sz).spheres.size());
  EXPECT_EQ(t1.spheres.size(), dem::buildSeed(dem::SeedShape::HorseTooth, sz, {}, {0.4, 1}).spheres.size());
  EXPECT_NE(t0.spheres.size(), t1.spheres.size());
  EXPECT_NE(parseError(replaced(text, "clump_spacing = 0.4", "clump_spacing = 2.0")).find("bodies[1].clump_spacing: expected"),
            std::string::npos);
  EXPECT_NE(parseError(replaced(text, "clump_extra_rows = 1", "clump_extra_rows = 1.5")).find("bodies[1].clump_extra_rows"),
            std::string::npos);
}

TEST(Scenario, FillPlacesNonOverlappingSeedsDeterministically) {
  auto s1 = metering::loadScenario(fs::path(SEEDDEM_SOURCE_DIR) / "metering/scenarios/seed_settle.toml");
  auto s2 = metering::loadScenario(fs::path(SEEDDEM_SOURCE_DIR) / "metering/scenarios/seed_settle.toml");
  ASSERT_EQ(s1.bodies.size(), 300u);
  auto a = metering::buildSimulation(s1), b = metering::buildSimulation(s2);
  EXPECT_EQ(a.stateHash(), b.stateHash());
  // 43:12:10 of 300 by largest remainder: 198, 55, 46 (-> 47 after rounding), total 300.
  std::map<std::string, int> per;
  for (const auto& body : s1.bodies) ++per[s1.templates[static_cast<size_t>(body.template_id)].name];
  EXPECT_EQ(per["horse-tooth"] + per["prism"] + per["spherical"], 300);
  EXPECT_NEAR(per["horse-tooth"], 300 * 43 / 65.0, 1.0);
  EXPECT_NEAR(per["prism"], 300 * 12 / 65.0, 1.0);
  // No initial overlaps: the first step has no sphere-sphere contact.
  a.step();
  std::vector<dem::ContactRecord> c;
  a.collectContacts(c);
  for (const auto& k : c) EXPECT_LT(k.body_b, 0) << "bodies " << k.body_a << " and " << k.body_b << " overlap";
}

TEST(Scenario, MeshWallsLoadFromScenarioFilesAndActLikeThePlane) {
  // A seed-sized sphere settling on the committed floor plate mesh (top face
  // at z = 0) and on an analytic plane: same resting height.
  auto scenario = [](const std::string& wall) {
    return std::string(R"([simulation]
duration = 0.05
gravity = [0.0, 0.0, -9.81]
threads = 1
[materials.seed]
density = 1197.0
shear_modulus = 1.37e8
poisson_ratio = 0.4
[materials.plexiglass]
density = 2700.0
shear_modulus = 2.5e10
poisson_ratio = 0.4
[[pairs]]
materials = ["seed", "plexiglass"]
restitution = 0.3
static_friction = 0.5
[[bodies]]
shape = "sphere"
radius = 0.004
material = "seed"
position = [0.01, 0.02, 0.0045]
)") + wall;
  };
  const std::string mesh = "[[walls]]\ntype = \"mesh\"\nfile = \"" + std::string(SEEDDEM_SOURCE_DIR) +
                           "/meshes/repose/floor.stl\"\nmaterial = \"plexiglass\"\n";
  const std::string plane = "[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"plexiglass\"\n";
  auto zEnd = [](const std::string& text) {
    auto sim = metering::buildSimulation(metering::parseScenario(text, "mesh.toml"));
    while (sim.time() < 0.05) sim.step();
    return sim.bodies().x[0].z();
  };
  const double zm = zEnd(scenario(mesh)), zp = zEnd(scenario(plane));
  EXPECT_LT(zm, 0.004);  // resting with some overlap
  EXPECT_NEAR(zm, zp, 1e-9);
  // A missing mesh file names the file and the scenario line.
  const std::string bad = replaced(scenario(mesh), "floor.stl", "no_such.stl");
  try {
    (void)metering::buildSimulation(metering::parseScenario(bad, "mesh.toml"));
    FAIL() << "expected InputError";
  } catch (const dem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no_such.stl"), std::string::npos) << m;
    EXPECT_NE(m.find("mesh.toml:"), std::string::npos) << m;
  }
}

// [simulation] max_initial_overlap: a packing with small overlaps (one
// settled elsewhere) is accepted up to the stated fraction of the smaller
// radius and refused beyond it with a message naming the option; the
// accepted overlap is released as a Hertz contact. Two glass spheres at rest
// overlapping by d (no gravity, e = 1: no damping, head-on: no friction)
// must end with the stored elastic energy U = 8/15 E* sqrt(R*) d^(5/2)
// (Johnson 1985, the integral of Fn = 4/3 E* sqrt(R*) d^(3/2)) as kinetic
// energy, to the accuracy of the step (1 %).
TEST(Scenario, SmallInitialOverlapsAreAcceptedWhenAskedAndReleaseTheHertzEnergy) {
  std::string bed = replaced(kBase, "position = [0.0101, 0.0, 0.0]", "position = [0.0098, 0.0, 0.0]");
  bed = replaced(bed, "position = [-0.0101, 0.0, 0.0]", "position = [-0.0098, 0.0, 0.0]");
  bed = replaced(bed, "velocity = [10.0, 0.0, 0.0]", "velocity = [0.0, 0.0, 0.0]");
  bed = replaced(bed, "velocity = [-10.0, 0.0, 0.0]", "velocity = [0.0, 0.0, 0.0]");
  const double d = 2.0 * 0.01 - 2.0 * 0.0098;  // 0.4 mm = 4 % of the radius
  auto message = [&](const std::string& text) {
    try {
      (void)metering::buildSimulation(metering::parseScenario(text, "bed.toml"));
    } catch (const dem::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string refused = message(bed);  // default: no overlap accepted
  EXPECT_NE(refused.find("overlap by 0.4 mm (4 % of the smaller radius)"), std::string::npos) << refused;
  EXPECT_NE(refused.find("max_initial_overlap"), std::string::npos) << refused;
  const std::string too_small = message(replaced(bed, "duration = 2e-4\n", "duration = 2e-4\nmax_initial_overlap = 0.03\n"));
  EXPECT_NE(too_small.find("accepted: up to 3 %"), std::string::npos) << too_small;
  EXPECT_NE(parseError(replaced(bed, "duration = 2e-4\n", "duration = 2e-4\nmax_initial_overlap = 0.2\n"))
                .find("max_initial_overlap"),
            std::string::npos);
  const std::string accepted = replaced(bed, "duration = 2e-4\n", "duration = 2e-4\nmax_initial_overlap = 0.05\n");
  EXPECT_EQ(message(accepted), "");
  auto sim = metering::buildSimulation(metering::parseScenario(accepted, "bed.toml"));
  const double E = 4.8e10, nu = 0.2;
  const double E_star = 1.0 / (2.0 * (1.0 - nu * nu) / E), R_star = 0.005;
  const double U = 8.0 / 15.0 * E_star * std::sqrt(R_star) * std::pow(d, 2.5);
  ASSERT_EQ(sim.kineticEnergy(), 0.0);
  for (int k = 0; k < 20000 && sim.activeContactCount() + (k == 0 ? 1 : 0) > 0; ++k) sim.step();
  ASSERT_EQ(sim.activeContactCount(), 0u) << "the spheres did not separate";
  EXPECT_NEAR(sim.kineticEnergy(), U, 0.01 * U);
  EXPECT_GT(sim.bodies().x[1].x() - sim.bodies().x[0].x(), 0.02);  // apart
}

TEST(Scenario, OverlappingStartIsRefusedAndSingleFreeBodyRuns) {
  const std::string overlapping = replaced(kBase, "position = [0.0101, 0.0, 0.0]", "position = [0.0095, 0.0, 0.0]");
  try {
    (void)metering::buildSimulation(metering::parseScenario(overlapping, "ov.toml"));
    FAIL() << "expected InputError";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bodies 0 and 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("overlap by 0.4 mm"), std::string::npos) << e.what();
  }
  // One body, no walls, no time_step: no contact can form, the run must not be refused.
  std::string single = replaced(kBase, "time_step = 1e-8\n", "");
  single = single.substr(0, single.rfind("[[bodies]]"));
  auto sim = metering::buildSimulation(metering::parseScenario(single, "single.toml"));
  sim.step();
  EXPECT_GT(sim.time(), 0.0);
}
