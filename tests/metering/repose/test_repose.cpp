// Small-scale repose test (the full-size runs are validation commands in
// docs/validation.md): the whole procedure runs, is a deterministic
// function of (config, seed) for any thread count, and ends with the tube
// empty and the pile at rest.
#include "metering/calibration/Calibration.hpp"
#include "metering/repose/ReposeSummary.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/Version.hpp"
#include "dem/Types.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <tuple>

using namespace seeddem;

namespace {

metering::ReposeConfig smallConfig(int threads) {
  metering::ReposeConfig c;
  c.shape = "spherical";
  c.seeds = 40;
  c.stiffness_scale = 0.05;  // reduced stiffness: a smoke test, not a validation
  c.lift_speed = 0.1;
  c.fill_bottom = 0.10;
  c.fill_top = 0.20;
  c.time_limit = 3.0;
  c.threads = threads;
  c.quiet = true;
  c.seed = 7;
  return c;
}

/// The small run with one sphere per seed ("--shape sphere").
metering::ReposeConfig sphereConfig(int threads) {
  metering::ReposeConfig c = smallConfig(threads);
  c.shape = metering::kSphereShape;
  c.sphere_diameter = 9.5e-3;  // not the default: the option is what sizes them
  c.stiffness_scale = 0.01;    // softer still and a lower fill: fewer steps (a smoke test)
  c.fill_bottom = 0.05;
  c.fill_top = 0.10;
  return c;
}

/// Bitwise equality of two vectors of doubles (NaN entries included, which == would fail).
bool bitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

TEST(Repose, SmallRunIsDeterministicAcrossThreadsAndEndsAtRest) {
  const auto a = metering::runRepose(smallConfig(1));
  const auto b = metering::runRepose(smallConfig(2));
  ASSERT_EQ(a.steps, b.steps);
  EXPECT_TRUE(a.settled);
  EXPECT_EQ(a.series.inside.back(), 0) << "seeds left in the lifted tube";
  EXPECT_EQ(a.carried, 0);
  EXPECT_EQ(a.series.inserted.back(), 40);
  EXPECT_GT(a.lift_start, a.fill_end);
  EXPECT_GT(a.settle_time, a.lift_start);
  // Potential energy drops from the fill to the pile.
  EXPECT_LT(a.series.potential.back(), a.series.potential[a.series.potential.size() / 4]);
  EXPECT_TRUE(bitwiseEqual(a.radial_distance, b.radial_distance));  // bitwise identical final state
  EXPECT_EQ(a.angle_error, b.angle_error);
  EXPECT_EQ(a.angle.angle_deg, b.angle.angle_deg);
  const auto j = nlohmann::json::parse(metering::reposeJson(smallConfig(1), a));
  for (const char* k : {"angle_deg", "settled", "settle_time_s", "seeds", "steps", "wall_time_s", "seeds_carried_by_tube"})
    EXPECT_TRUE(j.contains(k)) << k;
  // The record says which build made it: project version and git commit.
  ASSERT_TRUE(j.contains("code_version"));
  const std::string version = j["code_version"].get<std::string>();
  EXPECT_NE(version.find(metering::projectVersion()), std::string::npos) << version;
  EXPECT_NE(version.find(metering::gitDescribe()), std::string::npos) << version;
}

// The adaptive lift step leaves the fill alone, takes larger steps in the
// (slow) lift, and is as deterministic as the fixed one.
TEST(Repose, AdaptiveLiftStepKeepsTheFillAndTakesFewerSteps) {
  const auto fixed = metering::runRepose(smallConfig(1));
  auto cfg = smallConfig(1);
  cfg.adaptive_lift_step = true;
  const auto a = metering::runRepose(cfg);
  cfg.threads = 2;
  const auto b = metering::runRepose(cfg);  // the step is a max over bodies and contacts: any order
  std::printf("[adaptive lift step] steps %ld (fixed %ld), lift step %.3g..%.3g s (fill %.3g s), angle %.2f (fixed %.2f)\n",
              a.steps, fixed.steps, a.lift_step_min, a.lift_step_max, a.time_step, a.angle.angle_deg,
              fixed.angle.angle_deg);
  EXPECT_EQ(a.lift_start, fixed.lift_start);  // the same fill, bitwise
  const size_t n_fill = static_cast<size_t>(
      std::find(fixed.series.time.begin(), fixed.series.time.end(), fixed.lift_start) - fixed.series.time.begin());
  ASSERT_LT(n_fill, fixed.series.time.size());
  for (size_t k = 0; k <= n_fill; ++k) ASSERT_EQ(a.series.kinetic[k], fixed.series.kinetic[k]) << k;
  EXPECT_TRUE(a.settled);
  EXPECT_EQ(a.series.inside.back(), 0);
  EXPECT_EQ(a.time_step, fixed.time_step);
  EXPECT_GT(a.lift_step_max, fixed.time_step) << "the lift is slower than the fill's impacts";
  EXPECT_LE(a.lift_step_min, a.lift_step_max);
  EXPECT_LT(a.steps, fixed.steps);
  EXPECT_GT(a.lift_steps, 0);
  EXPECT_LT(a.lift_steps, a.steps);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_TRUE(bitwiseEqual(a.radial_distance, b.radial_distance));
  // Samples stay sample_interval apart in simulated time after the lift too.
  for (size_t k = n_fill + 1; k + 1 < a.series.time.size(); ++k)
    ASSERT_NEAR(a.series.time[k + 1] - a.series.time[k], cfg.sample_interval, a.lift_step_max) << k;
  const auto j = nlohmann::json::parse(metering::reposeJson(cfg, a));
  ASSERT_TRUE(j.contains("lift_time_step"));
  EXPECT_EQ(j["lift_time_step"]["steps"].get<long>(), a.lift_steps);
  EXPECT_FALSE(nlohmann::json::parse(metering::reposeJson(smallConfig(1), fixed)).contains("lift_time_step"));
  // A fixed step and the adaptive lift step exclude each other.
  cfg.time_step = 1e-6;
  EXPECT_THROW(metering::runRepose(cfg), dem::InputError);
}

// A run stopped with a checkpoint and resumed (another thread count) ends
// bitwise as the run that never stopped: in the fill, in the lift, and with
// the adaptive lift step. Settings that differ are refused by name.
TEST(Repose, ACheckpointedRunResumesBitwise) {
  const auto dir = std::filesystem::temp_directory_path() / ("seeddem_ckpt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (bool adaptive : {false, true}) {
    auto base = smallConfig(1);
    base.adaptive_lift_step = adaptive;
    // The step is re-estimated before every step, also the first after the
    // resume: from the restored contacts' overlaps.
    if (adaptive) base.lift_step_check = 1;
    const auto whole = metering::runRepose(base);
    ASSERT_TRUE(whole.settled);
    ASSERT_GT(whole.settle_time, whole.lift_start + 0.05);
    // Stops in the fill (seeds still being generated), after the lift started,
    // and in the rest; the adaptive lift step in the lift only.
    std::vector<double> stops{0.5 * (whole.lift_start + whole.settle_time)};
    if (!adaptive) stops.insert(stops.end(), {0.5 * whole.fill_end, whole.settle_time - 0.02});
    for (double stop : stops) {
      auto a = base;
      a.checkpoint = (dir / "run.ckpt").string();
      a.checkpoint_every = 0.07;
      a.stop_at = stop;
      const auto part = metering::runRepose(a);
      ASSERT_TRUE(part.stopped) << stop;
      EXPECT_LT(part.steps, whole.steps);
      auto b = a;
      b.stop_at.reset();
      b.resume = a.checkpoint;
      b.threads = 2;
      const auto rest = metering::runRepose(b);
      EXPECT_FALSE(rest.stopped);
      EXPECT_EQ(rest.steps, whole.steps) << stop;
      EXPECT_EQ(rest.settle_time, whole.settle_time) << stop;
      EXPECT_EQ(rest.angle.angle_deg, whole.angle.angle_deg) << stop;
      EXPECT_EQ(rest.series.kinetic, whole.series.kinetic) << stop;
      EXPECT_EQ(rest.series.inside, whole.series.inside) << stop;
      EXPECT_EQ(rest.lift_steps, whole.lift_steps) << stop;
      EXPECT_TRUE(bitwiseEqual(rest.radial_distance, whole.radial_distance)) << stop;
      EXPECT_GE(rest.wall_time, part.wall_time) << "the wall time before the stop counts";
    }
  }
  // Other settings: refused, naming the setting.
  auto a = smallConfig(1);
  a.checkpoint = (dir / "run.ckpt").string();
  a.stop_at = 0.1;
  ASSERT_TRUE(metering::runRepose(a).stopped);
  auto b = smallConfig(1);
  b.lift_speed = 0.2;
  b.resume = a.checkpoint;
  try {
    metering::runRepose(b);
    FAIL() << "expected an error";
  } catch (const metering::CheckpointError& e) {  // the file's fault: a caller may set it aside
    EXPECT_NE(std::string(e.what()).find("lift_speed"), std::string::npos) << e.what();
  }
  // Not a checkpoint (the file's fault); stopping without a checkpoint file
  // (the configuration's: a plain InputError, not a CheckpointError).
  std::ofstream(dir / "junk.ckpt") << "not a checkpoint";
  b = smallConfig(1);
  b.resume = (dir / "junk.ckpt").string();
  EXPECT_THROW(metering::runRepose(b), metering::CheckpointError);
  b.resume = (dir / "missing.ckpt").string();
  EXPECT_THROW(metering::runRepose(b), metering::CheckpointError);
  b = smallConfig(1);
  b.stop_at = 0.1;
  try {
    metering::runRepose(b);
    FAIL() << "expected an error";
  } catch (const metering::CheckpointError&) {
    FAIL() << "a configuration error reported as the checkpoint's";
  } catch (const dem::InputError&) {
  }
  std::filesystem::remove_all(dir);
}

// A lift step scaled from the fill's (--lift-step-factor): the fill is
// untouched, every lift step is F x the fill's, sampling stays on simulated
// time, and the setting is part of the scenario (a lift-phase key).
TEST(Repose, ScaledLiftStepKeepsTheFillAndStepsAtTheFactor) {
  const auto fixed = metering::runRepose(smallConfig(1));
  auto cfg = smallConfig(1);
  cfg.lift_step_factor = 1.5;
  const auto a = metering::runRepose(cfg);
  EXPECT_EQ(a.lift_start, fixed.lift_start);
  const size_t n_fill = static_cast<size_t>(
      std::find(fixed.series.time.begin(), fixed.series.time.end(), fixed.lift_start) - fixed.series.time.begin());
  ASSERT_LT(n_fill, fixed.series.time.size());
  for (size_t k = 0; k <= n_fill; ++k) ASSERT_EQ(a.series.kinetic[k], fixed.series.kinetic[k]) << k;
  EXPECT_TRUE(a.settled);
  EXPECT_DOUBLE_EQ(a.lift_step_max, 1.5 * a.time_step);
  EXPECT_DOUBLE_EQ(a.lift_step_min, 1.5 * a.time_step);
  // Steps from the lift on cover the simulated lift time at 1.5 x the step:
  // (t_end - t_lift) / (1.5 dt) within one sample interval of steps.
  const double lift_time = a.series.time.back() - a.lift_start;
  EXPECT_NEAR(static_cast<double>(a.lift_steps), lift_time / (1.5 * a.time_step),
              cfg.sample_interval / (1.5 * a.time_step) + 1.0);
  EXPECT_EQ(a.steps - a.lift_steps, std::lround(a.lift_start / a.time_step)) << "steps up to the lift: the fill's";
  for (size_t k = n_fill + 1; k + 1 < a.series.time.size(); ++k)
    ASSERT_NEAR(a.series.time[k + 1] - a.series.time[k], cfg.sample_interval, 1.5 * a.time_step) << k;
  const auto j = nlohmann::json::parse(metering::reposeJson(cfg, a));
  ASSERT_TRUE(j.contains("lift_time_step"));
  EXPECT_EQ(j["lift_time_step"]["factor"].get<double>(), 1.5);
  EXPECT_EQ(j["lift_time_step"]["steps"].get<long>(), a.lift_steps);
  EXPECT_EQ(j["scenario"]["lift_step_factor"].get<double>(), 1.5);
  EXPECT_NE(metering::reposeScenarioDigest(cfg), metering::reposeScenarioDigest(smallConfig(1)));
  EXPECT_NE(std::find(metering::liftPhaseKeys().begin(), metering::liftPhaseKeys().end(), "lift_step_factor"),
            metering::liftPhaseKeys().end());
  // Not with the adaptive step; a factor must be a positive number.
  cfg.adaptive_lift_step = true;
  EXPECT_THROW(metering::runRepose(cfg), dem::InputError);
  cfg.adaptive_lift_step = false;
  cfg.lift_step_factor = 0.0;
  EXPECT_THROW(metering::runRepose(cfg), dem::InputError);
  // Above the stability limit (the fill's step is 0.25 x it): refused before
  // the fill, with the limit in the message.
  cfg.lift_step_factor = 4.5;
  cfg.time_limit = 1e-9;  // if the check came after the fill, this would end the run without an error
  try {
    metering::runRepose(cfg);
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
}

TEST(Repose, RadialProfileCountsEachShapeInItsRing) {
  metering::ReposeResult r;
  r.shapes = {"horse-tooth", "spherical", "spherical", "horse-tooth", "prism"};
  r.radial_distance = {0.001, 0.004, 0.0051, 0.012, 0.0149};  // rings of 5 mm: 0, 0, 1, 2, 2
  const auto p = metering::radialProfile(r, 0.005);
  ASSERT_EQ(p.shapes, (std::vector<std::string>{"horse-tooth", "prism", "spherical"}));
  ASSERT_EQ(p.edges.size(), 4u);
  EXPECT_EQ(p.counts[0], (std::vector<int>{1, 0, 1}));
  EXPECT_EQ(p.counts[1], (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(p.counts[2], (std::vector<int>{1, 1, 0}));
  EXPECT_DOUBLE_EQ(p.fraction(2, 0), 0.5);
  EXPECT_DOUBLE_EQ(p.fraction(2, 1), 1.0);
  EXPECT_DOUBLE_EQ(p.fraction(0, 2), 0.5);
  EXPECT_THROW(metering::radialProfile(r, 0.0), dem::InputError);

  // The record's per-shape distances: spherical at 4 and 5.1 mm, mean 4.55,
  // sd |5.1 - 4| / sqrt(2) = 0.7778 mm, se sd / sqrt(2) = 0.55 mm; a shape
  // with one seed has no spread.
  metering::ReposeConfig cfg;
  cfg.shape = "mix";
  const auto j = nlohmann::json::parse(metering::reposeJson(cfg, r));
  const auto& sph = j["radial_distance"]["spherical"];
  EXPECT_EQ(sph["count"], 2);
  EXPECT_NEAR(sph["mean_mm"].get<double>(), 4.55, 1e-9);
  EXPECT_NEAR(sph["sd_mm"].get<double>(), 1.1 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(sph["se_mm"].get<double>(), 0.55, 1e-9);
  EXPECT_FALSE(j["radial_distance"]["prism"].contains("sd_mm"));

  // A seed left in the tube (carried up: NaN distance) is in neither the
  // per-shape statistics nor the rings.
  r.shapes.push_back("spherical");
  r.radial_distance.push_back(std::numeric_limits<double>::quiet_NaN());
  const auto jt = nlohmann::json::parse(metering::reposeJson(cfg, r));
  EXPECT_EQ(jt["radial_distance"]["spherical"]["count"], 2);
  EXPECT_NEAR(jt["radial_distance"]["spherical"]["mean_mm"].get<double>(), 4.55, 1e-9);
  const auto pt = metering::radialProfile(r, 0.005);
  EXPECT_EQ(pt.counts, p.counts);
}

TEST(Repose, AFillThatCannotFinishEndsWithTheReason) {
  // 150 seeds of ~8 mm into a 15 mm slab just above the floor of a 50 mm
  // tube: once the slab is full and the seeds in it are at rest, no room opens.
  metering::ReposeConfig c = smallConfig(2);
  c.seeds = 150;
  c.fill_bottom = 0.0;
  c.fill_top = 0.015;
  c.settle_limit = 0.2;
  const auto r = metering::runRepose(c);
  EXPECT_FALSE(r.settled);
  EXPECT_LT(r.series.inserted.back(), 150);
  EXPECT_NE(r.fill_error.find("of 150 seeds could be generated"), std::string::npos) << r.fill_error;
  EXPECT_NE(r.fill_error.find("insertion slab (0-15 mm"), std::string::npos) << r.fill_error;
  EXPECT_EQ(r.angle_error, r.fill_error);
  EXPECT_LT(r.series.time.back(), 1.5);  // ended soon after the stall, not at the 3 s time limit
}

TEST(Repose, SeedsRisingWithTheTubeCountAsCarried) {
  // One sphere per body, radius 3 mm; the tube bottom at 60 mm, inner radius 25 mm, rising at 1.25 mm/s.
  dem::BodyArrays B;
  dem::SphereArrays S;
  auto body = [&](dem::Vec3 x, dem::Vec3 v) {
    B.x.push_back(x);
    B.v.push_back(v);
    B.first_sphere.push_back(static_cast<int32_t>(S.x.size()));
    B.sphere_count.push_back(1);
    S.x.push_back(x);
    S.radius.push_back(0.003);
  };
  const dem::Vec3 up(0, 0, 0.00125);
  body({0.010, 0.0, 0.080}, 0.64 * up + dem::Vec3(1e-4, 0, 0));  // in the bore, above the bottom edge, rising (slipping)
  body({0.0, -0.015, 0.070}, {0, 0, -0.05});                     // in the bore, falling out
  body({0.040, 0.0, 0.020}, {0, 0, 0});                          // outside the bore: the pile
  body({0.0, 0.010, 0.050}, up);                                 // in the bore but below the bottom edge: the pile
  const auto c = metering::countTubeSeeds(B, S, 0.025, 0.060, up);
  EXPECT_EQ(c.inside, 2);
  EXPECT_EQ(c.carried, 1);
  EXPECT_DOUBLE_EQ(c.top, 0.053);  // the highest seed outside the tube: 50 mm + 3 mm
  // A tube at rest carries nothing; a seed at rest in a rising tube is not carried.
  EXPECT_EQ(metering::countTubeSeeds(B, S, 0.025, 0.060, dem::Vec3::Zero()).carried, 0);
  B.v[0] = dem::Vec3(0, 0, 0.05 * up.z());
  EXPECT_EQ(metering::countTubeSeeds(B, S, 0.025, 0.060, up).carried, 0);
}

TEST(Repose, TheLiftEndsWithoutCarriedSeedsOnlyAfterTheWindow) {
  const double w = metering::kCarriedWindow;
  metering::TubeCount empty, one_carried, one_free, many;
  one_carried.inside = one_carried.carried = 1;
  one_free.inside = 1;
  many.inside = many.carried = 6;
  double held = -1.0;
  EXPECT_TRUE(metering::liftCanEnd(empty, true, 5, 1.0, held));    // the usual end
  EXPECT_FALSE(metering::liftCanEnd(empty, false, 5, 1.0, held));  // not clear of the pile yet
  // One seed rising with the tube: the lift goes on for the window, then ends.
  held = -1.0;
  EXPECT_FALSE(metering::liftCanEnd(one_carried, true, 5, 10.0, held));
  EXPECT_FALSE(metering::liftCanEnd(one_carried, true, 5, 10.0 + 0.5 * w, held));
  EXPECT_TRUE(metering::liftCanEnd(one_carried, true, 5, 10.0 + w, held));
  // A sample where it does not rise (a bounce) restarts the window.
  held = -1.0;
  EXPECT_FALSE(metering::liftCanEnd(one_carried, true, 5, 10.0, held));
  EXPECT_FALSE(metering::liftCanEnd(one_free, true, 5, 10.0 + 0.6 * w, held));
  EXPECT_FALSE(metering::liftCanEnd(one_carried, true, 5, 10.0 + 1.2 * w, held));
  EXPECT_TRUE(metering::liftCanEnd(one_carried, true, 5, 10.0 + 2.2 * w, held));
  // More than the limit (a plug), a limit of 0, or the tube not yet clear: never.
  for (auto [c, limit, clear] : {std::tuple{many, 5, true}, {one_carried, 0, true}, {one_carried, 5, false}}) {
    held = -1.0;
    for (int k = 0; k < 100; ++k) EXPECT_FALSE(metering::liftCanEnd(c, clear, limit, 0.01 * k * w, held));
  }
}

TEST(Repose, ScenarioDigestChangesWithWhatShapesThePileOnly) {
  const metering::ReposeConfig base;
  const std::string d0 = metering::reposeScenarioDigest(base);
  ASSERT_EQ(d0.size(), 16u);
  // Settings the record carries elsewhere, or that do not change a settled pile.
  auto same = [&](auto edit, const char* what) {
    metering::ReposeConfig c = base;
    edit(c);
    EXPECT_EQ(metering::reposeScenarioDigest(c), d0) << what;
  };
  same([](auto& c) { c.time_limit = 60.0; }, "time limit");
  same([](auto& c) { c.threads = 2; }, "threads");
  same([](auto& c) { c.skin = 1e-3; }, "skin");
  same([](auto& c) { c.seed = 9; }, "random seed");
  same([](auto& c) { c.lift_speed = 2.0 * metering::ReposeConfig{}.lift_speed; }, "lift speed (its own key)");
  same([](auto& c) { c.shape = "prism"; }, "shape (its own key)");
  same([](auto& c) { c.mu_r = 0.01; }, "mu_r (the rolling_friction table)");
  // Settings that do.
  auto differs = [&](auto edit, const char* what) {
    metering::ReposeConfig c = base;
    edit(c);
    EXPECT_NE(metering::reposeScenarioDigest(c), d0) << what;
  };
  differs([](auto& c) { c.rate = 250.0; }, "rate");
  differs([](auto& c) { c.fill_bottom = 0.2; }, "fill slab");
  differs([](auto& c) { c.rest_speed = 0.001; }, "rest criterion");
  differs([](auto& c) { c.clearance = 0.02; }, "clearance");
  differs([](auto& c) { c.time_step = 1e-6; }, "fixed time step");
  differs([](auto& c) { c.adaptive_lift_step = true; }, "adaptive lift step");
  differs([](auto& c) { c.carried_limit = 0; }, "seeds the tube may carry away");
  differs([](auto& c) { c.angle.azimuths = 4; }, "azimuths");
  differs([](auto& c) { c.angle.band_high = 0.7; }, "fit band");
  differs([](auto& c) { c.sample_interval = 0.02; }, "sampling (rest and the lift start are checked on it)");
  // The parameter file by its values, not its path or text; the seed-seed
  // rolling friction is the record's own table, not the scenario.
  const auto dir = std::filesystem::temp_directory_path() / ("seeddem_scen_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string text;
  {
    std::ifstream in(std::filesystem::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml");
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto variant = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    std::ofstream(dir / "v.toml") << t;
    metering::ReposeConfig c = base;
    c.params = dir / "v.toml";
    return metering::reposeScenarioDigest(c);
  };
  EXPECT_EQ(variant("# The source paper", "# Edited comment; the source paper"), d0) << "a comment";
  EXPECT_EQ(variant("rolling_friction = 0.0042", "rolling_friction = 0.03"), d0) << "seed-seed mu_r";
  EXPECT_NE(variant("restitution = 0.37", "restitution = 0.5"), d0) << "a restitution";
  EXPECT_NE(variant("shear_modulus = 2.5e10", "shear_modulus = 2.0e10"), d0) << "the wall's modulus";
  std::filesystem::remove_all(dir);
  // The record carries the digest and the settings behind it.
  metering::ReposeResult r;
  const auto j = nlohmann::json::parse(metering::reposeJson(base, r));
  EXPECT_EQ(j["scenario_digest"].get<std::string>(), d0);
  EXPECT_EQ(j["scenario"]["rate_per_s"].get<double>(), base.rate);
  EXPECT_EQ(j["time_limit_s"].get<double>(), base.time_limit);
}

// The monodisperse sphere test (--shape sphere): one sphere per seed of
// exactly the given diameter, of the spherical seeds' material, run as
// deterministically as the seed shapes; its run key and record say the
// diameter, and only for this shape.
TEST(Repose, SphereShapeRunsOneSphereOfTheDiameterPerSeed) {
  const auto a = metering::runRepose(sphereConfig(1));
  const auto b = metering::runRepose(sphereConfig(2));
  std::printf("[sphere] steps %ld, step %.3g s, at rest at %.3f s, wall %.2f s (1 thread), %.2f s (2 threads)%s\n",
              a.steps, a.time_step, a.settle_time, a.wall_time, b.wall_time,
              a.angle_error.empty() ? "" : "; no angle (40 spheres spread into a layer)");
  EXPECT_TRUE(a.settled);
  EXPECT_EQ(a.series.inserted.back(), 40);
  EXPECT_EQ(a.series.inside.back(), 0);
  EXPECT_EQ(a.carried, 0);
  EXPECT_GT(a.settle_time, a.lift_start);
  // One sphere per body, every one of radius d / 2 exactly.
  EXPECT_EQ(a.seeds, 40);
  EXPECT_EQ(a.spheres, 40);
  EXPECT_EQ(a.sphere_radius_min, 0.5 * 9.5e-3);
  EXPECT_EQ(a.sphere_radius_max, 0.5 * 9.5e-3);
  EXPECT_EQ(a.shapes, std::vector<std::string>(40, metering::kSphereShape));
  // Deterministic for any thread count, bitwise.
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.settle_time, b.settle_time);
  EXPECT_EQ(a.angle_error, b.angle_error);
  EXPECT_EQ(a.angle.angle_deg, b.angle.angle_deg);
  EXPECT_EQ(a.series.kinetic, b.series.kinetic);
  EXPECT_TRUE(bitwiseEqual(a.radial_distance, b.radial_distance));
  // The spherical seeds' material: the paper's spherical seed-seed mu_r.
  bool found = false;
  for (const auto& [x, y, mu] : a.rolling_friction)
    if (x == "spherical" && y == "spherical") {
      found = true;
      EXPECT_EQ(mu, 0.047);
    }
  EXPECT_TRUE(found);

  // The record: shape, diameter, the fill (slab, rate, insertion speed).
  const auto cfg = sphereConfig(1);
  const auto j = nlohmann::json::parse(metering::reposeJson(cfg, a));
  EXPECT_EQ(j["shape"], "sphere");
  EXPECT_EQ(j["sphere_diameter_m"].get<double>(), 9.5e-3);
  EXPECT_EQ(j["scenario"]["fill_m"], nlohmann::json({0.05, 0.10}));
  EXPECT_EQ(j["scenario"]["rate_per_s"].get<double>(), cfg.rate);
  EXPECT_EQ(j["scenario"]["insert_speed_m_s"].get<double>(), cfg.insert_speed);
  EXPECT_EQ(j["radial_distance"]["sphere"]["count"], 40);
  EXPECT_FALSE(nlohmann::json::parse(metering::reposeJson(smallConfig(1), metering::ReposeResult{}))
                   .contains("sphere_diameter_m"));

  // Run key: the diameter is in it for "sphere" only; the seed shapes' keys
  // have no such entry (so they are the keys of runs made before it).
  const auto key = nlohmann::json::parse(metering::reposeRunKey(cfg));
  EXPECT_EQ(key["sphere_diameter"].get<double>(), 9.5e-3);
  for (const char* shape : {"horse-tooth", "prism", "spherical", "mix"}) {
    auto c = smallConfig(1);
    c.shape = shape;
    EXPECT_FALSE(nlohmann::json::parse(metering::reposeRunKey(c)).contains("sphere_diameter")) << shape;
  }
  // The spherical seeds with the same settings: another key, which differs
  // in the shape and the diameter only.
  auto seeds_cfg = cfg;
  seeds_cfg.shape = "spherical";
  seeds_cfg.sphere_diameter.reset();
  EXPECT_NE(metering::reposeRunKey(cfg), metering::reposeRunKey(seeds_cfg));
  auto as_seeds = key;
  as_seeds.erase("sphere_diameter");
  as_seeds["shape"] = "spherical";
  EXPECT_EQ(as_seeds, nlohmann::json::parse(metering::reposeRunKey(seeds_cfg)));
  auto other = cfg;
  other.sphere_diameter = 8.0e-3;
  EXPECT_NE(metering::reposeRunKey(other), metering::reposeRunKey(cfg));
  auto by_default = cfg;
  by_default.sphere_diameter.reset();  // --shape sphere without --diameter: 8.8 mm
  EXPECT_EQ(metering::sphereDiameter(by_default), 8.8e-3);
  other.sphere_diameter = 8.8e-3;
  EXPECT_EQ(metering::reposeRunKey(by_default), metering::reposeRunKey(other));
  EXPECT_FALSE(metering::sphereDiameter(smallConfig(1)).has_value());
  other.sphere_diameter = 8.0e-3;
  // The scenario (fill, tube, materials, ...) is that of the seed shapes: the
  // shape and the diameter are keys of their own.
  EXPECT_EQ(metering::reposeScenarioDigest(cfg), metering::reposeScenarioDigest(seeds_cfg));

  // --diameter with another shape, or a diameter that is not positive or does
  // not fit the tube: refused before any step, naming the option.
  for (const char* shape : {"spherical", "horse-tooth", "mix"}) {
    auto c = smallConfig(1);
    c.shape = shape;
    c.sphere_diameter = 8.8e-3;
    try {
      metering::runRepose(c);
      ADD_FAILURE() << shape << ": expected an error";
    } catch (const dem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--diameter"), std::string::npos) << e.what();
    }
  }
  for (double d : {0.0, -1e-3, 0.06}) {
    auto c = cfg;
    c.sphere_diameter = d;
    EXPECT_THROW(metering::runRepose(c), dem::InputError) << d;
  }

  // Summaries: sphere records group by diameter and never with the
  // spherical seeds' records.
  const auto dir = std::filesystem::temp_directory_path() / ("seeddem_sphere_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sphere_a.json") << j.dump();
  std::ofstream(dir / "sphere_b.json") << metering::reposeJson(sphereConfig(2), b);
  std::ofstream(dir / "sphere_8mm.json") << metering::reposeJson(other, a);
  metering::ReposeResult none;  // a spherical-seed run of the same settings (no pile: only its test matters here)
  none.seeds = 40;
  std::ofstream(dir / "spherical.json") << metering::reposeJson(seeds_cfg, none);
  const auto records = metering::readReposeRecords({dir});
  ASSERT_EQ(records.size(), 4u);
  const auto groups = metering::groupReposeRecords(records);
  ASSERT_EQ(groups.size(), 3u);
  std::vector<std::string> labels;
  for (const auto& g : groups) labels.push_back(g.label);
  std::sort(labels.begin(), labels.end());
  EXPECT_EQ(labels[0].rfind("sphere 8 mm, mu_r 0.047,", 0), 0u) << labels[0];
  EXPECT_EQ(labels[1].rfind("sphere 9.5 mm, mu_r 0.047,", 0), 0u) << labels[1];
  EXPECT_EQ(labels[2].rfind("spherical, mu_r 0.047,", 0), 0u) << labels[2];
  for (const auto& g : groups) {
    if (g.label.rfind("sphere 9.5 mm", 0) == 0) {
      EXPECT_EQ(g.members.size(), 2u);
    }
  }
  // A record without its diameter is not a sphere record.
  auto broken = j;
  broken.erase("sphere_diameter_m");
  std::ofstream(dir / "broken.json") << broken.dump();
  EXPECT_THROW(metering::readReposeRecord(dir / "broken.json"), dem::InputError);

  // Calibration: refused for the sphere shape (its mu_r would be written
  // into the spherical seeds' pair), and a spherical calibration's --from
  // leaves sphere records out.
  metering::CalibrationConfig cc;
  cc.base = cfg;
  EXPECT_THROW(metering::calibratedPair(cc), dem::InputError);
  cc.base = seeds_cfg;
  try {
    metering::loadCalibrationRuns(cc, {dir / "sphere_a.json"});
    ADD_FAILURE() << "expected an error";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shape 'sphere'"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
