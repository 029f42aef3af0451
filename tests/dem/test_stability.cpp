// Blow-up detection (dem/Stability.hpp, issue 23 item 5): each cause is
// provoked on purpose and the check must stop on it within a few steps,
// naming the body, the contact and the cause. Seeds of 5 mm radius at the
// paper's stiffness (tests/dem/TestUtil.hpp, seedTable).
#include "TestUtil.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Stability.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

constexpr double kR = 0.005;  // [m]

/// Steps `sim` and checks every `every` steps, from the start; returns the
/// first instability and the steps taken (at most `max_steps`).
std::pair<std::optional<dem::Instability>, long> runChecked(dem::Simulation& sim, const dem::StabilityLimits& lim,
                                                            long max_steps, long every = 4) {
  const long start = sim.stepCount();
  if (auto in = dem::checkStability(sim, lim, start)) return {in, 0};
  for (long k = 1; k <= max_steps; ++k) {
    sim.step();
    if (k % every == 0)
      if (auto in = dem::checkStability(sim, lim, start)) return {in, k};
  }
  return {std::nullopt, max_steps};
}

}  // namespace

// A resolved collision at the recommended step is never flagged: the check
// must not cry wolf (two seeds meeting head-on at 2 x 2 m/s, and resting).
TEST(Stability, AResolvedCollisionIsNotFlagged) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::seedTable(0.0), cfg);
  test::addSphere(sim, kR, Vec3(-kR - 1e-4, 0, 0.02), Vec3(2, 0, 0));
  test::addSphere(sim, kR, Vec3(kR + 1e-4, 0, 0.02), Vec3(-2, 0, 0));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
  sim.setTimeStep(sim.estimateTimeStep(4.0).recommended, 4.0);
  const auto [in, steps] = runChecked(sim, {.max_speed = 50.0}, 20000);
  EXPECT_FALSE(in) << in->message;
  EXPECT_EQ(steps, 20000);
}

// The step chosen for 1 cm/s impacts (at the stability limit there, the
// Rayleigh step) meets a 2 x 30 m/s head-on impact: the contact is crossed in
// a few steps, the overlap goes far beyond a resolved one. Cause: the step.
TEST(Stability, ATimeStepAboveTheHertzLimitIsNamed) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  cfg.gravity = Vec3::Zero();
  dem::Simulation sim(test::seedTable(0.0), cfg);
  const int a = test::addSphere(sim, kR, Vec3(-kR - 1e-4, 0, 0), Vec3(30, 0, 0));
  const int b = test::addSphere(sim, kR, Vec3(kR + 1e-4, 0, 0), Vec3(-30, 0, 0));
  const auto slow = sim.estimateTimeStep(0.01);
  sim.setTimeStep(slow.critical, 0.01);
  // Independently: at 60 m/s the 0.2 x Hertz limit is below the step in use.
  const auto fast = sim.estimateTimeStep(60.0);
  ASSERT_LT(fast.critical, sim.timeStep());
  const auto [in, steps] = runChecked(sim, {.max_speed = 1000.0}, 200, 1);
  ASSERT_TRUE(in);
  std::printf("[stability] %s\n", in->message.c_str());
  EXPECT_LE(steps, 3);
  EXPECT_EQ(in->kind, dem::Instability::Kind::Overlap);
  EXPECT_EQ(in->cause, dem::Instability::Cause::TimeStep);
  EXPECT_TRUE((in->body == a && in->partner == b) || (in->body == b && in->partner == a));
  EXPECT_GT(in->overlap, 0.25 * kR);
  EXPECT_LT(in->critical, in->time_step);
  EXPECT_NE(in->message.find("time step"), std::string::npos);
  EXPECT_NE(in->message.find("body " + std::to_string(in->partner)), std::string::npos);
}

// Two seeds placed 40 % into each other: found before the first step.
TEST(Stability, AnInsertionOverlapIsFoundBeforeTheFirstStep) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::seedTable(0.0), cfg);
  test::addSphere(sim, kR, Vec3(0, 0, 0.02));
  test::addSphere(sim, kR, Vec3(0, 0, 0.02 + 1.6 * kR));
  test::addSphere(sim, kR, Vec3(0.05, 0, 0.02));  // apart: not named
  sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
  const auto [in, steps] = runChecked(sim, {}, 100);
  ASSERT_TRUE(in);
  std::printf("[stability] %s\n", in->message.c_str());
  EXPECT_EQ(steps, 0);
  EXPECT_EQ(in->cause, dem::Instability::Cause::InsertionOverlap);
  EXPECT_EQ(in->body, 0);
  EXPECT_EQ(in->partner, 1);
  EXPECT_NEAR(in->overlap, 0.4 * kR, 1e-12);
  EXPECT_NE(in->message.find("insertion overlap"), std::string::npos);
}

// A ceiling moving down at 0.2 m/s presses a seed into the floor: the speeds
// are slow and the step resolves them, but the seed is pushed ever deeper
// into a wall. Cause: a wall pierced (here, a wall moving through a body).
TEST(Stability, ASeedPressedIntoAWallAtASafeStepIsAPiercedWall) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::seedTable(0.0), cfg);
  test::addSphere(sim, kR, Vec3(0, 0, kR));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
  dem::Motion down;
  down.velocity = Vec3(0, 0, -0.2);
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, 0, 2 * kR + 1e-4), -Vec3::UnitZ(), 1, down));
  sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
  const double dt = sim.timeStep();
  // The squeeze splits evenly between floor and ceiling (same wall
  // material; the weight is negligible against these forces), so the floor
  // overlap reaches 25 % of R when the ceiling has moved 1e-4 m + 2 x 0.25 R.
  const long expected = std::lround((1e-4 + 2.0 * 0.25 * kR) / 0.2 / dt);
  const auto [in, steps] = runChecked(sim, {.max_speed = 50.0}, 4 * expected);
  ASSERT_TRUE(in);
  std::printf("[stability] %s\n", in->message.c_str());
  EXPECT_EQ(in->kind, dem::Instability::Kind::Overlap);
  EXPECT_EQ(in->cause, dem::Instability::Cause::WallPierced);
  EXPECT_EQ(in->body, 0);
  EXPECT_LT(in->partner, 0) << "a wall";
  EXPECT_LE(steps, expected + 8) << "found within a few steps of the limit";
  EXPECT_GE(steps, expected - 8);
  EXPECT_NE(in->message.find("plane"), std::string::npos) << in->message;  // the wall is described
}

// A non-finite state and an absurd speed are named with the body.
TEST(Stability, NonFiniteStatesAndAbsurdSpeedsNameTheBody) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::seedTable(0.0), cfg);
  test::addSphere(sim, kR, Vec3(0, 0, 0.1));
  test::addSphere(sim, kR, Vec3(0.05, 0, 0.1));
  sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
  sim.step();
  EXPECT_FALSE(dem::checkStability(sim, {.max_speed = 50.0}, 0));
  sim.setBodyVelocity(1, Vec3(200, 0, 0), Vec3::Zero());
  auto in = dem::checkStability(sim, {.max_speed = 50.0}, 0);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->kind, dem::Instability::Kind::Speed);
  EXPECT_EQ(in->body, 1);
  EXPECT_DOUBLE_EQ(in->speed, 200.0);
  sim.setBodyVelocity(0, Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0), Vec3::Zero());
  in = dem::checkStability(sim, {.max_speed = 50.0}, 0);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->kind, dem::Instability::Kind::NonFinite);
  EXPECT_EQ(in->body, 0);
  std::printf("[stability] %s\n", in->message.c_str());
}
