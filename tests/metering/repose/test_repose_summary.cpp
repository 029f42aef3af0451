// Tables of repose run records (`seeddem summarize repose`): grouping by
// test, statistics against hand computations, the lift-speed halving
// criterion both ways, lift-phase settings compared on the same fills, and
// errors for files that are not records.
#include "metering/repose/ReposeSummary.hpp"
#include "metering/repose/ReposeTest.hpp"

#include "dem/Types.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

using namespace seeddem;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("seeddem_sum_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// The paper file's rolling-friction table as a record writes it.
nlohmann::json paperTable(const std::string& shape = "horse-tooth") {
  metering::ReposeConfig cfg;
  cfg.shape = shape;
  nlohmann::json t = nlohmann::json::array();
  for (const auto& [a, b, mu] : metering::rollingFrictionTable(metering::reposeMaterials(cfg)))
    t.push_back({{"pair", {a, b}}, {"mu_r", mu}});
  return t;
}

nlohmann::json record(const std::string& shape, std::uint64_t seed, double lift, double angle) {
  return {{"shape", shape},        {"seed", seed},        {"seeds", 1000},           {"lift_speed_m_s", lift},
          {"settled", true},       {"angle_deg", angle},  {"angle_sd_deg", 1.0},     {"pile_height_mm", 50.0},
          {"pile_radius_mm", 100.0}, {"stiffness_scale", 1.0}, {"steps", 1000}, {"wall_time_s", 10.0}};
}

void write(const fs::path& f, const nlohmann::json& j) { std::ofstream(f) << j.dump(); }

struct Analysis {
  std::vector<metering::ReposeRecord> recs;
  std::vector<metering::ReposeGroup> groups;
  std::vector<metering::LiftSpeedHalving> halvings;
};

Analysis analyse(const fs::path& dir) {
  Analysis a;
  a.recs = metering::readReposeRecords({dir});
  a.groups = metering::groupReposeRecords(a.recs);
  a.halvings = metering::liftSpeedHalvings(a.recs, a.groups);
  return a;
}

}  // namespace

