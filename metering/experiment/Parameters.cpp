#include "metering/experiment/Parameters.hpp"

#include "dem/ContactModel.hpp"
#include "dem/SeedShapes.hpp"
#include "dem/Types.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/io/ParseNumber.hpp"
#include "metering/scenario/Scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace seeddem::metering::experiment {

using dem::InputError;

namespace {

constexpr Target kAllTargets[] = {Target::PairValue,      Target::PairModel, Target::MaterialValue, Target::SizeScale,
                                  Target::ThicknessScale, Target::LiftSpeed, Target::AngleBand};

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

/// Does material `name` belong to group or name `g` (a name, "seed" or "wall")?
bool inGroup(const std::string& name, const std::string& g) {
  if (g == "seed") return isSeedMaterial(name);
  if (g == "wall") return !isSeedMaterial(name);
  return name == g;
}

std::vector<std::string> materialNames(const Model& m) {
  std::vector<std::string> out;
  if (const auto* t = m.params["materials"].as_table())
    for (const auto& [k, v] : *t) out.emplace_back(k.str());
  return out;
}

std::string joined(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

/// The [[pairs]] tables addressed by p.
std::vector<toml::table*> pairTables(Model& m, const Parameter& p) {
  std::vector<toml::table*> out;
  if (auto* arr = m.params["pairs"].as_array())
    for (auto& node : *arr) {
      auto* t = node.as_table();
      if (!t) continue;
      const auto* ma = (*t)["materials"].as_array();
      if (!ma || ma->size() != 2) continue;
      const std::string x = ma->get(0)->value_or(std::string()), y = ma->get(1)->value_or(std::string());
      if ((inGroup(x, p.a) && inGroup(y, p.b)) || (inGroup(x, p.b) && inGroup(y, p.a))) out.push_back(t);
    }
  if (out.empty())
    throw InputError(fmt::format("{}: no [[pairs]] entry of {} matches {} (materials: {})", m.source.string(), p.text,
                                 p.a + "-" + p.b, joined(materialNames(m))));
  return out;
}

std::vector<std::pair<std::string, toml::table*>> materialTables(Model& m, const Parameter& p) {
  std::vector<std::pair<std::string, toml::table*>> out;
  if (auto* t = m.params["materials"].as_table())
    for (auto& [k, v] : *t)
      if (inGroup(std::string(k.str()), p.a))
        if (auto* mt = v.as_table()) out.emplace_back(std::string(k.str()), mt);
  if (out.empty())
    throw InputError(m.source.string() + ": no material matches " + p.text + " (materials: " +
                     joined(materialNames(m)) + ")");
  return out;
}

double number(const toml::node* n) {
  if (!n) return std::nan("");
  if (auto f = n->as_floating_point()) return f->get();
  if (auto i = n->as_integer()) return static_cast<double>(i->get());
  return std::nan("");
}

double pairDefault(const std::string& key) {
  if (key == "rolling_friction" || key == "cohesion_energy_density") return 0.0;
  if (key == "rolling_damping") return 0.3;
  return std::nan("");
}

std::string bandText(std::pair<double, double> b) {
  return fmt::format("{:g}:{:g}", 100.0 * b.first, 100.0 * b.second);
}

const char* targetForm(Target t) {
  switch (t) {
    case Target::PairValue:
      return "pair(A,B).static_friction | rolling_friction | restitution | cohesion_energy_density | rolling_damping";
    case Target::PairModel: return "pair(A,B).rolling_model";
    case Target::MaterialValue: return "material(X).shear_modulus | density";
    case Target::SizeScale: return "seeds.size_scale";
    case Target::ThicknessScale: return "seeds.thickness_scale(SHAPE)";
    case Target::LiftSpeed: return "procedure.lift_speed";
    case Target::AngleBand: return "comparison.angle_band";
  }
  return "";
}

/// Why a parameter may not fit a command (for the refusal's message).
const char* targetRemark(Target t) {
  switch (t) {
    case Target::LiftSpeed: return "it is the repose test's tube lift speed";
    case Target::AngleBand:
      return "it is how `diagnose` compares a measured angle, not a setting of a run; repose has --angle-band L:H";
    default: return "";
  }
}

/// The entries a setting changes in `m` ("pair horse-tooth prism rolling_friction"), for the overlap check.
std::vector<std::string> entries(Model& m, const Parameter& p) {
  std::vector<std::string> out;
  switch (p.target) {
    case Target::PairValue:
    case Target::PairModel:
      for (toml::table* t : pairTables(m, p)) {
        const auto* ma = (*t)["materials"].as_array();
        std::string x = ma->get(0)->value_or(std::string()), y = ma->get(1)->value_or(std::string());
        if (y < x) std::swap(x, y);
        out.push_back("pair(" + x + "," + y + ")." + (p.target == Target::PairModel ? "rolling_model" : p.key));
      }
      break;
    case Target::MaterialValue:
      for (const auto& [name, t] : materialTables(m, p)) out.push_back("material(" + name + ")." + p.key);
      break;
    default:
      out.push_back(p.text);
  }
  return out;
}

}  // namespace

bool isSeedMaterial(const std::string& name) {
  for (auto s : kMixShapes)
    if (name == dem::toString(s)) return true;
  return false;
}

Model loadModel(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open parameter file");
  std::ostringstream ss;
  ss << in.rdbuf();
  (void)parseMaterials(ss.str(), file.string());  // the runs' own check: file, line, key
  Model m;
  m.source = file;
  try {
    m.params = toml::parse(ss.str(), file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string() + ": " + std::string(e.description()));
  }
  return m;
}

std::string paramsText(const Model& m, const std::string& note) {
  std::ostringstream os;
  if (!note.empty()) {
    std::istringstream lines(note);
    for (std::string l; std::getline(lines, l);) os << "# " << l << "\n";
    os << "\n";
  }
  os << toml::toml_formatter(m.params, toml::toml_formatter::default_flags & ~toml::format_flags::indentation)
     << "\n";
  return os.str();
}

dem::MaterialTable materialTable(const Model& m) {
  // The formatter writes every float as its shortest round-trip text
  // (std::to_chars), so the values read back are the document's, bitwise.
  return parseMaterials(paramsText(m), m.source.string() + " (with the parameters set)");
}

Parameter parseParameter(const std::string& text_in) {
  const std::string text = trim(text_in);
  static const std::regex pair_re(R"(pair\(\s*([A-Za-z0-9_.-]+)\s*,\s*([A-Za-z0-9_.-]+)\s*\)\.([a-z_]+))");
  static const std::regex mat_re(R"(material\(\s*([A-Za-z0-9_.-]+)\s*\)\.([a-z_]+))");
  static const std::regex thick_re(R"(seeds\.thickness_scale\(\s*([A-Za-z-]+)\s*\))");
  std::smatch mt;
  Parameter p;
  if (std::regex_match(text, mt, pair_re)) {
    p.a = mt[1];
    p.b = mt[2];
    p.key = mt[3];
    if (p.key == "rolling_model") p.target = Target::PairModel;
    else if (p.key == "static_friction" || p.key == "rolling_friction" || p.key == "restitution" ||
             p.key == "cohesion_energy_density" || p.key == "rolling_damping")
      p.target = Target::PairValue;
    else
      throw InputError("parameter '" + text + "': unknown pair key '" + p.key +
                       "' (static_friction, rolling_friction, restitution, cohesion_energy_density, rolling_damping, "
                       "rolling_model)");
    p.text = "pair(" + p.a + "," + p.b + ")." + p.key;
  } else if (std::regex_match(text, mt, mat_re)) {
    p.target = Target::MaterialValue;
    p.a = mt[1];
    p.key = mt[2];
    if (p.key != "shear_modulus" && p.key != "density")
      throw InputError("parameter '" + text + "': unknown material key '" + p.key + "' (shear_modulus, density)");
    p.text = "material(" + p.a + ")." + p.key;
  } else if (std::regex_match(text, mt, thick_re)) {
    p.target = Target::ThicknessScale;
    const auto s = dem::parseSeedShape(std::string(mt[1]));
    if (!s) throw InputError("parameter '" + text + "': unknown seed shape (" + dem::seedShapeNames() + ")");
    p.a = std::string(dem::toString(*s));
    p.text = "seeds.thickness_scale(" + p.a + ")";
  } else if (text == "seeds.size_scale") {
    p.target = Target::SizeScale;
    p.text = text;
  } else if (text == "procedure.lift_speed") {
    p.target = Target::LiftSpeed;
    p.text = text;
  } else if (text == "comparison.angle_band") {
    p.target = Target::AngleBand;
    p.text = text;
  } else {
    throw InputError("parameter '" + text + "': not a parameter name (" + parameterForms(kAllTargets) +
                     "; A, B, X: a material, seed or wall)");
  }
  return p;
}

std::pair<double, double> parsePercentBand(const std::string& text) {
  const auto colon = text.find(':');
  auto num = [&](const std::string& t) {
    const auto v = io::parseFiniteNumber(t);
    if (!v)
      throw InputError("--angle-band '" + text + "': '" + t +
                       "' is not a number (expected LOW:HIGH in % of the pile height, e.g. 20:80)");
    return *v;
  };
  if (colon == std::string::npos)
    throw InputError("--angle-band '" + text + "': expected LOW:HIGH in % of the pile height, e.g. 20:80");
  const double lo = num(text.substr(0, colon)), hi = num(text.substr(colon + 1));
  if (!(lo >= 0.0 && lo < hi && hi <= 100.0))
    throw InputError("--angle-band '" + text + "': need 0 <= LOW < HIGH <= 100 (% of the pile height)");
  return {lo / 100.0, hi / 100.0};
}

void checkParameterValue(const Parameter& p, double v) {
  auto need = [&](bool ok, const char* what) {
    if (!ok) throw InputError(fmt::format("{}: expected {}, got {:g}", p.text, what, v));
  };
  need(std::isfinite(v), "a finite number");
  switch (p.target) {
    case Target::PairValue:
      if (p.key == "restitution") need(v > 0.0 && v <= 1.0, "a restitution coefficient in (0, 1]");
      else if (p.key == "cohesion_energy_density") need(v >= 0.0, "a cohesion energy density >= 0 [J/m^3]");
      else if (p.key == "rolling_damping") need(v >= 0.0, "a damping ratio >= 0");
      else need(v >= 0.0, "a friction coefficient >= 0");
      return;
    case Target::MaterialValue:
      need(v > 0.0, p.key == "density" ? "a density > 0 [kg/m^3]" : "a modulus > 0 [Pa]");
      return;
    case Target::SizeScale:
    case Target::ThicknessScale:
      need(v >= 0.5 && v <= 2.0, "a factor in [0.5, 2] (a larger change is another seed, not a correction)");
      return;
    case Target::LiftSpeed:
      need(v > 0.0, "a lift speed > 0 [m/s]");
      return;
    default:
      throw InputError("parameter " + p.text + " is a choice, not a number");
  }
}

nlohmann::json Setting::valueJson() const {
  return parameter.discrete() ? nlohmann::json(choice) : nlohmann::json(number);
}

std::string parameterForms(std::span<const Target> targets) {
  std::string s;
  for (Target t : targets) s += (s.empty() ? "" : ", ") + std::string(targetForm(t));
  return s;
}

Setting parseSetting(const std::string& text, std::span<const Target> accepted, const std::string& command,
                     const std::string& option) {
  const std::string where = option + " '" + text + "'";
  const std::string takes = command + " " + option + " takes " + parameterForms(accepted) +
                            " (A, B, X: a material of the parameter file, seed or wall)";
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw InputError(where + ": expected NAME=VALUE, e.g. 'pair(seed,seed).rolling_friction=0.01'; " + takes);
  Setting s;
  s.origin = where;
  try {
    s.parameter = parseParameter(text.substr(0, eq));
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what() + "; " + takes);
  }
  Parameter& p = s.parameter;
  if (std::find(accepted.begin(), accepted.end(), p.target) == accepted.end()) {
    const std::string remark = targetRemark(p.target);
    throw InputError(where + ": " + p.text + " does not apply to " + command + (remark.empty() ? "" : " (" + remark + ")") +
                     "; " + takes);
  }
  if (p.target == Target::PairValue || p.target == Target::PairModel) {  // canonical: the pair in name order
    if (p.b < p.a) std::swap(p.a, p.b);
    p.text = "pair(" + p.a + "," + p.b + ")." + p.key;
  }
  const std::string v = trim(text.substr(eq + 1));
  if (p.target == Target::PairModel) {
    if (!dem::parseRollingModel(v))
      throw InputError(where + ": unknown rolling model '" + v + "' (expected " + dem::rollingModelNames() + ")");
    s.choice = v;
  } else if (p.target == Target::AngleBand) {
    try {
      (void)parsePercentBand(v);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    s.choice = v;
  } else {
    const auto x = io::parseFiniteNumber(v);
    if (!x) throw InputError(where + ": '" + v + "' is not a number");
    try {
      checkParameterValue(p, *x);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    s.number = *x;
  }
  return s;
}

nlohmann::json settingsJson(const std::vector<Setting>& settings, bool file_only) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& s : settings)
    if (!file_only || s.parameter.inParameterFile()) j[s.parameter.text] = s.valueJson();
  return j;
}

