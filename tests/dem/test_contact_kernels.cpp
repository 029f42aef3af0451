// Tier (a): kernels against closed forms (docs/theory.md: Hertz–Mindlin,
// damping, rolling and time-step formulas).
#include "dem/ContactKernels.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/TimeStep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <numbers>

using namespace seeddem::dem;

namespace {

MaterialTable seedAndPlexiglass() {
  MaterialTable t;
  t.addMaterial({"seed", 1197.0, 1.37e8, 0.4});
  t.addMaterial({"plexiglass", 2700.0, 2.5e10, 0.4});
  PairParameters ss;
  ss.restitution = 0.37;
  ss.static_friction = 0.2;
  t.setPair("seed", "seed", ss);
  PairParameters sp;
  sp.restitution = 0.709;
  sp.static_friction = 0.459;
  t.setPair("seed", "plexiglass", sp);
  return t;
}

}  // namespace

TEST(Kernels, EffectiveModuliMatchDesignFormulas) {
  const MaterialTable t = seedAndPlexiglass();
  const auto& pc = t.pair(0, 1);
  const double G1 = 1.37e8, G2 = 2.5e10, nu = 0.4;
  const double E1 = 2 * G1 * (1 + nu), E2 = 2 * G2 * (1 + nu);
  EXPECT_NEAR(pc.E_star, 1.0 / ((1 - nu * nu) / E1 + (1 - nu * nu) / E2), 1e-9 * pc.E_star);
  EXPECT_NEAR(pc.G_star, 1.0 / ((2 - nu) / G1 + (2 - nu) / G2), 1e-9 * pc.G_star);
  // Symmetric table.
  EXPECT_EQ(t.pair(1, 0).E_star, pc.E_star);
  // beta(e): ln(0.709)/sqrt(ln^2 + pi^2)
  const double l = std::log(0.709);
  EXPECT_NEAR(pc.beta, l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi), 1e-15);
  EXPECT_NEAR(kernels::betaFromRestitution(0.709), pc.beta, 1e-15);
  EXPECT_EQ(kernels::betaFromRestitution(1.0), 0.0);
}