TEST(ReposeSummary, GroupsRecordsOfOneTestAndComputesTheScatterBetweenPiles) {
  const auto d = tempDir("group");
  // Three horse-tooth piles of one test: one record carries the paper table,
  // one only "mu_r" (the paper value), one nothing (older records): all
  // three used the same rolling friction and belong together.
  auto a = record("horse-tooth", 2, 0.01, 27.0);
  a["rolling_friction"] = paperTable();
  auto b = record("horse-tooth", 1, 0.01, 25.0);
  b["mu_r"] = 0.0042;
  auto c = record("horse-tooth", 3, 0.01, 29.0);
  // A pair that cannot occur in a horse-tooth pile differs: still the same test.
  auto t = paperTable();
  for (auto& e : t)
    if (e["pair"][0] == "prism" && e["pair"][1] == "prism") e["mu_r"] = 0.5;
  c["rolling_friction"] = t;
  write(d / "a.json", a);
  write(d / "b.json", b);
  write(d / "c.json", c);
  // Other tests: another mu_r, another clump, another shape.
  auto e = record("horse-tooth", 4, 0.01, 30.0);
  e["mu_r"] = 0.0;
  write(d / "e.json", e);
  auto f = record("horse-tooth", 1, 0.01, 28.0);
  f["clump"] = {{"row_spacing", 0.4}, {"extra_rows", 1}};
  write(d / "f.json", f);
  write(d / "g.json", record("spheroid", 1, 0.01, 21.0));
  // A calibration summary in the folder is skipped.
  write(d / "summary.json", nlohmann::json{{"sweep", nlohmann::json::array()}, {"mu_r", 0.004}});

  const auto recs = metering::readReposeRecords({d});
  ASSERT_EQ(recs.size(), 6u);
  const auto groups = metering::groupReposeRecords(recs);
  ASSERT_EQ(groups.size(), 4u);
  const auto& g = groups[0];
  ASSERT_EQ(g.members.size(), 3u);
  EXPECT_EQ(recs[g.members[0]].seed, 1u);  // sorted by random seed
  EXPECT_EQ(recs[g.members[2]].seed, 3u);
  EXPECT_DOUBLE_EQ(g.mean_deg, 27.0);
  ASSERT_TRUE(g.sd_deg && g.se_deg);
  EXPECT_NEAR(*g.sd_deg, 2.0, 1e-12);  // sqrt((4 + 0 + 4) / 2)
  EXPECT_NEAR(*g.se_deg, 2.0 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(g.settled, 3);
  EXPECT_EQ(g.label, "horse-tooth, mu_r 0.0042, lift 0.01 m/s");
  EXPECT_FALSE(groups[1].sd_deg);  // one pile: no scatter
  EXPECT_NE(groups[2].label.find("clump 0.4/1"), std::string::npos);
  EXPECT_EQ(recs[groups[3].members[0]].shape, "spherical");  // canonical name
  fs::remove_all(d);
}

TEST(ReposeSummary, LiftSpeedHalvingComparesTheChangeWithThePooledScatter) {
  const auto d = tempDir("halving");
  // Fast: 25, 27, 29 (sd 2). Slow: 27.5 and 29.5 (sd sqrt(2)): change +1.5,
  // pooled sd sqrt((2*4 + 1*2) / 3) = sqrt(10/3) = 1.826 > 1.5: within the
  // scatter; se of the change 1.826 sqrt(1/3 + 1/2) = 1.667, so 1.5 < 2 se:
  // not resolved. Seed 1 is at both speeds: one same-fill pair, +2.5.
  write(d / "f1.json", record("prism", 1, 0.01, 25.0));
  write(d / "f2.json", record("prism", 2, 0.01, 27.0));
  write(d / "f3.json", record("prism", 3, 0.01, 29.0));
  write(d / "s1.json", record("prism", 1, 0.005, 27.5));
  write(d / "s2.json", record("prism", 7, 0.005, 29.5));
  // A third speed that is not half of either: no comparison with it.
  write(d / "o.json", record("prism", 9, 0.003, 40.0));
  auto h = analyse(d).halvings;
  ASSERT_EQ(h.size(), 1u);
  EXPECT_NEAR(h[0].change_deg, 1.5, 1e-12);
  ASSERT_TRUE(h[0].scatter_deg && h[0].within_scatter && h[0].change_se_deg && h[0].resolved);
  EXPECT_NEAR(*h[0].scatter_deg, std::sqrt(10.0 / 3.0), 1e-12);
  EXPECT_NEAR(*h[0].change_se_deg, std::sqrt(10.0 / 3.0) * std::sqrt(1.0 / 3.0 + 1.0 / 2.0), 1e-12);
  EXPECT_TRUE(*h[0].within_scatter);
  EXPECT_FALSE(*h[0].resolved);
  EXPECT_EQ(h[0].paired, 1);
  EXPECT_NEAR(h[0].paired_change_deg, 2.5, 1e-12);
  ASSERT_TRUE(h[0].paired_within_scatter);
  EXPECT_FALSE(*h[0].paired_within_scatter);  // 2.5 > pooled sd 1.826: the same fill moved more than the scatter

  EXPECT_EQ(h[0].dof, 3);  // (3 - 1) + (2 - 1)

  // The slow piles 6 degrees higher: beyond the scatter and resolved
  // (pooled sd sqrt(8/3) = 1.633, se 1.633 sqrt(5/6) = 1.491, t = 4.02 on
  // 3 dof beyond the 5 % point 3.18; p from the closed form for 3 dof,
  // 1 - (2/pi) (atan(x) + x / (1 + x^2)) with x = t / sqrt(3)).
  write(d / "s1.json", record("prism", 1, 0.005, 33.0));
  write(d / "s2.json", record("prism", 7, 0.005, 33.0));
  h = analyse(d).halvings;
  ASSERT_EQ(h.size(), 1u);
  EXPECT_NEAR(h[0].change_deg, 6.0, 1e-12);
  EXPECT_FALSE(*h[0].within_scatter);
  EXPECT_TRUE(*h[0].resolved);
  {
    const double x = 6.0 / (std::sqrt(8.0 / 3.0) * std::sqrt(5.0 / 6.0)) / std::sqrt(3.0);
    ASSERT_TRUE(h[0].p_value);
    EXPECT_NEAR(*h[0].p_value, 1.0 - 2.0 / std::numbers::pi * (std::atan(x) + x / (1.0 + x * x)), 1e-10);
  }
  // 4 degrees higher (the same pooled sd, the two slow piles equal): t =
  // 4 / 1.491 = 2.68, beyond the normal rule's 2 se but below 3.18, the 5 %
  // point on 3 dof: not resolved.
  write(d / "s1.json", record("prism", 1, 0.005, 31.0));
  write(d / "s2.json", record("prism", 7, 0.005, 31.0));
  h = analyse(d).halvings;
  ASSERT_EQ(h.size(), 1u);
  EXPECT_NEAR(h[0].change_deg, 4.0, 1e-12);
  EXPECT_GT(h[0].change_deg, 2.0 * *h[0].change_se_deg);
  EXPECT_FALSE(*h[0].resolved);

  // One slow pile against three fast ones: the scatter comes from the fast
  // group alone; 2.5 > sd 2 but < 2 se = 2 * 2 * sqrt(1/3 + 1) = 4.62.
  fs::remove(d / "s2.json");
  write(d / "s1.json", record("prism", 1, 0.005, 29.5));
  h = analyse(d).halvings;
  ASSERT_EQ(h.size(), 1u);
  EXPECT_NEAR(*h[0].scatter_deg, 2.0, 1e-12);
  EXPECT_FALSE(*h[0].within_scatter);
  EXPECT_FALSE(*h[0].resolved);
  EXPECT_FALSE(*h[0].paired_within_scatter);  // same fill: 29.5 - 25 = 4.5 > 2
  // The slow pile of seed 1 at 26: the group means differ by 1 (within),
  // and the same fill moved by +1 < 2: within on both counts.
  write(d / "s1.json", record("prism", 1, 0.005, 26.0));
  h = analyse(d).halvings;
  ASSERT_EQ(h.size(), 1u);
  EXPECT_NEAR(h[0].paired_change_deg, 1.0, 1e-12);
  EXPECT_TRUE(*h[0].within_scatter);
  EXPECT_TRUE(*h[0].paired_within_scatter);

  // One pile per speed: no verdict, and no shared fill.
  const auto one = tempDir("halving_one");
  write(one / "a.json", record("prism", 1, 0.01, 25.0));
  write(one / "b.json", record("prism", 2, 0.005, 25.1));
  const auto a = analyse(one);
  ASSERT_EQ(a.halvings.size(), 1u);
  EXPECT_FALSE(a.halvings[0].within_scatter.has_value());
  EXPECT_EQ(a.halvings[0].paired, 0);
  EXPECT_FALSE(a.halvings[0].paired_within_scatter.has_value());
  EXPECT_NE(metering::summaryMarkdown(a.recs, a.groups, a.halvings).find("no verdict"), std::string::npos);
  fs::remove_all(d);
  fs::remove_all(one);
}

TEST(ReposeSummary, PilesNotAtRestAreCountedButLeftOutOfTheStatistics) {
  const auto d = tempDir("unsettled");
  write(d / "a.json", record("spherical", 1, 0.01, 21.0));
  write(d / "b.json", record("spherical", 2, 0.01, 23.0));
  auto c = record("spherical", 3, 0.01, 40.0);
  c["settled"] = false;  // hit the time limit
  write(d / "c.json", c);
  auto e = record("spherical", 4, 0.01, 0.0);
  e["angle_deg"] = nullptr;  // no pile to measure
  write(d / "e.json", e);
  const auto a = analyse(d);
  ASSERT_EQ(a.groups.size(), 1u);
  const auto& g = a.groups[0];
  EXPECT_EQ(g.members.size(), 4u);
  EXPECT_EQ(g.measured, 2);
  EXPECT_EQ(g.settled, 3);
  EXPECT_DOUBLE_EQ(g.mean_deg, 22.0);
  EXPECT_NEAR(*g.sd_deg, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(g.carried, 0);  // records without the key: none carried
  fs::remove_all(d);
}

TEST(ReposeSummary, SeedsCarriedByTheTubeAreCountedAndShown) {
  const auto d = tempDir("carried");
  auto a = record("spherical", 1, 0.01, 21.0);
  a["seeds_carried_by_tube"] = 2;
  write(d / "a.json", a);
  auto b = record("spherical", 2, 0.01, 23.0);
  b["seeds_carried_by_tube"] = 0;
  write(d / "b.json", b);
  auto c = record("spherical", 3, 0.01, 30.0);
  c["settled"] = false;  // not in the statistics: neither are its carried seeds
  c["seeds_carried_by_tube"] = 4;
  write(d / "c.json", c);
  const auto an = analyse(d);
  ASSERT_EQ(an.groups.size(), 1u);
  EXPECT_EQ(an.recs[0].carried, 2);
  EXPECT_EQ(an.groups[0].carried, 2);
  const std::string md = metering::summaryMarkdown(an.recs, an.groups, an.halvings);
  EXPECT_NE(md.find("Seeds left in the rising tube"), std::string::npos) << md;
  EXPECT_NE(md.find("seed 1: 2"), std::string::npos) << md;
  EXPECT_NE(md.find("seed 3: 4"), std::string::npos) << md;  // shown for every pile, measured or not
  EXPECT_EQ(md.find("seed 2: 0"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(metering::summaryJson(an.recs, an.groups, an.halvings));
  EXPECT_EQ(j["groups"][0]["seeds_carried_by_tube"], 2);
  EXPECT_EQ(j["groups"][0]["runs"][2]["seeds_carried_by_tube"], 4);
  // A count that is not a number of seeds is an error naming the key.
  c["seeds_carried_by_tube"] = -1;
  write(d / "c.json", c);
  try {
    metering::readReposeRecords({d});
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seeds_carried_by_tube"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(ReposeSummary, MixRecordsKeepTheirInterShapePairs) {
  const auto d = tempDir("mix");
  auto a = record("mix", 1, 0.01, 26.0);
  a["mix_ratio"] = {50.0, 50.0, 0.0};
  a["rolling_friction"] = paperTable("mix");
  auto b = a;
  b["seed"] = 2;
  b["mix_ratio"] = {1.0, 1.0, 0.0};  // the same fractions
  auto c = a;
  c["seed"] = 3;
  for (auto& e : c["rolling_friction"])
    if (e["pair"][0] == "horse-tooth" && e["pair"][1] == "prism") e["mu_r"] = 0.02;  // the swept pair differs
  auto e = a;
  e["seed"] = 4;
  for (auto& x : e["rolling_friction"])
    if (x["pair"][0] == "prism" && x["pair"][1] == "spherical") x["mu_r"] = 0.5;  // no spherical seeds
  write(d / "a.json", a);
  write(d / "b.json", b);
  write(d / "c.json", c);
  write(d / "e.json", e);
  const auto recs = metering::readReposeRecords({d});
  const auto groups = metering::groupReposeRecords(recs);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].members.size(), 3u);  // a, b, e
  EXPECT_EQ(recs[groups[1].members[0]].seed, 3u);
  EXPECT_EQ(recs[groups[0].members[0]].rolling_friction.size(), 3u);  // hh, hp, pp
  EXPECT_NE(groups[0].label.find("50:50:0 %"), std::string::npos);
  fs::remove_all(d);
}

TEST(ReposeSummary, LiftSpeedChartPlotsEachTestAtItsSpeeds) {
  const auto d = tempDir("chart");
  write(d / "f1.json", record("prism", 1, 0.01, 25.0));
  write(d / "f2.json", record("prism", 2, 0.01, 27.0));
  write(d / "s1.json", record("prism", 1, 0.005, 28.0));
  auto moving = record("prism", 3, 0.005, 10.0);
  moving["settled"] = false;  // not a repose angle: not plotted
  write(d / "s3.json", moving);
  write(d / "h.json", record("horse-tooth", 1, 0.01, 26.0));  // one speed only: no series
  const auto a = analyse(d);
  const auto chart = metering::liftSpeedChart(a.recs, a.groups);
  ASSERT_EQ(chart.series.size(), 2u);  // the prism piles and their means
  const auto& piles = chart.series[0];
  const auto& means = chart.series[1];
  EXPECT_EQ(piles.x, (std::vector<double>{0.005, 0.01, 0.01}));
  EXPECT_EQ(piles.y, (std::vector<double>{28.0, 25.0, 27.0}));
  EXPECT_EQ(means.x, (std::vector<double>{0.005, 0.01}));
  EXPECT_DOUBLE_EQ(means.y[0], 28.0);
  EXPECT_DOUBLE_EQ(means.y[1], 26.0);
  EXPECT_DOUBLE_EQ(means.y_err[0], 0.0);             // one pile: no bar
  EXPECT_NEAR(means.y_err[1], std::sqrt(2.0), 1e-12);  // sd of 25 and 27
  EXPECT_NE(means.label.find("prism"), std::string::npos);
  EXPECT_EQ(means.label.find("lift"), std::string::npos) << means.label;
  EXPECT_NE(metering::renderSvg(chart).find("<svg"), std::string::npos);
  fs::remove(d / "s1.json");
  fs::remove(d / "s3.json");
  const auto b = analyse(d);
  EXPECT_TRUE(metering::liftSpeedChart(b.recs, b.groups).series.empty());
  fs::remove_all(d);
}

TEST(ReposeSummary, RunsOfAnotherScenarioFormTheirOwnGroup) {
  const auto d = tempDir("scenario");
  metering::ReposeConfig defaults;
  metering::ReposeConfig slower_fill;
  slower_fill.rate = 250.0;
  ASSERT_NE(metering::reposeScenarioDigest(defaults), metering::reposeScenarioDigest(slower_fill));
  auto legacy = record("horse-tooth", 1, 0.01, 25.0);  // before the key: taken as the defaults
  auto a = record("horse-tooth", 2, 0.01, 27.0);
  a["scenario_digest"] = metering::reposeScenarioDigest(defaults);
  auto b = record("horse-tooth", 3, 0.01, 29.0);
  b["scenario_digest"] = metering::reposeScenarioDigest(slower_fill);
  b["scenario"] = nlohmann::json::parse(metering::reposeScenario(slower_fill));
  write(d / "legacy.json", legacy);
  write(d / "a.json", a);
  write(d / "b.json", b);
  const auto x = analyse(d);
  ASSERT_EQ(x.groups.size(), 2u);
  EXPECT_EQ(x.groups[0].members.size(), 2u);  // a and the legacy record
  EXPECT_DOUBLE_EQ(x.groups[0].mean_deg, 26.0);
  EXPECT_EQ(x.groups[0].label.find("scenario"), std::string::npos) << x.groups[0].label;
  EXPECT_EQ(x.recs[x.groups[1].members[0]].seed, 3u);
  const std::string tag = "scenario " + metering::reposeScenarioDigest(slower_fill).substr(0, 8);
  EXPECT_NE(x.groups[1].label.find(tag + " (rate_per_s 250.0)"), std::string::npos) << x.groups[1].label;
  // The label names every key that differs, sorted, including one the defaults lack.
  metering::ReposeConfig adaptive_slow = slower_fill;
  adaptive_slow.adaptive_lift_step = true;
  auto c = record("horse-tooth", 5, 0.01, 28.0);
  c["scenario_digest"] = metering::reposeScenarioDigest(adaptive_slow);
  c["scenario"] = nlohmann::json::parse(metering::reposeScenario(adaptive_slow));
  write(d / "c.json", c);
  const auto y = analyse(d);
  ASSERT_EQ(y.groups.size(), 3u);
  bool found = false;
  for (const auto& g : y.groups)
    found = found ||
            g.label.find(" (lift_time_step {\"adaptive_check_steps\":100}, rate_per_s 250.0)") != std::string::npos;
  EXPECT_TRUE(found) << y.groups[2].label;
  fs::remove(d / "c.json");
  // Two lift-step factors: told apart by their values, not only by digest.
  for (double f : {0.99, 1.5}) {
    metering::ReposeConfig scaled;
    scaled.lift_step_factor = f;
    auto r = record("horse-tooth", 6, 0.01, 28.0);
    r["scenario_digest"] = metering::reposeScenarioDigest(scaled);
    r["scenario"] = nlohmann::json::parse(metering::reposeScenario(scaled));
    write(d / ("f" + std::to_string(f) + ".json"), r);
  }
  const auto z = analyse(d);
  ASSERT_EQ(z.groups.size(), 4u);
  int factors = 0;
  for (const auto& g : z.groups)
    factors += (g.label.find("(lift_step_factor 0.99)") != std::string::npos) +
               (g.label.find("(lift_step_factor 1.5)") != std::string::npos);
  EXPECT_EQ(factors, 2);
  for (double f : {0.99, 1.5}) fs::remove(d / ("f" + std::to_string(f) + ".json"));
  auto bad = record("horse-tooth", 4, 0.01, 25.0);
  bad["scenario_digest"] = 7;
  write(d / "bad.json", bad);
  EXPECT_THROW(metering::readReposeRecords({d / "bad.json"}), dem::InputError);
  fs::remove_all(d);
}

TEST(ReposeSummary, LiftPhaseSettingsAreComparedOnTheSameFills) {
  const auto d = tempDir("liftphase");
  metering::ReposeConfig adaptive;
  adaptive.adaptive_lift_step = true;
  metering::ReposeConfig adaptive_slow_fill = adaptive;
  adaptive_slow_fill.rate = 250.0;
  // Every run: a fill of 1 000 steps, lifting at 2.1 s; the adaptive runs record their lift steps.
  auto rec = [&](std::uint64_t seed, double lift, double angle, const metering::ReposeConfig* cfg, long steps) {
    auto r = record("horse-tooth", seed, lift, angle);
    r["steps"] = steps;
    r["wall_time_s"] = 0.001 * static_cast<double>(steps);
    r["lift_start_s"] = 2.1;
    if (cfg) {
      r["scenario_digest"] = metering::reposeScenarioDigest(*cfg);
      r["scenario"] = nlohmann::json::parse(metering::reposeScenario(*cfg));
      r["lift_time_step"] = {{"policy", "adaptive"}, {"steps", steps - 1000}};
    }
    return r;
  };
  // Default runs at 0.005 m/s: 28, 29, 30 (sd 1). Adaptive: seeds 1 and 2
  // (+0.5, -0.2: mean +0.15 < 1, within), seed 9 without a default partner.
  write(d / "f1.json", rec(1, 0.005, 28.0, nullptr, 4000));
  write(d / "f2.json", rec(2, 0.005, 29.0, nullptr, 4000));
  write(d / "f3.json", rec(3, 0.005, 30.0, nullptr, 4000));
  write(d / "a1.json", rec(1, 0.005, 28.5, &adaptive, 2000));
  write(d / "a2.json", rec(2, 0.005, 28.8, &adaptive, 2000));
  write(d / "a9.json", rec(9, 0.005, 35.0, &adaptive, 2000));
  // Not comparable: another lift speed (no default group there), and a run
  // whose fill differs too (rate): its seed does not mean the same fill.
  write(d / "o1.json", rec(1, 0.01, 20.0, &adaptive, 1000));
  write(d / "r1.json", rec(1, 0.005, 20.0, &adaptive_slow_fill, 2000));
  auto x = analyse(d);
  const auto c = metering::liftPhaseComparisons(x.recs, x.groups);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].keys, std::vector<std::string>{"lift_time_step"});
  ASSERT_EQ(c[0].pairs.size(), 2u);
  EXPECT_NEAR(c[0].mean_change_deg, 0.15, 1e-12);
  ASSERT_TRUE(c[0].change_sd_deg && c[0].scatter_deg && c[0].within_scatter);
  EXPECT_NEAR(*c[0].change_sd_deg, std::sqrt(0.245), 1e-12);  // changes 0.5 and -0.2 about 0.15
  EXPECT_NEAR(*c[0].scatter_deg, 1.0, 1e-12);
  EXPECT_TRUE(*c[0].within_scatter);
  // Lift steps: (4000 - 1000) / (2000 - 1000) = 3 per pair; wall time of the whole runs 4 / 2.
  ASSERT_TRUE(c[0].lift_step_ratio && c[0].wall_ratio);
  EXPECT_NEAR(*c[0].lift_step_ratio, 3.0, 1e-12);
  EXPECT_NEAR(*c[0].wall_ratio, 2.0, 1e-12);
  const std::string md = metering::summaryMarkdown(x.recs, x.groups, x.halvings, c);
  EXPECT_NE(md.find("| 2 (1, 2) | +0.50°, -0.20° | +0.15° | 1.00° | within the scatter | 3.00 | 2.00 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("): 2, mean change +0.15°, sd 0.49°, se 0.35°, t 0.43 on 1 dof, two-sided p 0.74 (not resolved from zero, "
                    "p >= 0.05)"),
            std::string::npos)
      << md;
  const auto j = nlohmann::json::parse(metering::summaryJson(x.recs, x.groups, x.halvings, c));
  ASSERT_EQ(j["lift_phase_comparisons"].size(), 1u);
  EXPECT_NEAR(j["lift_phase_comparisons"][0]["pairs"][1]["change_deg"].get<double>(), -0.2, 1e-12);

  // Seed 1 of the adaptive runs 3 degrees up: beyond the default scatter.
  write(d / "a1.json", rec(1, 0.005, 31.0, &adaptive, 2000));
  x = analyse(d);
  const auto c2 = metering::liftPhaseComparisons(x.recs, x.groups);
  ASSERT_EQ(c2.size(), 1u);
  EXPECT_NEAR(c2[0].mean_change_deg, 1.4, 1e-12);
  EXPECT_FALSE(*c2[0].within_scatter);

  // A rerun of seed 2 (another thread count): the default run of seed 2 is
  // in one pair only.
  auto rerun = rec(2, 0.005, 28.8, &adaptive, 2000);
  rerun["threads"] = 1;
  write(d / "a2b.json", rerun);
  x = analyse(d);
  ASSERT_EQ(metering::liftPhaseComparisons(x.recs, x.groups).at(0).pairs.size(), 2u);
  // Seed 2's default lifting later is another fill (not paired); a default
  // run without a wall time leaves the wall-time ratio out.
  auto f2 = rec(2, 0.005, 29.0, nullptr, 4000);
  f2["lift_start_s"] = 2.2;
  write(d / "f2.json", f2);
  auto f1 = rec(1, 0.005, 28.0, nullptr, 4000);
  f1.erase("wall_time_s");
  write(d / "f1.json", f1);
  x = analyse(d);
  const auto c3 = metering::liftPhaseComparisons(x.recs, x.groups);
  ASSERT_EQ(c3.size(), 1u);
  ASSERT_EQ(c3[0].pairs.size(), 1u);  // seed 1 only
  EXPECT_EQ(x.recs[c3[0].pairs[0].first].seed, 1u);
  EXPECT_FALSE(c3[0].wall_ratio.has_value());
  EXPECT_FALSE(c3[0].change_sd_deg.has_value());

  // A scaled lift step (--lift-step-factor) is a lift-phase setting of its
  // own: compared with the same default runs, separately from the adaptive ones.
  metering::ReposeConfig scaled;
  scaled.lift_step_factor = 0.99;
  auto s3 = rec(3, 0.005, 29.5, &scaled, 4030);
  s3["lift_time_step"] = {{"policy", "fill step x factor"}, {"factor", 0.99}, {"steps", 3030}};
  write(d / "s3.json", s3);
  x = analyse(d);
  const auto c4 = metering::liftPhaseComparisons(x.recs, x.groups);
  ASSERT_EQ(c4.size(), 2u);
  const auto& sc = c4[0].keys == std::vector<std::string>{"lift_step_factor"} ? c4[0] : c4[1];
  ASSERT_EQ(sc.keys, std::vector<std::string>{"lift_step_factor"});
  ASSERT_EQ(sc.pairs.size(), 1u);
  EXPECT_EQ(x.recs[sc.pairs[0].second].seed, 3u);
  EXPECT_NEAR(sc.mean_change_deg, -0.5, 1e-12);
  ASSERT_TRUE(sc.lift_step_ratio);
  EXPECT_NEAR(*sc.lift_step_ratio, 3000.0 / 3030.0, 1e-12);
  fs::remove_all(d);
}

TEST(ReposeSummary, ErrorsNameTheFileAndTheKey) {
  const auto d = tempDir("errors");
  auto bad = record("horse-tooth", 1, 0.01, 25.0);
  bad.erase("lift_speed_m_s");
  write(d / "bad.json", bad);
  try {
    metering::readReposeRecords({d / "bad.json"});
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find("lift_speed_m_s"), std::string::npos) << m;
  }
  // In a folder the same file is skipped; with nothing else there, nothing is found.
  EXPECT_THROW(metering::readReposeRecords({d}), dem::InputError);
  auto wrong = record("horse-tooth", 1, 0.01, 25.0);
  wrong["seeds"] = "many";
  write(d / "wrong.json", wrong);
  try {
    metering::readReposeRecords({d});  // a record with a bad value is an error even in a folder
    FAIL() << "expected an error";
  } catch (const dem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("wrong.json"), std::string::npos) << m;
    EXPECT_NE(m.find("'seeds'"), std::string::npos) << m;
  }
  write(d / "summary.json", nlohmann::json{{"sweep", nlohmann::json::array()}});
  EXPECT_THROW(metering::readReposeRecords({d / "summary.json"}), dem::InputError);  // named: an error
  EXPECT_THROW(metering::readReposeRecords({d / "none"}), dem::InputError);
  fs::remove_all(d);
}

