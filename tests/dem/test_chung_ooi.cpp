// Tier (b): single-contact benchmarks after Chung & Ooi (2011), Granular
// Matter 13:643, tests 1-4, against Hertz theory and independent integrations.
#include "TestUtil.hpp"
#include "dem/ContactKernels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

struct ImpactResult {
  double max_overlap = 0.0, max_force = 0.0, duration = 0.0;
  Vec3 v_after = Vec3::Zero(), w_after = Vec3::Zero();
  double max_ft_over_fn = 0.0;
};

/// Steps until the contact has come and gone; records overlap, force, duration.
ImpactResult runImpact(dem::Simulation& sim, int body, long max_steps) {
  ImpactResult r;
  std::vector<dem::ContactRecord> c;
  bool seen = false;
  long active = 0;
  for (long k = 0; k < max_steps; ++k) {
    sim.step();
    sim.collectContacts(c);
    if (!c.empty()) {
      seen = true;
      ++active;
      r.max_overlap = std::max(r.max_overlap, c[0].overlap);
      const double fn = c[0].normal_force.norm();
      r.max_force = std::max(r.max_force, fn);
      if (fn > 0) r.max_ft_over_fn = std::max(r.max_ft_over_fn, c[0].tangential_force.norm() / fn);
    } else if (seen) {
      break;
    }
  }
  r.duration = static_cast<double>(active) * sim.timeStep();
  r.v_after = sim.bodies().v[static_cast<size_t>(body)];
  r.w_after = sim.bodies().omega[static_cast<size_t>(body)];
  return r;
}

/// Hertz elastic impact closed forms (Johnson 1985): relative speed v.
struct Hertz {
  double dmax, fmax, tc;
  Hertz(double m_star, double R_star, double E_star, double v) {
    dmax = std::pow(15.0 * m_star * v * v / (16.0 * E_star * std::sqrt(R_star)), 0.4);
    fmax = 4.0 / 3.0 * E_star * std::sqrt(R_star) * std::pow(dmax, 1.5);
    // t_c = 2 (dmax / v) int_0^1 dx / sqrt(1 - x^(5/2)) = 2 (dmax/v) B(2/5, 1/2) / (5/2)
    const double I = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9) / 2.5;
    tc = 2.0 * I * dmax / v;
  }
};

dem::Simulation glassSim(double e, double mu) {
  dem::SimulationConfig cfg;
  cfg.gravity = Vec3::Zero();
  cfg.threads = 1;
  return dem::Simulation(test::singleMaterial(test::glass(), test::pairParams(e, mu)), cfg);
}

}  // namespace

// Test 1: elastic normal impact of two identical glass spheres, R = 10 mm, 10 m/s each.
TEST(ChungOoi, Test1SphereSphereElasticNormalImpact) {
  auto sim = glassSim(1.0, 0.35);
  const double R = 0.01;
  test::addSphere(sim, R, Vec3(-0.0101, 0, 0), Vec3(10, 0, 0));
  test::addSphere(sim, R, Vec3(0.0101, 0, 0), Vec3(-10, 0, 0));
  sim.setTimeStep(1e-8);
  const auto r = runImpact(sim, 0, 100000);
  const auto& pc = sim.materials().pair(0, 0);
  const double m = sim.bodies().mass[0];
  const Hertz h(0.5 * m, 0.5 * R, pc.E_star, 20.0);
  EXPECT_NEAR(r.max_overlap, h.dmax, 0.01 * h.dmax);
  EXPECT_NEAR(r.max_force, h.fmax, 0.01 * h.fmax);
  EXPECT_NEAR(r.duration, h.tc, 0.01 * h.tc);
  EXPECT_NEAR(r.v_after.x(), -10.0, 1e-3);  // elastic: velocity reversed
  std::printf("[chung-ooi 1] dmax %.5e (Hertz %.5e)  Fmax %.5e N (%.5e)  tc %.5e s (%.5e)\n", r.max_overlap, h.dmax,
              r.max_force, h.fmax, r.duration, h.tc);
}

// Test 2: elastic normal impact of a sphere on a rigid-ish flat wall (glass), 10 m/s.
TEST(ChungOoi, Test2SphereWallElasticNormalImpact) {
  auto sim = glassSim(1.0, 0.35);
  const double R = 0.01;
  test::addSphere(sim, R, Vec3(0, 0, R + 1e-4), Vec3(0, 0, -10));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
  sim.setTimeStep(1e-8);
  const auto r = runImpact(sim, 0, 100000);
  const double m = sim.bodies().mass[0];
  const Hertz h(m, R, sim.materials().pair(0, 0).E_star, 10.0);
  EXPECT_NEAR(r.max_overlap, h.dmax, 0.01 * h.dmax);
  EXPECT_NEAR(r.max_force, h.fmax, 0.01 * h.fmax);
  EXPECT_NEAR(r.duration, h.tc, 0.01 * h.tc);
  EXPECT_NEAR(r.v_after.z(), 10.0, 1e-3);
  std::printf("[chung-ooi 2] dmax %.5e (Hertz %.5e)  Fmax %.5e N (%.5e)  tc %.5e s (%.5e)\n", r.max_overlap, h.dmax,
              r.max_force, h.fmax, r.duration, h.tc);
}

