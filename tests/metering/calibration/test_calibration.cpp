// Calibration numerics against closed forms (least-squares line, its
// standard errors, inversion of a line and a parabola), input parsing, the
// calibrated parameter file, and the synthetic-recovery test: "measure" an
// angle with the simulator at a known mu_r, calibrate against it, and find
// the known value inside the reported interval.
#include "metering/calibration/Calibration.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/stats/Statistics.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>

using namespace seeddem;
using metering::MeasuredAngle;

namespace {

std::filesystem::path tempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("seeddem_cal_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// Two 40-seed spherical runs at low stiffness and a fast lift (about a
/// second each): too small a pile for an angle, enough for the machinery.
metering::CalibrationConfig tinySweep() {
  metering::CalibrationConfig c;
  c.base.shape = "spherical";
  c.base.seeds = 40;
  c.base.stiffness_scale = 0.05;
  c.base.lift_speed = 0.1;
  c.base.fill_bottom = 0.10;
  c.base.fill_top = 0.20;
  c.base.time_limit = 3.0;
  c.mu_r = {0.1, 0.3};
  c.replicates = 1;
  c.jobs = 1;
  c.base.threads = 1;
  c.measured = metering::parseMeasuredAngle("20+-1");
  return c;
}

}  // namespace

TEST(Calibration, LinearFitMatchesTheClosedFormRegression) {
  // y = 12 + 900 x + noise; closed-form slope, intercept, residual sd and
  // the standard error of the fitted mean s sqrt(1/n + (x - xbar)^2 / Sxx).
  const std::vector<double> x{0.001, 0.001, 0.003, 0.003, 0.005, 0.005, 0.007, 0.007};
  const std::vector<double> noise{0.3, -0.2, -0.4, 0.1, 0.25, -0.35, 0.05, 0.2};
  std::vector<double> y;
  for (size_t i = 0; i < x.size(); ++i) y.push_back(12.0 + 900.0 * x[i] + noise[i]);
  const double n = static_cast<double>(x.size());
  const double xb = std::accumulate(x.begin(), x.end(), 0.0) / n, yb = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - xb) * (x[i] - xb);
    sxy += (x[i] - xb) * (y[i] - yb);
    syy += (y[i] - yb) * (y[i] - yb);
  }
  const double b1 = sxy / sxx, b0 = yb - b1 * xb;
  double ssr = 0;
  for (size_t i = 0; i < x.size(); ++i) ssr += std::pow(y[i] - b0 - b1 * x[i], 2);
  const double s = std::sqrt(ssr / (n - 2));
  const auto f = metering::fitPolynomial(x, y, 1);
  EXPECT_NEAR(f.coef[0], b0, 1e-10);
  EXPECT_NEAR(f.coef[1], b1, 1e-7);
  EXPECT_NEAR(f.r2, 1.0 - ssr / syy, 1e-12);
  EXPECT_NEAR(f.residual_sd, s, 1e-12);
  EXPECT_EQ(f.dof, 6);
  for (double q : {0.0, 0.004, 0.01})
    EXPECT_NEAR(f.standardError(q), s * std::sqrt(1.0 / n + (q - xb) * (q - xb) / sxx), 1e-10) << q;
  EXPECT_NEAR(f.slope(0.004), b1, 1e-7);
  // The slope's t test: se = s / sqrt(Sxx) wherever it is asked, Student's t on n - 2 dof.
  const double se_b1 = s / std::sqrt(sxx);
  for (double q : {0.0, 0.004, 0.01}) {
    const auto st = metering::slopeTest(f, q);
    EXPECT_NEAR(st.slope, b1, 1e-7) << q;
    EXPECT_NEAR(st.se, se_b1, 1e-9 * se_b1) << q;
    ASSERT_TRUE(st.t && st.p) << q;
    EXPECT_NEAR(*st.t, b1 / se_b1, 1e-6) << q;
    EXPECT_NEAR(*st.p, metering::studentTTwoSidedP(b1 / se_b1, 6.0), 1e-12) << q;
  }

  // Inversion: mu = (theta - b0) / b1, interval theta -/+ k u with
  // u^2 = (sd / sqrt(n_m))^2 + se_fit(mu)^2 mapped through the line.
  MeasuredAngle m;
  m.mean = 15.5;
  m.sd = 0.6;
  m.n = 5;
  metering::IntervalOptions wald;
  wald.method = metering::IntervalMethod::Wald;
  wald.coverage = 2.0;
  const auto inv = metering::invertFit(f, 0.001, 0.007, m, wald);
  const double mu = (15.5 - b0) / b1;
  EXPECT_NEAR(inv.mu_r, mu, 1e-9);
  const double se_fit = s * std::sqrt(1.0 / n + (mu - xb) * (mu - xb) / sxx);  // closed form at mu
  const double u = std::sqrt(0.36 / 5 + se_fit * se_fit);
  EXPECT_NEAR(inv.angle_uncertainty, u, 1e-9);
  EXPECT_NEAR(inv.low, mu - 2.0 * u / b1, 1e-9);
  EXPECT_NEAR(inv.high, mu + 2.0 * u / b1, 1e-9);
  EXPECT_FALSE(inv.extrapolated);
  EXPECT_FALSE(inv.coverage_from_t);

  // Fieller with the same explicit k: the roots of the quadratic
  // (b0 + b1 x - m)^2 = k^2 (se_m^2 + s^2 (1/n + (x - xbar)^2 / Sxx)),
  // i.e. A x^2 + B x + C = 0 with
  //   A = b1^2 - k^2 s^2 / Sxx,
  //   B = 2 b1 (b0 - m) + 2 k^2 s^2 xbar / Sxx,
  //   C = (b0 - m)^2 - k^2 (se_m^2 + s^2 / n + s^2 xbar^2 / Sxx).
  for (double k : {2.0, 3.5}) {
    metering::IntervalOptions fieller;
    fieller.coverage = k;
    const auto fi = metering::invertFit(f, 0.001, 0.007, m, fieller);
    const double k2 = k * k, s2 = s * s, se_m2 = 0.36 / 5, d0 = b0 - 15.5;
    const double A = b1 * b1 - k2 * s2 / sxx, B = 2 * b1 * d0 + 2 * k2 * s2 * xb / sxx,
                 C = d0 * d0 - k2 * (se_m2 + s2 / n + s2 * xb * xb / sxx);
    ASSERT_GT(A, 0.0) << k;  // the slope is resolved: a bounded interval
    const double disc = std::sqrt(B * B - 4 * A * C);
    EXPECT_NEAR(fi.mu_r, mu, 1e-9);
    EXPECT_NEAR(fi.low, (-B - disc) / (2 * A), 1e-9) << k;
    EXPECT_NEAR(fi.high, (-B + disc) / (2 * A), 1e-9) << k;
    EXPECT_TRUE(fi.low_bounded && fi.high_bounded);
  }
}

