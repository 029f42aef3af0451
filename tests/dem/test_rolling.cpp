// Rolling resistance: a sphere rolling on a plane (Ai et al. 2011 tests).
#include "TestUtil.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace seeddem;
using seeddem::test::Vec3;

namespace {

struct RollRun {
  std::vector<double> t, v, w;
};

RollRun rollSphere(dem::RollingModel model, double mu_r, double v0, double duration) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(test::singleMaterial(test::glass(), test::pairParams(0.5, 0.5, mu_r, model)), cfg);
  const double R = 0.005;
  // Start at the static equilibrium overlap so that there is no bounce.
  const double m = 2800.0 * 4.0 / 3.0 * M_PI * R * R * R;
  const double Es = sim.materials().pair(0, 0).E_star;
  const double d0 = std::pow(m * 9.81 / (4.0 / 3.0 * Es * std::sqrt(R)), 2.0 / 3.0);
  test::addSphere(sim, R, Vec3(0, 0, R - d0), Vec3(v0, 0, 0), Vec3(0, v0 / (R - 0.5 * d0), 0));
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 0));
  RollRun r;
  const long n = static_cast<long>(duration / sim.estimateTimeStep().recommended);
  sim.setTimeStep(duration / static_cast<double>(n));
  for (long k = 0; k < n; ++k) {
    sim.step();
    r.t.push_back(sim.time());
    r.v.push_back(sim.bodies().v[0].x());
    r.w.push_back(sim.bodies().omega[0].y());
  }
  return r;
}

/// Least-squares slope of y(t) over t in [t0, t1].
double slope(const RollRun& r, const std::vector<double>& y, double t0, double t1) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (size_t k = 0; k < r.t.size(); ++k) {
    if (r.t[k] < t0 || r.t[k] > t1) continue;
    n += 1;
    st += r.t[k];
    sy += y[k];
    stt += r.t[k] * r.t[k];
    sty += r.t[k] * y[k];
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

}  // namespace

TEST(Rolling, StandardModelDeceleratesAtFiveSeventhsMuRG) {
  const double mu_r = 0.05;
  const auto r = rollSphere(dem::RollingModel::Standard, mu_r, 0.1, 0.12);
  const double a = slope(r, r.v, 0.02, 0.12);
  const double expected = -5.0 / 7.0 * mu_r * 9.81;
  EXPECT_NEAR(a, expected, 0.01 * std::abs(expected));
  std::printf("[rolling] standard: a = %.5f m/s^2, -(5/7) mu_r g = %.5f\n", a, expected);
}

TEST(Rolling, EpsdComesToRestWithoutTheTypeAOscillation) {
  const double mu_r = 0.05, v0 = 0.02, T = 0.15;
  const auto epsd = rollSphere(dem::RollingModel::Epsd, mu_r, v0, T);
  const auto stdm = rollSphere(dem::RollingModel::Standard, mu_r, v0, T);
  // While rolling, EPSD at full mobilisation decelerates like the constant torque.
  const double a = slope(epsd, epsd.v, 0.005, 0.04);
  EXPECT_NEAR(a, -5.0 / 7.0 * mu_r * 9.81, 0.03 * 5.0 / 7.0 * mu_r * 9.81);
  // After stopping (v0 / a ~ 0.057 s), count sign reversals of omega in the last 0.05 s
  // (ignoring round-off below 1e-9 rad/s).
  auto reversals = [](const RollRun& r, double from) {
    int n = 0;
    for (size_t k = 1; k < r.t.size(); ++k)
      if (r.t[k] > from && r.w[k] * r.w[k - 1] < 0.0 && std::max(std::abs(r.w[k]), std::abs(r.w[k - 1])) > 1e-9) ++n;
    return n;
  };
  const int rev_std = reversals(stdm, T - 0.05), rev_epsd = reversals(epsd, T - 0.05);
  EXPECT_GT(rev_std, 1000) << "the constant-torque model should chatter at rest";
  EXPECT_LE(rev_epsd, 5);
  EXPECT_LT(std::abs(epsd.w.back()), 1e-4);
  EXPECT_LT(std::abs(epsd.v.back()), 1e-6);
  std::printf("[rolling] at rest: omega sign reversals in 0.05 s: standard %d, epsd %d; final |w| epsd %.2e rad/s\n",
              rev_std, rev_epsd, std::abs(epsd.w.back()));
}
