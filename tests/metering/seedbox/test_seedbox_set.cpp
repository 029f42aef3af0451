// `seeddem seedbox --set NAME=VALUE` (issue 20): the seed-box drop takes the
// registry's parameters of the parameter file and the seeds; a setting
// changes exactly the entries it addresses, enters the run and test keys
// (which are today's without settings), and the record says which.
#include "dem/Types.hpp"
#include "metering/experiment/Parameters.hpp"
#include "metering/experiment/RunRecord.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/seedbox/SeedboxTest.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

using namespace seeddem;
using namespace seeddem::metering;
namespace fs = std::filesystem;

namespace {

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

TEST(SeedboxSet, ChangesExactlyTheAddressedPairsAndEntersTheKeys) {
  seedbox::SeedboxConfig base;
  const auto mt0 = loadMaterials(fs::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml");
  seedbox::SeedboxConfig c = base;
  seedbox::addSeedboxSetting(c, "pair(prism,spherical).static_friction=0.35");
  const auto mt = seedbox::seedboxMaterials(c);
  ASSERT_EQ(mt.size(), mt0.size());
  int differing = 0;
  for (int i = 0; i < mt.size(); ++i) {
    EXPECT_EQ(mt.material(i).name, mt0.material(i).name);
    EXPECT_EQ(mt.material(i).shear_modulus, mt0.material(i).shear_modulus);
    EXPECT_EQ(mt.material(i).density, mt0.material(i).density);
    for (int j = i; j < mt.size(); ++j) {
      ASSERT_EQ(mt.hasPair(i, j), mt0.hasPair(i, j));
      if (!mt.hasPair(i, j)) continue;
      const auto &p = mt.pair(i, j).params, &q = mt0.pair(i, j).params;
      const bool addressed = (mt.material(i).name == "prism" && mt.material(j).name == "spherical") ||
                             (mt.material(j).name == "prism" && mt.material(i).name == "spherical");
      EXPECT_EQ(p.static_friction, addressed ? 0.35 : q.static_friction);
      EXPECT_EQ(p.restitution, q.restitution);
      EXPECT_EQ(p.rolling_friction, q.rolling_friction);
      EXPECT_EQ(p.rolling_model, q.rolling_model);
      differing += p.static_friction != q.static_friction;
    }
  }
  EXPECT_EQ(differing, 1);
  // Keys: today's without settings, the settings in them with.
  const auto k0 = seedbox::seedboxRunKey(base), k1 = seedbox::seedboxRunKey(c);
  EXPECT_FALSE(k0.contains("parameters_set"));
  EXPECT_EQ(k1["parameters_set"], nlohmann::json({{"pair(prism,spherical).static_friction", 0.35}}));
  EXPECT_NE(experiment::keyDigest(seedbox::seedboxTestKey(base)), experiment::keyDigest(seedbox::seedboxTestKey(c)));
  seedbox::SeedboxConfig c2 = base;
  seedbox::addSeedboxSetting(c2, "pair(spherical,prism).static_friction=0.36");
  EXPECT_NE(seedbox::seedboxRunKey(c2), k1);
  // Seeds: their own key, not parameters_set.
  seedbox::SeedboxConfig s = base;
  seedbox::addSeedboxSetting(s, "seeds.thickness_scale(horse-tooth)=1.2");
  EXPECT_EQ(s.seed_scale.thickness[0], 1.2);
  EXPECT_FALSE(seedbox::seedboxRunKey(s).contains("parameters_set"));
  seedbox::SeedboxConfig by_option = base;
  by_option.seed_scale.thickness[0] = 1.2;
  EXPECT_EQ(seedbox::seedboxRunKey(s), seedbox::seedboxRunKey(by_option));
  // The record: every setting, and the rolling-friction table of the materials used.
  seedbox::SeedboxConfig r = base;
  seedbox::addSeedboxSetting(r, "pair(prism,prism).rolling_friction=0.02");
  seedbox::addSeedboxSetting(r, "seeds.size_scale=0.95");
  const auto j = seedbox::seedboxRecord(r, seedbox::SeedboxResult{});
  EXPECT_EQ(j["parameters_set"],
            nlohmann::json({{"pair(prism,prism).rolling_friction", 0.02}, {"seeds.size_scale", 0.95}}));
  bool found = false;
  for (const auto& e : j["rolling_friction"])
    if (e["pair"] == nlohmann::json({"prism", "prism"})) {
      found = true;
      EXPECT_EQ(e["mu_r"], 0.02);
    }
  EXPECT_TRUE(found);
  EXPECT_FALSE(seedbox::seedboxRecord(base, seedbox::SeedboxResult{}).contains("parameters_set"));
}

TEST(SeedboxSet, RefusesNamesThatDoNotApplyAndBadValues) {
  auto message = [](const char* text, const std::string& mix = "") {
    return refusal([&] {
      seedbox::SeedboxConfig c;
      if (!mix.empty()) c.mix = experiment::parseMix(mix);
      seedbox::addSeedboxSetting(c, text);
      (void)seedbox::seedboxMaterials(c);
    });
  };
  const std::string takes = "seeddem seedbox --set takes pair(A,B).static_friction";
  auto m = message("procedure.lift_speed=0.01");
  EXPECT_TRUE(has(m, "procedure.lift_speed does not apply to seeddem seedbox")) << m;
  EXPECT_TRUE(has(m, "repose test's tube lift speed")) << m;
  EXPECT_TRUE(has(m, takes)) << m;
  EXPECT_FALSE(has(m, "procedure.lift_speed,")) << "not among what it takes: " << m;
  m = message("pair(seed,seed).restitution=0");
  EXPECT_TRUE(has(m, "--set 'pair(seed,seed).restitution=0'")) << m;
  EXPECT_TRUE(has(m, "(0, 1]")) << m;
  m = message("pair(horse-tooth,horse-tooth).static_friction=0.3", "prism");
  EXPECT_TRUE(has(m, "addresses only pairs this run does not use")) << m;
  EXPECT_EQ(message("pair(seed,wall).static_friction=0.3", "prism"), "");
  // The command line: exit status 2 with the message, before the drop.
  const std::string exe = SEEDDEM_SEEDDEM_EXE;
  const auto out = fs::temp_directory_path() / ("seeddem_box_set_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = exe + " seedbox -q --set 'material(prism).densty=1' > " + out.string() + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(has(text, "unknown material key 'densty'")) << text;
  EXPECT_TRUE(has(text, takes)) << text;
  fs::remove(out);
}
