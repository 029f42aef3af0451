// Fast paths against slow references: cell grid vs brute force, and the
// state after a settling pile (and after clumps landing on a turning floor)
// identical for 1, 2 and 4 threads.
#include "TestUtil.hpp"
#include "dem/NeighborList.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <string>

using namespace seeddem;
using seeddem::test::Vec3;

TEST(NeighborList, CellGridEqualsBruteForceOnRandomPolydisperseScenes) {
  std::mt19937_64 gen(42);
  for (int scene = 0; scene < 20; ++scene) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const int n = 200 + 100 * scene;
    const double box = 0.02 + 0.01 * scene;
    std::vector<Vec3> x(n);
    std::vector<double> r(n);
    std::vector<int32_t> body(n);
    for (int i = 0; i < n; ++i) {
      x[i] = Vec3(U(gen), U(gen), U(gen) * (scene % 3 == 0 ? 0.1 : 1.0)) * box;
      // Polydisperse: radii spanning a factor 10, a few large ones.
      r[i] = (U(gen) < 0.05 ? 3e-3 : 3e-4 + 1.5e-3 * U(gen));
      // Consecutive spheres grouped into "clumps" of 1-4 spheres.
      body[i] = (i == 0) ? 0 : body[i - 1] + (U(gen) < 0.4 ? 0 : 1);
    }
    const double skin = 1e-4 * (scene % 4);
    std::vector<dem::SpherePair> a, b;
    dem::findPairsCellGrid({x, r, body, skin}, a, 2);
    dem::findPairsBruteForce({x, r, body, skin}, b);
    ASSERT_EQ(a, b) << "scene " << scene;
    EXPECT_GT(b.size(), 0u);
    for (const auto& p : b) EXPECT_NE(body[p.i], body[p.j]);
  }
  // Degenerate inputs: empty, single sphere, all spheres at one point.
  std::vector<dem::SpherePair> a;
  dem::findPairsCellGrid({{}, {}, {}, 0.0}, a);
  EXPECT_TRUE(a.empty());
  std::vector<Vec3> x(5, Vec3(1, 2, 3));
  std::vector<double> r(5, 1e-3);
  std::vector<int32_t> body{0, 1, 2, 3, 4};
  dem::findPairsCellGrid({x, r, body, 0.0}, a);
  EXPECT_EQ(a.size(), 10u);
}

namespace {

/// Seeds (material 0) and plexiglass walls (material 1) at the paper's
/// stiffness, seed-seed rolling friction mu_r (standard model).
dem::Simulation seedSimulation(int threads, double mu_r) {
  dem::MaterialTable mt = test::seedTable(mu_r);
  dem::SimulationConfig cfg;
  cfg.threads = threads;
  return dem::Simulation(std::move(mt), cfg);
}

/// Four plexiglass side walls at x, y = +-h.
void addSideWalls(dem::Simulation& sim, double h) {
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(-h, 0, 0), Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(h, 0, 0), -Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, -h, 0), Vec3::UnitY(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, h, 0), -Vec3::UnitY(), 1));
}

/// A settling pile of polydisperse spheres and a few two-sphere clumps in an
/// open box of five planes, at the paper's seed stiffness.
dem::Simulation settlingPile(int threads) {
  dem::Simulation sim = seedSimulation(threads, 0.01);
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int pair_t = sim.addTemplate(dem::ClumpTemplate::fromSpheres(
      "pair", {{Vec3(-1.2e-3, 0, 0), 2e-3}, {Vec3(1.2e-3, 0, 0), 1.6e-3}}));
  int k = 0;
  for (int iz = 0; iz < 4; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 6; ++ix, ++k) {
        const Vec3 p(-0.0125 + 0.005 * ix, -0.0125 + 0.005 * iy, 0.003 + 0.0055 * iz);
        const Vec3 v(0.2 * (U(gen) - 0.5), 0.2 * (U(gen) - 0.5), -0.4 - 0.4 * U(gen));
        if (k % 7 == 0) {
          dem::BodyInit b;
          b.template_id = pair_t;
          b.material = 0;
          b.position = p;
          b.velocity = v;
          b.orientation = dem::Quat(Eigen::AngleAxisd(6.0 * U(gen), Vec3(U(gen), U(gen), U(gen)).normalized()));
          sim.addBody(b);
        } else {
          test::addSphere(sim, 1.5e-3 + 0.9e-3 * U(gen), p, v, Vec3::Zero(), 0);
        }
      }
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
  addSideWalls(sim, 0.016);
  sim.setTimeStep(4e-6);
  return sim;
}

}  // namespace