TEST(Calibration, DefaultIntervalUsesTheTQuantileOfTheWelchSatterthwaiteDof) {
  // Four points on a line: 2 residual dof. With an exact measurement (sd 0)
  // u is the fit's alone, nu = 2 and k = t(0.975, 2) = 0.95 / sqrt(2 0.975 0.025) = 4.3027,
  // not the 2 that "about 95 %" would suggest.
  const std::vector<double> x{0.0, 0.0, 0.1, 0.1};
  const std::vector<double> y{24.6, 25.4, 28.5, 29.5};
  const auto f = metering::fitPolynomial(x, y, 1);
  ASSERT_EQ(f.dof, 2);
  MeasuredAngle exact;
  exact.mean = 27.0;
  metering::IntervalOptions wald;
  wald.method = metering::IntervalMethod::Wald;
  const auto a = metering::invertFit(f, 0.0, 0.1, exact, wald);
  EXPECT_NEAR(a.dof, 2.0, 1e-12);
  EXPECT_NEAR(a.coverage, 0.95 / std::sqrt(2 * 0.975 * 0.025), 1e-9);
  EXPECT_TRUE(a.coverage_from_t);
  EXPECT_NEAR(a.high - a.mu_r, a.coverage * a.angle_uncertainty / f.coef[1], 1e-9);
  // Five measured values (4 dof): nu = u^4 / (se_m^4 / 4 + se_f^4 / 2), the t quantile of that.
  const auto m = metering::parseMeasuredAngle("26.5,27.5,27.0,26.8,27.2");
  const auto b = metering::invertFit(f, 0.0, 0.1, m, wald);
  const double se_m = m.sd / std::sqrt(5.0), se_f = f.standardError(b.mu_r);
  const double nu = std::pow(se_m * se_m + se_f * se_f, 2) / (std::pow(se_m, 4) / 4 + std::pow(se_f, 4) / 2);
  EXPECT_NEAR(b.dof, nu, 1e-9);
  EXPECT_NEAR(b.coverage, metering::studentTQuantile(0.975, nu), 1e-9);
  // A 90 % level: t(0.95, nu).
  wald.level = 0.90;
  EXPECT_NEAR(metering::invertFit(f, 0.0, 0.1, m, wald).coverage, metering::studentTQuantile(0.95, nu), 1e-9);
  // An unresolved slope (k^2 s^2 / Sxx > b1^2): the Fieller set does not close on the far side.
  const auto flat = metering::fitPolynomial(x, {25.0, 27.0, 25.5, 27.7}, 1);
  const auto open = metering::invertFit(flat, 0.0, 0.1, exact);
  EXPECT_FALSE(open.high_bounded);
}

TEST(Calibration, FiellerSetOfTwoRaysIsOpenNotBoundedAtTheFirstExit) {
  // angle = mu - 5 with se_fit(mu)^2 = 0.1 (mu - 10)^2 (C00 10, C01 -1, C11 0.1)
  // on 2 dof, an exact measurement at 1: mu* = 6, k = t(0.975, 2) = 4.303.
  // (mu - 6)^2 <= k^2 0.1 (mu - 10)^2 fails only between 8.3 and 21.1: the
  // 95 % set is (-inf, 8.3] U [21.1, inf), so the right side is open, not 8.3.
  metering::PolyFit f;
  f.degree = 1;
  f.coef = {-5.0, 1.0};
  f.dof = 2;
  f.covariance = Eigen::MatrixXd(2, 2);
  f.covariance << 10.0, -1.0, -1.0, 0.1;
  MeasuredAngle m;
  m.mean = 1.0;
  const auto inv = metering::invertFit(f, 5.0, 7.0, m);
  EXPECT_NEAR(inv.mu_r, 6.0, 1e-9);
  const double k = 0.95 / std::sqrt(2 * 0.975 * 0.025), c = k * std::sqrt(0.1);
  ASSERT_NEAR(inv.coverage, k, 1e-9);
  EXPECT_FALSE(inv.high_bounded) << "reported " << inv.high << ", the gap starts at " << (6 - 10 * c) / (1 - c);
  // The left side closes at zero (mu_r >= 0) without a gap: bounded.
  EXPECT_TRUE(inv.low_bounded);
}

TEST(Calibration, NoFrictionAboveZeroIsDecidedByTheIntervalAtZero) {
  // Rising line, fit(0) = 25 +- se_f(0); measured 24.0 +- 0.5 (n = 1: known sd).
  const std::vector<double> x{0.0, 0.0, 0.1, 0.1};
  const std::vector<double> y{24.6, 25.4, 28.6, 29.4};
  const auto f = metering::fitPolynomial(x, y, 1);
  ASSERT_NEAR(f.eval(0.0), 25.0, 1e-12);
  const double se0 = f.standardError(0.0);
  // Inside the interval at zero: clipped to mu_r = 0, not "too steep".
  auto m = metering::parseMeasuredAngle("24.0+-0.5");
  const double k0 = metering::studentTQuantile(0.975, metering::welchSatterthwaite(0.5, m.dof(), se0, 2.0));
  ASSERT_LT(25.0 - k0 * std::sqrt(0.25 + se0 * se0), 24.0);  // the data's premise
  const auto inv = metering::invertFit(f, 0.0, 0.1, m);
  EXPECT_TRUE(inv.at_zero);
  EXPECT_EQ(inv.mu_r, 0.0);
  EXPECT_EQ(inv.low, 0.0);
  EXPECT_GT(inv.high, 0.0);
  // The same point estimate gap with a tight measurement and a tight fit: resolved, refused.
  const auto tight = metering::fitPolynomial(x, {24.98, 25.02, 28.98, 29.02}, 1);
  m = metering::parseMeasuredAngle("24.0+-0.05");
  ASSERT_GT(25.0 - 4.31 * std::sqrt(0.0025 + std::pow(tight.standardError(0.0), 2)), 24.0);
  try {
    metering::invertFit(tight, 0.0, 0.1, m);
    ADD_FAILURE() << "a resolved gap at mu_r = 0 was inverted";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no rolling friction >= 0"), std::string::npos) << e.what();
  }
}

