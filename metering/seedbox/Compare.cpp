#include "metering/seedbox/Compare.hpp"

#include "dem/Types.hpp"
#include "metering/plot/ChartPng.hpp"
#include "metering/stats/Statistics.hpp"
#include "metering/plot/SvgPlot.hpp"
#include "metering/experiment/RunRecord.hpp"
#include "metering/io/TomlReader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

namespace seeddem::metering::seedbox {

using dem::InputError;

std::vector<MeasuredFeature> loadMeasuredFeatures(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the measured-features file");
  std::ostringstream ss;
  ss << in.rdbuf();
  io::TomlReader r(file.string());
  const toml::table root = io::parseToml(ss.str(), file.string());
  r.checkKeys(root, "", {"source", "features"});
  const toml::array* a = io::arrayOfTables(r, root, "features");
  if (!a || a->empty()) r.fail(&root, "features", "missing: expected [[features]] entries (name, values, unit)");
  std::vector<MeasuredFeature> out;
  for (size_t k = 0; k < a->size(); ++k) {
    const std::string path = "features[" + std::to_string(k) + "]";
    const toml::table& t = *a->get(k)->as_table();
    r.checkKeys(t, path, {"name", "values", "unit", "sd", "note"});
    MeasuredFeature f;
    f.name = r.string(t, path, "name", std::nullopt);
    f.unit = r.string(t, path, "unit", "");
    const toml::node* v = t.get("values");
    if (!v) r.fail(&t, path + ".values", "missing key; expected a list of measured values");
    f.values = r.numbers(*v, path + ".values", 0);
    if (f.values.empty()) r.fail(v, path + ".values", "expected at least one value");
    if (t.get("sd")) f.sd = r.number(t, path, "sd", std::nullopt, io::nonnegative, "an sd >= 0");
    out.push_back(f);
  }
  return out;
}

namespace {

std::pair<double, std::optional<double>> meanSd(const std::vector<double>& v) {
  const double n = static_cast<double>(v.size());
  const double m = std::accumulate(v.begin(), v.end(), 0.0) / n;
  if (v.size() < 2) return {m, std::nullopt};
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return {m, std::sqrt(s / (n - 1.0))};
}

}  // namespace

std::vector<FeatureRow> compareFeatures(const std::vector<MeasuredFeature>& measured, const std::filesystem::path& runs) {
  if (!std::filesystem::is_directory(runs)) throw InputError(runs.string() + ": not a folder of run records");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(runs))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(runs.string() + ": no *.json run records");
  std::vector<nlohmann::json> recs;
  std::string test_key;
  for (const auto& f : files) {
    auto j = experiment::readRecord(f, "seedbox");
    const std::string k = j.value("test_key", std::string());
    if (recs.empty()) test_key = k;
    else if (k != test_key)
      throw InputError(f.string() + ": key 'test_key': " + k + " differs from " + test_key + " of " +
                       files.front().string() + " (another test, not a replicate): one test per folder");
    recs.push_back(std::move(j));
  }
  std::vector<FeatureRow> rows;
  for (const auto& m : measured) {
    FeatureRow row;
    row.name = m.name;
    row.unit = m.unit;
    row.runs = runs.string();
    std::vector<double> sim;
    for (size_t i = 0; i < recs.size(); ++i) {
      const auto& j = recs[i];
      if (!j.contains(m.name))
        throw InputError(files[i].string() + ": key '" + m.name + "' missing (the measured file names it)");
      if (j[m.name].is_null()) continue;  // the run had no feature result: counted out
      if (!j[m.name].is_number()) throw InputError(files[i].string() + ": key '" + m.name + "': expected a number");
      if (j.value("settled", false)) sim.push_back(j[m.name].get<double>());
      else ++row.n_unsettled;
    }
    if (sim.empty()) throw InputError(runs.string() + ": no settled run with a value of '" + m.name + "'");
    row.n_sim = static_cast<int>(sim.size());
    std::tie(row.sim_mean, row.sim_sd) = meanSd(sim);
    row.n_meas = static_cast<int>(m.values.size());
    std::tie(row.meas_mean, row.meas_sd) = meanSd(m.values);
    if (!row.meas_sd && m.sd) row.meas_sd = m.sd;
    row.measured_scatter_known = row.meas_sd.has_value();
    row.difference_pct = 100.0 * (row.sim_mean - row.meas_mean) / row.meas_mean;
    // Welch: se^2 = s1^2/n1 + s2^2/n2, dof by Welch-Satterthwaite. A side
    // without a scatter contributes nothing (and no dof).
    const double u1 = row.sim_sd ? *row.sim_sd / std::sqrt(row.n_sim) : 0.0;
    const double u2 = row.meas_sd ? *row.meas_sd / std::sqrt(row.n_meas) : 0.0;
    const double nu1 = row.sim_sd ? row.n_sim - 1.0 : std::numeric_limits<double>::infinity();
    const double nu2 = row.meas_sd && row.n_meas > 1 ? row.n_meas - 1.0 : std::numeric_limits<double>::infinity();
    const double se = std::sqrt(u1 * u1 + u2 * u2);
    if (se > 0.0) {
      const double nu = welchSatterthwaite(u1, nu1, u2, nu2);
      row.p = std::isinf(nu) ? std::erfc(std::abs(row.sim_mean - row.meas_mean) / se / std::sqrt(2.0))
                             : studentTTwoSidedP((row.sim_mean - row.meas_mean) / se, nu);
      row.resolved = *row.p < 0.05;
    }
    rows.push_back(row);
  }
  return rows;
}