std::vector<Setting> settingsFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + "key 'parameters_set': expected an object {\"NAME\": value}, got " + j.dump());
  std::vector<Setting> out;
  for (const auto& [name, v] : j.items()) {
    Setting s;
    s.origin = where + "parameters_set '" + name + "'";
    try {
      s.parameter = parseParameter(name);
      if (s.parameter.discrete()) {
        if (!v.is_string()) throw InputError("expected a choice (a string), got " + v.dump());
        s.choice = v.get<std::string>();
      } else {
        if (!v.is_number()) throw InputError("expected a number, got " + v.dump());
        s.number = v.get<double>();
        checkParameterValue(s.parameter, s.number);
      }
    } catch (const InputError& e) {
      throw InputError(s.origin + ": " + e.what());
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> addressedPairs(const Model& m_in, const Parameter& p) {
  Model& m = const_cast<Model&>(m_in);  // pairTables only reads here
  std::vector<std::pair<std::string, std::string>> out;
  for (toml::table* t : pairTables(m, p)) {
    const auto* ma = (*t)["materials"].as_array();
    out.emplace_back(ma->get(0)->value_or(std::string()), ma->get(1)->value_or(std::string()));
  }
  return out;
}

std::vector<std::string> addressedMaterials(const Model& m_in, const Parameter& p) {
  Model& m = const_cast<Model&>(m_in);  // read only
  std::vector<std::string> out;
  for (const auto& [name, t] : materialTables(m, p)) out.push_back(name);
  return out;
}

double value(const Model& m_in, const Parameter& p) {
  Model& m = const_cast<Model&>(m_in);  // read only
  std::vector<double> vals;
  switch (p.target) {
    case Target::PairValue:
      for (toml::table* t : pairTables(m, p)) {
        double v = number(t->get(p.key));
        if (std::isnan(v)) v = pairDefault(p.key);
        vals.push_back(v);
      }
      break;
    case Target::MaterialValue:
      for (const auto& [name, t] : materialTables(m, p)) {
        double v = number(t->get(p.key));
        if (std::isnan(v) && p.key == "shear_modulus") {
          const double E = number(t->get("young_modulus")), nu = number(t->get("poisson_ratio"));
          v = E / (2.0 * (1.0 + nu));
        }
        vals.push_back(v);
      }
      break;
    case Target::SizeScale:
      return m.seed_scale.size;
    case Target::ThicknessScale:
      return m.seed_scale.thickness[static_cast<size_t>(mixIndex(*dem::parseSeedShape(p.a)))];
    case Target::LiftSpeed:
      return m.lift_speed.value_or(kDefaultLiftSpeed);
    default:
      throw InputError("parameter " + p.text + " is a choice, not a number");
  }
  for (double v : vals)
    if (!(std::fabs(v - vals.front()) <= 1e-12 * std::fabs(vals.front())))
      throw InputError(fmt::format("{}: the entries {} addresses hold different values ({:g} and {:g}); name one pair",
                                   m.source.string(), p.text, vals.front(), v));
  return vals.front();
}

std::string choice(const Model& m_in, const Parameter& p) {
  Model& m = const_cast<Model&>(m_in);
  if (p.target == Target::AngleBand)
    return bandText(m.angle_band.value_or(std::make_pair(kDefaultAngleBandLow, kDefaultAngleBandHigh)));
  if (p.target != Target::PairModel) throw InputError("parameter " + p.text + " is a number, not a choice");
  std::set<std::string> seen;
  for (toml::table* t : pairTables(m, p)) seen.insert((*t)["rolling_model"].value_or(std::string("standard")));
  if (seen.size() != 1)
    throw InputError(m.source.string() + ": the pairs " + p.text + " addresses use different rolling models");
  return *seen.begin();
}

void apply(Model& m, const Parameter& p, double v) {
  if (!std::isfinite(v)) throw InputError("parameter " + p.text + ": the value must be finite");
  switch (p.target) {
    case Target::PairValue:
      for (toml::table* t : pairTables(m, p)) t->insert_or_assign(p.key, v);
      return;
    case Target::MaterialValue:
      for (const auto& [name, t] : materialTables(m, p)) {
        if (p.key == "shear_modulus" && t->contains("young_modulus")) {
          const double nu = number(t->get("poisson_ratio"));
          t->insert_or_assign("young_modulus", 2.0 * v * (1.0 + nu));  // E = 2 G (1 + nu)
        } else {
          t->insert_or_assign(p.key, v);
        }
      }
      return;
    case Target::SizeScale:
      m.seed_scale.size = v;
      m.seed_scale.validate();
      return;
    case Target::ThicknessScale:
      m.seed_scale.thickness[static_cast<size_t>(mixIndex(*dem::parseSeedShape(p.a)))] = v;
      m.seed_scale.validate();
      return;
    case Target::LiftSpeed:
      if (!(v > 0.0)) throw InputError("parameter " + p.text + ": the lift speed must be > 0 m/s");
      m.lift_speed = v;
      return;
    default:
      throw InputError("parameter " + p.text + " is a choice, not a number");
  }
}

void apply(Model& m, const Parameter& p, const std::string& c) {
  if (p.target == Target::AngleBand) {
    m.angle_band = parsePercentBand(c);
    return;
  }
  if (p.target != Target::PairModel) throw InputError("parameter " + p.text + " is a number, not a choice");
  if (!dem::parseRollingModel(c))
    throw InputError("parameter " + p.text + ": unknown rolling model '" + c + "' (" + dem::rollingModelNames() + ")");
  for (toml::table* t : pairTables(m, p)) t->insert_or_assign("rolling_model", c);
}

void checkSettingUsed(const Model& m, const Setting& s, const std::set<std::string>& used) {
  const Parameter& p = s.parameter;
  std::vector<std::string> addressed;
  try {
    if (p.target == Target::PairValue || p.target == Target::PairModel) {
      for (const auto& [a, b] : addressedPairs(m, p)) {
        if (used.count(a) && used.count(b)) return;
        addressed.push_back(a + "-" + b);
      }
    } else if (p.target == Target::MaterialValue) {
      for (const auto& x : addressedMaterials(m, p)) {
        if (used.count(x)) return;
        addressed.push_back(x);
      }
    } else {
      return;
    }
  } catch (const InputError& e) {
    throw InputError(s.origin + ": " + e.what());
  }
  throw InputError(s.origin + ": " + p.text + " addresses only " +
                   (p.target == Target::MaterialValue ? "materials" : "pairs") + " this run does not use (" +
                   joined(addressed) + "; the run uses the materials " +
                   joined(std::vector<std::string>(used.begin(), used.end())) + ")");
}

void applySettings(Model& m, const std::vector<Setting>& settings) {
  std::map<std::string, const Setting*> set_by;
  for (const auto& s : settings) {
    try {
      for (const auto& e : entries(m, s.parameter)) {
        const auto [it, fresh] = set_by.emplace(e, &s);
        if (!fresh)
          throw InputError(e + " is set twice: by " + it->second->origin + " and by " + s.origin +
                           " (give each entry one value)");
      }
      if (s.parameter.discrete()) apply(m, s.parameter, s.choice);
      else apply(m, s.parameter, s.number);
    } catch (const InputError& e) {
      const std::string what = e.what();
      throw InputError(what.rfind(s.origin, 0) == 0 || what.find(" is set twice: ") != std::string::npos
                           ? what
                           : s.origin + ": " + what);
    }
  }
}

}  // namespace seeddem::metering::experiment