TEST(Calibration, QuadraticFitAndInversionAreExactOnAParabola) {
  // angle = 20 + 200 mu - 1000 mu^2 is increasing on [0, 0.1); exact data.
  std::vector<double> x, y;
  for (double q : {0.01, 0.03, 0.05, 0.07})
    for (int r = 0; r < 2; ++r) x.push_back(q), y.push_back(20 + 200 * q - 1000 * q * q);
  const auto f = metering::fitPolynomial(x, y, 2);
  EXPECT_NEAR(f.coef[0], 20.0, 1e-9);
  EXPECT_NEAR(f.coef[1], 200.0, 1e-6);
  EXPECT_NEAR(f.coef[2], -1000.0, 1e-4);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  MeasuredAngle m;
  m.mean = 27.0;
  m.sd = 0.0;
  const auto inv = metering::invertFit(f, 0.01, 0.07, m);
  // 1000 mu^2 - 200 mu + 7 = 0, smaller root.
  EXPECT_NEAR(inv.mu_r, (200 - std::sqrt(200.0 * 200 - 4 * 1000 * 7)) / 2000, 1e-9);
  EXPECT_NEAR(inv.low, inv.mu_r, 1e-9);  // no scatter anywhere: a point
  EXPECT_NEAR(inv.high, inv.mu_r, 1e-9);
}

TEST(Calibration, SlopeTestOfAQuadraticIsTheCentredFitsLinearCoefficient) {
  // A quadratic with scatter: the slope at q and its standard error equal the
  // linear coefficient, and its standard error, of the same fit written in
  // (x - q), computed here from the normal equations directly.
  const std::vector<double> x{0.0, 0.0, 0.02, 0.02, 0.05, 0.05, 0.1, 0.1, 0.1};
  const std::vector<double> noise{0.4, -0.3, 0.2, -0.5, 0.6, -0.1, -0.2, 0.3, 0.1};
  std::vector<double> y;
  for (size_t i = 0; i < x.size(); ++i) y.push_back(25.0 + 80.0 * x[i] - 300.0 * x[i] * x[i] + noise[i]);
  const auto f = metering::fitPolynomial(x, y, 2);
  for (double q : {0.0, 0.05, 0.08}) {
    Eigen::MatrixXd X(static_cast<Eigen::Index>(x.size()), 3);
    Eigen::VectorXd Y(static_cast<Eigen::Index>(x.size()));
    for (size_t i = 0; i < x.size(); ++i) {
      const double u = x[i] - q;
      X.row(static_cast<Eigen::Index>(i)) << 1.0, u, u * u;
      Y[static_cast<Eigen::Index>(i)] = y[i];
    }
    const Eigen::MatrixXd XtXi = (X.transpose() * X).inverse();
    const Eigen::VectorXd c = XtXi * X.transpose() * Y;
    const double s2 = (Y - X * c).squaredNorm() / static_cast<double>(x.size() - 3);
    const double se = std::sqrt(s2 * XtXi(1, 1));
    const auto st = metering::slopeTest(f, q);
    EXPECT_NEAR(st.slope, c[1], 1e-6 * std::abs(c[1])) << q;
    EXPECT_NEAR(st.se, se, 1e-6 * se) << q;
    ASSERT_TRUE(st.p) << q;
    EXPECT_NEAR(*st.p, metering::studentTTwoSidedP(c[1] / se, 6.0), 1e-6) << q;
  }
  // Exact data: no scatter, nothing to test against.
  std::vector<double> yl;
  for (double v : x) yl.push_back(10.0 + 50.0 * v);
  const auto st = metering::slopeTest(metering::fitPolynomial(x, yl, 1), 0.05);
  EXPECT_NEAR(st.slope, 50.0, 1e-9);
  EXPECT_FALSE(st.p.has_value());
}

TEST(Calibration, InversionRefusesATurningFitAndCountsAGridRootOnce) {
  // 20 + 200 mu - 2000 mu^2 peaks at mu = 0.05 inside the sweep: 24 deg has two solutions.
  std::vector<double> x, y;
  for (double q : {0.01, 0.03, 0.05, 0.07, 0.09}) x.push_back(q), y.push_back(20 + 200 * q - 2000 * q * q);
  MeasuredAngle m;
  m.mean = 24.0;
  EXPECT_THROW(metering::invertFit(metering::fitPolynomial(x, y, 2), 0.01, 0.09, m), dem::InputError);
  // angle = mu exactly, target on a grid point of the root scan: one root, no error.
  metering::PolyFit line;
  line.degree = 1;
  line.coef = {0.0, 1.0};
  line.covariance = Eigen::MatrixXd::Zero(2, 2);
  m.mean = 1.0;
  const auto inv = metering::invertFit(line, 0.0, 1.0, m);
  EXPECT_DOUBLE_EQ(inv.mu_r, 1.0);
  EXPECT_TRUE(inv.low_bounded && inv.high_bounded);
}

TEST(Calibration, InversionRefusesAnAngleTheFitDoesNotReach) {
  const auto f = metering::fitPolynomial({0.0, 0.0, 1.0, 1.0}, {20.0, 20.2, 21.0, 21.2}, 1);
  MeasuredAngle m;
  m.mean = 40.0;
  EXPECT_THROW(metering::invertFit(f, 0.0, 1.0, m), dem::InputError);
  // Below the angle at mu_r = 0 of a rising fit: no mu_r >= 0, and the message says so.
  m.mean = 15.0;
  try {
    metering::invertFit(f, 0.0, 1.0, m);
    ADD_FAILURE() << "inverted below the angle at zero";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no rolling friction >= 0"), std::string::npos) << e.what();
  }
  // Beyond the sweep but within one range width: solved and flagged.
  m.mean = 21.6;
  const auto inv = metering::invertFit(f, 0.0, 1.0, m);
  EXPECT_NEAR(inv.mu_r, 1.5, 1e-9);
  EXPECT_TRUE(inv.extrapolated);
  EXPECT_THROW(metering::fitPolynomial({0.1, 0.1, 0.1}, {1, 2, 3}, 1), dem::InputError);  // one distinct x
  EXPECT_THROW(metering::fitPolynomial({0.1, 0.2}, {1, 2}, 1), dem::InputError);          // no dof
}

