// Diagnosis (metering/diagnosis): the parameter registry, the measured-data
// file, and at small scale the hidden-effect tests of issue 21: data
// synthesized with an effect the test draws, from which `diagnose` must name
// the effect with the hidden value inside its interval; a null control; an
// effect outside the catalogue; two candidates the observables cannot tell
// apart, separated by the observable the tool recommends.
//
// The small scale (tests/data/diagnosis/small_piles.toml: 150 spheres at 1 %
// stiffness, 2-5 s a run) tests the machinery, not the physics. Replicates
// are fixed before running, the robust design (since 2026-12-25): 8 "lab"
// measurements, 6 runs per model point, decisions at alpha = 0.001, 99 %
// intervals, regressed verification slopes, the outside-the-catalogue
// offset 30 mm, the tie's separation 2 se. The method's error rates under
// this design are measured over 100-200 realizations of a known response
// in the fast tier (test_diagnosis_method.cpp); here each test is one draw
// of the real piles.
//
// SEEDDEM_TEST_REALIZATION=k (default 0) shifts every seed the tests use
// (the synthetic lab's, the runs', the hidden values' draws);
// SEEDDEM_TEST_PROFILE=suite runs the design before 2026-12-25 (6 lab
// values, 4 runs, alpha = 0.05, 95 %, secant slopes, offset 20 mm, tie
// separation 3 se), whose power the known-response tests found too low
// (docs/diagnosis.md, "The method on a known response").
#include "dem/Types.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/diagnosis/Diagnose.hpp"
#include "dem/ContactModel.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <sstream>
#include <tuple>

using namespace seeddem;
using namespace seeddem::metering::diagnosis;

