// The per-sphere and per-body reductions of the contact results against
// independent checks: a body's force is the sum of its contacts' forces as
// collectContacts reports them (summed here, in another order), and a cloud
// of colliding clumps without gravity or walls keeps its momentum and its
// angular momentum. The second holds only if each pair's two sides get
// equal and opposite forces at one contact point and couples that cancel:
// the torque on the j side is what the i side does not check. Symplectic
// Euler keeps both exactly in exact arithmetic (x_{n+1} x p_{n+1} =
// x_n x p_n + x_n x F dt, and L += tau dt), so the tolerance is round-off.
#include "TestUtil.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

/// Seeds and plexiglass walls (test::seedTable) under `gravity` [m/s^2].
dem::Simulation seeds(double mu_r, dem::RollingModel rm, const Vec3& gravity, int threads) {
  dem::MaterialTable mt = test::seedTable(mu_r, rm);
  dem::SimulationConfig cfg;
  cfg.gravity = gravity;
  cfg.threads = threads;
  return dem::Simulation(std::move(mt), cfg);
}

/// Bent seven-sphere rods (bounding radius < 4.2 mm), `n` per side of a
/// cubic lattice with spacing `spacing` [m] centred on the origin, random
/// orientations and spins; velocity `drift` [m/s] + `inward` [1/s] x
/// (-position) + a random part of up to `spread`/2 [m/s] per component.
void addRodCloud(dem::Simulation& sim, int n, double spacing, const Vec3& drift, double inward, double spread,
                 uint64_t seed) {
  std::vector<dem::SphereSpec> parts;
  for (int k = 0; k < 7; ++k)
    parts.push_back({Vec3(-3.0e-3 + 1.0e-3 * k, 0.3e-3 * (k % 2), 0.2e-3 * (k % 3)), 1.0e-3 + 0.1e-3 * (k % 3)});
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("rod7", parts));
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  const double c = 0.5 * (n - 1) * spacing;
  for (int iz = 0; iz < n; ++iz)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        dem::BodyInit b;
        b.template_id = t;
        b.material = 0;
        b.position = Vec3(ix * spacing - c, iy * spacing - c, iz * spacing - c);
        b.velocity = drift - inward * b.position + spread * Vec3(U(gen), U(gen), U(gen));
        b.angular_velocity = 40.0 * Vec3(U(gen), U(gen), U(gen));  // [rad/s]
        b.orientation = dem::Quat(Eigen::AngleAxisd(6.0 * (U(gen) + 0.5), Vec3(U(gen), U(gen), U(gen)).normalized()));
        sim.addBody(b);
      }
}

struct Totals {
  Vec3 P = Vec3::Zero(), L = Vec3::Zero();  // [kg m/s], [kg m^2/s] about the origin
  double P_scale = 0.0, L_scale = 0.0;      // sums of the magnitudes of the terms
};

Totals totals(const dem::Simulation& sim) {
  const auto& B = sim.bodies();
  Totals s;
  for (size_t b = 0; b < B.size(); ++b) {
    const Vec3 p = B.mass[b] * B.v[b];
    const Vec3 orbit = B.x[b].cross(p);
    s.P += p;
    s.L += orbit + B.L[b];
    s.P_scale += p.norm();
    s.L_scale += orbit.norm() + B.L[b].norm();
  }
  return s;
}

}  // namespace

TEST(Reduction, BodyForcesAreTheSumsOfTheirContactForces) {
  // Rods falling into a box: sphere-sphere contacts within and between
  // bodies' neighbours, and plane-wall contacts.
  auto sim = seeds(0.0042, dem::RollingModel::Standard, Vec3(0, 0, -9.81), 2);
  // Converging and drifting down onto a floor just below the lowest rods.
  addRodCloud(sim, 4, 8.5e-3, Vec3(0, 0, -0.5), 40.0, 0.2, 3);
  const double h = 0.022;
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, 0, -0.0175), Vec3::UnitZ(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(-h, 0, 0), Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(h, 0, 0), -Vec3::UnitX(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, -h, 0), Vec3::UnitY(), 1));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3(0, h, 0), -Vec3::UnitY(), 1));
  sim.setTimeStep(4e-6);
  sim.run(2500);  // 10 ms: the rods have reached the floor and each other
  std::vector<dem::ContactRecord> contacts;
  int checked = 0, with_walls = 0;
  for (int round = 0; round < 12; ++round) {
    sim.run(250);  // the forces and contacts below are those of the last step
    sim.collectContacts(contacts);
    const auto& B = sim.bodies();
    std::vector<Vec3> sum(B.size(), Vec3::Zero());
    double scale = 0.0;  // [N] largest contact force
    bool wall = false;
    for (const auto& c : contacts) {
      const Vec3 f = c.normal_force + c.tangential_force;  // on body_a
      scale = std::max(scale, f.norm());
      sum[static_cast<size_t>(c.body_a)] += f;
      if (c.body_b >= 0) sum[static_cast<size_t>(c.body_b)] -= f;
      else wall = true;
    }
    if (contacts.empty()) continue;
    ++checked;
    with_walls += wall ? 1 : 0;
    for (size_t b = 0; b < B.size(); ++b)
      ASSERT_LE((B.force[b] - sum[b]).norm(), 1e-12 * scale) << "body " << b << ", round " << round;
  }
  EXPECT_GE(checked, 10);
  EXPECT_GE(with_walls, 8);
}

TEST(Reduction, CollidingClumpsKeepMomentumAndAngularMomentum) {
  // Without gravity and walls every force is internal. mu_r = 0 and the
  // RVD model (equal and opposite rolling couples) conserve angular
  // momentum; the standard model (each body's own spin) does not, so it is
  // not used here.
  for (const auto rm : {dem::RollingModel::None, dem::RollingModel::Rvd}) {
    auto sim = seeds(0.05, rm, Vec3::Zero(), 2);
    addRodCloud(sim, 4, 8.5e-3, Vec3::Zero(), 40.0, 0.2, 5);  // converging at up to 0.5 m/s per component
    sim.setTimeStep(4e-6);
    const Totals t0 = totals(sim);
    const double ke0 = sim.kineticEnergy();
    size_t most = 0;
    for (int k = 0; k < 40; ++k) {
      sim.run(250);
      most = std::max(most, sim.activeContactCount());
      const Totals t = totals(sim);
      ASSERT_LE((t.P - t0.P).norm(), 1e-12 * t0.P_scale) << "after " << sim.stepCount() << " steps";
      ASSERT_LE((t.L - t0.L).norm(), 1e-12 * t0.L_scale) << "after " << sim.stepCount() << " steps";
    }
    // It collided: many contacts at once, and the inelastic contacts took energy.
    EXPECT_GT(most, 10u);
    EXPECT_LT(sim.kineticEnergy(), 0.9 * ke0);
  }
}
