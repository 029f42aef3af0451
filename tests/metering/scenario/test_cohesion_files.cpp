// Linear cohesion in the input files: the parameter-file key
// cohesion_energy_density (read, defaulted to 0, bad values refused naming
// the key) and k = 0 bitwise the same as no key on a scenario run
// (the physics tests: tests/dem/test_cohesion.cpp).
#include "dem/MaterialTable.hpp"
#include "dem/Simulation.hpp"
#include "metering/scenario/Scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

using namespace seeddem;

// (4) The parameter-file key: read, defaulted to 0, negative / NaN refused naming the key.
TEST(Cohesion, ParameterFileKeyIsReadAndInvalidValuesAreRefused) {
  const std::string head = R"(
[materials.seed]
density = 1197.0
shear_modulus = 1.37e8
poisson_ratio = 0.4
[[pairs]]
materials = ["seed", "seed"]
restitution = 0.37
static_friction = 0.2
)";
  EXPECT_EQ(metering::parseMaterials(head, "p.toml").pair(0, 0).params.cohesion_energy_density, 0.0);
  EXPECT_EQ(metering::parseMaterials(head + "cohesion_energy_density = 25000.0\n", "p.toml")
                .pair(0, 0)
                .params.cohesion_energy_density,
            25000.0);
  EXPECT_EQ(metering::parseMaterials(head + "cohesion_energy_density = 300\n", "p.toml")  // an integer
                .pair(0, 0)
                .params.cohesion_energy_density,
            300.0);
  for (const char* bad : {"-1.0", "nan", "inf", "\"strong\""}) {
    try {
      (void)metering::parseMaterials(head + "cohesion_energy_density = " + bad + "\n", "p.toml");
      ADD_FAILURE() << "accepted cohesion_energy_density = " << bad;
    } catch (const dem::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("p.toml:"), std::string::npos) << msg;
      EXPECT_NE(msg.find("pairs[0].cohesion_energy_density"), std::string::npos) << msg;
      EXPECT_NE(msg.find(">= 0 [J/m^3]"), std::string::npos) << msg;
    }
  }
  // The solver's own check (MaterialTable::setPair), for callers that skip the reader.
  dem::MaterialTable t;
  t.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  dem::PairParameters p;
  for (double v : {-1e-9, std::nan(""), std::numeric_limits<double>::infinity()}) {
    p.cohesion_energy_density = v;
    try {
      t.setPair(0, 0, p);
      ADD_FAILURE() << "setPair accepted " << v;
    } catch (const dem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cohesion_energy_density"), std::string::npos) << e.what();
    }
  }
  p.cohesion_energy_density = 0.0;
  EXPECT_NO_THROW(t.setPair(0, 0, p));
}

// (5) k = 0 is bitwise the law without cohesion: a short run of clumped seeds
// (seed-seed and seed-wall contacts, standard and EPSD rolling) with the key
// set to 0 ends in the same state hash as the run without the key; k > 0
// changes it (the run does have contacts for the comparison to mean something).
TEST(Cohesion, ZeroCohesionLeavesAMultiSphereRunBitwiseUnchanged) {
  const auto scenario = [](const std::string& cohesion) {
    return R"(
[simulation]
duration = 0.01
seed = 3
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
)" + cohesion + R"(
[[pairs]]
materials = ["seed", "plexiglass"]
restitution = 0.709
static_friction = 0.459
rolling_friction = 0.0931
rolling_model = "epsd"
)" + cohesion + R"(
[[fill]]
shape = ["horse-tooth", "prism", "spherical"]
ratio = [2, 1, 1]
sizes = "sampled"
count = 12
material = "seed"
box_min = [-0.025, -0.017, 0.004]
box_max = [0.025, 0.017, 0.04]
velocity = [0.0, 0.0, -1.0]
[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "plexiglass"
)";
  };
  struct Seen {
    int wall = 0, pair = 0;  // contacts seen at the samples (every 100 steps)
  };
  const auto run = [&](const std::string& cohesion, Seen* seen) {
    dem::Simulation sim = metering::buildSimulation(metering::parseScenario(scenario(cohesion), "k0.toml"));
    sim.setThreads(1);
    std::vector<dem::ContactRecord> c;
    for (int s = 0; s < 60; ++s) {
      sim.run(200);
      if (!seen) continue;
      sim.collectContacts(c);
      for (const auto& rec : c) ++(rec.body_b < 0 ? seen->wall : seen->pair);
    }
    if (seen) std::printf("[cohesion] t = %.4f s, dt = %.3e s\n", sim.time(), sim.timeStep());
    return sim.stateHash();
  };
  Seen seen;
  const uint64_t none = run("", &seen);
  EXPECT_GT(seen.wall, 20);
  EXPECT_GT(seen.pair, 0);
  std::printf("[cohesion] k=0 run: %d wall and %d seed-seed contacts at 60 samples\n", seen.wall, seen.pair);
  EXPECT_EQ(run("cohesion_energy_density = 0.0", nullptr), none);
  EXPECT_EQ(run("cohesion_energy_density = 0", nullptr), none);
  EXPECT_NE(run("cohesion_energy_density = 1000.0", nullptr), none);
}