TEST(Determinism, OneTwoAndFourThreadsGiveBitwiseIdenticalStates) {
  std::vector<uint64_t> hashes;
  for (int threads : {1, 2, 4}) {
    auto sim = settlingPile(threads);
    const double pe0 = sim.potentialEnergy();
    sim.run(10000);
    // It is a real pile: bodies fell and touch each other and the walls.
    EXPECT_LT(sim.potentialEnergy(), pe0);
    EXPECT_GT(sim.activeContactCount(), sim.bodies().size() / 2);
    EXPECT_GT(sim.neighborRebuilds(), 1);
    hashes.push_back(sim.stateHash());
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[0], hashes[2]);
}

namespace {

/// Seven-sphere clumps in several blocks of wall queries (1 024 spheres per
/// block, so bodies straddle block boundaries), falling onto a floor that
/// turns about the vertical (a rotating infinite plane has no finite
/// displacement bound: it is asked about every sphere every step, without
/// candidate lists) inside four static walls (candidate lists).
dem::Simulation clumpsOnTurningFloor(int threads) {
  dem::Simulation sim = seedSimulation(threads, 0.0042);
  std::vector<dem::SphereSpec> parts;
  for (int k = 0; k < 7; ++k) parts.push_back({Vec3(-3.0e-3 + 1.0e-3 * k, 0.3e-3 * (k % 2), 0), 1.0e-3 + 0.1e-3 * (k % 3)});
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("rod7", parts));
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int iz = 0; iz < 6; ++iz)
    for (int iy = 0; iy < 7; ++iy)
      for (int ix = 0; ix < 7; ++ix) {
        dem::BodyInit b;
        b.template_id = t;
        b.material = 0;
        b.position = Vec3(-0.018 + 0.006 * ix, -0.018 + 0.006 * iy, 0.004 + 0.0045 * iz);
        b.velocity = Vec3(0.2 * (U(gen) - 0.5), 0.2 * (U(gen) - 0.5), -0.6 - 0.6 * U(gen));
        b.angular_velocity = Vec3(U(gen) - 0.5, U(gen) - 0.5, U(gen) - 0.5) * 20.0;
        b.orientation = dem::Quat(Eigen::AngleAxisd(6.0 * U(gen), Vec3(U(gen), U(gen), U(gen)).normalized()));
        sim.addBody(b);
      }
  dem::Motion turn;
  turn.angular_speed = 3.0;  // [rad/s] about the z axis through the origin
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1, turn));
  addSideWalls(sim, 0.024);
  sim.setTimeStep(4e-6);
  return sim;
}

}  // namespace

TEST(Determinism, ClumpsAcrossWallBlocksOnATurningFloorAreThreadCountInvariant) {
  std::vector<uint64_t> hashes;
  for (int threads : {1, 2, 4}) {
    auto sim = clumpsOnTurningFloor(threads);
    ASSERT_GT(sim.spheres().size(), 2u * 1024u);  // three wall-query blocks
    static_assert(1024 % 7 != 0);                 // so bodies straddle the block boundaries
    // The clumps land on the turning floor and on each other. Contacts of
    // bouncing clumps are brief: floor contacts are summed over the samples,
    // clump pairs taken at the sample with the most.
    size_t floor = 0, pairs = 0;
    std::vector<dem::ContactRecord> c;
    for (int k = 0; k < 20; ++k) {
      sim.run(300);
      sim.collectContacts(c);
      size_t f = 0, p = 0;
      for (const auto& r : c) {
        if (r.body_b == -1) ++f;  // wall 0 is reported as body -1
        if (r.body_b >= 0) ++p;
      }
      floor += f;
      pairs = std::max(pairs, p);
    }
    EXPECT_GE(floor, 10u);
    EXPECT_GT(pairs, 20u);
    hashes.push_back(sim.stateHash());
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[0], hashes[2]);
}