TEST(Kernels, UndefinedPairIsAClearError) {
  MaterialTable t = seedAndPlexiglass();
  t.addMaterial({"steel", 7800.0, 7.9e10, 0.3});
  try {
    (void)t.pair(t.index("steel"), t.index("seed"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("steel"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos);
  }
  EXPECT_THROW(t.index("rubber"), InputError);
}

TEST(Kernels, InvalidMaterialsAndPairsAreRejected) {
  MaterialTable t;
  EXPECT_THROW(t.addMaterial({"a", -1.0, 1e8, 0.3}), InputError);
  EXPECT_THROW(t.addMaterial({"a", 1000.0, std::nan(""), 0.3}), InputError);
  EXPECT_THROW(t.addMaterial({"a", 1000.0, 1e8, 0.5}), InputError);
  t.addMaterial({"a", 1000.0, 1e8, 0.3});
  EXPECT_THROW(t.addMaterial({"a", 1000.0, 1e8, 0.3}), InputError);
  PairParameters p;
  p.restitution = 0.0;
  EXPECT_THROW(t.setPair(0, 0, p), InputError);
  p.restitution = 0.5;
  p.static_friction = -0.1;
  EXPECT_THROW(t.setPair(0, 0, p), InputError);
  p.static_friction = 0.1;
  p.rolling_friction = std::nan("");
  EXPECT_THROW(t.setPair(0, 0, p), InputError);
}

TEST(Kernels, HertzForceStiffnessAndMindlin) {
  const double E = 1e9, R = 2e-3, d = 1e-5, G = 3e8;
  EXPECT_NEAR(kernels::hertzForce(E, R, d), 4.0 / 3.0 * E * std::sqrt(R) * std::pow(d, 1.5), 1e-12);
  // Sn is the derivative of Fn: central difference.
  const double h = 1e-10;
  const double dF = (kernels::hertzForce(E, R, d + h) - kernels::hertzForce(E, R, d - h)) / (2 * h);
  EXPECT_NEAR(kernels::hertzStiffness(E, R, d), dF, 1e-6 * dF);
  EXPECT_NEAR(kernels::mindlinStiffness(G, R, d), 8.0 * G * std::sqrt(R * d), 1e-9);
  EXPECT_NEAR(kernels::dampingCoefficient(-0.3, 100.0, 2.0), 2.0 * std::sqrt(5.0 / 6.0) * 0.3 * std::sqrt(200.0), 1e-12);
}

TEST(Kernels, CoulombLimitAndSpringRotation) {
  MaterialTable t = seedAndPlexiglass();
  const PairConstants& pc = t.pair(0, 0);
  kernels::ContactInput c{};
  c.n = Vec3::UnitZ();
  c.overlap = 1e-5;
  c.R_star = 2e-3;
  c.m_star = 1e-4;
  c.dt = 1e-6;
  c.v_rel = Vec3(1.0, 0.0, 0.0);  // fast sliding: must hit the limit
  kernels::ContactHistory h;
  kernels::ContactResult r;
  for (int k = 0; k < 10; ++k) {  // |Ft| never exceeds the limit, from the first step on
    r = kernels::evaluate(pc, c, h);
    EXPECT_LE(r.tangential_force.norm(), 0.2 * r.fn * (1 + 1e-12));
  }
  EXPECT_NEAR(r.tangential_force.norm(), 0.2 * r.fn, 1e-12 * r.fn);
  EXPECT_LT(r.tangential_force.x(), 0.0);  // opposes the sliding
  // The spring was scaled back to the Coulomb limit.
  EXPECT_NEAR(kernels::mindlinStiffness(pc.G_star, c.R_star, c.overlap) * h.shear.norm(), 0.2 * r.fn, 1e-9 * r.fn);
  // Spring history is rotated into a new tangent plane with its magnitude kept.
  kernels::ContactHistory h2;
  h2.shear = Vec3(1e-7, 0.0, 0.0);
  c.v_rel.setZero();
  c.n = Vec3(std::sin(0.1), 0.0, std::cos(0.1));
  (void)kernels::evaluate(pc, c, h2);
  EXPECT_NEAR(h2.shear.dot(c.n), 0.0, 1e-20);
  EXPECT_NEAR(h2.shear.norm(), 1e-7, 1e-18);
}

TEST(Kernels, NoAttraction) {
  MaterialTable t = seedAndPlexiglass();
  kernels::ContactInput c{};
  c.n = Vec3::UnitZ();
  c.overlap = 1e-7;
  c.R_star = 2e-3;
  c.m_star = 1e-4;
  c.dt = 1e-6;
  c.v_rel = Vec3(0.0, 0.0, 5.0);  // separating fast: damping exceeds elastic force
  kernels::ContactHistory h;
  EXPECT_EQ(kernels::evaluate(t.pair(0, 0), c, h).fn, 0.0);
}

TEST(Kernels, RollingLawsReadLeversAndInertiaOnlyWhereTheHelpersSay) {
  // Simulation fills lever_i/lever_j and I_roll only where rollingReadsLevers
  // / rollingReadsInertia say the law reads them: with the others zeroed the
  // result must be the same, bit for bit, for every law, with and without mu_r.
  MaterialTable t = seedAndPlexiglass();
  kernels::ContactInput full{};
  full.n = Vec3(0.0, 0.6, 0.8);
  full.overlap = 2e-5;
  full.v_rel = Vec3(0.01, -0.02, 0.03);
  full.R_star = 2e-3;
  full.m_star = 1e-4;
  full.dt = 1e-6;
  full.lever_i = 3e-3;
  full.lever_j = 4e-3;
  full.R_roll = 1e-3;
  full.I_roll = 1e-9;
  full.omega_i = Vec3(0.3, 2.0, -0.5);
  full.omega_j = Vec3(1.0, -0.2, 0.4);
  for (bool wall : {false, true})
    for (double mu_r : {0.0, 0.1})
      for (auto model : {RollingModel::None, RollingModel::Standard, RollingModel::Rvd, RollingModel::Epsd}) {
        PairParameters p;
        p.restitution = 0.5;
        p.static_friction = 0.5;
        p.rolling_friction = mu_r;
        p.rolling_model = model;
        t.setPair(0, 0, p);
        const PairConstants& pc = t.pair(0, 0);
        kernels::ContactInput lean = full;
        lean.j_is_wall = full.j_is_wall = wall;
        if (!kernels::rollingReadsLevers(pc.params)) lean.lever_i = lean.lever_j = 0.0;
        if (!kernels::rollingReadsInertia(pc.params)) lean.I_roll = 0.0;
        kernels::ContactHistory h1, h2;
        h1.roll = h2.roll = Vec3(1e-9, 0.0, -2e-9);
        const auto a = kernels::evaluate(pc, full, h1), b = kernels::evaluate(pc, lean, h2);
        const auto same = [](const Vec3& x, const Vec3& y) { return x == y; };
        EXPECT_TRUE(a.fn == b.fn && same(a.normal_force, b.normal_force) &&
                    same(a.tangential_force, b.tangential_force) && same(a.roll_torque_i, b.roll_torque_i) &&
                    same(a.roll_torque_j, b.roll_torque_j) && same(h1.shear, h2.shear) && same(h1.roll, h2.roll))
            << "model " << static_cast<int>(model) << ", mu_r " << mu_r << ", wall " << wall;
        // And the helpers are not vacuous: where they say "reads", zeroing changes the torque.
        if (kernels::rollingReadsLevers(pc.params) && model == RollingModel::Standard) {
          kernels::ContactInput zeroed = full;
          zeroed.lever_i = 0.0;
          kernels::ContactHistory h3;
          EXPECT_NE(kernels::evaluate(pc, zeroed, h3).roll_torque_i, a.roll_torque_i);
        }
        if (kernels::rollingReadsInertia(pc.params)) {
          kernels::ContactInput zeroed = full;
          zeroed.I_roll = 0.0;
          kernels::ContactHistory h3;
          h3.roll = Vec3(1e-9, 0.0, -2e-9);
          EXPECT_NE(kernels::evaluate(pc, zeroed, h3).roll_torque_i, a.roll_torque_i);
        }
      }
}

TEST(Kernels, RollingModels) {
  MaterialTable t = seedAndPlexiglass();
  PairParameters p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = 0.1;
  kernels::ContactInput c{};
  c.n = Vec3::UnitZ();
  c.overlap = 1e-5;
  c.R_star = 2e-3;
  c.m_star = 1e-4;
  c.dt = 1e-6;
  c.lever_i = 3e-3;
  c.lever_j = 4e-3;
  c.R_roll = 1e-3;
  c.I_roll = 1e-9;
  c.omega_i = Vec3(0.0, 2.0, 0.0);
  c.omega_j = Vec3(1.0, 0.0, 0.0);
  for (auto model : {RollingModel::Standard, RollingModel::Rvd, RollingModel::Epsd}) {
    p.rolling_model = model;
    t.setPair(0, 0, p);
    kernels::ContactHistory h;
    const auto r = kernels::evaluate(t.pair(0, 0), c, h);
    if (model == RollingModel::Standard) {
      // Each body: -mu_r Fn R_i w_i/|w_i| with its own omega and lever arm.
      EXPECT_NEAR(r.roll_torque_i.y(), -0.1 * r.fn * 3e-3, 1e-12 * r.fn);
      EXPECT_NEAR(r.roll_torque_j.x(), -0.1 * r.fn * 4e-3, 1e-12 * r.fn);
    } else if (model == RollingModel::Rvd) {
      const Vec3 w = (c.omega_i - c.omega_j).normalized();
      EXPECT_NEAR((r.roll_torque_i + 0.1 * r.fn * 1e-3 * w).norm(), 0.0, 1e-12 * r.fn);
      EXPECT_NEAR((r.roll_torque_i + r.roll_torque_j).norm(), 0.0, 1e-15);
    } else {
      // First step: spring torque -k_r w dt, plus damping -eta_r 2 sqrt(I_r k_r) w (below the limit).
      const Vec3 w = c.omega_i - c.omega_j;  // already perpendicular to n
      const double kr = 2.25 * kernels::hertzStiffness(t.pair(0, 0).E_star, c.R_star, c.overlap) * 0.01 * 1e-6;
      EXPECT_NEAR((h.roll + kr * w * c.dt).norm(), 0.0, 1e-12 * kr * c.dt);
      const Vec3 expected = h.roll - 0.3 * 2.0 * std::sqrt(c.I_roll * kr) * w;
      EXPECT_NEAR((r.roll_torque_i - expected).norm(), 0.0, 1e-12 * expected.norm());
      EXPECT_LT(h.roll.norm(), 0.1 * 1e-3 * r.fn);
    }
  }
}

TEST(TimeStep, RayleighAndHertzClosedForms) {
  // Seed values of the paper: r = 4.4 mm, rho = 1197, G = 1.37e8, nu = 0.4.
  const double dtR = rayleighTimeStep(4.4e-3, 1197.0, 1.37e8, 0.4);
  EXPECT_NEAR(dtR, std::numbers::pi * 4.4e-3 * std::sqrt(1197.0 / 1.37e8) / (0.1631 * 0.4 + 0.8766), 1e-15);
  // Hertz time equals 2 * integral of d(delta)/v(delta) for an elastic impact.
  const double m = 1e-3, R = 2e-3, E = 1e8, v = 1.0;
  const double k = 4.0 / 3.0 * E * std::sqrt(R);
  const double dmax = std::pow(15.0 * m * v * v / (16.0 * E * std::sqrt(R)), 0.4);
  // integral_0^1 dx / sqrt(1 - x^2.5) = B(0.4, 0.5) / 2.5
  const double I = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9) / 2.5;
  (void)k;
  EXPECT_NEAR(hertzContactTime(m, R, E, v), 2.0 * I * dmax / v, 2e-3 * hertzContactTime(m, R, E, v));
}

// The fast kernel (the one the simulation calls) against the reference
// composition of slots: random contacts over every regime (approach and
// separation, sticking and sliding, a spring history out of the tangent
// plane, cohesion on and off, each rolling model, walls), every output and
// the updated history within 1e-12 of the result's scale.
TEST(Kernels, FastKernelEqualsTheReferenceComposition) {
  MaterialTable t = seedAndPlexiglass();
  std::mt19937_64 g(20261220);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&] {
    Vec3 v(u(g), u(g), u(g));
    return Vec3(v / v.norm());
  };
  const RollingModel models[] = {RollingModel::None, RollingModel::Standard, RollingModel::Rvd, RollingModel::Epsd};
  int sliding = 0, sticking = 0, clamped = 0;
  for (int k = 0; k < 4000; ++k) {
    PairParameters p;
    p.restitution = 0.2 + 0.75 * (0.5 + 0.5 * u(g));
    p.static_friction = k % 7 == 0 ? 0.0 : 0.6 * (0.5 + 0.5 * u(g));
    p.rolling_friction = k % 5 == 0 ? 0.0 : 0.05 * (0.5 + 0.5 * u(g));
    p.rolling_model = models[k % 4];
    p.rolling_damping = 0.3;
    p.cohesion_energy_density = k % 3 == 0 ? 2e4 * (0.5 + 0.5 * u(g)) : 0.0;
    t.setPair("seed", "plexiglass", p);
    const PairConstants& pc = t.pair(0, 1);
    kernels::ContactInput c{};
    c.n = unit();
    c.overlap = std::pow(10.0, -7.0 + 3.0 * (0.5 + 0.5 * u(g)));  // 1e-7 .. 1e-4 m
    c.R_star = 1e-3 + 4e-3 * (0.5 + 0.5 * u(g));
    c.m_star = 1e-5 + 1e-3 * (0.5 + 0.5 * u(g));
    c.v_rel = Vec3(u(g), u(g), u(g)) * std::pow(10.0, -3.0 + 3.0 * (0.5 + 0.5 * u(g)));
    c.lever_i = 2e-3 * (1.0 + u(g) * 0.5);
    c.lever_j = 2e-3 * (1.0 + u(g) * 0.5);
    c.omega_i = Vec3(u(g), u(g), u(g)) * 50.0;
    c.omega_j = Vec3(u(g), u(g), u(g)) * 50.0;
    c.R_roll = c.R_star;
    c.I_roll = 1e-9;
    c.j_is_wall = k % 2 == 0;
    c.dt = 1e-6 * (1.0 + 4.0 * (0.5 + 0.5 * u(g)));
    kernels::ContactHistory h0;
    if (k % 4 != 0) {  // an old spring, partly out of the new tangent plane
      h0.shear = Vec3(u(g), u(g), u(g)) * c.overlap * 0.5;
      h0.roll = Vec3(u(g), u(g), u(g)) * 1e-6;
    }
    kernels::ContactHistory ha = h0, hb = h0;
    const auto ra = kernels::evaluate(pc, c, ha);
    const auto rb = kernels::evaluateFast(pc, c, hb);
    const double F = std::max({ra.fn, ra.fn_cohesion, ra.tangential_force.norm(), 1e-300});
    EXPECT_NEAR(rb.fn, ra.fn, 1e-12 * F) << k;
    EXPECT_NEAR(rb.fn_cohesion, ra.fn_cohesion, 1e-12 * F) << k;
    EXPECT_LE((rb.normal_force - ra.normal_force).norm(), 1e-12 * F) << k;
    EXPECT_LE((rb.tangential_force - ra.tangential_force).norm(), 1e-12 * F) << k;
    const double T = std::max({ra.roll_torque_i.norm(), ra.roll_torque_j.norm(), 1e-300});
    EXPECT_LE((rb.roll_torque_i - ra.roll_torque_i).norm(), 1e-12 * T) << k;
    EXPECT_LE((rb.roll_torque_j - ra.roll_torque_j).norm(), 1e-12 * T) << k;
    const double S = std::max(ha.shear.norm(), 1e-300);
    EXPECT_LE((hb.shear - ha.shear).norm(), 1e-12 * S) << k;
    EXPECT_LE((hb.roll - ha.roll).norm(), 1e-12 * std::max(ha.roll.norm(), 1e-300)) << k;
    if (ra.fn == 0.0) ++clamped;
    else if (ra.tangential_force.norm() >= p.static_friction * ra.fn * (1 - 1e-9)) ++sliding;
    else ++sticking;
  }
  // Every regime was visited.
  EXPECT_GT(sliding, 100);
  EXPECT_GT(sticking, 100);
  EXPECT_GT(clamped, 10);
}
