#include "metering/diagnosis/MeasuredData.hpp"

#include "dem/Types.hpp"
#include "metering/io/DataPath.hpp"
#include "metering/io/TomlReader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace seeddem::metering::diagnosis {

using dem::InputError;

size_t MeasuredData::observableCount() const {
  size_t n = 0;
  for (const auto& e : experiments) n += e.measured.size();
  return n;
}

const std::vector<std::string>& settingNames(const std::string& type) {
  static const std::vector<std::string> repose{
      "shape", "diameter", "mix", "seeds", "lift_speed", "rate", "insert_speed", "fill_bottom", "fill_top",
      "stiffness_scale", "time_limit", "angle_band", "cylinder", "carried_limit", "clump_spacing", "clump_extra_rows"};
  static const std::vector<std::string> seedbox{"device", "mix", "seeds", "rate", "insert_speed",
                                                "stiffness_scale", "time_limit", "plate_rpm"};
  static const std::vector<std::string> none;
  if (type == "repose") return repose;
  if (type == "seedbox") return seedbox;
  return none;
}

const std::vector<std::string>& labObservables(const std::string& type) {
  static const std::vector<std::string> repose{"angle_deg", "pile_height_mm", "pile_radius_mm"};
  static const std::vector<std::string> seedbox{"L1_mm", "L2_mm", "surface_angle_deg"};
  static const std::vector<std::string> none;
  if (type == "repose") return repose;
  if (type == "seedbox") return seedbox;
  return none;
}

std::filesystem::path resolvePath(const std::filesystem::path& measured_file, const std::string& p) {
  const std::filesystem::path path(p);
  if (path.is_absolute()) return path;
  const auto dir = measured_file.parent_path();
  std::vector<std::filesystem::path> bases{dir, std::filesystem::current_path()};
  if (const auto data = findDataDir()) bases.push_back(*data);  // a shipped parameter file by its data path
  for (const auto& base : bases)
    if (std::filesystem::exists(base / path)) return base / path;
  return dir / path;
}