TEST(Calibration, ParsesMeasuredAnglesAndSweeps) {
  const auto t = metering::parseMeasuredAngle("table2:horse-tooth");
  EXPECT_EQ(t.n, 5);
  EXPECT_NEAR(t.mean, 25.34, 1e-12);  // Table 2 prints 25.3
  // Sample sd (n - 1) = sqrt(1.892 / 4); Table 2 prints 0.62, the population sd sqrt(1.892 / 5) = 0.615.
  EXPECT_NEAR(t.sd, std::sqrt(1.892 / 4.0), 1e-9);
  const auto l = metering::parseMeasuredAngle("22.0, 22.7,21.9");
  EXPECT_EQ(l.n, 3);
  EXPECT_NEAR(l.mean, 22.2, 1e-12);
  const auto p = metering::parseMeasuredAngle("23.5+-0.62/5");
  EXPECT_EQ(p.n, 5);
  EXPECT_NEAR(p.standardError(), 0.62 / std::sqrt(5.0), 1e-12);
  EXPECT_EQ(metering::parseMeasuredAngle("23.5+-0.62").n, 1);
  for (const char* bad : {"", "abc", "23.5+-x", "table2:oblate", "95", "23+-1/0", "23+-1/2.5", "1,"})
    EXPECT_THROW(metering::parseMeasuredAngle(bad), dem::InputError) << bad;
  EXPECT_EQ(metering::parseSweep("0.001,0.003,0.005"), (std::vector<double>{0.001, 0.003, 0.005}));
  const auto r = metering::parseSweep("0.01:0.07:4");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r[1], 0.03, 1e-15);
  EXPECT_NEAR(r[3], 0.07, 1e-15);
  for (const char* bad : {"0.01:0.07", "a,b", "0.01:0.07:1", "-0.1,0.2", "0.1,,0.2", "0.1,0.2,"})
    EXPECT_THROW(metering::parseSweep(bad), dem::InputError) << bad;
}

TEST(Calibration, WritesAParameterFileThatReadsBackWithTheNewValueOnly) {
  const auto d = tempDir("params");
  const auto src = std::filesystem::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml";
  const auto out = d / "cal.toml";
  metering::writeCalibratedParams(src, out, "prism", "spherical", 0.0123, "test");
  const auto a = metering::loadMaterials(src), b = metering::loadMaterials(out);
  for (int i = 0; i < a.size(); ++i)
    for (int j = i; j < a.size(); ++j) {
      if (!a.hasPair(i, j)) continue;
      const bool target = (a.material(i).name == "prism" && a.material(j).name == "spherical") ||
                          (a.material(j).name == "prism" && a.material(i).name == "spherical");
      const double mb = b.pair(b.index(a.material(i).name), b.index(a.material(j).name)).params.rolling_friction;
      EXPECT_DOUBLE_EQ(mb, target ? 0.0123 : a.pair(i, j).params.rolling_friction);
    }
  EXPECT_THROW(metering::writeCalibratedParams(src, d / "x.toml", "prism", "oblate", 0.01, ""), dem::InputError);
  std::filesystem::remove_all(d);
}

// Checkpoints in the runs folder: a calibration stopped at its wall limit
// leaves a checkpoint and no record; the same calibration again continues
// that run and gives records equal to an uninterrupted sweep's; a checkpoint
// that cannot be continued is set aside and the run made again.
TEST(Calibration, RunsStoppedAtTheWallLimitContinueFromTheirCheckpointsBitwise) {
  const auto d = tempDir("ckpt"), plain = tempDir("ckpt_plain");
  metering::CalibrationConfig c = tinySweep();
  // The reference: the same sweep without checkpoints.
  metering::CalibrationConfig ref = c;
  ref.runs_dir = plain;
  ref.checkpoint_every = 0.0;
  const auto want = metering::runCalibration(ref);
  for (const auto& e : std::filesystem::directory_iterator(plain)) EXPECT_NE(e.path().extension(), ".ckpt");

  c.runs_dir = d;
  c.checkpoint_every = 0.2;
  // [s]: a third of the first run's own wall time (scaled, so that it stops
  // part way on a fast or a slow machine alike); the second is not started.
  c.wall_limit = 0.3 * want.runs[0].wall_time_s;
  const auto stopped = metering::runCalibration(c);
  ASSERT_EQ(stopped.runs.size(), 2u);
  EXPECT_EQ(stopped.stopped, 2);
  EXPECT_TRUE(stopped.fit.coef.empty());
  EXPECT_NE(stopped.inversion_error.find("run the same command again"), std::string::npos) << stopped.inversion_error;
  for (const auto& r : stopped.runs) EXPECT_TRUE(r.stopped && !r.ok);
  EXPECT_EQ(stopped.runs[0].error.rfind("stopped at", 0), 0u) << stopped.runs[0].error;
  EXPECT_EQ(stopped.runs[1].error.rfind("not started", 0), 0u) << stopped.runs[1].error;
  EXPECT_EQ(nlohmann::json::parse(metering::calibrationJson(c, stopped))["stopped_runs"], 2);
  int checkpoints = 0, records = 0;
  for (const auto& e : std::filesystem::directory_iterator(d))
    (e.path().extension() == ".ckpt" ? checkpoints : records) += 1;
  EXPECT_EQ(checkpoints, 1);
  EXPECT_EQ(records, 0);  // a stopped run leaves no record to be reused

  c.wall_limit = 0.0;
  const auto done = metering::runCalibration(c);
  EXPECT_EQ(done.stopped, 0);
  EXPECT_TRUE(done.runs[0].resumed);
  EXPECT_FALSE(done.runs[1].resumed);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_FALSE(done.runs[k].stopped);
    EXPECT_EQ(done.runs[k].ok, want.runs[k].ok);
    EXPECT_EQ(done.runs[k].angle_deg, want.runs[k].angle_deg) << k;  // bitwise
    EXPECT_EQ(done.runs[k].pile_height_mm, want.runs[k].pile_height_mm) << k;
    EXPECT_EQ(done.runs[k].error, want.runs[k].error) << k;
  }
  for (const auto& e : std::filesystem::directory_iterator(d))
    EXPECT_NE(e.path().extension(), ".ckpt") << "a finished run removes its checkpoint";
  // The records, key by key (the seeds' radial distances to every digit, the
  // steps, the times), but for the wall time and the neighbour-list builds
  // (one forced build at the resume).
  for (const auto& e : std::filesystem::directory_iterator(plain)) {
    nlohmann::json a, b;
    std::ifstream(e.path()) >> a;
    std::ifstream(d / e.path().filename()) >> b;
    ASSERT_TRUE(a.contains("radial_distance") && a.contains("steps")) << e.path();
    for (auto* j : {&a, &b}) {
      j->erase("wall_time_s");
      j->erase("neighbor_rebuilds");
    }
    EXPECT_EQ(a, b) << e.path().filename();
  }

  // A checkpoint that cannot be continued (damaged, or of another build) is
  // set aside: the run starts again and gives the same result.
  const auto first = d / (std::string("spherical_mu0.1_seed") + std::to_string(done.runs[0].seed) + ".json");
  ASSERT_TRUE(std::filesystem::exists(first));
  std::filesystem::remove(first);
  std::ofstream(std::filesystem::path(first).replace_extension(".ckpt")) << "not a checkpoint";
  const auto again = metering::runCalibration(c);
  EXPECT_FALSE(again.runs[0].resumed);
  EXPECT_FALSE(again.runs[0].reused);
  EXPECT_TRUE(again.runs[1].reused);
  EXPECT_EQ(again.runs[0].angle_deg, want.runs[0].angle_deg);
  const auto ckpt0 = std::filesystem::path(first).replace_extension(".ckpt");
  EXPECT_FALSE(std::filesystem::exists(ckpt0));
  ASSERT_TRUE(std::filesystem::exists(ckpt0.string() + ".unusable")) << "set aside, not deleted";
  {
    std::ifstream f(ckpt0.string() + ".unusable");
    std::string text;
    std::getline(f, text);
    EXPECT_EQ(text, "not a checkpoint");
  }

  c.runs_dir.clear();
  c.wall_limit = 10.0;  // nowhere to continue from
  EXPECT_THROW(metering::runCalibration(c), dem::InputError);
  std::filesystem::remove_all(d);
  std::filesystem::remove_all(plain);
}

