#include "metering/repose/ReposeSummary.hpp"

#include "dem/Types.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/stats/Statistics.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numeric>

namespace seeddem::metering {
namespace {

using dem::InputError;
namespace fs = std::filesystem;

/// Equal to a relative 1e-9: values typed by hand against values computed.
bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

std::string fmt(const char* f, double v) {
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// The scenario of the defaults with parameter file `params`, and its digest.
struct DefaultScenario {
  std::string digest;
  nlohmann::json scenario;
};
DefaultScenario defaultScenario(const fs::path& params) {
  ReposeConfig defaults;
  defaults.params = params;
  return {reposeScenarioDigest(defaults), nlohmann::json::parse(reposeScenario(defaults))};
}

/// A file found in a folder that is not a repose record, or the record of a
/// run that did not finish: skipped there (named on its own, an error). A
/// repose record with a bad key is an error either way.
bool skippedInFolder(ReposeRecordError::Kind k) {
  using K = ReposeRecordError::Kind;
  return k == K::NotJson || k == K::CalibrationSummary || k == K::NotRepose || k == K::OtherExperiment ||
         k == K::Incomplete;
}

const char* kShapes[3] = {"horse-tooth", "prism", "spherical"};  // order of mix_ratio

/// Shapes that occur in the test.
std::vector<std::string> presentShapes(const ReposeRecord& r) {
  if (r.shape == kSphereShape) return {"spherical"};  // the spheres are of the spherical seeds' material
  if (r.shape != "mix") return {r.shape};
  std::vector<std::string> out;
  for (size_t k = 0; k < 3; ++k)
    if (r.mix_ratio[k] > 0.0) out.emplace_back(kShapes[k]);
  return out;
}

bool sameTest(const ReposeRecord& a, const ReposeRecord& b, bool ignore_lift_speed, bool ignore_scenario = false) {
  if (a.shape != b.shape || a.seeds != b.seeds || !same(a.stiffness_scale, b.stiffness_scale)) return false;
  if (a.sphere_diameter_m.has_value() != b.sphere_diameter_m.has_value()) return false;
  if (a.sphere_diameter_m && !same(*a.sphere_diameter_m, *b.sphere_diameter_m)) return false;
  if (!ignore_lift_speed && !same(a.lift_speed, b.lift_speed)) return false;
  if (!same(a.clump.row_spacing, b.clump.row_spacing) || a.clump.extra_rows != b.clump.extra_rows) return false;
  if (a.mix_ratio.size() != b.mix_ratio.size()) return false;
  for (size_t k = 0; k < a.mix_ratio.size(); ++k)
    if (!same(a.mix_ratio[k], b.mix_ratio[k])) return false;
  if (!ignore_scenario && a.scenario_digest != b.scenario_digest) return false;
  if (a.rolling_friction.size() != b.rolling_friction.size()) return false;
  for (size_t k = 0; k < a.rolling_friction.size(); ++k) {
    const auto& [x, y, u] = a.rolling_friction[k];
    const auto& [p, q, w] = b.rolling_friction[k];
    if (x != p || y != q || !same(u, w)) return false;
  }
  return true;
}

/// Appends pieces one by one (GCC 12 warns falsely on "literal" + std::string).
template <class... T>
void add(std::string& s, const T&... pieces) {
  (s.append(pieces), ...);
}

/// The scenario keys a record changes, each with its value where short
/// ("lift_step_factor 0.99"), comma separated.
std::string settingLabel(const ReposeRecord& r) {
  std::string s;
  for (size_t k = 0; k < r.scenario_changes.size(); ++k) {
    add(s, k ? ", " : "", r.scenario_changes[k]);
    // Short values inline (a number, a small object); the digest names the rest.
    if (k < r.scenario_change_values.size() && r.scenario_change_values[k].size() <= 40)
      add(s, " ", r.scenario_change_values[k]);
  }
  return s;
}

std::string label(const ReposeRecord& r, bool with_lift = true) {
  std::string s = r.shape;
  if (r.sphere_diameter_m) add(s, " ", fmt("%.4g", 1e3 * *r.sphere_diameter_m), " mm");
  if (r.shape == "mix") {
    s += ' ';
    for (size_t k = 0; k < 3; ++k) add(s, k ? ":" : "", fmt("%.4g", 100.0 * r.mix_ratio[k]));
    s += " %";
  }
  s += ", mu_r";
  for (const auto& [a, b, mu] : r.rolling_friction) {
    if (r.shape != "mix") add(s, " ", fmt("%.4g", mu));
    else add(s, " ", a, ":", b, " ", fmt("%.4g", mu));
  }
  if (with_lift) add(s, ", lift ", fmt("%.4g", r.lift_speed), " m/s");
  if (r.seeds != 1000) add(s, ", ", std::to_string(r.seeds), " seeds");
  if (!same(r.stiffness_scale, 1.0)) add(s, ", stiffness x ", fmt("%.4g", r.stiffness_scale));
  const dem::ClumpResolution def;
  if (!same(r.clump.row_spacing, def.row_spacing) || r.clump.extra_rows != def.extra_rows)
    add(s, ", clump ", fmt("%.3g", r.clump.row_spacing), "/", std::to_string(r.clump.extra_rows));
  if (!r.default_scenario) {
    add(s, ", scenario ", r.scenario_digest.substr(0, 8));
    if (!r.scenario_changes.empty()) add(s, " (", settingLabel(r), ")");
  }
  return s;
}

}  // namespace

namespace {
ReposeRecord readRecord(const fs::path& file, const fs::path& params, const DefaultScenario& def);
}  // namespace

ReposeRecord readReposeRecord(const fs::path& file, const fs::path& params) {
  return readRecord(file, params, defaultScenario(params));
}

namespace {
ReposeRecord readRecord(const fs::path& file, const fs::path& params, const DefaultScenario& def) {
  // Parsing and validity checks: the one reader (ReposeRecordFile.hpp).
  const nlohmann::json j = readReposeRecordFile(file).json;
  const std::string where = file.string() + ": ";
  auto number = [&](const char* key, double fallback) { return j.contains(key) ? j[key].get<double>() : fallback; };
  ReposeRecord r;
  r.file = file.string();
  const std::string shape = j["shape"].get<std::string>();
  if (shape == "mix") {
    r.shape = "mix";
    for (const auto& w : j["mix_ratio"]) r.mix_ratio.push_back(w.get<double>());
    const double sum = std::accumulate(r.mix_ratio.begin(), r.mix_ratio.end(), 0.0);
    for (double& w : r.mix_ratio) w /= sum;
  } else if (shape == kSphereShape) {
    r.shape = shape;
    r.sphere_diameter_m = j["sphere_diameter_m"].get<double>();
  } else {
    r.shape = std::string(dem::toString(*dem::parseSeedShape(shape)));
  }
  r.seeds = j["seeds"].get<long>();
  r.seed = j["seed"].get<std::uint64_t>();
  r.lift_speed = j["lift_speed_m_s"].get<double>();
  r.stiffness_scale = number("stiffness_scale", 1.0);
  r.settled = j["settled"].get<bool>();
  if (j["angle_deg"].is_number()) r.angle_deg = j["angle_deg"].get<double>();
  r.side_sd_deg = number("angle_sd_deg", 0.0);
  r.height_mm = number("pile_height_mm", 0.0);
  r.radius_mm = number("pile_radius_mm", 0.0);
  r.wall_time_s = number("wall_time_s", 0.0);
  r.steps = static_cast<long>(number("steps", 0.0));
  if (j.contains("seeds_carried_by_tube")) r.carried = j["seeds_carried_by_tube"].get<int>();
  if (j.contains("lift_start_s")) r.lift_start_s = number("lift_start_s", 0.0);
  if (j.contains("lift_time_step") && j["lift_time_step"].contains("steps"))
    r.lift_steps = j["lift_time_step"]["steps"].get<long>();
  if (j.contains("clump")) r.clump = {j["clump"]["row_spacing"].get<double>(), j["clump"]["extra_rows"].get<int>()};
  r.code_version = j.contains("code_version") && j["code_version"].is_string() ? j["code_version"].get<std::string>()
                                                                               : std::string("not recorded");

  // Scenario: the record's digest, else that of the defaults with `params`.
  if (j.contains("scenario_digest")) {
    r.scenario_digest = j["scenario_digest"].get<std::string>();
    r.scenario_recorded = true;
  } else {
    r.scenario_digest = def.digest;
  }
  r.default_scenario = r.scenario_digest == def.digest;
  // What differs from the defaults, by key, when the record says what it ran.
  if (!r.default_scenario && j.contains("scenario") && j["scenario"].is_object()) {
    const auto& sc = j["scenario"];
    for (const auto& [k, v] : sc.items())
      if (!def.scenario.contains(k) || def.scenario[k] != v) r.scenario_changes.push_back(k);
    for (const auto& [k, v] : def.scenario.items())
      if (!sc.contains(k)) r.scenario_changes.push_back(k);
    std::sort(r.scenario_changes.begin(), r.scenario_changes.end());
    for (const auto& k : r.scenario_changes)
      r.scenario_change_values.push_back(sc.contains(k) ? sc[k].dump() : std::string("absent"));
  }

  // Rolling friction: the record's table (what the run used), else the
  // parameter file's with the record's "mu_r" applied (what the run did).
  std::vector<std::tuple<std::string, std::string, double>> table;
  if (j.contains("rolling_friction")) {
    for (const auto& e : j["rolling_friction"]) {
      table.emplace_back(e["pair"][0].get<std::string>(), e["pair"][1].get<std::string>(), e["mu_r"].get<double>());
    }
  } else {
    ReposeConfig cfg;
    cfg.shape = r.shape;
    if (r.shape == "mix") cfg.mix_ratio = j["mix_ratio"].get<std::vector<double>>();
    cfg.params = params;
    if (j.contains("mu_r")) cfg.mu_r = number("mu_r", 0.0);
    try {
      table = rollingFrictionTable(reposeMaterials(cfg));
    } catch (const InputError& e) {
      throw InputError(where + "no rolling_friction table; taking it from the parameter file failed: " + e.what());
    }
    r.rolling_from_params = true;
  }
  const auto present = presentShapes(r);
  auto in = [&](const std::string& s) { return std::find(present.begin(), present.end(), s) != present.end(); };
  for (auto [a, b, mu] : table) {
    const auto ka = dem::parseSeedShape(a), kb = dem::parseSeedShape(b);
    if (ka) a = std::string(dem::toString(*ka));
    if (kb) b = std::string(dem::toString(*kb));
    if (b < a) std::swap(a, b);
    if (in(a) && in(b)) r.rolling_friction.emplace_back(a, b, mu);
  }
  std::sort(r.rolling_friction.begin(), r.rolling_friction.end());
  return r;
}

}  // namespace

std::vector<RecordFile> listRecordFiles(const std::vector<fs::path>& from) {
  std::vector<RecordFile> files;
  for (const auto& p : from) {
    std::error_code ec;
    const auto st = fs::status(p, ec);
    if (ec && ec != std::errc::no_such_file_or_directory)
      throw InputError(p.string() + ": cannot read: " + ec.message());
    if (fs::is_directory(st)) {
      std::vector<fs::path> in;
      fs::directory_iterator it(p, ec), end;
      for (; !ec && it != end; it.increment(ec)) {
        std::error_code fe;
        if (it->is_regular_file(fe) && it->path().extension() == ".json") in.push_back(it->path());
      }
      if (ec) throw InputError(p.string() + ": cannot list the folder: " + ec.message());
      if (in.empty()) throw InputError(p.string() + ": no .json run records in this folder");
      std::sort(in.begin(), in.end());
      for (auto& f : in) files.push_back({f, true});
    } else if (fs::is_regular_file(st)) {
      files.push_back({p, false});
    } else {
      throw InputError(p.string() + ": no such file or folder");
    }
  }
  std::vector<RecordFile> unique;
  std::vector<fs::path> seen;
  for (auto& in : files) {
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(in.file, ec);
    const auto at = std::find(seen.begin(), seen.end(), c);
    if (at != seen.end()) {
      auto& kept = unique[static_cast<size_t>(at - seen.begin())];
      kept.listed = kept.listed && in.listed;  // named by the user anywhere: errors are errors
      continue;
    }
    seen.push_back(c);
    unique.push_back(in);
  }
  return unique;
}

std::string UnidentifiedRecords::message(size_t of, const std::string& flag) const {
  if (total == 0) return {};
  return std::to_string(total) + " of " + std::to_string(of) + " records left out: " +
         std::to_string(no_code_version) + " without a code_version, " + std::to_string(no_scenario_digest) +
         " without a scenario_digest (made before those keys; " + flag +
         " pools them as runs of the default scenario with the given parameter file)";
}

UnidentifiedRecords dropUnidentified(std::vector<ReposeRecord>& records, bool keep) {
  UnidentifiedRecords u;
  for (const auto& r : records) {
    if (r.identified()) continue;
    ++u.total;
    if (r.code_version == "not recorded") ++u.no_code_version;
    if (!r.scenario_recorded) ++u.no_scenario_digest;
  }
  if (!keep) std::erase_if(records, [](const ReposeRecord& r) { return !r.identified(); });
  return u;
}

std::vector<ReposeRecord> readReposeRecords(const std::vector<fs::path>& from, const fs::path& params) {
  std::vector<ReposeRecord> out;
  const DefaultScenario def = defaultScenario(params);
  int skipped = 0, incomplete = 0;
  for (const auto& [f, listed] : listRecordFiles(from)) {
    try {
      out.push_back(readRecord(f, params, def));
    } catch (const ReposeRecordError& e) {
      if (!listed || !skippedInFolder(e.kind)) throw;
      spdlog::warn("summarize: skipped {}", e.what());
      ++skipped;
      if (e.kind == ReposeRecordError::Kind::Incomplete) ++incomplete;
    }
  }
  if (skipped > 0)
    spdlog::warn("summarize: {} file{} skipped: {} not a repose run record, {} the record of a run that did not finish",
                 skipped, skipped == 1 ? "" : "s", skipped - incomplete, incomplete);
  if (out.empty()) throw InputError("summarize: no repose run records found");
  return out;
}

std::vector<ReposeGroup> groupReposeRecords(const std::vector<ReposeRecord>& records) {
  std::vector<ReposeGroup> groups;
  for (size_t i = 0; i < records.size(); ++i) {
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const ReposeGroup& g) { return sameTest(records[g.members.front()], records[i], false); });
    if (it == groups.end()) {
      groups.push_back({});
      groups.back().label = label(records[i]);
      it = groups.end() - 1;
    }
    it->members.push_back(i);
  }
  for (auto& g : groups) {
    std::stable_sort(g.members.begin(), g.members.end(),
                     [&](size_t a, size_t b) { return records[a].seed < records[b].seed; });
    std::vector<double> a;
    double side = 0.0, h = 0.0, rad = 0.0;
    for (size_t m : g.members) {
      const auto& r = records[m];
      g.settled += r.settled ? 1 : 0;
      if (!r.angle_deg || !r.settled) continue;  // a pile still moving is not a repose angle
      a.push_back(*r.angle_deg);
      g.carried += r.carried;
      side += r.side_sd_deg;
      h += r.height_mm;
      rad += r.radius_mm;
    }
    g.measured = static_cast<int>(a.size());
    if (a.empty()) continue;
    const double n = static_cast<double>(a.size());
    g.mean_deg = std::accumulate(a.begin(), a.end(), 0.0) / n;
    g.side_sd_deg = side / n;
    g.height_mm = h / n;
    g.radius_mm = rad / n;
    if (a.size() >= 2) {
      double ss = 0.0;
      for (double x : a) ss += (x - g.mean_deg) * (x - g.mean_deg);
      g.sd_deg = std::sqrt(ss / (n - 1.0));
      g.se_deg = *g.sd_deg / std::sqrt(n);
    }
  }
  return groups;
}

