// The parameter registry on the experiment layer (metering/experiment/
// Parameters.hpp, ParameterName.hpp; issue 20): settings "NAME=VALUE" parse
// to canonical names with range checks and messages naming the option and
// what it takes, round-trip through a record's `parameters_set`, apply
// order-independently (one entry set twice is refused), and the model's
// material table is the parameter file's, bit for bit.
#include "dem/Types.hpp"
#include "metering/experiment/Parameters.hpp"
#include "metering/scenario/Scenario.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>

using namespace seeddem::metering;
using experiment::Target;
namespace fs = std::filesystem;

namespace {

constexpr Target kPairsOnly[] = {Target::PairValue, Target::PairModel};

std::string refusal(const std::string& text, std::span<const Target> accepted = kPairsOnly) {
  try {
    (void)experiment::parseSetting(text, accepted, "seeddem test");
  } catch (const seeddem::dem::InputError& e) {
    return e.what();
  }
  return "";
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(Parameters, SettingsParseToCanonicalNamesWithRangeChecks) {
  const auto s = experiment::parseSetting(" pair( wall , seed ).static_friction = 0.4 ", kPairsOnly, "seeddem test");
  EXPECT_EQ(s.parameter.text, "pair(seed,wall).static_friction");
  EXPECT_EQ(s.number, 0.4);
  EXPECT_EQ(s.valueJson(), 0.4);
  EXPECT_TRUE(s.parameter.inParameterFile());
  const auto m = experiment::parseSetting("pair(prism,horse-tooth).rolling_model=rvd", kPairsOnly, "seeddem test");
  EXPECT_EQ(m.parameter.text, "pair(horse-tooth,prism).rolling_model");
  EXPECT_EQ(m.valueJson(), "rvd");
  // Messages: the option and the text, and what the command takes.
  const std::string takes = "seeddem test --set takes pair(A,B).static_friction | rolling_friction | restitution | "
                            "cohesion_energy_density | rolling_damping, pair(A,B).rolling_model";
  for (const auto& [text, part] : std::vector<std::pair<std::string, std::string>>{
           {"seeds.size_scale=1.1", "seeds.size_scale does not apply to seeddem test"},
           {"nothing", "expected NAME=VALUE"},
           {"pair(a,b).mu=1", "unknown pair key 'mu'"},
           {"pair(a,b).static_friction=inf", "'inf' is not a number"},
           {"pair(a,b).static_friction=-0", ""},
           {"pair(a,b).cohesion_energy_density=-5", "expected a cohesion energy density >= 0"}}) {
    const std::string msg = refusal(text);
    if (part.empty()) {
      EXPECT_EQ(msg, "") << text;
      continue;
    }
    EXPECT_NE(msg.find("--set '" + text + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << msg;
    if (part.find("does not apply") != std::string::npos || part.find("NAME=VALUE") != std::string::npos) {
      EXPECT_NE(msg.find(takes), std::string::npos) << msg;
    }
  }
}

TEST(Parameters, SettingsRoundTripThroughTheirJson) {
  constexpr Target all[] = {Target::PairValue, Target::PairModel, Target::MaterialValue, Target::SizeScale,
                            Target::ThicknessScale, Target::LiftSpeed};
  std::vector<experiment::Setting> s;
  for (const char* t : {"pair(seed,seed).restitution=0.4", "material(prism).density=1250",
                        "pair(seed,wall).rolling_model=none", "seeds.thickness_scale(prism)=1.1",
                        "procedure.lift_speed=0.002"})
    s.push_back(experiment::parseSetting(t, all, "seeddem test"));
  const auto j = experiment::settingsJson(s);
  EXPECT_EQ(j.size(), 5u);
  EXPECT_EQ(experiment::settingsJson(s, true),
            nlohmann::json({{"pair(seed,seed).restitution", 0.4},
                            {"material(prism).density", 1250.0},
                            {"pair(seed,wall).rolling_model", "none"}}));
  const auto back = experiment::settingsFromJson(j, "rec.json: ");
  EXPECT_EQ(experiment::settingsJson(back), j);
  try {
    (void)experiment::settingsFromJson(nlohmann::json({{"pair(seed,seed).restitution", 2.0}}), "rec.json: ");
    ADD_FAILURE();
  } catch (const seeddem::dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rec.json: parameters_set 'pair(seed,seed).restitution'"), std::string::npos)
        << e.what();
  }
}

TEST(Parameters, ModelMaterialTableIsTheFilesBitForBit) {
  for (const char* f : {"paper.toml", "paper_measured.toml", "table4.toml", "uncalibrated.toml"}) {
    const fs::path file = fs::path(SEEDDEM_SOURCE_DIR) / "metering/params" / f;
    if (f != std::string("paper.toml")) {
      // Only parameter files (paper_measured.toml is measured data, not one).
      try {
        (void)loadMaterials(file);
      } catch (const seeddem::dem::InputError&) {
        continue;
      }
    }
    const auto a = loadMaterials(file), b = experiment::materialTable(experiment::loadModel(file));
    ASSERT_EQ(a.size(), b.size()) << f;
    for (int i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a.material(i).name, b.material(i).name);
      EXPECT_TRUE(sameBits(a.material(i).shear_modulus, b.material(i).shear_modulus)) << f;
      EXPECT_TRUE(sameBits(a.material(i).density, b.material(i).density)) << f;
      EXPECT_TRUE(sameBits(a.material(i).poisson_ratio, b.material(i).poisson_ratio)) << f;
      for (int j = i; j < a.size(); ++j) {
        ASSERT_EQ(a.hasPair(i, j), b.hasPair(i, j));
        if (!a.hasPair(i, j)) continue;
        const auto &p = a.pair(i, j).params, &q = b.pair(i, j).params;
        EXPECT_TRUE(sameBits(p.restitution, q.restitution) && sameBits(p.static_friction, q.static_friction) &&
                    sameBits(p.rolling_friction, q.rolling_friction) && sameBits(p.rolling_damping, q.rolling_damping) &&
                    sameBits(p.cohesion_energy_density, q.cohesion_energy_density) &&
                    p.rolling_model == q.rolling_model)
            << f << " " << a.material(i).name << "-" << a.material(j).name;
      }
    }
  }
}

TEST(Parameters, OneEntrySetTwiceIsRefusedWhateverTheOrder) {
  constexpr Target pm[] = {Target::PairValue, Target::MaterialValue};
  auto m = experiment::loadModel(fs::path(SEEDDEM_SOURCE_DIR) / "metering/params/paper.toml");
  const auto a = experiment::parseSetting("pair(seed,seed).static_friction=0.3", pm, "seeddem test");
  const auto b = experiment::parseSetting("pair(prism,spherical).static_friction=0.4", pm, "seeddem test");
  const auto c = experiment::parseSetting("pair(prism,spherical).restitution=0.4", pm, "seeddem test");
  for (const auto& order : {std::vector{a, b}, std::vector{b, a}}) {
    auto x = m;
    try {
      experiment::applySettings(x, order);
      ADD_FAILURE();
    } catch (const seeddem::dem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("pair(prism,spherical).static_friction is set twice"), std::string::npos)
          << e.what();
    }
  }
  auto y = m;
  experiment::applySettings(y, {a, c});  // different keys of one pair: fine
  EXPECT_EQ(experiment::value(y, experiment::parseParameter("pair(prism,spherical).static_friction")), 0.3);
  EXPECT_EQ(experiment::value(y, experiment::parseParameter("pair(prism,spherical).restitution")), 0.4);
  EXPECT_EQ(experiment::value(y, experiment::parseParameter("pair(seed,wall).restitution")), 0.709);
  // An unknown material names the setting.
  const auto z = experiment::parseSetting("material(steel).density=7800", pm, "seeddem test");
  try {
    experiment::applySettings(m, {z});
    ADD_FAILURE();
  } catch (const seeddem::dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--set 'material(steel).density=7800': "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no material matches"), std::string::npos) << e.what();
  }
}
