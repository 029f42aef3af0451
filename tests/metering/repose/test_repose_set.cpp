// `seeddem repose --set NAME=VALUE` (issue 20): parameters addressed by name
// through the one registry (metering/experiment/Parameters.hpp). A setting
// changes exactly the entries it addresses; --mu-r and --mu-r-pair are
// shorthands on the same path; bad names, values and names that do not
// apply are refused with the option and what it takes; the run key holds
// the settings (and is today's without them); a record with them reads back.
#include "dem/Types.hpp"
#include "metering/experiment/Parameters.hpp"
#include "metering/repose/ReposeAngle.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/scenario/Scenario.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <tuple>

using namespace seeddem;
namespace fs = std::filesystem;

namespace {

const fs::path kPaper = fs::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml";

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Every value of a material table by name: "material(X).density", "pair(A,B).restitution", ...
std::map<std::string, double> values(const dem::MaterialTable& mt) {
  std::map<std::string, double> out;
  for (int i = 0; i < mt.size(); ++i) {
    const auto& m = mt.material(i);
    out["material(" + m.name + ").density"] = m.density;
    out["material(" + m.name + ").shear_modulus"] = m.shear_modulus;
    out["material(" + m.name + ").poisson_ratio"] = m.poisson_ratio;
  }
  for (int i = 0; i < mt.size(); ++i)
    for (int j = i; j < mt.size(); ++j) {
      if (!mt.hasPair(i, j)) continue;
      std::string a = mt.material(i).name, b = mt.material(j).name;
      if (b < a) std::swap(a, b);
      const auto& p = mt.pair(i, j).params;
      const std::string n = "pair(" + a + "," + b + ").";
      out[n + "restitution"] = p.restitution;
      out[n + "static_friction"] = p.static_friction;
      out[n + "rolling_friction"] = p.rolling_friction;
      out[n + "rolling_model"] = static_cast<double>(p.rolling_model);
      out[n + "rolling_damping"] = p.rolling_damping;
      out[n + "cohesion_energy_density"] = p.cohesion_energy_density;
    }
  return out;
}

/// The entries of `got` that differ (bitwise) from the parameter file's, as name -> value.
std::map<std::string, double> changed(const dem::MaterialTable& got, const fs::path& file = kPaper) {
  const auto base = values(metering::loadMaterials(file)), now = values(got);
  EXPECT_EQ(base.size(), now.size());
  std::map<std::string, double> out;
  for (const auto& [k, v] : now) {
    const auto it = base.find(k);
    if (it == base.end() || !sameBits(it->second, v)) out[k] = v;
  }
  return out;
}

metering::ReposeConfig withSets(const std::string& shape, std::initializer_list<const char*> sets) {
  metering::ReposeConfig c;
  c.shape = shape;
  for (const char* s : sets) metering::addReposeSetting(c, s);
  return c;
}

/// The message of the InputError `f` throws ("" if none).
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const dem::InputError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(ReposeSet, ChangesExactlyTheAddressedPairs) {
  // One pair: that value only, every other value of the file bitwise as read.
  {
    const auto c = withSets("prism", {"pair(prism,prism).rolling_friction=0.01"});
    const auto d = changed(metering::reposeMaterials(c));
    EXPECT_EQ(d, (std::map<std::string, double>{{"pair(prism,prism).rolling_friction", 0.01}}));
  }
  // A group: every seed-wall pair of the file (also the seeds a run does not use), nothing else.
  {
    const auto c = withSets("mix", {"pair(seed,wall).static_friction=0.3"});
    const auto d = changed(metering::reposeMaterials(c));
    EXPECT_EQ(d, (std::map<std::string, double>{{"pair(horse-tooth,plexiglass).static_friction", 0.3},
                                                {"pair(plexiglass,prism).static_friction", 0.3},
                                                {"pair(plexiglass,spherical).static_friction", 0.3}}));
  }
  // Several settings of different entries, a choice, a material.
  {
    const auto c = withSets("mix", {"pair(horse-tooth,prism).restitution=0.5", "pair(prism,horse-tooth).rolling_model=epsd",
                                    "material(spherical).density=1300", "pair(seed,seed).cohesion_energy_density=2e4"});
    const auto d = changed(metering::reposeMaterials(c));
    std::map<std::string, double> want{{"pair(horse-tooth,prism).restitution", 0.5},
                                       {"pair(horse-tooth,prism).rolling_model", static_cast<double>(dem::RollingModel::Epsd)},
                                       {"material(spherical).density", 1300.0}};
    for (const char* p : {"pair(horse-tooth,horse-tooth)", "pair(horse-tooth,prism)", "pair(horse-tooth,spherical)",
                          "pair(prism,prism)", "pair(prism,spherical)", "pair(spherical,spherical)"})
      want[std::string(p) + ".cohesion_energy_density"] = 2e4;
    EXPECT_EQ(d, want);
  }
  // The stiffness scale after the settings, as before (every material but plexiglass).
  {
    auto c = withSets("prism", {"pair(prism,prism).static_friction=0.25"});
    c.stiffness_scale = 0.5;
    const auto d = changed(metering::reposeMaterials(c));
    EXPECT_EQ(d.at("pair(prism,prism).static_friction"), 0.25);
    EXPECT_EQ(d.at("material(prism).shear_modulus"), 0.5 * 1.37e8);
    EXPECT_EQ(d.count("material(plexiglass).shear_modulus"), 0u);
  }
  // Seeds and procedure: the config's own fields, the parameter file untouched.
  {
    const auto c = withSets("prism", {"seeds.size_scale=1.1", "seeds.thickness_scale(prism)=0.9",
                                      "procedure.lift_speed=0.003"});
    EXPECT_EQ(c.seed_scale.size, 1.1);
    EXPECT_EQ(c.seed_scale.thickness[1], 0.9);
    EXPECT_EQ(c.lift_speed, 0.003);
    EXPECT_TRUE(changed(metering::reposeMaterials(c)).empty());
  }
}

TEST(ReposeSet, MuRIsAShorthandOfTheRollingFrictionSetting) {
  // A file with one seed material: --mu-r X is pair(seed,seed).rolling_friction = X.
  const auto dir = fs::temp_directory_path() / ("seeddem_set_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "spherical.toml") << "[materials.spherical]\ndensity = 1197.0\nshear_modulus = 1.37e8\n"
                                           "poisson_ratio = 0.4\n[materials.plexiglass]\ndensity = 2700.0\n"
                                           "shear_modulus = 2.5e10\npoisson_ratio = 0.4\n"
                                           "[[pairs]]\nmaterials = [\"spherical\", \"spherical\"]\nrestitution = 0.37\n"
                                           "static_friction = 0.2\nrolling_friction = 0.047\n"
                                           "[[pairs]]\nmaterials = [\"spherical\", \"plexiglass\"]\nrestitution = 0.7\n"
                                           "static_friction = 0.459\nrolling_friction = 0.0931\n";
  for (const char* shape : {"spherical", "sphere"}) {
    metering::ReposeConfig a;
    a.shape = shape;
    a.params = dir / "spherical.toml";
    a.mu_r = 0.0123;
    metering::ReposeConfig b = withSets(shape, {"pair(seed,seed).rolling_friction=0.0123"});
    b.params = a.params;
    EXPECT_EQ(values(metering::reposeMaterials(a)), values(metering::reposeMaterials(b))) << shape;
    EXPECT_EQ(changed(metering::reposeMaterials(a), a.params),
              (std::map<std::string, double>{{"pair(spherical,spherical).rolling_friction", 0.0123}}));
  }
  fs::remove_all(dir);
  // The paper's file (inter-shape pairs too): --mu-r is the shape's own pair,
  // for a mix every shape's own pair, not the inter-shape ones.
  {
    metering::ReposeConfig a;
    a.shape = "horse-tooth";
    a.mu_r = 0.02;
    const auto b = withSets("horse-tooth", {"pair(horse-tooth,horse-tooth).rolling_friction=0.02"});
    EXPECT_EQ(values(metering::reposeMaterials(a)), values(metering::reposeMaterials(b)));
  }
  {
    metering::ReposeConfig a;
    a.shape = "mix";
    a.mu_r = 0.02;
    a.pair_mu_r = {{"horse-tooth", "prism", 0.005}};
    const auto b = withSets("mix", {"pair(horse-tooth,horse-tooth).rolling_friction=0.02",
                                    "pair(prism,prism).rolling_friction=0.02",
                                    "pair(spherical,spherical).rolling_friction=0.02",
                                    "pair(horse-tooth,prism).rolling_friction=0.005"});
    EXPECT_EQ(values(metering::reposeMaterials(a)), values(metering::reposeMaterials(b)));
    EXPECT_EQ(changed(metering::reposeMaterials(a)).size(), 4u);
  }
  // Bitwise the table the shorthands gave before they went through the
  // registry: the file as loaded with the one value replaced.
  {
    metering::ReposeConfig a;
    a.shape = "prism";
    a.mu_r = 0.1 / 3.0;  // no short decimal
    const auto got = metering::reposeMaterials(a);
    const auto k = *got.find("prism");
    EXPECT_TRUE(sameBits(got.pair(k, k).params.rolling_friction, 0.1 / 3.0));
    EXPECT_EQ(changed(got).size(), 1u);
  }
  // One entry set twice (a shorthand and --set, or two --set) is refused, naming both.
  {
    metering::ReposeConfig a = withSets("prism", {"pair(seed,seed).rolling_friction=0.01"});
    a.mu_r = 0.02;
    const auto m = refusal([&] { (void)metering::reposeMaterials(a); });
    EXPECT_TRUE(has(m, "pair(prism,prism).rolling_friction is set twice")) << m;
    EXPECT_TRUE(has(m, "--mu-r 0.02")) << m;
    EXPECT_TRUE(has(m, "--set 'pair(seed,seed).rolling_friction=0.01'")) << m;
    const auto b = withSets("mix", {"pair(seed,wall).restitution=0.6", "pair(prism,plexiglass).restitution=0.5"});
    EXPECT_TRUE(has(refusal([&] { (void)metering::reposeMaterials(b); }), "is set twice")) << "overlapping groups";
    metering::ReposeConfig c;
    metering::addReposeSetting(c, "seeds.size_scale=1.1");
    EXPECT_TRUE(has(refusal([&] { metering::addReposeSetting(c, "seeds.size_scale=1.2"); }), "set twice"));
  }
}

TEST(ReposeSet, BadNamesValuesAndNamesThatDoNotApplyAreRefused) {
  auto message = [](const char* text, const std::string& shape = "prism") {
    return refusal([&] {
      metering::ReposeConfig c;
      c.shape = shape;
      metering::addReposeSetting(c, text);
      (void)metering::reposeMaterials(c);
    });
  };
  const std::string takes = "seeddem repose --set takes pair(A,B).static_friction";
  struct Case {
    const char* text;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"pair(prism,prism).rolling_friction", {"--set 'pair(prism,prism).rolling_friction'", "expected NAME=VALUE", takes}},
      {"friction=0.3", {"--set 'friction=0.3'", "not a parameter name", takes}},
      {"pair(prism,prism).roling_friction=0.01", {"unknown pair key 'roling_friction'", takes}},
      {"material(prism).youngs=1e8", {"unknown material key 'youngs'"}},
      {"seeds.thickness_scale(cube)=1.1", {"unknown seed shape"}},
      {"comparison.angle_band=10:90", {"comparison.angle_band does not apply to seeddem repose", "--angle-band", takes}},
      {"pair(prism,prism).rolling_friction=abc", {"'abc' is not a number"}},
      {"pair(prism,prism).rolling_friction=-0.1", {"pair(prism,prism).rolling_friction: expected a friction coefficient >= 0, got -0.1"}},
      {"pair(seed,seed).restitution=1.5", {"expected a restitution coefficient in (0, 1]"}},
      {"material(prism).density=0", {"expected a density > 0"}},
      {"seeds.size_scale=3", {"expected a factor in [0.5, 2]"}},
      {"procedure.lift_speed=-1", {"expected a lift speed > 0"}},
      {"pair(prism,prism).rolling_model=sticky", {"unknown rolling model 'sticky'", "standard"}},
      {"pair(prism,steel).static_friction=0.3", {"no [[pairs]] entry", "materials: horse-tooth, plexiglass, prism, spherical"}},
      {"pair(horse-tooth,horse-tooth).static_friction=0.3", {"addresses only pairs this run does not use", "horse-tooth-horse-tooth"}},
      {"material(spherical).density=1300", {"addresses only materials this run does not use"}},
  };
  for (const auto& c : cases) {
    const std::string m = message(c.text);
    EXPECT_FALSE(m.empty()) << c.text;
    for (const auto& p : c.parts) EXPECT_TRUE(has(m, p)) << c.text << "\n  message: " << m << "\n  lacks: " << p;
  }
  // A --set shear modulus beside --stiffness-scale, which would scale it.
  {
    auto c = withSets("prism", {"material(prism).shear_modulus=1e8"});
    c.stiffness_scale = 0.5;
    EXPECT_TRUE(has(refusal([&] { (void)metering::reposeMaterials(c); }), "--stiffness-scale 0.5 would multiply"));
  }
  // Accepted: a group with one used pair, a wall material, both spellings of a pair.
  EXPECT_EQ(message("pair(seed,seed).static_friction=0.3"), "");
  EXPECT_EQ(message("material(wall).shear_modulus=2e10"), "");
  EXPECT_EQ(message("pair(plexiglass,prism).rolling_friction=0.05"), "");
}

TEST(ReposeSet, RunKeysHoldTheSettingsAndAreTodaysWithout) {
  const metering::ReposeConfig base;
  const auto k0 = nlohmann::json::parse(metering::reposeRunKey(base));
  EXPECT_FALSE(k0.contains("parameters_set"));
  // Seeds and the lift speed are their own keys: no parameters_set for them either.
  const auto ks = nlohmann::json::parse(metering::reposeRunKey(withSets("horse-tooth", {"seeds.size_scale=1.1"})));
  EXPECT_FALSE(ks.contains("parameters_set"));
  EXPECT_EQ(ks["seed_scale"]["size"], 1.1);
  metering::ReposeConfig by_option;
  by_option.seed_scale.size = 1.1;
  EXPECT_EQ(metering::reposeRunKey(by_option), ks.dump()) << "--size-scale 1.1 and --set seeds.size_scale=1.1: one run";
  // Every parameter-file setting enters the key: different settings, different keys.
  const std::string a = metering::reposeRunKey(withSets("horse-tooth", {"pair(seed,wall).static_friction=0.3"}));
  const std::string b = metering::reposeRunKey(withSets("horse-tooth", {"pair(seed,wall).static_friction=0.31"}));
  const std::string c = metering::reposeRunKey(withSets("horse-tooth", {"pair(seed,wall).restitution=0.3"}));
  const std::string d = metering::reposeRunKey(
      withSets("horse-tooth", {"pair(seed,wall).static_friction=0.3", "material(horse-tooth).density=1300"}));
  for (const auto& k : {a, b, c, d}) EXPECT_NE(k, k0.dump());
  EXPECT_NE(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
  EXPECT_EQ(nlohmann::json::parse(a)["parameters_set"], nlohmann::json({{"pair(seed,wall).static_friction", 0.3}}));
  // The canonical name: a pair in either order is one run.
  EXPECT_EQ(metering::reposeRunKey(withSets("horse-tooth", {"pair(wall,seed).static_friction=0.3"})), a);
  // The settings of the parameter file are part of the scenario (summaries
  // group them apart), except the seed-seed rolling friction, which the
  // record's rolling_friction table carries.
  const std::string s0 = metering::reposeScenarioDigest(base);
  EXPECT_NE(metering::reposeScenarioDigest(withSets("horse-tooth", {"pair(seed,wall).static_friction=0.3"})), s0);
  EXPECT_EQ(metering::reposeScenarioDigest(withSets("horse-tooth", {"pair(seed,seed).rolling_friction=0.01"})), s0);
}

TEST(ReposeSet, ARecordWithSettingsReadsBack) {
  auto cfg = withSets("prism", {"pair(prism,prism).rolling_friction=0.01", "pair(seed,wall).rolling_model=epsd",
                                "seeds.size_scale=1.05"});
  metering::ReposeResult r;
  r.seeds = 10;
  r.settled = true;
  r.rolling_friction = metering::rollingFrictionTable(metering::reposeMaterials(cfg));
  const auto file = fs::temp_directory_path() / ("seeddem_set_record_" + std::to_string(::getpid()) + ".json");
  metering::writeReposeRecord(file, cfg, r, {{"run_key", metering::reposeRunKey(cfg)}});
  const auto back = metering::readReposeRecordFile(file);
  EXPECT_FALSE(back.legacy);
  const nlohmann::json want{{"pair(prism,prism).rolling_friction", 0.01},
                            {"pair(seed,wall).rolling_model", "epsd"},
                            {"seeds.size_scale", 1.05}};
  EXPECT_EQ(back.json["parameters_set"], want);
  // The existing keys as they were: the rolling-friction table holds the value used.
  bool found = false;
  for (const auto& e : back.json["rolling_friction"])
    if (e["pair"] == nlohmann::json({"prism", "prism"})) {
      found = true;
      EXPECT_EQ(e["mu_r"], 0.01);
    }
  EXPECT_TRUE(found);
  EXPECT_EQ(back.json["seed_scale"]["size"], 1.05);
  EXPECT_FALSE(back.json.contains("mu_r"));
  // The settings read back are the ones written.
  const auto set = metering::experiment::settingsFromJson(back.json["parameters_set"], file.string() + ": ");
  ASSERT_EQ(set.size(), 3u);
  EXPECT_EQ(metering::experiment::settingsJson(set), want);
  // A damaged parameters_set is refused, naming the file and the entry.
  auto j = back.json;
  j["parameters_set"] = {{"pair(prism,prism).rolling_fricton", 0.01}};
  std::ofstream(file) << j.dump();
  try {
    (void)metering::readReposeRecordFile(file);
    ADD_FAILURE() << "a bad parameters_set was read";
  } catch (const metering::ReposeRecordError& e) {
    EXPECT_EQ(e.kind, metering::ReposeRecordError::Kind::Invalid);
    EXPECT_TRUE(has(e.what(), file.string())) << e.what();
    EXPECT_TRUE(has(e.what(), "rolling_fricton")) << e.what();
  }
  fs::remove(file);
  // A record without settings has no such key.
  EXPECT_FALSE(metering::reposeRecord(metering::ReposeConfig{}, r).contains("parameters_set"));
}

// The registry's defaults for an unset lift speed and angle band are the repose test's.
TEST(ReposeSet, RegistryDefaultsAreTheReposeTestsDefaults) {
  EXPECT_EQ(metering::ReposeConfig{}.lift_speed, metering::experiment::kDefaultLiftSpeed);
  EXPECT_EQ(metering::ReposeAngleOptions{}.band_low, metering::experiment::kDefaultAngleBandLow);
  EXPECT_EQ(metering::ReposeAngleOptions{}.band_high, metering::experiment::kDefaultAngleBandHigh);
}

// The command line: --set reaches the registry, its refusals exit with status 2
// and the message, before any simulation.
TEST(ReposeSet, CommandLineRefusesBadSettingsBeforeTheRun) {
  const auto out = fs::temp_directory_path() / ("seeddem_set_cli_" + std::to_string(::getpid()) + ".txt");
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(SEEDDEM_SEEDDEM_EXE) + " repose " + args + " > " + out.string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    std::ifstream in(out);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return std::make_pair(WEXITSTATUS(status), text);
  };
  {
    const auto [rc, text] = run("--shape prism --set 'pair(prism,prism).rolling_friction=-1'");
    EXPECT_EQ(rc, 2) << text;
    EXPECT_TRUE(has(text, "--set 'pair(prism,prism).rolling_friction=-1'")) << text;
  }
  {
    const auto [rc, text] = run("--shape prism --mu-r 0.01 --set 'pair(prism,prism).rolling_friction=0.02'");
    EXPECT_EQ(rc, 2) << text;
    EXPECT_TRUE(has(text, "is set twice")) << text;
  }
  {
    const auto [rc, text] = run("--shape prism --size-scale 1.1 --set seeds.size_scale=1.2");
    EXPECT_EQ(rc, 2) << text;
    EXPECT_TRUE(has(text, "--size-scale sets it too")) << text;
  }
  {
    const auto [rc, text] = run("--shape prism --set comparison.angle_band=10:90");
    EXPECT_EQ(rc, 2) << text;
    EXPECT_TRUE(has(text, "does not apply to seeddem repose")) << text;
  }
  fs::remove(out);
}