TEST(Determinism, SameInputSameStateAndHashSeesChanges) {
  auto a = settlingPile(2), b = settlingPile(2);
  a.run(500);
  b.run(500);
  EXPECT_EQ(a.stateHash(), b.stateHash());
  b.setBodyVelocity(3, b.bodies().v[3] + Vec3(1e-12, 0, 0), b.bodies().omega[3]);
  EXPECT_NE(a.stateHash(), b.stateHash());
}

// A checkpoint (Simulation::saveState) restored into a freshly set-up
// simulation continues bitwise as the run that never stopped, although the
// restored run rebuilds its neighbour list at another step than the original
// (and with another thread count).
TEST(Determinism, ARunSavedAndRestoredContinuesBitwise) {
  auto whole = settlingPile(2);
  whole.run(10000);
  auto first = settlingPile(2);
  first.run(7000);
  ASSERT_GT(first.activeContactCount(), 20u) << "contacts with history at the save point";
  std::stringstream state;
  first.saveState(state);
  auto resumed = settlingPile(1);
  resumed.loadState(state);
  EXPECT_EQ(resumed.stepCount(), 7000);
  EXPECT_EQ(resumed.time(), first.time());
  EXPECT_EQ(resumed.stateHash(), first.stateHash());
  resumed.run(3000);
  EXPECT_EQ(resumed.stateHash(), whole.stateHash());

  // The same with clumps on the turning floor (wall contacts without candidate lists).
  auto whole_c = clumpsOnTurningFloor(2);
  whole_c.run(4000);
  auto first_c = clumpsOnTurningFloor(2);
  first_c.run(2000);
  std::stringstream state_c;
  first_c.saveState(state_c);
  auto resumed_c = clumpsOnTurningFloor(2);
  resumed_c.loadState(state_c);
  resumed_c.run(2000);
  EXPECT_EQ(resumed_c.stateHash(), whole_c.stateHash());

  std::stringstream again;
  first.saveState(again);
  std::string bytes = again.str();
  auto twice = settlingPile(1);
  std::stringstream s1(bytes);
  twice.loadState(s1);
  EXPECT_EQ(twice.stateHash(), first.stateHash());
  EXPECT_EQ(twice.activeContactCount(), first.activeContactCount()) << "the last step's contacts are restored";
  std::vector<dem::ContactRecord> ca, cb;
  first.collectContacts(ca);
  twice.collectContacts(cb);
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t k = 0; k < ca.size(); ++k) EXPECT_EQ(ca[k].overlap, cb[k].overlap) << k;
  EXPECT_EQ(twice.overlapEquivalentSpeed(), first.overlapEquivalentSpeed());

  // A state of another simulation is refused with the counts named.
  auto other = clumpsOnTurningFloor(1);
  std::stringstream s2(bytes);
  try {
    other.loadState(s2);
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bodies"), std::string::npos) << e.what();
  }
  std::stringstream cut(bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(settlingPile(1).loadState(cut), dem::InputError);
  // A state in the earlier format (result slots with torques) is named as such.
  std::string old_format = bytes;
  old_format[7] = '3';  // "SEDStat4" -> "SEDStat3"
  std::stringstream s3(old_format);
  try {
    settlingPile(1).loadState(s3);
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("older state format"), std::string::npos) << e.what();
  }
}