TEST(ReposeSummary, UnidentifiedRecordsAreLeftOutAndCountedByReason) {
  // Records without a code_version or scenario_digest (made before the keys)
  // are dropped by default, with the count per reason; kept when asked.
  const auto d = tempDir("unidentified");
  metering::ReposeConfig defaults;
  auto full = record("horse-tooth", 1, 0.01, 27.0);
  full["code_version"] = "seeddem test";
  full["scenario_digest"] = metering::reposeScenarioDigest(defaults);
  auto no_version = record("horse-tooth", 2, 0.01, 26.0);
  no_version["scenario_digest"] = metering::reposeScenarioDigest(defaults);
  auto no_digest = record("horse-tooth", 3, 0.01, 28.0);
  no_digest["code_version"] = "seeddem test";
  const auto neither = record("horse-tooth", 4, 0.01, 25.0);
  write(d / "a.json", full);
  write(d / "b.json", no_version);
  write(d / "c.json", no_digest);
  write(d / "d.json", neither);
  auto recs = metering::readReposeRecords({d});
  ASSERT_EQ(recs.size(), 4u);
  auto kept = recs;
  const auto k = metering::dropUnidentified(kept, /*keep=*/true);
  EXPECT_EQ(kept.size(), 4u);
  EXPECT_EQ(k.total, 3);
  const auto u = metering::dropUnidentified(recs);
  ASSERT_EQ(recs.size(), 1u);
  EXPECT_EQ(recs[0].seed, 1u);
  EXPECT_EQ(u.total, 3);
  EXPECT_EQ(u.no_code_version, 2);
  EXPECT_EQ(u.no_scenario_digest, 2);
  const std::string msg = u.message(4);
  EXPECT_NE(msg.find("3 of 4 records left out"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--include-unidentified"), std::string::npos) << msg;
  EXPECT_EQ(metering::UnidentifiedRecords{}.message(4), "");
  fs::remove_all(d);
}

TEST(ReposeSummary, LiftSpeedCriterionIsAnIntervalStatementDecidedOnSameFills) {
  // Three fills (seeds 1-3) at both speeds. The independent-pile interval is
  // change -/+ t(0.975, 4) se; the same-fill interval is the paired t
  // interval, mean d -/+ t(0.975, 2) sd_d / sqrt(3), t(0.975, 2) = 4.3027.
  const auto d = tempDir("halving_ci");
  const double fast[3] = {25.0, 27.0, 29.0};
  auto run = [&](const double (&diff)[3]) {
    for (int k = 0; k < 3; ++k) {
      char f[16], s[16];
      std::snprintf(f, sizeof f, "f%d.json", k);
      std::snprintf(s, sizeof s, "s%d.json", k);
      write(d / f, record("prism", k + 1, 0.01, fast[k]));
      write(d / s, record("prism", k + 1, 0.005, fast[k] + diff[k]));
    }
    const auto h = analyse(d).halvings;
    EXPECT_EQ(h.size(), 1u);
    return h.empty() ? metering::LiftSpeedHalving{} : h[0];
  };
  const double t2 = 0.95 / std::sqrt(2 * 0.975 * 0.025);  // closed form for 2 dof
  // Differences 0.2, 0.1, 0.3: mean 0.2, sd 0.1 -> [0.2 -/+ 4.3027 * 0.0577] inside +-1: quasi-static.
  auto h = run({0.2, 0.1, 0.3});
  ASSERT_TRUE(h.paired_ci_deg && h.change_ci_deg && h.quasi_static);
  EXPECT_NEAR(h.paired_ci_deg->first, 0.2 - t2 * 0.1 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(h.paired_ci_deg->second, 0.2 + t2 * 0.1 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(h.change_ci_deg->second - h.change_deg, metering::studentTQuantile(0.975, 4) * *h.change_se_deg, 1e-9);
  EXPECT_TRUE(*h.quasi_static);
  EXPECT_TRUE(h.decided_on_pairs);
  // The independent piles alone could not decide it (pooled sd ~2 deg).
  EXPECT_LT(h.change_ci_deg->first, -metering::liftSpeedTolerance());
  // Every fill 2 deg higher: the interval lies beyond +1: the criterion fails.
  h = run({2.0, 2.1, 1.9});
  ASSERT_TRUE(h.quasi_static);
  EXPECT_FALSE(*h.quasi_static);
  // 0.9 +- 0.25: resolved from zero but straddling +1: not decided either way.
  h = run({0.8, 1.0, 0.9});
  ASSERT_TRUE(h.paired_ci_deg);
  EXPECT_GT(h.paired_ci_deg->first, 0.0);
  EXPECT_FALSE(h.quasi_static.has_value());
  // Scattered same-fill changes: neither inside +-1 nor away from 0: not decided.
  h = run({-1.0, 1.5, 0.2});
  EXPECT_FALSE(h.quasi_static.has_value());
  const auto a = analyse(d);
  EXPECT_NE(metering::summaryMarkdown(a.recs, a.groups, a.halvings).find("not decided (same fills)"),
            std::string::npos);
  fs::remove_all(d);
}

TEST(ReposeSummary, TheValidationRecordsStillReadAndGroup) {
  // Every record in docs/validation/ must stay readable by the current code
  // (the project's results rest on them), and the identified ones are those
  // that carry both keys, counted here independently of the reader.
  const fs::path dir = fs::path(SEEDDEM_SOURCE_DIR) / "docs/validation";
  int files = 0, with_both = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    ++files;
    std::ifstream in(e.path());
    const auto j = nlohmann::json::parse(in);
    if (j.contains("code_version") && j.contains("scenario_digest")) ++with_both;
  }
  ASSERT_GT(files, 0);
  auto recs = metering::readReposeRecords({dir});
  EXPECT_EQ(static_cast<int>(recs.size()), files);
  const auto groups = metering::groupReposeRecords(recs);
  EXPECT_GT(groups.size(), 5u);
  const auto u = metering::dropUnidentified(recs);
  EXPECT_EQ(static_cast<int>(recs.size()), with_both);
  EXPECT_EQ(u.total, files - with_both);
}