// Resume: a second calibration with the same settings reuses every run
// from the runs folder; a changed setting runs again. Two runs cannot carry
// a line with its errors: the result says so instead of throwing.
TEST(Calibration, ResumesFromTheRunsFolderAndReportsAMissingFit) {
  const auto d = tempDir("resume");
  metering::CalibrationConfig c = tinySweep();
  c.runs_dir = d;
  const auto a = metering::runCalibration(c);
  ASSERT_EQ(a.runs.size(), 2u);
  EXPECT_NE(a.runs[0].seed, a.runs[1].seed) << "every run its own random seed";
  for (const auto& r : a.runs) EXPECT_FALSE(r.reused);
  EXPECT_TRUE(a.fit.coef.empty());
  EXPECT_EQ(a.inversion_error.rfind("no fit", 0), 0u) << a.inversion_error;
  const auto b = metering::runCalibration(c);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(b.runs[k].reused);
    EXPECT_EQ(b.runs[k].angle_deg, a.runs[k].angle_deg);
    EXPECT_EQ(b.runs[k].error, a.runs[k].error);
  }
  // The same records as a --from calibration: mu_r read from each record's
  // rolling-friction table (the plain "mu_r" key removed, so the table must
  // be what is read), results as run; the run_key must match.
  {
    for (const auto& e : std::filesystem::directory_iterator(d)) {
      nlohmann::json j;
      std::ifstream(e.path()) >> j;
      ASSERT_TRUE(j.contains("rolling_friction")) << e.path();
      j.erase("mu_r");
      std::ofstream(e.path()) << j.dump();
    }
    metering::CalibrationConfig f = c;
    f.mu_r.clear();
    const auto runs = metering::loadCalibrationRuns(f, {d});
    ASSERT_EQ(runs.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(runs[k].mu_r, a.runs[k].mu_r);
      EXPECT_EQ(runs[k].seed, a.runs[k].seed);
      EXPECT_EQ(runs[k].error, a.runs[k].error);
      if (a.runs[k].ok) {
        EXPECT_EQ(runs[k].angle_deg, a.runs[k].angle_deg);
      }
    }
    f.base.time_limit = 2.5;  // another calibration's records: refused by their run_key
    EXPECT_THROW(metering::loadCalibrationRuns(f, {d}), dem::InputError);
  }
  c.base.lift_speed = 0.12;  // a different test: nothing may be reused
  const auto e = metering::runCalibration(c);
  for (const auto& r : e.runs) EXPECT_FALSE(r.reused);
  EXPECT_EQ(nlohmann::json::parse(metering::calibrationJson(c, e))["lift_time_step"], "fill");
  c.base.lift_speed = 0.1;
  c.base.adaptive_lift_step = true;  // the same test with the other lift step: nothing may be reused
  const auto g = metering::runCalibration(c);
  for (const auto& r : g.runs) EXPECT_FALSE(r.reused);
  EXPECT_EQ(nlohmann::json::parse(metering::calibrationJson(c, g))["lift_time_step"], "adaptive");
  // Lift-phase settings that keep the fill: each must be part of the run key.
  // The runs folder holds the default runs again first (run file names carry
  // only the pair, mu_r and seed), so a reuse would be of those.
  c.base.adaptive_lift_step = false;
  metering::runCalibration(c);
  c.base.carried_limit = 0;  // another end-of-lift rule: nothing may be reused
  for (const auto& r : metering::runCalibration(c).runs) EXPECT_FALSE(r.reused);
  c.base.carried_limit = metering::ReposeConfig{}.carried_limit;
  metering::runCalibration(c);
  c.base.lift_step_factor = 0.99;  // another lift step
  for (const auto& r : metering::runCalibration(c).runs) EXPECT_FALSE(r.reused);
  c.base.lift_step_factor = 1.0;
  c.mu_r = {0.1, 0.1};
  EXPECT_THROW(metering::runCalibration(c), dem::InputError);
  std::filesystem::remove_all(d);
}

