#include "metering/diagnosis/Model.hpp"

#include "dem/ContactModel.hpp"
#include "dem/SeedShapes.hpp"
#include "dem/Types.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/experiment/SeedMix.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace seeddem::metering::diagnosis {

using dem::InputError;

namespace {

const char* kForms =
    "pair(A,B).static_friction | rolling_friction | restitution | cohesion_energy_density | rolling_model, "
    "material(X).shear_modulus | density, seeds.size_scale, seeds.thickness_scale(SHAPE), procedure.lift_speed, "
    "comparison.angle_band; A, B, X: a material, seed or wall";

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
                                 p.a + "-" + p.b, [&] {
                                   std::string s;
                                   for (const auto& n : materialNames(m)) s += (s.empty() ? "" : ", ") + n;
                                   return s;
                                 }()));
  return out;
}

std::vector<toml::table*> materialTables(Model& m, const Parameter& p) {
  std::vector<toml::table*> out;
  if (auto* t = m.params["materials"].as_table())
    for (auto& [k, v] : *t)
      if (inGroup(std::string(k.str()), p.a))
        if (auto* mt = v.as_table()) out.push_back(mt);
  if (out.empty()) throw InputError(m.source.string() + ": no material matches " + p.text);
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

}  // namespace

bool isSeedMaterial(const std::string& name) {
  for (auto s : experiment::kMixShapes)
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
    throw InputError("parameter '" + text + "': not a parameter name (" + kForms + ")");
  }
  return p;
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
      for (toml::table* t : materialTables(m, p)) {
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
      return m.seed_scale.thickness[static_cast<size_t>(experiment::mixIndex(*dem::parseSeedShape(p.a)))];
    case Target::LiftSpeed:
      return m.lift_speed.value_or(ReposeConfig{}.lift_speed);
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
  if (p.target == Target::AngleBand) {
    const ReposeAngleOptions d;
    return bandText(m.angle_band.value_or(std::make_pair(d.band_low, d.band_high)));
  }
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
      for (toml::table* t : materialTables(m, p)) {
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
      m.seed_scale.thickness[static_cast<size_t>(experiment::mixIndex(*dem::parseSeedShape(p.a)))] = v;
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
    m.angle_band = parseAngleBand(c);
    return;
  }
  if (p.target != Target::PairModel) throw InputError("parameter " + p.text + " is a number, not a choice");
  if (!dem::parseRollingModel(c))
    throw InputError("parameter " + p.text + ": unknown rolling model '" + c + "' (" + dem::rollingModelNames() + ")");
  for (toml::table* t : pairTables(m, p)) t->insert_or_assign("rolling_model", c);
}

}  // namespace seeddem::metering::diagnosis