std::string compareMarkdown(const std::vector<std::vector<FeatureRow>>& sets) {
  std::string s =
      "| feature | runs | simulated mean ± sd (n) | measured mean ± sd (n) | difference | p (Welch) | verdict |\n"
      "|---|---|---|---|---|---|---|\n";
  char b[512];
  for (const auto& rows : sets)
    for (const auto& r : rows) {
      auto ms = [&](double m, const std::optional<double>& sd, int n) {
        char t[96];
        if (sd) std::snprintf(t, sizeof t, "%.2f ± %.2f (%d)", m, *sd, n);
        else std::snprintf(t, sizeof t, "%.2f (%d)", m, n);
        return std::string(t);
      };
      std::string verdict = !r.resolved ? "no scatter to judge by"
                            : *r.resolved ? "differs (resolved)"
                                          : "not resolved from the measurement";
      if (r.resolved && !r.measured_scatter_known) verdict += "; measurement scatter unknown";
      char pb[32] = "—";
      if (r.p) std::snprintf(pb, sizeof pb, "%.2g", *r.p);
      const std::string p = pb;
      if (r.n_unsettled > 0) verdict += "; " + std::to_string(r.n_unsettled) + " runs not at rest left out";
      std::snprintf(b, sizeof b, "| %s [%s] | %s | %s | %s | %+.2f %% | %s | %s |\n", r.name.c_str(), r.unit.c_str(),
                    r.runs.c_str(), ms(r.sim_mean, r.sim_sd, r.n_sim).c_str(),
                    ms(r.meas_mean, r.meas_sd, r.n_meas).c_str(), r.difference_pct, p.c_str(), verdict.c_str());
      s += b;
    }
  return s;
}

SvgChart compareChart(const std::vector<std::vector<FeatureRow>>& sets) {
  SvgChart c;
  c.title = "feature sizes: simulated (mean, sd between runs) and measured";
  c.x_label = "feature (1, 2, ... in the measured file's order)";
  c.y_label = sets.empty() || sets.front().empty() ? "value" : "value [" + sets.front().front().unit + "]";
  SvgSeries meas;
  meas.style = SvgSeries::Style::Markers;
  meas.label = "measured";
  meas.color = "#000000";
  meas.width = 5.0;
  const char* colors[2] = {"#ff7f0e", "#1f77b4"};
  for (size_t s = 0; s < sets.size(); ++s) {
    SvgSeries sim;
    sim.style = SvgSeries::Style::Markers;
    sim.label = "simulated: " + (sets[s].empty() ? std::string() : sets[s].front().runs);
    sim.color = colors[s % 2];
    sim.width = 4.0;
    for (size_t k = 0; k < sets[s].size(); ++k) {
      const auto& r = sets[s][k];
      sim.x.push_back(k + 1.0 + (s == 0 ? -0.12 : 0.12));
      sim.y.push_back(r.sim_mean);
      sim.y_err.push_back(r.sim_sd.value_or(0.0));
      if (s == 0) {
        meas.x.push_back(k + 1.0);
        meas.y.push_back(r.meas_mean);
      }
    }
    c.series.push_back(sim);
  }
  c.series.push_back(meas);
  c.x_min = 0.5;
  c.x_max = (sets.empty() ? 1.0 : static_cast<double>(sets.front().size())) + 0.5;
  return c;
}

void writeCompareSvg(const std::filesystem::path& file, const std::vector<std::vector<FeatureRow>>& sets) {
  writeSvg(file, compareChart(sets));
}

void writeComparePng(const std::filesystem::path& file, const std::vector<std::vector<FeatureRow>>& sets) {
  writeChartPng(file, compareChart(sets));
}

nlohmann::json compareJson(const std::vector<std::vector<FeatureRow>>& sets) {
  nlohmann::json j = nlohmann::json::array();
  auto opt = [](const auto& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  for (const auto& rows : sets)
    for (const auto& r : rows)
      j.push_back({{"feature", r.name}, {"unit", r.unit}, {"runs", r.runs}, {"n_sim", r.n_sim},
                   {"sim_mean", r.sim_mean}, {"sim_sd", opt(r.sim_sd)}, {"n_measured", r.n_meas},
                   {"measured_mean", r.meas_mean}, {"measured_sd", opt(r.meas_sd)},
                   {"difference_pct", r.difference_pct}, {"p_welch", opt(r.p)}, {"resolved", opt(r.resolved)},
                   {"measured_scatter_known", r.measured_scatter_known}, {"n_unsettled", r.n_unsettled}});
  return j;
}

}  // namespace seeddem::metering::seedbox