namespace {

/// A hand-made `seeddem repose --json` record.
nlohmann::json runRecord(const std::string& shape, std::uint64_t seed, double angle) {
  return {{"shape", shape}, {"seed", seed}, {"seeds", 1000}, {"lift_speed_m_s", metering::ReposeConfig{}.lift_speed},
          {"stiffness_scale", 1.0},
          {"settled", true}, {"settle_time_s", 8.0}, {"angle_deg", angle}, {"angle_sd_deg", 1.0},
          {"pile_height_mm", 45.0}, {"wall_time_s", 1.0}};
}

void put(const std::filesystem::path& f, const nlohmann::json& j) { std::ofstream(f) << j.dump(); }

}  // namespace

TEST(Calibration, FitsRunRecordsMadeElsewhere) {
  // Records as `seeddem repose --json` writes them: mu_r from the rolling
  // friction table, from a plain "mu_r" key, or (older records) from the
  // parameter file (paper.toml: horse-tooth 0.0042). The fit must equal the
  // closed-form line through the same points.
  const auto d = tempDir("from");
  const std::vector<std::pair<double, double>> pts{{0.0042, 27.0}, {0.0042, 28.0}, {0.0042, 26.5},
                                                   {0.001, 24.0},  {0.001, 23.2},  {0.002, 25.1}};
  for (size_t k = 0; k < pts.size(); ++k) {
    auto j = runRecord("horse-tooth", k + 1, pts[k].second);
    if (k == 0) {
      // older record: no mu_r at all
    } else if (k % 2) {
      // The table is what the run used: it wins over a stale "mu_r" key,
      // and the swept pair is not the first entry.
      j["rolling_friction"] = {{{"pair", {"horse-tooth", "prism"}}, {"mu_r", 0.5}},
                               {{"pair", {"horse-tooth", "horse-tooth"}}, {"mu_r", pts[k].first}}};
      j["mu_r"] = 0.9;
    } else if (k == 4) {
      j["mu_r"] = pts[k].first * (1.0 + 1e-13);  // 0.001 as a FROM:TO:N range writes it: the same value
    } else {
      j["mu_r"] = pts[k].first;
    }
    char name[32];
    std::snprintf(name, sizeof name, "r%zu.json", k);
    put(d / name, j);
  }
  metering::CalibrationConfig c;
  c.base.shape = "horse-tooth";
  c.measured = metering::parseMeasuredAngle("25.3+-0.62/5");
  // These hand-made records carry no code_version and no scenario_digest (as
  // records made before those keys): left out by default, refused when
  // named, fitted as the default scenario only when asked for.
  try {
    metering::loadCalibrationRuns(c, {d});
    ADD_FAILURE() << "unidentified records were fitted by default";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("code_version"), std::string::npos) << e.what();
  }
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "r1.json"}), dem::InputError);
  {
    // One identified record beside them: only it is read.
    auto j = runRecord("horse-tooth", 50, 26.0);
    j["mu_r"] = 0.003;
    j["code_version"] = "test";
    j["scenario_digest"] = metering::reposeScenarioDigest(metering::calibrationRunConfig(c, 0.003, 50));
    put(d / "identified.json", j);
    metering::CalibrationConfig two = c;
    two.mu_r.clear();
    try {
      metering::loadCalibrationRuns(two, {d});  // one value: too few for a line, but it was the only one read
      ADD_FAILURE();
    } catch (const dem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("hold 1 mu_r value"), std::string::npos) << e.what();
    }
    std::filesystem::remove(d / "identified.json");
  }
  c.include_unidentified = true;
  auto runs = metering::loadCalibrationRuns(c, {d});
  ASSERT_EQ(runs.size(), pts.size());
  EXPECT_EQ(metering::sweepValues(runs), (std::vector<double>{0.001, 0.002, 0.0042}));
  for (const auto& r : runs) {
    EXPECT_TRUE(r.ok);
    EXPECT_TRUE(r.reused);
    EXPECT_EQ(r.mu_r, pts[r.seed - 1].first) << r.source;
    EXPECT_EQ(r.angle_deg, pts[r.seed - 1].second);
  }
  c.mu_r = metering::sweepValues(runs);
  const auto res = metering::fitCalibration(c, runs);
  double xb = 0, yb = 0;
  for (const auto& [x, y] : pts) xb += x / 6.0, yb += y / 6.0;
  double sxx = 0, sxy = 0;
  for (const auto& [x, y] : pts) sxx += (x - xb) * (x - xb), sxy += (x - xb) * (y - yb);
  ASSERT_EQ(res.fit.coef.size(), 2u);
  EXPECT_NEAR(res.fit.coef[1], sxy / sxx, 1e-6);
  EXPECT_NEAR(res.fit.coef[0], yb - sxy / sxx * xb, 1e-9);
  ASSERT_TRUE(res.inversion);
  EXPECT_NEAR(res.inversion->mu_r, (25.3 - res.fit.coef[0]) / res.fit.coef[1], 1e-12);
  // The rise is tested at the middle of the sweep, and the JSON carries it.
  ASSERT_TRUE(res.rise && res.rise->p);
  EXPECT_DOUBLE_EQ(res.rise->at, 0.5 * (0.001 + 0.0042));
  EXPECT_NEAR(res.rise->slope, sxy / sxx, 1e-6);
  const auto jr = nlohmann::json::parse(metering::calibrationJson(c, res))["rise"];
  EXPECT_DOUBLE_EQ(jr["at_mu_r"].get<double>(), res.rise->at);
  EXPECT_DOUBLE_EQ(jr["p_two_sided"].get<double>(), *res.rise->p);

  // --mu-r with --from keeps those values; a value without records is an error.
  c.mu_r = {0.001, 0.0042};
  EXPECT_EQ(metering::loadCalibrationRuns(c, {d}).size(), 5u);
  c.mu_r = {0.003};
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d}), dem::InputError);
  c.mu_r.clear();

  // Records that do not belong to this calibration are refused when named,
  // naming the file and key (found in a folder, another test's record is
  // skipped: checked below).
  auto refused = [&](const nlohmann::json& j, const std::string& expect) {
    const auto f = d / "bad.json";
    put(f, j);
    try {
      metering::loadCalibrationRuns(c, {d, f});
      ADD_FAILURE() << "accepted: " << j.dump();
    } catch (const dem::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("bad.json"), std::string::npos) << msg;
      EXPECT_NE(msg.find(expect), std::string::npos) << msg;
    }
    std::filesystem::remove(f);
  };
  auto other = runRecord("horse-tooth", 99, 25.0);
  other["seeds"] = 300;
  refused(other, "seeds");
  refused(runRecord("prism", 99, 25.0), "shape");
  other = runRecord("horse-tooth", 99, 25.0);
  other["lift_speed_m_s"] = 2.0 * metering::ReposeConfig{}.lift_speed;
  refused(other, "lift_speed");
  other = runRecord("horse-tooth", 2, 25.0);
  other["rolling_friction"] = {{{"pair", {"horse-tooth", "horse-tooth"}}, {"mu_r", pts[1].first}}};
  refused(other, "same run");
  other = runRecord("horse-tooth", 99, 25.0);
  other.erase("settled");
  refused(other, "settled");
  other = runRecord("horse-tooth", 99, 25.0);
  other["stiffness_scale"] = 0.1;
  refused(other, "stiffness_scale");
  other = runRecord("horse-tooth", 99, 25.0);
  other["seeds"] = "1000";
  refused(other, "seeds");
  // Another clump resolution is another model; the default written out is the same model.
  other = runRecord("horse-tooth", 99, 25.0);
  other["clump"] = {{"row_spacing", 0.4}, {"extra_rows", 1}};
  refused(other, "clump resolution");
  other["clump"] = {{"row_spacing", 0.6}, {"extra_rows", "1"}};
  refused(other, "clump");
  {
    other["clump"] = {{"row_spacing", 0.6}, {"extra_rows", 0}};
    put(d / "default_clump.json", other);
    EXPECT_EQ(metering::loadCalibrationRuns(c, {d}).size(), pts.size() + 1);
    std::filesystem::remove(d / "default_clump.json");
    metering::CalibrationConfig fine = c;
    fine.base.clump = {0.4, 1};
    EXPECT_THROW(metering::loadCalibrationRuns(fine, {d / "r1.json"}), dem::InputError);  // default-layout records
    // Records made at that resolution belong to it.
    for (int k = 0; k < 2; ++k) {
      auto rec = runRecord("horse-tooth", 50 + k, 24.0 + k);
      rec["mu_r"] = 0.001 * (k + 1);
      rec["clump"] = {{"row_spacing", 0.4}, {"extra_rows", 1}};
      put(d / ("fine" + std::to_string(k) + ".json"), rec);
    }
    const auto fine_runs = metering::loadCalibrationRuns(fine, {d / "fine0.json", d / "fine1.json"});
    EXPECT_EQ(fine_runs.size(), 2u);
    EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "fine0.json", d / "fine1.json"}), dem::InputError);
    std::filesystem::remove(d / "fine0.json");
    std::filesystem::remove(d / "fine1.json");
    // Spheroids have no rows: a spherical calibration ignores the setting.
    metering::ReposeConfig sph;
    sph.shape = "spherical";
    sph.clump = {0.4, 1};
    EXPECT_EQ(metering::effectiveClump(sph), dem::ClumpResolution{});
    sph.shape = "mix";
    sph.mix_ratio = {0.0, 1.0, 1.0};
    EXPECT_EQ(metering::effectiveClump(sph), (dem::ClumpResolution{0.4, 1}));
  }
  other = runRecord("horse-tooth", 99, 25.0);
  other["rolling_friction"] = {{"horse-tooth", 0.1}};
  refused(other, "rolling_friction");
  // Another scenario (here a slower fill) is another test; the default's digest is this one.
  {
    metering::ReposeConfig slower = c.base;
    slower.rate = 250.0;
    other = runRecord("horse-tooth", 99, 25.0);
    other["scenario_digest"] = metering::reposeScenarioDigest(slower);
    refused(other, "scenario_digest");
    other["scenario_digest"] = 5;
    refused(other, "scenario_digest");
    other = runRecord("horse-tooth", 99, 25.0);
    other["mu_r"] = 0.003;
    other["scenario_digest"] = metering::reposeScenarioDigest(c.base);
    put(d / "same_scenario.json", other);
    EXPECT_EQ(metering::loadCalibrationRuns(c, {d}).size(), pts.size() + 1);
    std::filesystem::remove(d / "same_scenario.json");
    // Records made before the key are the default scenario: not a slower fill's.
    metering::CalibrationConfig slow_fill = c;
    slow_fill.base.rate = 250.0;
    EXPECT_THROW(metering::loadCalibrationRuns(slow_fill, {d / "r1.json"}), dem::InputError);
    EXPECT_THROW(metering::loadCalibrationRuns(slow_fill, {d}), dem::InputError);  // all skipped: none left
  }
  {
    const auto f = d / "broken.json";
    std::ofstream(f) << "{\"shape\": ";
    EXPECT_THROW(metering::loadCalibrationRuns(c, {f}), dem::InputError);
    std::filesystem::remove(f);
  }
  // A summary in a folder is skipped; named on its own it is refused.
  put(d / "summary.json", nlohmann::json{{"sweep", nlohmann::json::array()}});
  EXPECT_EQ(metering::loadCalibrationRuns(c, {d}).size(), pts.size());
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "summary.json"}), dem::InputError);
  // A file named as well as found in its folder counts once.
  EXPECT_EQ(metering::loadCalibrationRuns(c, {d, d / "r1.json"}).size(), pts.size());
  std::filesystem::remove(d / "summary.json");
  // One value only: no line through it.
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "r1.json", d / "r2.json"}), dem::InputError);
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "missing.json"}), dem::InputError);
  std::filesystem::remove_all(d);
}