namespace {

/// Independent reference: the same normal law (Hertz + Tsuji damping, no
/// attraction) integrated with classical RK4 at a much smaller step.
double referenceRestitution(double e, double m, double R, double E_star, double v0) {
  const double beta = seeddem::dem::kernels::betaFromRestitution(e);
  auto acc = [&](double d, double u) {  // u = d(delta)/dt (> 0 approaching)
    if (d <= 0.0) return 0.0;
    const double Sn = 2.0 * E_star * std::sqrt(R * d);
    const double fe = 4.0 / 3.0 * E_star * std::sqrt(R) * std::pow(d, 1.5);
    const double fd = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(Sn * m) * u;
    return -std::max(0.0, fe + fd) / m;
  };
  double d = 0.0, u = v0;
  const Hertz h(m, R, E_star, v0);
  const double dt = h.tc / 2e5;
  for (long k = 0; k < 10000000; ++k) {
    const double k1d = u, k1u = acc(d, u);
    const double k2d = u + 0.5 * dt * k1u, k2u = acc(d + 0.5 * dt * k1d, u + 0.5 * dt * k1u);
    const double k3d = u + 0.5 * dt * k2u, k3u = acc(d + 0.5 * dt * k2d, u + 0.5 * dt * k2u);
    const double k4d = u + dt * k3u, k4u = acc(d + dt * k3d, u + dt * k3u);
    d += dt / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    u += dt / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (d < 0.0 && u < 0.0) break;
  }
  return -u / v0;
}

}  // namespace

// Test 3: normal impact with damping, e = 0.2 ... 1.0 (sphere on wall).
TEST(ChungOoi, Test3RestitutionSweep) {
  const double R = 0.01, v0 = 3.9;
  for (double e : {0.2, 0.4, 0.6, 0.8, 1.0}) {
    auto sim = glassSim(e, 0.0);
    test::addSphere(sim, R, Vec3(0, 0, R + 1e-5), Vec3(0, 0, -v0));
    sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
    sim.setTimeStep(2e-8);
    const auto r = runImpact(sim, 0, 1000000);
    const double e_sim = r.v_after.z() / v0;
    const double e_ref = referenceRestitution(e, sim.bodies().mass[0], R, sim.materials().pair(0, 0).E_star, v0);
    EXPECT_NEAR(e_sim, e_ref, 0.005 * e_ref) << "input e " << e;
    std::printf("[chung-ooi 3] input e %.2f  simulated e %.4f  reference integration %.4f  departure %+.2f %%\n", e,
                e_sim, e_ref, 100.0 * (e_sim - e) / e);
  }
}

// Test 4: oblique impact of a sphere on a wall at constant speed, gross
// sliding regime (tan(theta) > 3.5 mu (1 + e)): rigid-body impulse result.
TEST(ChungOoi, Test4ObliqueImpactGrossSliding) {
  const double R = 0.01, v = 5.0, mu = 0.35, e = 0.8;
  for (double theta_deg : {72.0, 76.0, 80.0, 85.0}) {
    const double th = theta_deg * std::numbers::pi / 180.0;
    const double vn = v * std::cos(th), vt = v * std::sin(th);
    ASSERT_GT(vt / vn, 3.5 * mu * (1 + e));
    auto sim = glassSim(e, mu);
    test::addSphere(sim, R, Vec3(0, 0, R + 1e-5), Vec3(vt, 0, -vn));
    sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
    sim.setTimeStep(2e-8);
    const auto r = runImpact(sim, 0, 1000000);
    // Rigid body with the measured normal impulse J = m (vn + vn'):
    // vt' = vt - mu (vn + vn'), w' = 5 mu (vn + vn') / (2 R) (solid sphere).
    const double dvn = vn + r.v_after.z();
    const double vt_rigid = vt - mu * dvn;
    const double w_rigid = 2.5 * mu * dvn / R;
    EXPECT_NEAR(r.v_after.x(), vt_rigid, 0.01 * vt_rigid) << theta_deg;
    EXPECT_NEAR(r.w_after.y(), w_rigid, 0.01 * w_rigid) << theta_deg;
    EXPECT_LE(r.max_ft_over_fn, mu * (1 + 1e-9));
    std::printf("[chung-ooi 4] theta %.0f deg: vt' %.5f m/s (rigid %.5f), w' %.3f rad/s (rigid %.3f)\n", theta_deg,
                r.v_after.x(), vt_rigid, r.w_after.y(), w_rigid);
  }
}
