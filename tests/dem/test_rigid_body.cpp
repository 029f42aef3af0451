// Tier (d): the integrator against its own discrete update and against an
// independent high-accuracy integration of Euler's equations.
#include "TestUtil.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace seeddem;
using seeddem::test::Vec3;

TEST(Integrator, FreeFallFollowsSymplecticEuler) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  cfg.gravity = Vec3(0.3, -0.2, -9.81);
  dem::Simulation sim(test::singleMaterial(test::glass(), test::pairParams(0.5, 0.3)), cfg);
  test::addSphere(sim, 1e-3, Vec3(0, 0, 1), Vec3(0.5, 0, 2.0));
  const double dt = 1e-4;
  sim.setTimeStep(dt);
  Vec3 x(0, 0, 1), v(0.5, 0, 2.0);
  for (int k = 0; k < 1000; ++k) {
    sim.step();
    v += cfg.gravity * dt;  // the scheme's own discrete update
    x += v * dt;
  }
  EXPECT_NEAR((sim.bodies().x[0] - x).norm(), 0.0, 1e-12);
  EXPECT_NEAR((sim.bodies().v[0] - v).norm(), 0.0, 1e-12);
  EXPECT_NEAR(sim.time(), 1000 * dt, 1e-12);
}

namespace {

/// Reference: Euler's equations in the body frame and quaternion kinematics,
/// classical RK4 at a small step.
dem::Quat referenceRotation(const Vec3& I, Vec3 w_body, dem::Quat q, double T, long n) {
  const double h = T / static_cast<double>(n);
  auto dw = [&](const Vec3& w) {
    return Vec3(((I.y() - I.z()) * w.y() * w.z()) / I.x(), ((I.z() - I.x()) * w.z() * w.x()) / I.y(),
                ((I.x() - I.y()) * w.x() * w.y()) / I.z());
  };
  auto dq = [](const dem::Quat& q, const Vec3& w) {  // q' = 1/2 q (0, w_body)
    dem::Quat p = q * dem::Quat(0, w.x(), w.y(), w.z());
    return Eigen::Vector4d(0.5 * p.w(), 0.5 * p.x(), 0.5 * p.y(), 0.5 * p.z());
  };
  auto toQ = [](const Eigen::Vector4d& v) { return dem::Quat(v[0], v[1], v[2], v[3]); };
  auto toV = [](const dem::Quat& q) { return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()); };
  for (long k = 0; k < n; ++k) {
    const Vec3 k1w = dw(w_body);
    const Eigen::Vector4d k1q = dq(q, w_body);
    const Vec3 w2 = w_body + 0.5 * h * k1w;
    const dem::Quat q2 = toQ(toV(q) + 0.5 * h * k1q);
    const Vec3 k2w = dw(w2);
    const Eigen::Vector4d k2q = dq(q2, w2);
    const Vec3 w3 = w_body + 0.5 * h * k2w;
    const dem::Quat q3 = toQ(toV(q) + 0.5 * h * k2q);
    const Vec3 k3w = dw(w3);
    const Eigen::Vector4d k3q = dq(q3, w3);
    const Vec3 w4 = w_body + h * k3w;
    const dem::Quat q4 = toQ(toV(q) + h * k3q);
    const Vec3 k4w = dw(w4);
    const Eigen::Vector4d k4q = dq(q4, w4);
    w_body += h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
    q = toQ(toV(q) + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)).normalized();
  }
  return q;
}

}  // namespace

TEST(Integrator, TorqueFreeAsymmetricClumpConservesLAndEnergy) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  cfg.gravity = Vec3::Zero();
  dem::Simulation sim(test::singleMaterial(test::glass(), test::pairParams(0.5, 0.3)), cfg);
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres(
      "asym", {{Vec3(0, 0, 0), 1e-3}, {Vec3(2e-3, 0, 0), 0.8e-3}, {Vec3(0, 1.5e-3, 0.5e-3), 0.6e-3}}));
  const Vec3 I = sim.clumpTemplate(t).unit_inertia;
  ASSERT_GT((I.maxCoeff() - I.minCoeff()) / I.maxCoeff(), 0.1) << "clump must be asymmetric";
  dem::BodyInit b;
  b.template_id = t;
  b.material = 0;
  b.orientation = dem::Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  b.angular_velocity = Vec3(3.0, 20.0, 1.5);
  sim.addBody(b);
  const double dt = 1e-5;
  sim.setTimeStep(dt);
  const Vec3 L0 = sim.bodies().L[0];
  const double E0 = sim.kineticEnergy();
  const dem::Quat q0 = sim.bodies().q[0];
  const Vec3 w_body0 = q0.toRotationMatrix().transpose() * b.angular_velocity;
  double max_dE = 0.0;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    if (k % 100 == 0) max_dE = std::max(max_dE, std::abs(sim.kineticEnergy() - E0) / E0);
  }
  EXPECT_LE((sim.bodies().L[0] - L0).norm() / L0.norm(), 1e-6);
  EXPECT_LE(max_dE, 1e-4);
  EXPECT_LE(std::abs(sim.kineticEnergy() - E0) / E0, 1e-4);
  // The motion itself: orientation after 1 s against RK4 of Euler's equations.
  const dem::Quat qref = referenceRotation(sim.bodies().inertia[0], w_body0, q0, 100000 * dt, 400000);
  EXPECT_LT(sim.bodies().q[0].angularDistance(qref), 1e-3);
  std::printf("[rigid] max |dE|/E %.2e, |dL|/L %.2e, orientation error vs RK4 %.2e rad\n", max_dE,
              (sim.bodies().L[0] - L0).norm() / L0.norm(), sim.bodies().q[0].angularDistance(qref));
}