TEST(Calibration, FitsPairRunRecordsOnlyForTheirMixAndFixedValues) {
  // Pair calibration horse-tooth:prism from 50:50 mix records: the inter-shape
  // entry is the sweep value; the mix and the intra-shape values (paper.toml:
  // 0.0042 and 0.0032) must be this calibration's.
  const auto d = tempDir("from_pair");
  auto rec = [](std::uint64_t seed, double mu, double angle) {
    auto j = runRecord("mix", seed, angle);
    j["mix_ratio"] = {500, 500, 0};
    j["mu_r"] = 0.9;  // ignored in a pair calibration
    j["rolling_friction"] = {{{"pair", {"horse-tooth", "horse-tooth"}}, {"mu_r", 0.0042}},
                             {{"pair", {"horse-tooth", "prism"}}, {"mu_r", mu}},
                             {{"pair", {"prism", "prism"}}, {"mu_r", 0.0032}},
                             {{"pair", {"horse-tooth", "spherical"}}, {"mu_r", 0.7}}};
    return j;
  };
  put(d / "a.json", rec(1, 0.002, 24.0));
  put(d / "b.json", rec(2, 0.006, 26.0));
  metering::CalibrationConfig c;
  c.include_unidentified = true;  // hand-made records without code_version / scenario_digest
  c.pair = std::make_pair(std::string("horse-tooth"), std::string("prism"));
  c.measured = metering::parseMeasuredAngle("25+-0.5");
  const auto runs = metering::loadCalibrationRuns(c, {d});
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].mu_r, 0.002);
  EXPECT_EQ(runs[1].mu_r, 0.006);
  auto refused = [&](const nlohmann::json& j, const std::string& expect) {
    put(d / "c.json", j);
    try {
      metering::loadCalibrationRuns(c, {d, d / "c.json"});
      ADD_FAILURE() << "accepted: " << j.dump();
    } catch (const dem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
    std::filesystem::remove(d / "c.json");
  };
  auto j = rec(3, 0.004, 25.0);
  j["mix_ratio"] = {1, 2, 0};
  refused(j, "not 50:50");
  j = rec(3, 0.004, 25.0);
  j.erase("mix_ratio");
  refused(j, "mix_ratio");
  j = rec(3, 0.004, 25.0);
  j["shape"] = "horse-tooth";
  refused(j, "50:50 mix");
  j = rec(3, 0.004, 25.0);
  j["rolling_friction"][0]["mu_r"] = 0.001;  // another intra-shape value
  refused(j, "mu_r(horse-tooth, horse-tooth)");
  // With that value fixed by --mu-r-pair, the same record belongs here.
  c.base.pair_mu_r.emplace_back("horse-tooth", "horse-tooth", 0.001);
  put(d / "c.json", j);
  EXPECT_THROW(metering::loadCalibrationRuns(c, {d / "a.json", d / "b.json"}), dem::InputError);  // now these do not
  auto k = rec(4, 0.008, 27.0);
  k["rolling_friction"][0]["mu_r"] = 0.001;
  put(d / "e.json", k);
  EXPECT_EQ(metering::loadCalibrationRuns(c, {d / "c.json", d / "e.json", d / "c.json"}).size(), 2u)
      << "named twice, read once";
  std::filesystem::remove_all(d);
}

