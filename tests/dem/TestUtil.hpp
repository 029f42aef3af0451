#pragma once
// Small builders shared by the dem tests.
#include "dem/ClumpTemplate.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Simulation.hpp"

#include <memory>

namespace seeddem::test {

using dem::Vec3;

/// Chung & Ooi (2011) glass: E = 4.8e10 Pa, nu = 0.2, rho = 2800 kg/m^3.
inline dem::Material glass() {
  dem::Material m;
  m.name = "glass";
  m.density = 2800.0;
  m.poisson_ratio = 0.2;
  m.shear_modulus = 4.8e10 / (2.0 * 1.2);
  return m;
}

inline dem::MaterialTable singleMaterial(const dem::Material& m, const dem::PairParameters& p) {
  dem::MaterialTable t;
  t.addMaterial(m);
  t.setPair(0, 0, p);
  return t;
}

inline dem::PairParameters pairParams(double e, double mu_s, double mu_r = 0.0,
                                      dem::RollingModel rm = dem::RollingModel::Standard) {
  dem::PairParameters p;
  p.restitution = e;
  p.static_friction = mu_s;
  p.rolling_friction = mu_r;
  p.rolling_model = rm;
  return p;
}

/// Seeds (material 0) at the paper's stiffness and plexiglass walls
/// (material 1); seed-seed rolling friction mu_r with model rm, the paper's
/// seed-wall pair (EPSD).
inline dem::MaterialTable seedTable(double mu_r, dem::RollingModel rm = dem::RollingModel::Standard) {
  dem::MaterialTable mt;
  mt.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  mt.addMaterial({"plexiglass", 2700.0, 2.5e10, 0.4});
  mt.setPair("seed", "seed", pairParams(0.37, 0.2, mu_r, rm));
  mt.setPair("seed", "plexiglass", pairParams(0.709, 0.459, 0.0931, dem::RollingModel::Epsd));
  return mt;
}

inline int addSphere(dem::Simulation& sim, double r, const Vec3& x, const Vec3& v = Vec3::Zero(),
                     const Vec3& w = Vec3::Zero(), int material = 0) {
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("sphere", {dem::SphereSpec{Vec3::Zero(), r}}));
  dem::BodyInit b;
  b.template_id = t;
  b.material = material;
  b.position = x;
  b.velocity = v;
  b.angular_velocity = w;
  return sim.addBody(b);
}

}  // namespace seeddem::test