std::vector<LiftSpeedHalving> liftSpeedHalvings(const std::vector<ReposeRecord>& records,
                                                const std::vector<ReposeGroup>& groups) {
  std::vector<LiftSpeedHalving> out;
  for (size_t f = 0; f < groups.size(); ++f)
    for (size_t s = 0; s < groups.size(); ++s) {
      const auto& fr = records[groups[f].members.front()];
      const auto& sr = records[groups[s].members.front()];
      if (f == s || groups[f].measured == 0 || groups[s].measured == 0) continue;
      if (!sameTest(fr, sr, true) || std::abs(sr.lift_speed - 0.5 * fr.lift_speed) > 1e-6 * fr.lift_speed) continue;
      LiftSpeedHalving h;
      h.fast = f;
      h.slow = s;
      h.change_deg = groups[s].mean_deg - groups[f].mean_deg;
      // Pooled sd between piles of the two groups (each with n - 1 degrees of freedom).
      double ss = 0.0, dof = 0.0;
      for (const auto* g : {&groups[f], &groups[s]})
        if (g->sd_deg) {
          ss += *g->sd_deg * *g->sd_deg * (g->measured - 1);
          dof += g->measured - 1;
        }
      if (dof > 0.0) {
        h.scatter_deg = std::sqrt(ss / dof);
        h.change_se_deg = *h.scatter_deg * std::sqrt(1.0 / groups[f].measured + 1.0 / groups[s].measured);
        h.within_scatter = std::abs(h.change_deg) < *h.scatter_deg;
        h.dof = static_cast<int>(dof);
        h.p_value = changePValue(h.change_deg, *h.change_se_deg, dof);
        if (h.p_value) h.resolved = *h.p_value < 0.05;  // piles all equal: no test
        if (*h.change_se_deg > 0.0) {
          const double k = studentTQuantile(0.975, dof);
          h.change_ci_deg = std::make_pair(h.change_deg - k * *h.change_se_deg, h.change_deg + k * *h.change_se_deg);
        }
      }
      std::vector<double> diffs;
      for (size_t a : groups[f].members)
        for (size_t b : groups[s].members) {
          const auto &ra = records[a], &rb = records[b];
          if (ra.seed != rb.seed || !ra.angle_deg || !rb.angle_deg || !ra.settled || !rb.settled) continue;
          h.paired_change_deg += *rb.angle_deg - *ra.angle_deg;
          diffs.push_back(*rb.angle_deg - *ra.angle_deg);
          ++h.paired;
        }
      if (h.paired > 0) {
        h.paired_change_deg /= h.paired;
        if (h.scatter_deg) h.paired_within_scatter = std::abs(h.paired_change_deg) < *h.scatter_deg;
      }
      if (const MeanTest m = meanAgainstZero(diffs); m.se && *m.se > 0.0) {
        const double k = studentTQuantile(0.975, m.dof);
        h.paired_ci_deg = std::make_pair(m.mean - k * *m.se, m.mean + k * *m.se);
      }
      const auto& ci = h.paired_ci_deg ? h.paired_ci_deg : h.change_ci_deg;
      h.decided_on_pairs = h.paired_ci_deg.has_value();
      if (ci) {
        if (ci->first > -liftSpeedTolerance() && ci->second < liftSpeedTolerance()) h.quasi_static = true;
        else if (ci->first >= liftSpeedTolerance() || ci->second <= -liftSpeedTolerance()) h.quasi_static = false;
      }
      out.push_back(h);
    }
  return out;
}