MeasuredData loadMeasuredData(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the measured-data file");
  std::ostringstream ss;
  ss << in.rdbuf();
  auto doc = std::make_shared<toml::table>();
  toml::table& root = *doc;
  try {
    root = toml::parse(ss.str(), file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: {}", file.string(), e.source().begin.line, e.source().begin.column,
                                 e.description()));
  }
  io::TomlReader r(file.string());
  r.checkKeys(root, "", {"model", "experiments"});
  MeasuredData d;
  d.doc = doc;
  d.file = file;
  const toml::table* model = root["model"].as_table();
  if (!model) r.fail(&root, "model", "missing table [model] with params = \"<parameter file>\"");
  r.checkKeys(*model, "model", {"params"});
  d.params = resolvePath(file, r.string(*model, "model", "params", std::nullopt));
  if (!std::filesystem::exists(d.params))
    r.fail(model->get("params"), "model.params", "no such file: " + d.params.string());

  const toml::array* exps = root["experiments"].as_array();
  if (!exps || exps->empty()) r.fail(&root, "experiments", "expected at least one [[experiments]] table");
  for (size_t i = 0; i < exps->size(); ++i) {
    const std::string path = "experiments[" + std::to_string(i) + "]";
    const toml::table* t = exps->get(i)->as_table();
    if (!t) r.fail(exps->get(i), path, "expected a table");
    Experiment e;
    e.source = t;
    e.line = static_cast<int>(t->source().begin.line);
    e.type = r.string(*t, path, "type", std::nullopt);
    if (e.type != "repose" && e.type != "seedbox")
      r.fail(t->get("type"), path + ".type", "unknown experiment type '" + e.type + "' (expected repose or seedbox)");
    e.name = r.string(*t, path, "name", e.type + " " + std::to_string(i + 1));
    const auto& allowed = settingNames(e.type);
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (key == "type" || key == "name" || key == "measured") continue;
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        r.fail(&v, path + "." + key, "unknown setting of a " + e.type + " experiment (allowed: " + list + ")");
      }
      e.settings.insert(k, v);
    }
    const toml::table* m = (*t)["measured"].as_table();
    if (!m || m->empty())
      r.fail(t, path + ".measured", "expected a table [experiments.measured] with at least one observable");
    for (const auto& [k, v] : *m) {
      const std::string key(k.str());
      const std::string full = path + ".measured." + key;
      if (key.size() > 3 && key.ends_with("_sd")) {
        if (!m->contains(key.substr(0, key.size() - 3)))
          r.fail(&v, full, "an sd without its observable '" + key.substr(0, key.size() - 3) + "'");
        continue;
      }
      Observable o;
      o.name = key;
      o.line = static_cast<int>(v.source().begin.line);
      if (v.is_array()) o.values = r.numbers(v, full, 0);
      else o.values = {r.number(*m, path + ".measured", key, std::nullopt, [](double) { return true; }, "a number")};
      o.n = static_cast<int>(o.values.size());
      if (o.n == 0) r.fail(&v, full, "expected at least one value");
      double s = 0.0;
      for (double x : o.values) s += x;
      o.mean = s / o.n;
      if (m->contains(key + "_sd")) {
        o.sd = r.number(*m, path + ".measured", key + "_sd", std::nullopt, [](double x) { return x > 0.0; },
                        "a standard deviation > 0");
        o.sd_given = true;
      } else if (o.n >= 2) {
        double ss2 = 0.0;
        for (double x : o.values) ss2 += (x - o.mean) * (x - o.mean);
        o.sd = std::sqrt(ss2 / (o.n - 1.0));  // sample sd
        if (!(o.sd > 0.0)) r.fail(&v, full, "the values do not scatter (sd 0): give " + key + "_sd");
      } else {
        r.fail(&v, full, "one value needs its sd: add " + key + "_sd = <sd of one measurement>");
      }
      e.measured.push_back(std::move(o));
    }
    d.experiments.push_back(std::move(e));
  }
  return d;
}

namespace {

/// A setting's value as TOML (shortest round-trip numbers, quoted strings).
std::string valueText(const toml::node& v) {
  if (auto s = v.as_string()) {
    std::string out = "\"";
    for (char c : s->get()) {
      if (c == '"' || c == '\\') out.push_back('\\');
      out.push_back(c);
    }
    return out + "\"";
  }
  if (auto f = v.as_floating_point()) {
    std::string t = fmt::format("{}", f->get());
    if (t.find_first_of(".eE") == std::string::npos) t += ".0";
    return t;
  }
  if (auto i = v.as_integer()) return fmt::format("{}", i->get());
  if (auto b = v.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = v.as_array()) {
    std::string out = "[";
    for (size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + valueText(*a->get(k));
    return out + "]";
  }
  return "\"\"";  // tables and dates are not settings
}

}  // namespace

std::string measuredText(const MeasuredData& d, const std::vector<std::vector<std::vector<double>>>& values,
                         const std::string& params_path) {
  std::ostringstream os;
  os << "[model]\nparams = \"" << params_path << "\"\n";
  for (size_t e = 0; e < d.experiments.size(); ++e) {
    const auto& ex = d.experiments[e];
    os << "\n[[experiments]]\nname = \"" << ex.name << "\"\ntype = \"" << ex.type << "\"\n";
    for (const auto& [k, v] : ex.settings) os << k.str() << " = " << valueText(v) << "\n";
    os << "[experiments.measured]\n";
    for (size_t o = 0; o < ex.measured.size(); ++o) {
      os << ex.measured[o].name << " = [";
      for (size_t i = 0; i < values[e][o].size(); ++i) os << (i ? ", " : "") << fmt::format("{:.6g}", values[e][o][i]);
      os << "]\n";
    }
  }
  return os.str();
}

}  // namespace seeddem::metering::diagnosis