namespace {

const std::filesystem::path kData = std::filesystem::path(SEEDDEM_TEST_DATA) / "diagnosis";

std::filesystem::path tempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("seeddem_diag_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::filesystem::path write(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
  return file;
}

void expectThrowContains(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one containing '" << part << "'";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

/// The robust design, unless SEEDDEM_TEST_PROFILE=suite (the design before 2026-12-25).
bool robust() {
  const char* v = std::getenv("SEEDDEM_TEST_PROFILE");
  return !(v && std::string(v) == "suite");
}
const int kLab = robust() ? 8 : 6;             // synthetic measurements per observable
const int kRuns = robust() ? 6 : 4;            // runs per model point
const double kAlpha = robust() ? 0.001 : 0.05;  // the diagnosis's family-wise level
const double kLevel = robust() ? 0.99 : 0.95;   // the confidence of its intervals

/// The realization (SEEDDEM_TEST_REALIZATION, default 0): every seed below is shifted by it.
std::uint64_t realization() {
  const char* v = std::getenv("SEEDDEM_TEST_REALIZATION");
  return v && *v ? std::stoull(v) : 0;
}

/// Measured data synthesized from `templ` with `effects`, written to dir.
MeasuredData synth(const std::filesystem::path& templ, const std::vector<std::pair<std::string, std::string>>& effects,
                   const std::filesystem::path& dir, std::uint64_t seed = 7, int lab = kLab) {
  SynthesizeOptions so;
  so.effects = effects;
  so.replicates = lab;
  so.seed = seed + 10 * realization();
  so.runs.runs_dir = dir / "runs";
  so.runs.jobs = 1;
  so.runs.quiet = true;
  const auto file = write(dir / "measured.toml", synthesize(loadMeasuredData(templ), so));
  return loadMeasuredData(file);
}

DiagnoseOptions options(const std::filesystem::path& dir, std::vector<std::string> candidates) {
  DiagnoseOptions o;
  o.candidates = std::move(candidates);
  o.replicates = kRuns;
  o.first_seed = 1 + 100 * realization();
  o.alpha = kAlpha;
  o.level = kLevel;
  o.regressed_slope = robust();
  o.runs.runs_dir = dir / "runs";
  o.runs.jobs = 1;
  o.runs.quiet = true;
  return o;
}

/// Uniform draw in [lo, hi] from a fixed test seed (the suite is reproducible).
double draw(std::uint64_t seed, double lo, double hi) {
  std::mt19937_64 g(seed + 7919 * realization());
  return lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(g);
}

const char* kRolling = "seed_seed_rolling(spherical)";

}  // namespace

// ---------------------------------------------------------------- registry and file (fast)

TEST(DiagnosisModel, ParametersAreAddressedByNameWithSeedAndWallGroups) {
  Model m = loadModel(std::filesystem::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml");
  const auto ss = parseParameter("pair(seed,seed).static_friction");
  EXPECT_EQ(addressedPairs(m, ss).size(), 6u);  // 3 intra + 3 inter-shape pairs
  EXPECT_DOUBLE_EQ(value(m, ss), 0.2);
  const auto sw = parseParameter(" pair( seed , wall ).static_friction ");
  EXPECT_EQ(sw.text, "pair(seed,wall).static_friction");
  EXPECT_EQ(addressedPairs(m, sw).size(), 3u);
  EXPECT_DOUBLE_EQ(value(m, sw), 0.459);
  apply(m, sw, 0.6);
  EXPECT_DOUBLE_EQ(value(m, sw), 0.6);
  EXPECT_DOUBLE_EQ(value(m, ss), 0.2) << "seed-seed pairs untouched";
  // Per-pair rolling friction differs across the seed pairs: reading the group is refused.
  expectThrowContains([&] { (void)value(m, parseParameter("pair(seed,seed).rolling_friction")); },
                      "different values");
  EXPECT_DOUBLE_EQ(value(m, parseParameter("pair(prism,prism).rolling_friction")), 0.0032);
  EXPECT_DOUBLE_EQ(value(m, parseParameter("pair(prism,horse-tooth).rolling_friction")), 0.0092);
  // Material values; the discrete rolling model; the seed scales.
  const auto g = parseParameter("material(seed).shear_modulus");
  EXPECT_DOUBLE_EQ(value(m, g), 1.37e8);
  const auto rm = parseParameter("pair(seed,seed).rolling_model");
  EXPECT_TRUE(rm.discrete());
  EXPECT_EQ(choice(m, rm), "standard");
  apply(m, rm, "rvd");
  EXPECT_EQ(choice(m, rm), "rvd");
  expectThrowContains([&] { apply(m, rm, "sticky"); }, "unknown rolling model");
  const auto t = parseParameter("seeds.thickness_scale(horse-tooth)");
  apply(m, t, 1.2);
  EXPECT_DOUBLE_EQ(m.seed_scale.thickness[0], 1.2);
  expectThrowContains([&] { apply(m, parseParameter("seeds.size_scale"), 3.0); }, "[0.5, 2]");
  // The changed model is a parameter file the runs load, with the values set.
  const std::string text = paramsText(m);
  const auto mt = metering::parseMaterials(text, "changed");
  EXPECT_DOUBLE_EQ(mt.pair(mt.index("prism"), mt.index("plexiglass")).params.static_friction, 0.6);
  EXPECT_EQ(mt.pair(mt.index("prism"), mt.index("prism")).params.rolling_model, dem::RollingModel::Rvd);
  // Bad names say what is accepted.
  expectThrowContains([] { (void)parseParameter("pair(seed,seed).stickiness"); }, "unknown pair key");
  expectThrowContains([] { (void)parseParameter("friction"); }, "not a parameter name");
  expectThrowContains([&] { (void)addressedPairs(m, parseParameter("pair(steel,seed).restitution")); },
                      "no [[pairs]] entry");
}

// The slope a verified candidate's interval is built on (pairedSlope):
// exact data, an independent least-squares fit with one column per seed,
// and the paired secant it reduces to with two points.
TEST(DiagnosisStats, PairedSlopeAgainstClosedFormsAndAnIndependentFit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // y = a_r + 2.5 x exactly: slope 2.5, no residual, dof = 12 values - 4 seeds - 1.
  const std::vector<double> x{0.1, 0.2, 0.35};
  const std::vector<double> a{1.0, 5.0, -2.0, 3.0};
  std::vector<std::vector<double>> y(3, std::vector<double>(4));
  for (size_t k = 0; k < 3; ++k)
    for (size_t r = 0; r < 4; ++r) y[k][r] = a[r] + 2.5 * x[k];
  auto e = pairedSlope(x, y);
  EXPECT_NEAR(e.slope, 2.5, 1e-12);
  EXPECT_NEAR(e.se, 0.0, 1e-6);
  EXPECT_EQ(e.dof, 7);
  // Noisy, with one value missing: against Eigen's least squares on [x | one column per seed].
  std::mt19937_64 g(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (auto& row : y)
    for (double& v : row) v += noise(g);
  y[1][2] = nan;
  const auto n = pairedSlope(x, y);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(11, 5);
  Eigen::VectorXd b(11);
  int row = 0;
  for (size_t k = 0; k < 3; ++k)
    for (size_t r = 0; r < 4; ++r) {
      if (std::isnan(y[k][r])) continue;
      A(row, 0) = x[k];
      A(row, 1 + static_cast<int>(r)) = 1.0;
      b(row++) = y[k][r];
    }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  const double rss = (A * c - b).squaredNorm();
  const double var = rss / (11 - 5) * (A.transpose() * A).inverse()(0, 0);
  EXPECT_NEAR(n.slope, c(0), 1e-10);
  EXPECT_NEAR(n.se, std::sqrt(var), 1e-10);
  EXPECT_EQ(n.dof, 6);
  // Two points: the paired secant (mean and sd of the per-seed differences over h).
  const std::vector<double> x2{0.2, 0.3};
  const std::vector<std::vector<double>> y2{{1.0, 2.0, 4.0}, {1.5, 2.2, 5.0}};
  const auto s2 = pairedSlope(x2, y2);
  const double d[3] = {0.5, 0.2, 1.0}, md = (0.5 + 0.2 + 1.0) / 3;
  double ss = 0;
  for (double v : d) ss += (v - md) * (v - md);
  EXPECT_NEAR(s2.slope, md / 0.1, 1e-12);
  EXPECT_NEAR(s2.se, std::sqrt(ss / 2) / std::sqrt(3.0) / 0.1, 1e-12);
  EXPECT_EQ(s2.dof, 2);
  // Not resolved: one seed, or no spread in x.
  EXPECT_EQ(pairedSlope({0.2, 0.3}, {{1.0}, {2.0}}).dof, 0);
  EXPECT_EQ(pairedSlope({0.2, 0.2}, {{1.0, 2.0}, {2.0, 3.0}}).dof, 0);
}

// The slope at a point of a curving response (pairedSlopeAt): exact on a
// quadratic with one intercept per seed (where the straight line's slope is
// biased by the curvature), against Eigen's least squares on
// [u | u^2 | one column per seed] with noise and a missing value, and the
// straight line with only two distinct x.
TEST(DiagnosisStats, PairedSlopeAtAPointAgainstAQuadraticAndAnIndependentFit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x{0.15, 0.225, 0.3, 0.375};
  const std::vector<double> a{1.0, 5.0, -2.0};
  const double x0 = 0.3;  // y = a_r + 2 (x - x0) - 40 (x - x0)^2: slope 2 at x0
  std::vector<std::vector<double>> y(4, std::vector<double>(3));
  for (size_t k = 0; k < 4; ++k)
    for (size_t r = 0; r < 3; ++r) y[k][r] = a[r] + 2.0 * (x[k] - x0) - 40.0 * (x[k] - x0) * (x[k] - x0);
  const auto e = pairedSlopeAt(x, y, x0);
  EXPECT_NEAR(e.slope, 2.0, 1e-9);
  EXPECT_NEAR(e.se, 0.0, 1e-5);
  EXPECT_EQ(e.dof, 12 - 3 - 2);
  EXPECT_GT(std::fabs(pairedSlope(x, y).slope - 2.0), 1.0);  // the line over the same points is far off
  std::mt19937_64 g(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (auto& row : y)
    for (double& v : row) v += noise(g);
  y[0][1] = nan;
  const auto n = pairedSlopeAt(x, y, x0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(11, 5);
  Eigen::VectorXd b(11);
  int row = 0;
  for (size_t k = 0; k < 4; ++k)
    for (size_t r = 0; r < 3; ++r) {
      if (std::isnan(y[k][r])) continue;
      A(row, 0) = x[k] - x0;
      A(row, 1) = (x[k] - x0) * (x[k] - x0);
      A(row, 2 + static_cast<int>(r)) = 1.0;
      b(row++) = y[k][r];
    }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  const double rss = (A * c - b).squaredNorm();
  EXPECT_NEAR(n.slope, c(0), 1e-9);
  EXPECT_NEAR(n.se, std::sqrt(rss / (11 - 5) * (A.transpose() * A).inverse()(0, 0)), 1e-9);
  EXPECT_EQ(n.dof, 6);
  // Two distinct x: the straight line (pairedSlope) itself.
  const std::vector<double> x2{0.2, 0.3, 0.3};
  const std::vector<std::vector<double>> y2{{1.0, 2.0}, {1.5, 2.2}, {1.6, 2.1}};
  EXPECT_EQ(pairedSlopeAt(x2, y2, 0.3).slope, pairedSlope(x2, y2).slope);
}

TEST(DiagnosisModel, TheCatalogueHoldsTheCandidatesOfTheIssue) {
  const Model m = loadModel(std::filesystem::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml");
  const auto c = catalogue(m);
  for (const char* n : {"seed_seed_friction", "seed_wall_friction", "seed_seed_rolling(horse-tooth)",
                        "seed_seed_rolling(horse-tooth,prism)", "seed_wall_rolling", "seed_seed_restitution",
                        "size_scale", "thickness_scale(horse-tooth)", "lift_speed", "angle_band", "rolling_model",
                        "seed_seed_cohesion"}) {
    bool found = false;
    for (const auto& x : c) found = found || x.name == n;
    EXPECT_TRUE(found) << n;
  }
  for (const auto& x : c) {
    EXPECT_NO_THROW((void)parseParameter(x.parameter)) << x.name;
    EXPECT_FALSE(x.effect.empty()) << x.name;
    if (!x.discrete) {
      EXPECT_LT(x.lo, x.hi) << x.name;
      EXPECT_GT(x.step, 0.0) << x.name;
    } else {
      EXPECT_GE(x.choices.size(), 2u) << x.name;
    }
  }
}

TEST(DiagnosisData, MeasuredFileErrorsNameFileLineAndKey) {
  const auto d = tempDir("file");
  const std::string head = "[model]\nparams = \"" + (kData / "spheres.toml").string() + "\"\n";
  auto load = [&](const std::string& body) { return loadMeasuredData(write(d / "m.toml", head + body)); };
  expectThrowContains([&] { load("[[experiments]]\ntype = \"pile\"\n[experiments.measured]\nangle_deg = [1.0, 2.0]\n"); },
                      "m.toml:4: experiments[0].type: unknown experiment type 'pile'");
  expectThrowContains([&] { load("[[experiments]]\ntype = \"repose\"\nshap = \"prism\"\n[experiments.measured]\nangle_deg = [1.0, 2.0]\n"); },
                      "experiments[0].shap: unknown setting");
  expectThrowContains([&] { load("[[experiments]]\ntype = \"repose\"\n[experiments.measured]\nangle_deg = 25.3\n"); },
                      "add angle_deg_sd");
  expectThrowContains([&] { load("[[experiments]]\ntype = \"repose\"\n[experiments.measured]\nangle_sd = 0.4\n"); },
                      "an sd without its observable");
  // Replicates: mean and sample sd (n - 1); a mean with its sd: known sd, infinite dof.
  const auto m = load("[[experiments]]\ntype = \"repose\"\nshape = \"prism\"\n[experiments.measured]\n"
                      "angle_deg = [24.7, 25.9, 26.2, 24.7, 25.2]\npile_height_mm = 50.0\npile_height_mm_sd = 1.5\n");
  ASSERT_EQ(m.experiments.size(), 1u);
  const auto& a = m.experiments[0].measured[0];
  EXPECT_NEAR(a.mean, 25.34, 1e-12);
  EXPECT_NEAR(a.sd, 0.6877499545, 1e-9);  // Table 2's prism values: the sample sd
  EXPECT_EQ(a.dof(), 4.0);
  const auto& h = m.experiments[0].measured[1];
  EXPECT_EQ(h.n, 1);
  EXPECT_TRUE(std::isinf(h.dof()));
  EXPECT_DOUBLE_EQ(h.varianceOfMean(), 2.25);
  std::filesystem::remove_all(d);
}

TEST(DiagnosisData, TheShippedPaperDataLoads) {
  const auto m = loadMeasuredData(std::filesystem::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper_measured.toml");
  EXPECT_EQ(m.experiments.size(), 4u);  // Table 2's three shapes and Table 4's seed box
  EXPECT_EQ(m.observableCount(), 5u);
  EXPECT_NEAR(m.experiments[0].measured[0].mean, 25.34, 1e-9);  // horse-tooth angles
  EXPECT_NEAR(m.experiments[1].measured[0].mean, 23.52, 1e-9);
  EXPECT_NEAR(m.experiments[2].measured[0].mean, 22.18, 1e-9);
}

// ---------------------------------------------------------------- hidden effects (slow)

// A hidden rolling friction, drawn by the test from the upper part of the
// candidate's range where the piles are steep enough to measure.
TEST(DiagnosisSlow, FindsAHiddenRollingFriction) {
  const auto dir = tempDir("rolling");
  const double hidden = draw(21001, 0.26, 0.34);
  const auto data = synth(kData / "small_piles.toml", {{kRolling, std::to_string(hidden)}}, dir);
  const auto d = diagnose(data, options(dir, {kRolling, "seed_seed_friction", "size_scale"}));
  std::printf("%s\nhidden %s = %.4f\n", diagnosisText(d).c_str(), kRolling, hidden);
  ASSERT_EQ(d.verdict, "explained");
  ASSERT_TRUE(d.cause);
  const auto& c = d.candidates[*d.cause];
  ASSERT_EQ(c.label(), kRolling);
  EXPECT_LE(c.low[0], hidden);
  EXPECT_GE(c.high[0], hidden);
  const auto cat = catalogue(loadModel(kData / "spheres.toml"));
  const auto it = std::find_if(cat.begin(), cat.end(), [](const Candidate& x) { return x.name == kRolling; });
  ASSERT_NE(it, cat.end());
  EXPECT_LT(c.high[0] - c.low[0], 0.5 * (it->hi - it->lo)) << "an interval over half the candidate's range says little";
  EXPECT_LT(d.gain.misfit_after, d.gain.misfit_before);
  EXPECT_LT(d.gain.held_out_after, d.gain.held_out_before);
  EXPECT_TRUE(d.gain.verified_by_rerun);
  std::filesystem::remove_all(dir);
}

// A hidden size scale (a coating the size measurement missed).
TEST(DiagnosisSlow, FindsAHiddenSizeScale) {
  const auto dir = tempDir("size");
  const double hidden = draw(21002, 1.15, 1.25);
  const auto data = synth(kData / "small_piles.toml", {{"size_scale", std::to_string(hidden)}}, dir);
  const auto d = diagnose(data, options(dir, {kRolling, "seed_seed_friction", "size_scale"}));
  std::printf("%s\nhidden size_scale = %.4f\n", diagnosisText(d).c_str(), hidden);
  ASSERT_EQ(d.verdict, "explained");
  const auto& c = d.candidates[*d.cause];
  ASSERT_EQ(c.label(), "size_scale");
  EXPECT_LE(c.low[0], hidden);
  EXPECT_GE(c.high[0], hidden);
  EXPECT_LT(c.high[0] - c.low[0], 0.5 * (1.25 - 0.8)) << "an interval over half the range says little";
  std::filesystem::remove_all(dir);
}

// Two effects at once: rolling friction and size.
TEST(DiagnosisSlow, FindsAHiddenTwoParameterCombination) {
  const auto dir = tempDir("pair");
  const double mu = draw(21003, 0.26, 0.32), s = draw(21004, 1.15, 1.22);
  const auto data =
      synth(kData / "small_piles.toml", {{kRolling, std::to_string(mu)}, {"size_scale", std::to_string(s)}}, dir);
  const auto d = diagnose(data, options(dir, {kRolling, "seed_seed_friction", "size_scale"}));
  std::printf("%s\nhidden %s = %.4f, size_scale = %.4f\n", diagnosisText(d).c_str(), kRolling, mu, s);
  ASSERT_EQ(d.verdict, "explained");
  const auto& c = d.candidates[*d.cause];
  ASSERT_EQ(c.names.size(), 2u) << c.label();
  for (size_t q = 0; q < 2; ++q) {
    const double h = c.names[q] == "size_scale" ? s : mu;
    EXPECT_TRUE(c.names[q] == "size_scale" || c.names[q] == kRolling) << c.names[q];
    EXPECT_LE(c.low[q], h) << c.names[q];
    EXPECT_GE(c.high[q], h) << c.names[q];
    const double range = c.names[q] == "size_scale" ? 1.25 - 0.8 : 0.6;  // the catalogue's ranges
    EXPECT_LT(c.high[q] - c.low[q], 0.5 * range) << c.names[q] << ": an interval over half the range says little";
  }
  std::filesystem::remove_all(dir);
}

// A hidden procedure of the comparison, not of the physics: the lab fitted
// the lower half of the silhouette (10-50 % of the pile's height, drawn by
// the test from the catalogue's bands other than the default). Found from the
// stored silhouettes of the base runs, without new runs for the band.
TEST(DiagnosisSlow, FindsAHiddenAngleBand) {
  const auto dir = tempDir("band");
  const std::vector<std::string> bands{"10:50", "0:100"};
  std::mt19937_64 g(21006 + 7919 * realization());
  const std::string hidden = bands[std::uniform_int_distribution<size_t>(0, bands.size() - 1)(g)];
  const auto data = synth(kData / "small_piles.toml", {{"angle_band", hidden}}, dir);
  const auto d = diagnose(data, options(dir, {"angle_band", "seed_seed_friction"}));
  std::printf("%s\nhidden angle_band = %s\n", diagnosisText(d).c_str(), hidden.c_str());
  ASSERT_EQ(d.verdict, "explained");
  const auto& c = d.candidates[*d.cause];
  ASSERT_EQ(c.label(), "angle_band");
  EXPECT_EQ(c.choice, hidden);
  std::filesystem::remove_all(dir);
}

// No effect: nothing missed, no cause.
TEST(DiagnosisSlow, NullControlIsConsistent) {
  const auto dir = tempDir("null");
  const auto data = synth(kData / "small_piles.toml", {}, dir);
  const auto d = diagnose(data, options(dir, {kRolling, "size_scale"}));
  std::printf("%s\n", diagnosisText(d).c_str());
  EXPECT_EQ(d.verdict, "consistent");
  EXPECT_FALSE(d.cause);
  EXPECT_EQ(d.runs_made, kRuns);
  // Asked again (a restarted diagnosis): every run is read back, none repeated, same answer.
  const auto again = diagnose(data, options(dir, {kRolling, "size_scale"}));
  EXPECT_EQ(again.runs_made, 0);
  EXPECT_EQ(again.runs_reused, kRuns);
  EXPECT_EQ(again.before.chi2, d.before.chi2);
  std::filesystem::remove_all(dir);
}

// An effect outside the catalogue: the lab measured the pile's footprint to
// its outermost seeds, 20 mm beyond the silhouette's base. No candidate
// widens the base that much without changing the height or the angle
// (size_scale at its range's end, 1.25, gives about 15 mm and a higher
// pile): "unexplained", and no name. (At 20 mm and alpha = 0.05, size_scale
// at 1.25 left chi2 17.7 over the 3 observables, p ~ 1e-4 on 2 dof: too thin
// a margin at alpha = 0.001, so the robust profile offsets 30 mm.)
TEST(DiagnosisSlow, AnEffectOutsideTheCatalogueIsUnexplained) {
  const auto dir = tempDir("outside");
  auto data = synth(kData / "small_piles.toml", {}, dir);
  for (auto& o : data.experiments[0].measured)
    if (o.name == "pile_radius_mm") {
      const double offset = robust() ? 30.0 : 20.0;  // [mm]
      for (double& v : o.values) v += offset;
      o.mean += offset;
    }
  const auto d = diagnose(data, options(dir, {kRolling, "seed_seed_friction", "size_scale"}));
  std::printf("%s\n", diagnosisText(d).c_str());
  EXPECT_EQ(d.verdict, "unexplained");
  EXPECT_FALSE(d.cause);
  int verified = 0;
  for (const auto& c : d.candidates) verified += c.after ? 1 : 0;
  EXPECT_GE(verified, 1) << "unexplained after trying, not because nothing was run";
  std::filesystem::remove_all(dir);
}

// The pile's radius alone cannot tell larger seeds from less rolling
// resistance on the floor: both widen the pile. The tool must say so and
// recommend the observable that separates them (seeds that roll out on the
// floor leave a flatter, lower pile; larger seeds a pile of the same angle),
// and with that observable measured too it must name the hidden one.
TEST(DiagnosisSlow, TwoIndistinguishableCandidatesAreSeparatedByTheRecommendedObservable) {
  const auto dir = tempDir("tie");
  const double hidden = draw(21005, 0.052, 0.062);  // seed_wall_rolling: 0.0931 in the model
  const auto data = synth(kData / "small_piles_radius.toml", {{"seed_wall_rolling", std::to_string(hidden)}}, dir);
  const auto opt = options(dir, {"size_scale", "seed_wall_rolling"});
  const auto d = diagnose(data, opt);
  std::printf("%s\nhidden seed_wall_rolling = %.4f\n", diagnosisText(d).c_str(), hidden);
  ASSERT_EQ(d.verdict, "ambiguous");
  EXPECT_FALSE(d.cause);
  ASSERT_EQ(d.tied.size(), 1u);
  ASSERT_TRUE(d.recommendation);
  const std::string add = d.recommendation->observable;
  EXPECT_TRUE(add == "angle_deg" || add == "pile_height_mm") << add;
  // Predicted to be resolved (one realization gave 4.5 standard errors,
  // another 2.77; the robust profile asks for 2: the proof that it separates
  // them is the second diagnosis).
  EXPECT_GT(d.recommendation->separation, robust() ? 2.0 : 3.0);
  // The lab measures it too (the same synthetic lab, the same hidden effect).
  std::ifstream in(kData / "small_piles_radius.toml");
  std::stringstream text;
  text << in.rdbuf();
  const auto tmpl2 = write(dir / "template2.toml",
                           std::regex_replace(text.str(), std::regex("params = \"spheres.toml\""),
                                              "params = \"" + (kData / "spheres.toml").string() + "\"") +
                               add + " = [1.0, 2.0]\n");
  const auto data2 = synth(tmpl2, {{"seed_wall_rolling", std::to_string(hidden)}}, dir);
  const auto d2 = diagnose(data2, opt);
  std::printf("%s\n", diagnosisText(d2).c_str());
  ASSERT_EQ(d2.verdict, "explained");
  const auto& c = d2.candidates[*d2.cause];
  ASSERT_EQ(c.label(), "seed_wall_rolling");
  EXPECT_LE(c.low[0], hidden);
  EXPECT_GE(c.high[0], hidden);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------- command line (fast)

TEST(DiagnosisCli, ListsCandidatesAndRefusesBadInputWithStatusTwo) {
  const auto d = tempDir("cli");
  const std::string exe = SEEDDEM_SEEDDEM_EXE;
  const auto out = (d / "out.txt").string();
  auto run = [&](const std::string& args) {
    const int rc = std::system((exe + " " + args + " > " + out + " 2>&1").c_str());
    std::ifstream in(out);
    std::stringstream s;
    s << in.rdbuf();
    return std::make_pair(WEXITSTATUS(rc), s.str());
  };
  auto [rc, text] = run("diagnose --list-candidates");
  EXPECT_EQ(rc, 0) << text;
  for (const char* n : {"seed_seed_friction", "seed_seed_cohesion", "angle_band", "lift_speed", "size_scale"})
    EXPECT_NE(text.find(n), std::string::npos) << n;
  std::tie(rc, text) = run("synthesize --measured " + (kData / "small_piles.toml").string() + " --effect size_scale --out " +
                           (d / "x.toml").string());
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("expected NAME=VALUE"), std::string::npos) << text;
  std::tie(rc, text) = run("synthesize --measured " + (kData / "small_piles.toml").string() +
                           " --effect friction=0.3 --out " + (d / "x.toml").string());
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("not a parameter name"), std::string::npos) << text;
  write(d / "bad.toml", "[model]\nparams = \"" + (kData / "spheres.toml").string() +
                            "\"\n[[experiments]]\ntype = \"repose\"\nseeds = \"many\"\n[experiments.measured]\n"
                            "angle_deg = [1.0, 2.0]\n");
  std::tie(rc, text) = run("diagnose " + (d / "bad.toml").string() + " --candidates size_scale -q");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("bad.toml:5: experiments[0].seeds"), std::string::npos) << text;
  const std::string ok = (kData / "small_piles.toml").string();
  std::tie(rc, text) = run("diagnose " + ok + " --candidates size_scale -q --level 95");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("--level 95 is not a confidence in (0, 1)"), std::string::npos) << text;
  std::tie(rc, text) = run("diagnose " + ok + " --candidates size_scale -q --alpha 0");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("--alpha 0 is not a level in (0, 1)"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(d / "x.toml"));
  std::filesystem::remove_all(d);
}
