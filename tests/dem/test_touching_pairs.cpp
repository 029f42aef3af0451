// The compacted pair loop (2026-12-25): the pair contacts a step evaluates
// are exactly the touching sphere pairs of the positions it started from
// (against a brute-force search), and the trajectory of a small settling
// pile of spheres and clumps, with a fixed body among them, is bitwise that
// of the engine before the compaction (a state hash recorded with 4aa591a,
// the layout with one result slot per listed pair). A change that moves
// trajectories (a kernel, a reordering) changes that hash: record the new
// value in the same commit and say so.
#include "TestUtil.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>
#include <vector>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

/// 144 bodies (spheres of 1.5-2.4 mm, every 5th a two-sphere clump, one
/// fixed sphere on the floor) falling into an open box of five planes.
dem::Simulation pile(int threads) {
  dem::SimulationConfig cfg;
  cfg.threads = threads;
  dem::Simulation sim(test::seedTable(0.01), cfg);
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int pair_t = sim.addTemplate(dem::ClumpTemplate::fromSpheres(
      "pair", {{Vec3(-1.2e-3, 0, 0), 2e-3}, {Vec3(1.2e-3, 0, 0), 1.6e-3}}));
  int k = 0;
  for (int iz = 0; iz < 4; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 6; ++ix, ++k) {
        const Vec3 p(-0.0125 + 0.005 * ix, -0.0125 + 0.005 * iy, 0.003 + 0.0055 * iz);
        const Vec3 v(0.2 * (U(gen) - 0.5), 0.2 * (U(gen) - 0.5), -0.4 - 0.4 * U(gen));
        dem::BodyInit b;
        b.material = 0;
        b.position = p;
        b.velocity = v;
        if (k % 5 == 0) {
          b.template_id = pair_t;
          b.orientation = dem::Quat(Eigen::AngleAxisd(6.0 * U(gen), Vec3(U(gen), U(gen), U(gen)).normalized()));
        } else {
          b.template_id = sim.addTemplate(
              dem::ClumpTemplate::fromSpheres("sphere", {dem::SphereSpec{Vec3::Zero(), 1.5e-3 + 0.9e-3 * U(gen)}}));
        }
        b.fixed = k == 14;  // one body of the bottom layer held in place
        sim.addBody(b);
      }
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
  const double h = 0.016;
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(-h, 0, 0), Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(h, 0, 0), -Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, -h, 0), Vec3::UnitY(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, h, 0), -Vec3::UnitY(), 1));
  sim.setTimeStep(4e-6);
  return sim;
}

using PairRecord = std::tuple<int32_t, int32_t, double>;  // body a, body b, overlap

/// The sphere pairs of different bodies that touch at positions `x` (not
/// two fixed bodies), in sphere order, as the step computes their overlap.
std::vector<PairRecord> bruteForceTouching(const dem::Simulation& sim, const std::vector<Vec3>& x) {
  const dem::SphereArrays& s = sim.spheres();
  const dem::BodyArrays& b = sim.bodies();
  std::vector<PairRecord> out;
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = i + 1; j < s.size(); ++j) {
      const auto bi = static_cast<size_t>(s.body[i]), bj = static_cast<size_t>(s.body[j]);
      if (bi == bj || (b.fixed[bi] && b.fixed[bj])) continue;
      const double d2 = (x[i] - x[j]).squaredNorm(), rs = s.radius[i] + s.radius[j];
      if (d2 < rs * rs && d2 != 0.0) out.emplace_back(s.body[i], s.body[j], rs - std::sqrt(d2));
    }
  return out;
}

}  // namespace

TEST(TouchingPairs, TheEvaluatedPairsAreExactlyTheTouchingOnes) {
  for (int threads : {1, 3}) {
    dem::Simulation sim = pile(threads);
    size_t most = 0;
    for (int step = 0; step < 12000; ++step) {
      const std::vector<Vec3> x = sim.spheres().x;
      sim.step();
      if (step % 200 != 0) continue;
      std::vector<dem::ContactRecord> got;
      sim.collectContacts(got);
      std::vector<PairRecord> pairs;
      for (const auto& c : got)
        if (c.body_b >= 0) pairs.emplace_back(c.body_a, c.body_b, c.overlap);
      ASSERT_EQ(pairs, bruteForceTouching(sim, x)) << "step " << step << ", " << threads << " threads";
      most = std::max(most, pairs.size());
    }
    EXPECT_GT(most, sim.bodies().size() / 2);  // a pile, not a gas
    EXPECT_GT(sim.neighborRebuilds(), 2);
  }
}

TEST(TouchingPairs, TrajectoryIsBitwiseThatOfThePerListedPairLayout) {
#if defined(__FMA__)
  GTEST_SKIP() << "built with FMA (-march=native): contractions change the round-off";
#endif
  for (int threads : {1, 2}) {
    dem::Simulation sim = pile(threads);
    sim.run(20000);
    EXPECT_EQ(sim.activeContactCount(), 247u) << threads << " threads";
    EXPECT_EQ(sim.neighborRebuilds(), 131) << threads << " threads";
    EXPECT_EQ(sim.stateHash(), 0xa4f2e1248d6e3c41ULL) << threads << " threads";
  }
}
