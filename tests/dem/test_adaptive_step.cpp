// The two state-dependent speeds behind the adaptive lift step of the repose
// test (metering/repose/ReposeTest.cpp): the approach-speed bound against its closed
// form, and the overlap-equivalent speed against the Hertz impact it inverts.
#include "TestUtil.hpp"
#include "dem/PlaneWall.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

/// Largest overlapEquivalentSpeed() over an impact, stepped to its end.
double peakOverlapSpeed(dem::Simulation& sim, long max_steps) {
  double peak = 0.0;
  bool seen = false;
  for (long k = 0; k < max_steps; ++k) {
    sim.step();
    const double v = sim.overlapEquivalentSpeed();
    if (v > 0.0) seen = true;
    else if (seen) break;
    peak = std::max(peak, v);
  }
  return peak;
}

dem::Simulation elasticSim(Vec3 gravity = Vec3::Zero()) {
  dem::SimulationConfig cfg;
  cfg.gravity = gravity;
  cfg.threads = 1;
  return dem::Simulation(test::singleMaterial(test::glass(), test::pairParams(1.0, 0.35)), cfg);
}

}  // namespace

// An elastic Hertz impact stores all of its kinetic energy at the deepest
// overlap, so the speed that overlap maps back to is the impact speed.
TEST(AdaptiveStep, OverlapEquivalentSpeedOfAnElasticImpactIsItsSpeed) {
  {
    auto sim = elasticSim();
    test::addSphere(sim, 0.01, Vec3(-0.0101, 0, 0), Vec3(1.5, 0, 0));
    test::addSphere(sim, 0.006, Vec3(0.0062, 0, 0), Vec3(-0.5, 0, 0));  // unequal radii and masses
    sim.setTimeStep(1e-8);
    EXPECT_EQ(sim.overlapEquivalentSpeed(), 0.0);  // apart: no contact
    EXPECT_NEAR(peakOverlapSpeed(sim, 200000), 2.0, 0.02 * 2.0);  // relative speed 2 m/s
  }
  {
    auto sim = elasticSim();
    test::addSphere(sim, 0.01, Vec3(0, 0, 0.0101), Vec3(0, 0, -3.0));
    sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
    sim.setTimeStep(1e-8);
    EXPECT_NEAR(peakOverlapSpeed(sim, 200000), 3.0, 0.02 * 3.0);
  }
}

// A sphere resting on a plane under gravity: delta = (F / (4/3 E* sqrt(R)))^(2/3)
// with F = m g, and the speed that overlap stands for follows from delta alone.
TEST(AdaptiveStep, OverlapEquivalentSpeedOfARestingLoad) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::singleMaterial(test::glass(), test::pairParams(0.3, 0.35)), cfg);
  const double R = 0.005;
  test::addSphere(sim, R, Vec3(0, 0, R));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
  sim.setTimeStep(2e-7);
  sim.run(200000);  // 0.04 s: well damped at e = 0.3
  const double m = sim.bodies().mass[0], E = sim.materials().pair(0, 0).E_star;
  const double delta = std::pow(m * 9.81 / (4.0 / 3.0 * E * std::sqrt(R)), 2.0 / 3.0);
  const double v = std::sqrt(16.0 * E * std::sqrt(R) * std::pow(delta, 2.5) / (15.0 * m));
  EXPECT_NEAR(sim.overlapEquivalentSpeed(), v, 0.02 * v);
}

TEST(AdaptiveStep, ApproachSpeedBoundIsTwiceTheFastestPointPlusGravityAndWalls) {
  auto sim = elasticSim(Vec3(0, 0, -9.81));
  test::addSphere(sim, 0.01, Vec3(0, 0, 0.5), Vec3(0.3, 0, 0), Vec3(0, 0, 20.0));  // point speed 0.3 + 0.2
  test::addSphere(sim, 0.004, Vec3(0.1, 0, 0.5), Vec3(0, -0.4, 0));                // 0.4
  const double h = 1e-3;
  EXPECT_NEAR(sim.approachSpeedBound(h), 2.0 * (0.5 + 9.81 * h), 1e-12);
  EXPECT_NEAR(sim.approachSpeedBound(0.0), 2.0 * 0.5, 1e-12);
  // A plane translating at 0.07 m/s adds its speed; a static one nothing.
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
  EXPECT_NEAR(sim.approachSpeedBound(h), 2.0 * (0.5 + 9.81 * h), 1e-12);
  dem::Motion up;
  up.velocity = Vec3(0, 0, 0.07);
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, 0, 1), -Vec3::UnitZ(), 0, up));
  EXPECT_NEAR(sim.approachSpeedBound(h), 2.0 * (0.5 + 9.81 * h) + 0.07, 1e-9);
  // A wall whose motion has no bound makes the bound infinite (callers keep their step).
  dem::Motion spin;
  spin.angular_speed = 1.0;
  spin.axis = Vec3::UnitX();
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, 0, 2), -Vec3::UnitZ(), 0, spin));
  EXPECT_FALSE(std::isfinite(sim.approachSpeedBound(h)));
}