std::vector<LiftPhaseComparison> liftPhaseComparisons(const std::vector<ReposeRecord>& records,
                                                      const std::vector<ReposeGroup>& groups) {
  const auto& lift_keys = liftPhaseKeys();
  auto atRest = [](const ReposeRecord& r) { return r.angle_deg && r.settled; };
  std::vector<LiftPhaseComparison> out;
  for (size_t b = 0; b < groups.size(); ++b) {
    const auto& br = records[groups[b].members.front()];
    if (!br.default_scenario) continue;
    for (size_t c = 0; c < groups.size(); ++c) {
      const auto& cr = records[groups[c].members.front()];
      // Only a change the record names, and only lift-phase keys: the fill is the default one.
      if (c == b || cr.default_scenario || cr.scenario_changes.empty() || !sameTest(br, cr, false, true)) continue;
      if (!std::all_of(cr.scenario_changes.begin(), cr.scenario_changes.end(), [&](const std::string& k) {
            return std::find(lift_keys.begin(), lift_keys.end(), k) != lift_keys.end();
          }))
        continue;
      LiftPhaseComparison cmp;
      cmp.base = b;
      cmp.changed = c;
      cmp.keys = cr.scenario_changes;
      double steps_b = 0.0, steps_c = 0.0, wall_b = 0.0, wall_c = 0.0;
      bool steps_known = true, wall_known = true;
      std::vector<double> d;
      std::vector<uint8_t> used(records.size(), 0);  // a record in one pair at most (reruns of one seed)
      for (size_t m : groups[c].members)
        for (size_t k : groups[b].members) {
          const auto &rb = records[k], &rc = records[m];
          if (used[k] || rb.seed != rc.seed || !atRest(rb) || !atRest(rc)) continue;
          if (rb.lift_start_s && rc.lift_start_s && *rb.lift_start_s != *rc.lift_start_s) continue;  // another fill
          used[k] = 1;
          cmp.pairs.emplace_back(k, m);
          d.push_back(*rc.angle_deg - *rb.angle_deg);
          // The fill's steps, the same in both runs, off the base run's total.
          if (rc.lift_steps && rc.steps >= *rc.lift_steps && rb.steps > rc.steps - *rc.lift_steps) {
            steps_b += static_cast<double>(rb.steps - (rc.steps - *rc.lift_steps));
            steps_c += static_cast<double>(*rc.lift_steps);
          } else {
            steps_known = false;
          }
          wall_known = wall_known && rb.wall_time_s > 0.0 && rc.wall_time_s > 0.0;
          wall_b += rb.wall_time_s;
          wall_c += rc.wall_time_s;
          break;
        }
      if (d.empty()) continue;
      const double n = static_cast<double>(d.size());
      cmp.mean_change_deg = std::accumulate(d.begin(), d.end(), 0.0) / n;
      if (d.size() >= 2) {
        double ss = 0.0;
        for (double x : d) ss += (x - cmp.mean_change_deg) * (x - cmp.mean_change_deg);
        cmp.change_sd_deg = std::sqrt(ss / (n - 1.0));
      }
      cmp.scatter_deg = groups[b].sd_deg;
      if (cmp.scatter_deg) cmp.within_scatter = std::abs(cmp.mean_change_deg) < *cmp.scatter_deg;
      if (steps_known && steps_c > 0.0) cmp.lift_step_ratio = steps_b / steps_c;
      if (wall_known) cmp.wall_ratio = wall_b / wall_c;
      out.push_back(std::move(cmp));
    }
  }
  return out;
}

