// Linear cohesion (EDEM "Hertz-Mindlin with linear cohesion", docs/theory.md
// "Linear cohesion"): an attractive normal force k pi R* d while two surfaces
// overlap, k = cohesion_energy_density [J/m^3]. Tier (a) against the closed
// form, tier (b) single-contact runs (rest on a plane and on a mesh wall at
// the cohesive equilibrium overlap, solved here by bisection; a slow drop that
// sticks), the parameter-file key, and k = 0 bitwise the same as no key.
#include "TestUtil.hpp"
#include "dem/ContactKernels.hpp"
#include "geometry/MeshWall.hpp"
#include "geometry/TriangleMesh.hpp"
#include "metering/Scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

constexpr double kPi = std::numbers::pi;

/// Corn seed on plexiglass (the paper's Table 3, docs/paper.md) with cohesion k [J/m^3].
dem::MaterialTable seedOnPlexiglass(double k, double e = 0.3) {
  dem::MaterialTable t;
  t.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  t.addMaterial({"plexiglass", 2700.0, 2.5e10, 0.4});
  dem::PairParameters ss = test::pairParams(0.37, 0.2);
  ss.cohesion_energy_density = k;
  t.setPair("seed", "seed", ss);
  dem::PairParameters sw = test::pairParams(e, 0.459, 0.0, dem::RollingModel::None);
  sw.cohesion_energy_density = k;
  t.setPair("seed", "plexiglass", sw);
  return t;
}

/// The equilibrium overlap of a sphere resting on a wall with linear cohesion:
/// the root of f(d) = 4/3 E* sqrt(R*) d^1.5 - k pi R* d - m g, by bisection
/// (written out here, independent of the kernels). f < 0 up to the overlap
/// d0 = (3 k pi sqrt(R*) / (4 E*))^2 where Hertz equals cohesion and f is
/// convex for d > 0, so [d0, d_hi] with f(d_hi) > 0 brackets the only root.
double cohesiveRestOverlap(double E_star, double R_star, double k, double weight) {
  const auto f = [&](double d) {
    return 4.0 / 3.0 * E_star * std::sqrt(R_star) * std::pow(d, 1.5) - k * kPi * R_star * d - weight;
  };
  const double s0 = 3.0 * k * kPi * std::sqrt(R_star) / (4.0 * E_star);
  double lo = s0 * s0, hi = std::max(2.0 * lo, 1e-12);
  while (f(hi) <= 0.0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

struct Rest {
  double overlap = 0.0;  ///< [m] from the contact record
  double fn = 0.0;       ///< net wall normal force on the sphere, along +z [N]
  int contacts = 0;
  double speed = 0.0;    ///< [m/s]
};

/// A seed-sized sphere (radius R) released on `wall` at zero overlap, settled for T seconds.
Rest settleOn(std::unique_ptr<dem::Wall> wall, double k, double R, const Vec3& x0, double T) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(seedOnPlexiglass(k), cfg);
  test::addSphere(sim, R, x0);
  sim.addWall(std::move(wall));
  sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
  sim.run(std::lround(T / sim.timeStep()));
  std::vector<dem::ContactRecord> c;
  sim.collectContacts(c);
  Rest out;
  for (const auto& rec : c) {
    out.overlap = rec.overlap;
    out.fn += rec.normal_force.z();
    ++out.contacts;
  }
  out.speed = sim.bodies().v[0].norm();
  return out;
}

}  // namespace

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

// (2) A sphere at rest on a plane and on a two-triangle mesh wall settles at
// the overlap solving 4/3 E* sqrt(R*) d^1.5 - k pi R* d = m g (R* = R).
TEST(Cohesion, SphereRestingOnPlaneAndMeshWallsReachesTheCohesiveEquilibriumOverlap) {
  const double R = 0.0044, k = 1.0e6;  // cohesion ~ a third of the Hertz force at rest
  const double m = 1197.0 * 4.0 / 3.0 * kPi * R * R * R, weight = m * 9.81;
  const double E_star = seedOnPlexiglass(k).pair(0, 1).E_star;
  const double d_coh = cohesiveRestOverlap(E_star, R, k, weight);
  const double d_hertz = cohesiveRestOverlap(E_star, R, 0.0, weight);
  ASSERT_GT(d_coh, 1.3 * d_hertz);  // cohesion must move the equilibrium measurably
  const double h = 0.02;
  const geometry::TriangleMesh two({{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}}, {{0, 1, 2}, {0, 2, 3}});
  const Rest plane = settleOn(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1), k, R,
                              Vec3(0.001, 0.002, R), 0.05);
  const Rest mesh = settleOn(std::make_unique<geometry::MeshWall>(two, 1), k, R, Vec3(0.001, 0.002, R), 0.05);
  for (const Rest* run : {&plane, &mesh}) {
    ASSERT_EQ(run->contacts, 1);
    // Stated tolerance: 1e-6 relative (the contact oscillation has decayed by
    // e^-40 after 50 ms at e = 0.3; the overlap from z loses ~1e-11 to round-off).
    EXPECT_NEAR(run->overlap, d_coh, 1e-6 * d_coh);
    EXPECT_NEAR(run->fn, weight, 1e-6 * weight);  // the net normal force carries the weight
    EXPECT_LT(run->speed, 1e-6);
  }
  std::printf("[cohesion] rest overlap: plane %.9e, mesh %.9e, bisection %.9e m (Hertz only %.9e m)\n",
              plane.overlap, mesh.overlap, d_coh, d_hertz);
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
