// Linear cohesion (EDEM "Hertz-Mindlin with linear cohesion", docs/theory.md
// "Linear cohesion"): an attractive normal force k pi R* d while two surfaces
// overlap, k = cohesion_energy_density [J/m^3]. Tier (a) against the closed
// form, tier (b) single-contact runs (rest on a plane at the cohesive
// equilibrium overlap, solved by bisection; a slow drop that sticks). The
// mesh-wall rest is in tests/geometry/test_cohesion_mesh.cpp, the
// parameter-file key and k = 0 bitwise in tests/metering/scenario/test_cohesion_files.cpp.
#include "CohesionTestUtil.hpp"
#include "TestUtil.hpp"
#include "dem/ContactKernels.hpp"
#include "dem/PlaneWall.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

using namespace seeddem;
using namespace seeddem::test::cohesion;
using seeddem::test::Vec3;

// (1) Kernel and solver: two spheres at rest in overlap feel Hertz minus k pi R* d.
TEST(Cohesion, StaticTwoSphereOverlapIsHertzMinusKPiRStarDelta) {
  const double k = 4.0e6;  // [J/m^3]
  const dem::MaterialTable mt = seedOnPlexiglass(k);
  const dem::PairConstants& pc = mt.pair(0, 0);
  const double ri = 0.004, rj = 0.0025, R_star = ri * rj / (ri + rj);
  const double d = 3e-5;  // [m]
  const double hertz = 4.0 / 3.0 * pc.E_star * std::sqrt(R_star) * std::pow(d, 1.5);
  const double coh = k * kPi * R_star * d;
  // The kernel directly.
  dem::kernels::ContactInput c{};
  c.n = Vec3(0.6, 0.0, 0.8);
  c.overlap = d;
  c.v_rel = Vec3::Zero();
  c.R_star = R_star;
  c.m_star = 1e-4;
  c.R_roll = R_star;
  c.dt = 1e-6;
  dem::kernels::ContactHistory h;
  const auto r = dem::kernels::evaluate(pc, c, h);
  EXPECT_NEAR(r.fn, hertz, 1e-13 * hertz);  // repulsive part: Hertz alone (no damping at rest)
  EXPECT_NEAR(r.fn_cohesion, coh, 1e-13 * coh);
  EXPECT_NEAR((r.normal_force - (hertz - coh) * c.n).norm(), 0.0, 1e-13 * hertz);
  EXPECT_LT(r.normal_force.dot(c.n), 0.8 * hertz);  // the attraction is there (coh / hertz ~ 0.3 here)

  // The solver's sphere-sphere path: two free spheres at rest, no gravity, one step.
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  cfg.gravity = Vec3::Zero();
  dem::Simulation sim(seedOnPlexiglass(k), cfg);
  test::addSphere(sim, ri, Vec3::Zero());
  test::addSphere(sim, rj, Vec3(ri + rj - d, 0.0, 0.0));
  sim.setTimeStep(1e-7);
  sim.step();
  std::vector<dem::ContactRecord> recs;
  sim.collectContacts(recs);
  ASSERT_EQ(recs.size(), 1u);
  const double dr = recs[0].overlap;
  EXPECT_NEAR(dr, d, 1e-12 * d);
  const double want = 4.0 / 3.0 * pc.E_star * std::sqrt(R_star) * std::pow(dr, 1.5) - k * kPi * R_star * dr;
  // On the sphere at the origin (body 0) the net force points along -x
  // (away from body 1) when repulsive: its x component is -(Hertz - cohesion).
  const dem::ContactRecord& rec = recs[0];
  const double on0 = rec.body_a == 0 ? -rec.normal_force.x() : rec.normal_force.x();
  EXPECT_NEAR(on0, want, 1e-12 * hertz);
  EXPECT_NEAR(recs[0].tangential_force.norm(), 0.0, 1e-12 * hertz);
}

// The Coulomb limit and the rolling torque take the repulsive force
// max(0, Hertz + damping), not the net force (docs/theory.md, "Linear cohesion").
TEST(Cohesion, CoulombLimitAndRollingTorqueUseTheRepulsivePart) {
  const double k = 5.0e6;
  dem::MaterialTable mt;
  mt.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  dem::PairParameters p = test::pairParams(0.5, 0.3, 0.1, dem::RollingModel::Standard);
  p.cohesion_energy_density = k;
  mt.setPair(0, 0, p);
  const dem::PairConstants& pc = mt.pair(0, 0);
  dem::kernels::ContactInput c{};
  c.n = Vec3::UnitZ();
  c.overlap = 2e-5;
  c.v_rel = Vec3(0.5, 0.0, 0.0);  // sliding, no normal speed: fn = Hertz
  c.R_star = 0.002;
  c.m_star = 1e-4;
  c.lever_i = c.lever_j = 0.004;
  c.omega_i = Vec3(0.0, 10.0, 0.0);
  c.omega_j = Vec3(0.0, -10.0, 0.0);
  c.R_roll = c.R_star;
  c.dt = 1e-5;
  dem::kernels::ContactHistory h;
  h.shear = Vec3(1e-3, 0.0, 0.0);  // far beyond the Coulomb limit
  const auto r = dem::kernels::evaluate(pc, c, h);
  const double hertz = dem::kernels::hertzForce(pc.E_star, c.R_star, c.overlap);
  ASSERT_GT(r.fn_cohesion, 0.2 * hertz);  // the net force differs enough to tell apart
  EXPECT_NEAR(r.fn, hertz, 1e-13 * hertz);
  EXPECT_NEAR(r.tangential_force.norm(), 0.3 * hertz, 1e-12 * hertz);
  EXPECT_NEAR(r.roll_torque_i.y(), -0.1 * hertz * 0.004, 1e-12 * hertz);
}