std::vector<PooledLiftPhaseChange> pooledLiftPhaseChanges(const std::vector<ReposeRecord>& records,
                                                          const std::vector<ReposeGroup>& groups,
                                                          const std::vector<LiftPhaseComparison>& comparisons) {
  std::vector<PooledLiftPhaseChange> out;
  for (const auto& c : comparisons) {
    const std::string& digest = records[groups[c.changed].members.front()].scenario_digest;
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& p) { return p.digest == digest; });
    if (it == out.end()) it = out.insert(out.end(), PooledLiftPhaseChange{digest, c.changed, c.keys, {}, {}});
    for (const auto& [b, m] : c.pairs) it->changes_deg.push_back(*records[m].angle_deg - *records[b].angle_deg);
  }
  for (auto& p : out) p.test = meanAgainstZero(p.changes_deg);
  return out;
}

SvgChart liftSpeedChart(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups) {
  SvgChart chart;
  chart.title = "Angle of repose versus lift speed";
  chart.x_label = "lift speed [m/s]";
  chart.y_label = "angle of repose [deg]";
  static const char* palette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  std::vector<bool> used(groups.size(), false);
  size_t colour = 0;
  double x_hi = 0.0;
  for (size_t g = 0; g < groups.size(); ++g) {
    if (used[g] || groups[g].measured == 0) continue;
    // The family: every measured group of the same test but for the lift speed.
    std::vector<size_t> fam;
    for (size_t h = g; h < groups.size(); ++h)
      if (!used[h] && groups[h].measured > 0 &&
          sameTest(records[groups[g].members.front()], records[groups[h].members.front()], true))
        fam.push_back(h);
    if (fam.size() < 2) continue;
    for (size_t h : fam) used[h] = true;
    std::sort(fam.begin(), fam.end(), [&](size_t a, size_t b) {
      return records[groups[a].members.front()].lift_speed < records[groups[b].members.front()].lift_speed;
    });
    const std::string c = palette[colour++ % (sizeof palette / sizeof *palette)];
    SvgSeries piles, means;
    piles.style = SvgSeries::Style::Markers;
    piles.color = c;
    piles.width = 2.0;
    means.style = SvgSeries::Style::LineMarkers;
    means.color = c;
    means.width = 3.5;
    means.label = label(records[groups[g].members.front()], false) + " (mean ± sd between piles)";
    for (size_t h : fam) {
      const double v = records[groups[h].members.front()].lift_speed;
      x_hi = std::max(x_hi, v);
      for (size_t m : groups[h].members)
        if (records[m].settled && records[m].angle_deg) {
          piles.x.push_back(v);
          piles.y.push_back(*records[m].angle_deg);
        }
      means.x.push_back(v);
      means.y.push_back(groups[h].mean_deg);
      means.y_err.push_back(groups[h].sd_deg.value_or(0.0));
    }
    chart.series.push_back(std::move(piles));
    chart.series.push_back(std::move(means));
  }
  if (x_hi > 0.0) {
    chart.x_min = 0.0;
    chart.x_max = 1.1 * x_hi;
    // Headroom above the data for the legend (top left).
    double lo = 1e300, hi = -1e300;
    for (const auto& sr : chart.series)
      for (size_t k = 0; k < sr.y.size(); ++k) {
        const double e = sr.y_err.empty() ? 0.0 : sr.y_err[k];
        lo = std::min(lo, sr.y[k] - e);
        hi = std::max(hi, sr.y[k] + e);
      }
    const double span = std::max(hi - lo, 1.0);
    chart.y_min = lo - 0.1 * span;
    chart.y_max = hi + (0.1 + 0.08 * static_cast<double>(colour)) * span;
  }
  return chart;
}

