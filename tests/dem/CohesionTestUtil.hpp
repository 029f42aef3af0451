// Helpers of the linear-cohesion tests (tests/dem/test_cohesion.cpp and
// tests/geometry/test_cohesion_mesh.cpp): the seed-on-plexiglass material
// table, the cohesive rest overlap by bisection, and a one-sphere settle run.
#pragma once

#include "TestUtil.hpp"
#include "dem/Simulation.hpp"
#include "dem/Wall.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

namespace seeddem::test::cohesion {

inline constexpr double kPi = std::numbers::pi;

/// Corn seed on plexiglass (the paper's Table 3, docs/paper.md) with cohesion k [J/m^3].
inline dem::MaterialTable seedOnPlexiglass(double k, double e = 0.3) {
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
inline double cohesiveRestOverlap(double E_star, double R_star, double k, double weight) {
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
inline Rest settleOn(std::unique_ptr<dem::Wall> wall, double k, double R, const Vec3& x0, double T) {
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


}  // namespace seeddem::test::cohesion