// Synthetic recovery at small scale (300 spherical seeds, reduced stiffness,
// low fill, fast lift: a test of the calibration machinery, not of the
// physics). "Measurements": three runs at mu_r = 0.22 with seeds the sweep
// does not use; the sweep 3 values x 2 replicates. The known value must lie
// inside the reported 95 % interval and the interval must be no wider than
// +-40 % of the calibrated value. SEEDDEM_TEST_REALIZATION=k shifts every
// seed; SEEDDEM_TEST_PROFILE=robust: 6 measurements, 3 replicates, the 99 %
// interval, each side within 50 % (docs/diagnosis.md, "Robustness over
// realizations").
TEST(CalibrationSlow, RecoversAKnownRollingFrictionFromSyntheticMeasurements) {
  const char* rz = std::getenv("SEEDDEM_TEST_REALIZATION");
  const std::uint64_t k = rz && *rz ? std::stoull(rz) : 0;
  const char* pf = std::getenv("SEEDDEM_TEST_PROFILE");
  const bool robust = pf && std::string(pf) == "robust";
  metering::CalibrationConfig c;
  c.base.shape = "spherical";
  c.base.seeds = 300;
  c.base.stiffness_scale = 0.01;
  c.base.fill_bottom = 0.08;
  c.base.fill_top = 0.25;
  c.base.insert_speed = 0.5;
  c.base.rate = 4000.0;
  c.base.lift_speed = 0.02;
  c.base.time_limit = 6.0;
  c.base.quiet = true;
  c.mu_r = {0.12, 0.22, 0.32};
  c.replicates = robust ? 3 : 2;
  c.first_seed = 1 + 100 * k;
  c.jobs = 2;
  c.quiet = true;
  c.interval.level = robust ? 0.99 : 0.95;
  const double truth = 0.22;
  // The synthetic measurement, made with the same machinery (one run per seed).
  std::vector<double> angles;
  for (std::uint64_t s = 101 + 100 * k; s <= (robust ? 106 : 103) + 100 * k; ++s) {
    const auto r = metering::runRepose(metering::calibrationRunConfig(c, truth, s));
    ASSERT_TRUE(r.settled && r.angle_error.empty()) << "seed " << s << ": " << r.angle_error;
    angles.push_back(r.angle.angle_deg);
  }
  std::string list;
  for (double a : angles) {
    if (!list.empty()) list += ',';
    list += std::to_string(a);
  }
  c.measured = metering::parseMeasuredAngle(list);

  const auto res = metering::runCalibration(c);
  for (const auto& r : res.runs) EXPECT_TRUE(r.ok) << "mu_r " << r.mu_r << " seed " << r.seed << ": " << r.error;
  EXPECT_TRUE(res.increasing) << "the angle should rise with mu_r";
  ASSERT_TRUE(res.inversion) << res.inversion_error;
  const auto& inv = *res.inversion;
  std::printf("synthetic: measured %.2f +- %.2f deg; fit %.2f + %.2f mu (R2 %.3f); mu_r %.4f [%.4f, %.4f]\n",
              c.measured.mean, c.measured.sd, res.fit.coef[0], res.fit.coef[1], res.fit.r2, inv.mu_r, inv.low,
              inv.high);
  EXPECT_LE(inv.low, truth);
  EXPECT_GE(inv.high, truth);
  // The default 95 % Fieller interval with the t quantile (fit 4 dof, the
  // measurement 2 dof) is asymmetric and wider than the K = 2 interval this
  // test once used (+-21 %; -27 % / +36 % measured, +47 % for another
  // realization): each side within 40 % (robust profile: 50 % at 99 %).
  const double side = robust ? 0.50 : 0.40;
  EXPECT_LE(inv.high - inv.mu_r, side * inv.mu_r);
  EXPECT_LE(inv.mu_r - inv.low, side * inv.mu_r);
  EXPECT_TRUE(inv.coverage_from_t);
  EXPECT_GT(inv.coverage, 2.0);  // few dof: the t quantile exceeds the normal rule's 2
  const auto j = nlohmann::json::parse(metering::calibrationJson(c, res));
  for (const char* k : {"mu_r", "mu_r_low", "mu_r_high", "fit", "rise", "sweep"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["sweep"].size(), 3u);
}