std::string summaryMarkdown(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups,
                            const std::vector<LiftSpeedHalving>& halvings,
                            const std::vector<LiftPhaseComparison>& comparisons) {
  auto opt = [](const std::optional<double>& v, const char* f) { return v ? fmt(f, *v) : std::string("—"); };
  std::string s =
      "| test | piles | random seeds | angle mean | sd between piles | se | mean side sd | height | base radius | at rest |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& g : groups) {
    std::string seeds;
    for (size_t m : g.members) add(seeds, seeds.empty() ? "" : ", ", std::to_string(records[m].seed));
    const std::string none = "—";
    add(s, "| ", g.label, " | ", std::to_string(g.members.size()), " | ", seeds, " | ",
        g.measured ? fmt("%.2f°", g.mean_deg) : none, " | ", opt(g.sd_deg, "%.2f°"), " | ", opt(g.se_deg, "%.2f°"),
        " | ", g.measured ? fmt("%.2f°", g.side_sd_deg) : none, " | ", g.measured ? fmt("%.1f mm", g.height_mm) : none,
        " | ", g.measured ? fmt("%.1f mm", g.radius_mm) : none, " | ", std::to_string(g.settled), "/",
        std::to_string(g.members.size()), " |\n");
  }
  // Piles measured without the seeds the tube carried up (ReposeConfig::carried_limit).
  std::string carried;
  for (const auto& g : groups)
    for (size_t m : g.members)
      if (records[m].carried > 0)
        add(carried, carried.empty() ? "" : "; ", g.label, ", seed ", std::to_string(records[m].seed), ": ",
            std::to_string(records[m].carried));
  if (!carried.empty())
    add(s, "\nSeeds left in the rising tube (carried up; not in the pile or its angle): ", carried, ".\n");
  if (!halvings.empty()) {
    s += "\nLift speed halved (criterion: the change lies within ±" + fmt("%.3g", liftSpeedTolerance()) +
         "° with 95 % confidence; decided on the same-fill pairs' paired-t interval where there are two or more "
         "pairs, else on change ± t(0.975, dof) se with the pooled sd between piles; p: two-sided, Student's t of "
         "change / se):\n\n"
         "| test | fast → slow | change | pooled sd (dof) | se of change | 95 % interval | p | same-fill pairs | "
         "verdict |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& h : halvings) {
      const auto& fr = records[groups[h.fast].members.front()];
      const auto& sr = records[groups[h.slow].members.front()];
      const auto interval = [](const std::optional<std::pair<double, double>>& ci) {
        return ci ? "[" + fmt("%+.2f", ci->first) + ", " + fmt("%+.2f", ci->second) + "]°" : std::string("—");
      };
      std::string verdict = "no verdict (no scatter to judge by)";
      if (h.quasi_static) verdict = *h.quasi_static ? "within ±" + fmt("%.3g", liftSpeedTolerance()) + "°"
                                                     : "beyond ±" + fmt("%.3g", liftSpeedTolerance()) + "°";
      else if (h.change_ci_deg || h.paired_ci_deg) verdict = "not decided";
      if (h.change_ci_deg || h.paired_ci_deg) verdict += h.decided_on_pairs ? " (same fills)" : " (independent piles)";
      std::string pairs = "none";
      if (h.paired) {
        pairs = std::to_string(h.paired);
        add(pairs, ": mean ", fmt("%+.2f°", h.paired_change_deg));
        if (h.paired_ci_deg) add(pairs, " ", interval(h.paired_ci_deg));
      }
      add(s, "| ", groups[h.slow].label, " | ", fmt("%.4g", fr.lift_speed), " → ", fmt("%.4g", sr.lift_speed),
          " m/s | ", fmt("%+.2f°", h.change_deg), " | ", opt(h.scatter_deg, "%.2f°"),
          h.scatter_deg ? " (" + std::to_string(h.dof) + ")" : std::string(), " | ", opt(h.change_se_deg, "%.2f°"),
          " | ", interval(h.change_ci_deg), " | ", opt(h.p_value, "%.2g"), " | ", pairs, " | ", verdict, " |\n");
    }
  }
  if (!comparisons.empty()) {
    s += "\nLift-phase settings on the same fills (changed − default run of the same random seed; criterion: "
         "|mean change| < sd between the default piles):\n\n"
         "| test | setting | pairs (seeds) | changes | mean change | sd between default piles | verdict | "
         "lift steps default/changed | wall time default/changed (whole runs) |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& c : comparisons) {
      std::string seeds, changes;
      const std::string keys = settingLabel(records[groups[c.changed].members.front()]);
      const std::string& digest = records[groups[c.changed].members.front()].scenario_digest;
      for (const auto& [b, m] : c.pairs) {
        const double d = *records[m].angle_deg - *records[b].angle_deg;
        add(seeds, seeds.empty() ? "" : ", ", std::to_string(records[b].seed));
        add(changes, changes.empty() ? "" : ", ", fmt("%+.2f°", d));
      }
      std::string verdict = "no verdict (fewer than two default piles at rest)";
      if (c.within_scatter) verdict = *c.within_scatter ? "within the scatter" : "beyond the scatter";
      add(s, "| ", groups[c.base].label, " | ", keys, " (scenario ", digest.substr(0, 8), ") | ",
          std::to_string(c.pairs.size()), " (", seeds, ") | ", changes, " | ", fmt("%+.2f°", c.mean_change_deg),
          " | ", opt(c.scatter_deg, "%.2f°"), " | ", verdict, " | ", opt(c.lift_step_ratio, "%.2f"), " | ",
          opt(c.wall_ratio, "%.2f"), " |\n");
    }
    for (const auto& p : pooledLiftPhaseChanges(records, groups, comparisons)) {
      const std::string keys = settingLabel(records[groups[p.group].members.front()]);
      add(s, "\nAll same-fill pairs of ", keys, " (scenario ", p.digest.substr(0, 8), "): ", std::to_string(p.test.n),
          ", mean change ", fmt("%+.2f°", p.test.mean));
      if (p.test.sd) add(s, ", sd ", fmt("%.2f°", *p.test.sd), ", se ", fmt("%.2f°", *p.test.se));
      if (p.test.resolved)
        add(s, ", t ", fmt("%.2f", *p.test.t), " on ", std::to_string(p.test.dof), " dof, two-sided p ",
            fmt("%.2g", *p.test.p),
            *p.test.resolved ? " (resolved from zero, p < 0.05)" : " (not resolved from zero, p >= 0.05)");
      else if (p.test.sd)
        s += " (all changes equal: no scatter to test against)";
      s += ".\n";
    }
  }
  return s;
}

