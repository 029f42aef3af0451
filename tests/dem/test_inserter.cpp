// Rate-controlled insertion: no overlaps, the requested rate, determinism.
#include "TestUtil.hpp"
#include "dem/Inserter.hpp"
#include "dem/SeedShapes.hpp"

#include <gtest/gtest.h>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

dem::Simulation seedSim() {
  dem::MaterialTable mt;
  mt.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  mt.setPair("seed", "seed", test::pairParams(0.37, 0.2, 0.0042));
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  cfg.gravity = Vec3::Zero();  // bodies stay where they were put
  return dem::Simulation(std::move(mt), cfg);
}

dem::InsertionPlan plan(dem::Simulation& sim, int n, std::uint64_t seed) {
  dem::InsertionPlan p;
  p.region.shape = dem::InsertionRegion::Shape::Cylinder;
  p.region.center = Vec3(0, 0, 0.1);
  p.region.radius = 0.0245;
  p.region.height = 0.09;
  p.material = 0;
  p.rate = 500.0;
  p.seed = seed;
  dem::Rng rng(seed);
  for (int k = 0; k < n; ++k)
    p.templates.push_back(sim.addTemplate(dem::buildSeed(dem::SeedShape::HorseTooth,
                                                         dem::sampleSizes(dem::SeedShape::HorseTooth, rng))));
  return p;
}

}  // namespace

TEST(Inserter, PlacesBodiesInsideTheRegionWithoutOverlapAtTheRate) {
  auto sim = seedSim();
  dem::Inserter ins(plan(sim, 20, 3));
  sim.setTimeStep(1e-5);
  // At t = 0 one body is due; after 0.01 s, floor(0.01 * 500) + 1 = 6.
  EXPECT_EQ(ins.apply(sim), 1);
  for (int k = 0; k < 1000; ++k) sim.step();
  EXPECT_NEAR(sim.time(), 0.01, 1e-12);
  ins.apply(sim);
  EXPECT_EQ(ins.inserted(), 6u);
  for (int k = 0; k < 3000; ++k) sim.step();
  ins.apply(sim);
  ASSERT_TRUE(ins.done());
  // Exact sphere-level check: no two spheres of different bodies overlap.
  const auto& S = sim.spheres();
  for (size_t a = 0; a < S.size(); ++a)
    for (size_t b = a + 1; b < S.size(); ++b) {
      if (S.body[a] == S.body[b]) continue;
      EXPECT_GE((S.x[a] - S.x[b]).norm(), S.radius[a] + S.radius[b] - 1e-12) << a << " " << b;
    }
  // Inside the region: every sphere within the cylinder.
  for (size_t a = 0; a < S.size(); ++a) {
    EXPECT_LE(S.x[a].head<2>().norm() + S.radius[a], 0.0245 + 1e-12);
    EXPECT_GE(S.x[a].z() - S.radius[a], 0.1 - 1e-12);
    EXPECT_LE(S.x[a].z() + S.radius[a], 0.19 + 1e-12);
  }
}

TEST(Inserter, SameSeedSamePlacementDifferentSeedDifferent) {
  auto a = seedSim(), b = seedSim(), c = seedSim();
  dem::Inserter ia(plan(a, 5, 11)), ib(plan(b, 5, 11)), ic(plan(c, 5, 12));
  for (auto* s : {&a, &b, &c}) s->setTimeStep(1e-3);
  for (int k = 0; k < 20; ++k) {
    ia.apply(a);
    ib.apply(b);
    ic.apply(c);
    a.step();
    b.step();
    c.step();
  }
  EXPECT_EQ(a.bodies().size(), 5u);
  EXPECT_EQ(a.stateHash(), b.stateHash());
  EXPECT_NE(a.stateHash(), c.stateHash());
}

TEST(Inserter, FullRegionDefersInsteadOfOverlapping) {
  auto sim = seedSim();
  auto p = plan(sim, 200, 5);  // far more than fit in the region
  p.rate = 1e6;
  p.attempts_per_body = 50;
  dem::Inserter ins(p);
  sim.setTimeStep(1e-3);
  sim.step();  // t = 1 ms: all 200 are due
  ins.apply(sim);
  EXPECT_LT(ins.inserted(), 200u);
  EXPECT_GT(ins.inserted(), 5u);
  EXPECT_FALSE(ins.done());
  EXPECT_GT(ins.failedAttempts(), 0);
}