// (2) A sphere at rest on a plane settles at the overlap solving
// 4/3 E* sqrt(R*) d^1.5 - k pi R* d = m g (R* = R).
TEST(Cohesion, SphereRestingOnAPlaneReachesTheCohesiveEquilibriumOverlap) {
  const double R = 0.0044, k = 1.0e6;  // cohesion ~ a third of the Hertz force at rest
  const double m = 1197.0 * 4.0 / 3.0 * kPi * R * R * R, weight = m * 9.81;
  const double E_star = seedOnPlexiglass(k).pair(0, 1).E_star;
  const double d_coh = cohesiveRestOverlap(E_star, R, k, weight);
  const double d_hertz = cohesiveRestOverlap(E_star, R, 0.0, weight);
  ASSERT_GT(d_coh, 1.3 * d_hertz);  // cohesion must move the equilibrium measurably
  const Rest plane = settleOn(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1), k, R,
                              Vec3(0.001, 0.002, R), 0.05);
  ASSERT_EQ(plane.contacts, 1);
  // Stated tolerance: 1e-6 relative (the contact oscillation has decayed by
  // e^-40 after 50 ms at e = 0.3; the overlap from z loses ~1e-11 to round-off).
  EXPECT_NEAR(plane.overlap, d_coh, 1e-6 * d_coh);
  EXPECT_NEAR(plane.fn, weight, 1e-6 * weight);  // the net normal force carries the weight
  EXPECT_LT(plane.speed, 1e-6);
  std::printf("[cohesion] rest overlap: plane %.9e, bisection %.9e m (Hertz only %.9e m)\n", plane.overlap, d_coh,
              d_hertz);
}

// (3) A slow drop: with strong cohesion the sphere stays in contact after the
// first touch and comes to rest at the cohesive overlap; with k = 0 it rebounds.
TEST(Cohesion, SlowDropSticksWithStrongCohesionAndReboundsWithout) {
  const double R = 0.0044, v0 = 0.05, gap = 1e-5;
  const double m = 1197.0 * 4.0 / 3.0 * kPi * R * R * R;
  struct Drop {
    bool touched = false, left = false;
    double max_up = 0.0;  // largest upward speed after the first touch [m/s]
    double overlap = 0.0;
  };
  const auto drop = [&](double k) {
    dem::SimulationConfig cfg;
    cfg.threads = 1;
    dem::Simulation sim(seedOnPlexiglass(k, 0.709), cfg);  // the paper's seed-plexiglass restitution
    test::addSphere(sim, R, Vec3(0.0, 0.0, R + gap), Vec3(0.0, 0.0, -v0));
    sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
    sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
    Drop d;
    const long n = std::lround(0.03 / sim.timeStep());
    for (long s = 0; s < n; ++s) {
      sim.step();
      const double z = sim.bodies().x[0].z();
      if (z < R) d.touched = true;
      if (d.touched && z > R) d.left = true;
      if (d.touched) d.max_up = std::max(d.max_up, sim.bodies().v[0].z());
    }
    d.overlap = R - sim.bodies().x[0].z();
    return d;
  };
  // Strong: the attraction at rest is ~300 times the weight, the well of the
  // net normal force, 0.1 k pi R d0^2 with d0 = (3 k pi sqrt(R) / (4 E*))^2,
  // holds several times the kinetic energy of the impact (1/2 m v^2).
  const double k = 1.0e7;
  const double E_star = seedOnPlexiglass(k).pair(0, 1).E_star;
  const double s0 = 3.0 * k * kPi * std::sqrt(R) / (4.0 * E_star), d0 = s0 * s0;
  ASSERT_GT(0.1 * k * kPi * R * d0 * d0, 2.0 * 0.5 * m * v0 * v0);
  const Drop sticky = drop(k), plain = drop(0.0);
  ASSERT_TRUE(sticky.touched && plain.touched);
  EXPECT_TRUE(plain.left);
  EXPECT_GT(plain.max_up, 0.5 * v0);  // rebounds (effective e ~ 0.73, docs/theory.md)
  EXPECT_FALSE(sticky.left);
  const double d_eq = cohesiveRestOverlap(E_star, R, k, m * 9.81);
  EXPECT_NEAR(sticky.overlap, d_eq, 1e-3 * d_eq);  // at rest on the wall by the end
  std::printf("[cohesion] drop at %.3f m/s: k=0 rebounds at %.4f m/s; k=%.0e stays, overlap %.4e m (eq. %.4e m)\n",
              v0, plain.max_up, k, sticky.overlap, d_eq);
}