std::string summaryJson(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups,
                        const std::vector<LiftSpeedHalving>& halvings,
                        const std::vector<LiftPhaseComparison>& comparisons) {
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["records"] = records.size();
  j["groups"] = nlohmann::json::array();
  for (const auto& g : groups) {
    const auto& r0 = records[g.members.front()];
    nlohmann::json e{{"test", g.label},
                     {"shape", r0.shape},
                     {"seeds", r0.seeds},
                     {"lift_speed_m_s", r0.lift_speed},
                     {"stiffness_scale", r0.stiffness_scale},
                     {"clump", {{"row_spacing", r0.clump.row_spacing}, {"extra_rows", r0.clump.extra_rows}}},
                     {"scenario_digest", r0.scenario_digest},
                     {"piles", g.members.size()},
                     {"measured", g.measured},
                     {"settled", g.settled},
                     {"seeds_carried_by_tube", g.carried},
                     {"angle_mean_deg", g.measured ? nlohmann::json(g.mean_deg) : nlohmann::json(nullptr)},
                     {"angle_sd_deg", opt(g.sd_deg)},
                     {"angle_se_deg", opt(g.se_deg)},
                     {"side_sd_mean_deg", g.measured ? nlohmann::json(g.side_sd_deg) : nlohmann::json(nullptr)},
                     {"pile_height_mean_mm", g.measured ? nlohmann::json(g.height_mm) : nlohmann::json(nullptr)},
                     {"pile_radius_mean_mm", g.measured ? nlohmann::json(g.radius_mm) : nlohmann::json(nullptr)}};
    if (r0.shape == "mix") e["mix_fractions"] = r0.mix_ratio;
    if (r0.sphere_diameter_m) e["sphere_diameter_m"] = *r0.sphere_diameter_m;
    for (const auto& [a, b, mu] : r0.rolling_friction) e["rolling_friction"].push_back({{"pair", {a, b}}, {"mu_r", mu}});
    for (size_t m : g.members) {
      const auto& r = records[m];
      e["runs"].push_back({{"file", r.file},
                           {"seed", r.seed},
                           {"angle_deg", opt(r.angle_deg)},
                           {"settled", r.settled},
                           {"seeds_carried_by_tube", r.carried},
                           {"rolling_friction_from_params", r.rolling_from_params},
                           {"scenario_recorded", r.scenario_recorded},
                           {"code_version", r.code_version}});
    }
    j["groups"].push_back(e);
  }
  const auto ci = [](const std::optional<std::pair<double, double>>& c) {
    return c ? nlohmann::json::array({c->first, c->second}) : nlohmann::json(nullptr);
  };
  j["lift_speed_halvings"] = nlohmann::json::array();
  for (const auto& h : halvings)
    j["lift_speed_halvings"].push_back({{"fast_group", h.fast},
                                        {"slow_group", h.slow},
                                        {"fast_m_s", records[groups[h.fast].members.front()].lift_speed},
                                        {"slow_m_s", records[groups[h.slow].members.front()].lift_speed},
                                        {"change_deg", h.change_deg},
                                        {"pooled_sd_deg", opt(h.scatter_deg)},
                                        {"change_se_deg", opt(h.change_se_deg)},
                                        {"within_scatter", h.within_scatter ? nlohmann::json(*h.within_scatter)
                                                                            : nlohmann::json(nullptr)},
                                        {"dof", h.scatter_deg ? nlohmann::json(h.dof) : nlohmann::json(nullptr)},
                                        {"p_value", opt(h.p_value)},
                                        {"resolved", h.resolved ? nlohmann::json(*h.resolved) : nlohmann::json(nullptr)},
                                        {"same_fill_pairs", h.paired},
                                        {"same_fill_change_deg",
                                         h.paired ? nlohmann::json(h.paired_change_deg) : nlohmann::json(nullptr)},
                                        {"same_fill_within_scatter", h.paired_within_scatter
                                                                         ? nlohmann::json(*h.paired_within_scatter)
                                                                         : nlohmann::json(nullptr)},
                                        {"change_ci95_deg", ci(h.change_ci_deg)},
                                        {"same_fill_ci95_deg", ci(h.paired_ci_deg)},
                                        {"tolerance_deg", liftSpeedTolerance()},
                                        {"quasi_static", h.quasi_static ? nlohmann::json(*h.quasi_static)
                                                                        : nlohmann::json(nullptr)},
                                        {"decided_on", !(h.change_ci_deg || h.paired_ci_deg)
                                                           ? nlohmann::json(nullptr)
                                                           : nlohmann::json(h.decided_on_pairs ? "same_fill_pairs"
                                                                                               : "independent_piles")}});
  j["lift_phase_comparisons"] = nlohmann::json::array();
  for (const auto& c : comparisons) {
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& [b, m] : c.pairs)
      pairs.push_back({{"seed", records[b].seed},
                       {"default_file", records[b].file},
                       {"changed_file", records[m].file},
                       {"default_deg", *records[b].angle_deg},
                       {"changed_deg", *records[m].angle_deg},
                       {"change_deg", *records[m].angle_deg - *records[b].angle_deg}});
    j["lift_phase_comparisons"].push_back({{"default_group", c.base},
                                           {"changed_group", c.changed},
                                           {"keys", c.keys},
                                           {"pairs", pairs},
                                           {"mean_change_deg", c.mean_change_deg},
                                           {"change_sd_deg", opt(c.change_sd_deg)},
                                           {"default_sd_deg", opt(c.scatter_deg)},
                                           {"within_scatter", c.within_scatter ? nlohmann::json(*c.within_scatter)
                                                                               : nlohmann::json(nullptr)},
                                           {"changed_scenario_digest",
                                            records[groups[c.changed].members.front()].scenario_digest},
                                           {"lift_step_ratio", opt(c.lift_step_ratio)},
                                           {"wall_ratio", opt(c.wall_ratio)}});
  }
  j["lift_phase_pooled"] = nlohmann::json::array();
  for (const auto& p : pooledLiftPhaseChanges(records, groups, comparisons))
    j["lift_phase_pooled"].push_back({{"changed_scenario_digest", p.digest},
                                      {"keys", p.keys},
                                      {"changes_deg", p.changes_deg},
                                      {"mean_change_deg", p.test.mean},
                                      {"sd_deg", opt(p.test.sd)},
                                      {"se_deg", opt(p.test.se)},
                                      {"t", opt(p.test.t)},
                                      {"dof", p.test.resolved ? nlohmann::json(p.test.dof) : nlohmann::json(nullptr)},
                                      {"p_value", opt(p.test.p)},
                                      {"resolved", p.test.resolved ? nlohmann::json(*p.test.resolved)
                                                                   : nlohmann::json(nullptr)}});
  return j.dump(2) + "\n";
}

}  // namespace seeddem::metering
