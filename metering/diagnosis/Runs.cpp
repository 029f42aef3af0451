#include "metering/diagnosis/Runs.hpp"

#include "dem/Types.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/Version.hpp"
#include "metering/experiment/RunRecord.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/io/TomlReader.hpp"
#include "metering/seedbox/SeedboxTest.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

namespace seeddem::metering::diagnosis {

using dem::InputError;

namespace {

std::string path(size_t i) { return "experiments[" + std::to_string(i) + "]"; }

auto any = [](double) { return true; };
auto positive = [](double v) { return v > 0.0; };

ReposeConfig reposeConfig(const MeasuredData& d, size_t i, const Model& m, const std::filesystem::path& params,
                          std::uint64_t seed) {
  const Experiment& e = d.experiments[i];
  const io::TomlReader r(d.file.string());
  const toml::table& s = e.table();  // with source lines for messages
  const std::string p = path(i);
  ReposeConfig c;
  c.shape = r.string(s, p, "shape", c.shape);
  if (s.contains("mix")) {
    const auto w = experiment::parseMix(r.string(s, p, "mix", std::nullopt), p + ".mix");
    c.shape = "mix";
    c.mix_ratio.assign(w.begin(), w.end());
  }
  if (s.contains("diameter")) c.sphere_diameter = r.number(s, p, "diameter", std::nullopt, positive, "a diameter > 0 [m]");
  c.seeds = static_cast<int>(r.number(s, p, "seeds", c.seeds, [](double v) { return v >= 1 && v == std::floor(v); },
                                      "a whole number of seeds >= 1"));
  c.lift_speed = r.number(s, p, "lift_speed", c.lift_speed, positive, "a speed > 0 [m/s]");
  if (m.lift_speed) c.lift_speed = *m.lift_speed;  // the procedure candidate overrides every experiment's
  c.rate = r.number(s, p, "rate", c.rate, positive, "a rate > 0 [seeds/s]");
  c.insert_speed = r.number(s, p, "insert_speed", c.insert_speed, [](double v) { return v >= 0; }, "a speed >= 0 [m/s]");
  c.fill_bottom = r.number(s, p, "fill_bottom", c.fill_bottom, [](double v) { return v >= 0; }, "a height >= 0 [m]");
  c.fill_top = r.number(s, p, "fill_top", c.fill_top, positive, "a height > 0 [m]");
  c.stiffness_scale = r.number(s, p, "stiffness_scale", c.stiffness_scale, [](double v) { return v > 0 && v <= 1; },
                               "a scale in (0, 1]");
  c.time_limit = r.number(s, p, "time_limit", c.time_limit, positive, "a time > 0 [s]");
  if (s.contains("angle_band")) (void)parseAngleBand(r.string(s, p, "angle_band", std::nullopt));  // checked here
  if (s.contains("cylinder")) c.cylinder = resolvePath(d.file, r.string(s, p, "cylinder", std::nullopt));
  c.carried_limit = static_cast<int>(r.number(s, p, "carried_limit", c.carried_limit,
                                              [](double v) { return v >= 0 && v == std::floor(v); }, "a count >= 0"));
  c.clump.row_spacing = r.number(s, p, "clump_spacing", c.clump.row_spacing, positive, "a spacing ratio > 0");
  c.clump.extra_rows = static_cast<int>(r.number(s, p, "clump_extra_rows", c.clump.extra_rows,
                                                 [](double v) { return v >= 0 && v == std::floor(v); }, "a count >= 0"));
  c.seed_scale = m.seed_scale;
  c.params = params;
  c.seed = seed;
  c.threads = 1;
  c.quiet = true;
  return c;
}

seedbox::SeedboxConfig seedboxConfig(const MeasuredData& d, size_t i, const Model& m,
                                     const std::filesystem::path& params, std::uint64_t seed) {
  const Experiment& e = d.experiments[i];
  const io::TomlReader r(d.file.string());
  const toml::table& s = e.table();  // with source lines for messages
  const std::string p = path(i);
  seedbox::SeedboxConfig c;
  if (s.contains("device")) c.device = resolvePath(d.file, r.string(s, p, "device", std::nullopt));
  if (s.contains("mix")) c.mix = experiment::parseMix(r.string(s, p, "mix", std::nullopt), p + ".mix");
  c.seeds = static_cast<long>(r.number(s, p, "seeds", static_cast<double>(c.seeds),
                                       [](double v) { return v >= 1 && v == std::floor(v); }, "a whole number >= 1"));
  c.rate = r.number(s, p, "rate", c.rate, positive, "a rate > 0 [seeds/s]");
  c.insert_speed = r.number(s, p, "insert_speed", c.insert_speed, [](double v) { return v >= 0; }, "a speed >= 0 [m/s]");
  c.stiffness_scale = r.number(s, p, "stiffness_scale", c.stiffness_scale, [](double v) { return v > 0 && v <= 1; },
                               "a scale in (0, 1]");
  c.time_limit = r.number(s, p, "time_limit", c.time_limit, positive, "a time > 0 [s]");
  if (s.contains("plate_rpm")) c.plate_rpm = r.number(s, p, "plate_rpm", std::nullopt, any, "a speed [rpm]");
  c.seed_scale = m.seed_scale;
  c.params = params;
  c.seed = seed;
  c.threads = 1;
  c.quiet = true;
  return c;
}

/// The run's key and the file its record lives in.
struct Identity {
  nlohmann::json key;
  std::filesystem::path file;
};

Identity identity(const MeasuredData& d, size_t i, const Model& m, const std::filesystem::path& params,
                  std::uint64_t seed, const std::filesystem::path& dir) {
  const Experiment& e = d.experiments[i];
  Identity id;
  if (e.type == "repose") id.key = nlohmann::json::parse(reposeRunKey(reposeConfig(d, i, m, params, seed)));
  else id.key = seedbox::seedboxRunKey(seedboxConfig(d, i, m, params, seed));
  id.file = dir / (e.type + "-" + experiment::keyDigest(id.key) + ".json");
  return id;
}

const nlohmann::json* find(const nlohmann::json& j, const std::string& dotted) {
  const nlohmann::json* cur = &j;
  size_t from = 0;
  while (true) {
    const size_t dot = dotted.find('.', from);
    const std::string part = dotted.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!cur->is_object() || !cur->contains(part)) return nullptr;
    cur = &(*cur)[part];
    if (dot == std::string::npos) return cur;
    from = dot + 1;
  }
}

}  // namespace

Runner::Runner(const MeasuredData& data, RunOptions opt) : data_(data), opt_(std::move(opt)) {
  if (opt_.runs_dir.empty()) {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() / fmt::format("seeddem_diagnosis_{}_{:08x}", ::getpid(), rd());
    temporary_ = true;
  } else {
    dir_ = opt_.runs_dir;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir_ / "params", ec);
  if (ec) throw InputError(dir_.string() + ": cannot create the runs folder: " + ec.message());
}

Runner::~Runner() {
  if (temporary_) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
}

std::filesystem::path Runner::paramsFile(const Model& m) {
  // No path in it: the same model reached from another working directory is
  // the same file, the same key, the same run.
  const std::string text = paramsText(m, "parameter file of a diagnosis run");
  const auto file = dir_ / "params" / (experiment::textDigest(text) + ".toml");
  if (!std::filesystem::exists(file)) {
    (void)parseMaterials(text, m.source.string() + " (as changed)");  // a value the solver refuses: say so now
    const auto tmp = file.string() + fmt::format(".{}.tmp", ::getpid());
    {
      std::ofstream o(tmp, std::ios::trunc);
      o << text;
      if (!o) throw InputError(tmp + ": cannot write a parameter file");
    }
    std::filesystem::rename(tmp, file);
  }
  return file;
}

std::vector<RunOutcome> Runner::run(const std::vector<RunRequest>& requests) {
  std::vector<RunOutcome> out(requests.size());
  if (opt_.surrogate) {
    for (size_t k = 0; k < requests.size(); ++k)
      out[k].record = opt_.surrogate(data_.experiments[requests[k].experiment], *requests[k].model, requests[k].seed);
    made_ += static_cast<int>(requests.size());
    return out;
  }
  // Each distinct run once: requests with the same record file share it.
  struct Job {
    size_t experiment;
    const Model* model;
    std::filesystem::path params;
    std::uint64_t seed;
    Identity id;
    std::string label;
    std::vector<size_t> slots;
  };
  std::vector<Job> jobs;
  std::map<std::string, size_t> by_file;
  for (size_t k = 0; k < requests.size(); ++k) {
    const auto& q = requests[k];
    const auto params = paramsFile(*q.model);
    Identity id = identity(data_, q.experiment, *q.model, params, q.seed, dir_);
    auto [it, fresh] = by_file.try_emplace(id.file.string(), jobs.size());
    if (fresh) jobs.push_back({q.experiment, q.model, params, q.seed, std::move(id), q.label, {}});
    jobs[it->second].slots.push_back(k);
  }
  // Reuse what the runs folder holds.
  std::vector<size_t> todo;
  std::vector<RunOutcome> res(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) {
    const auto& jb = jobs[j];
    res[j].file = jb.id.file.string();
    if (std::filesystem::exists(jb.id.file)) {
      try {
        const std::string& type = data_.experiments[jb.experiment].type;
        auto rec = type == kReposeExperiment ? readReposeRecordFile(jb.id.file).json
                                             : experiment::readRecord(jb.id.file, type);
        if (rec.contains("run_key") && rec["run_key"] == jb.id.key) {
          // The key is the run; a record of another build is still reused
          // (counted, so that the report can say so).
          if (rec.value("code_version", std::string()) != codeVersion()) ++other_version_;
          res[j].record = std::move(rec);
          res[j].reused = true;
          continue;
        }
      } catch (const InputError&) {
        // damaged or foreign: run it again (the new record replaces it)
      }
    }
    todo.push_back(j);
  }
  reused_ += static_cast<int>(jobs.size() - todo.size());

  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = std::clamp(opt_.jobs > 0 ? opt_.jobs : hw, 1, std::max<int>(1, static_cast<int>(todo.size())));
  std::atomic<size_t> next{0};
  std::mutex mu;
  std::exception_ptr config_error;
  int done = 0;
  double wall_sum = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (size_t n; (n = next.fetch_add(1)) < todo.size();) {
      Job& jb = jobs[todo[n]];
      RunOutcome& o = res[todo[n]];
      const auto& e = data_.experiments[jb.experiment];
      const auto ts = std::chrono::steady_clock::now();
      try {
        nlohmann::json rec;
        if (e.type == "repose") {
          const ReposeConfig c = reposeConfig(data_, jb.experiment, *jb.model, jb.params, jb.seed);
          const ReposeResult r = runRepose(c);
          rec = writeReposeRecord(jb.id.file, c, r, {{"run_key", jb.id.key}, {"diagnosis_label", jb.label}});
        } else {
          const seedbox::SeedboxConfig c = seedboxConfig(data_, jb.experiment, *jb.model, jb.params, jb.seed);
          rec = seedbox::seedboxRecord(c, seedbox::runSeedbox(c));
          rec["diagnosis_label"] = jb.label;
          experiment::writeRecord(jb.id.file, rec, e.type);
        }
        o.record = std::move(rec);
      } catch (const CheckpointError& ex) {
        o.error = ex.what();
      } catch (const InputError& ex) {
        std::lock_guard<std::mutex> lk(mu);
        if (!config_error) config_error = std::current_exception();
        next = todo.size();  // every run would fail the same way
        o.error = ex.what();
      } catch (const std::exception& ex) {
        o.error = ex.what();
      }
      o.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
      std::lock_guard<std::mutex> lk(mu);
      ++done;
      wall_sum += o.wall_time_s;
      if (!opt_.quiet) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double eta = elapsed / done * static_cast<double>(todo.size() - static_cast<size_t>(done));
        std::fprintf(stderr, "  [%d/%zu] %s, seed %llu (%s): %.1f s%s; batch ETA %.0f s\n", done, todo.size(),
                     e.name.c_str(), static_cast<unsigned long long>(jb.seed), jb.label.c_str(), o.wall_time_s,
                     o.error.empty() ? "" : (" FAILED: " + o.error).c_str(), eta);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (config_error) std::rethrow_exception(config_error);
  made_ += done;
  wall_ += wall_sum;
  for (size_t j = 0; j < jobs.size(); ++j)
    for (size_t k : jobs[j].slots) out[k] = res[j];
  return out;
}

std::optional<double> observableValue(const Experiment& e, const Model& m, const nlohmann::json& record,
                                      const std::string& name, std::string& why) {
  if (record.is_null()) {
    why = "no record";
    return std::nullopt;
  }
  if (!record.value("settled", false)) {
    why = "the run did not come to rest";
    return std::nullopt;
  }
  if (e.type == "repose" && name == "angle_deg") {
    std::optional<std::pair<double, double>> band = m.angle_band;
    if (!band && e.settings.contains("angle_band")) band = parseAngleBand(e.settings["angle_band"].value_or(std::string()));
    const ReposeAngleOptions d;
    if (band && (band->first != d.band_low || band->second != d.band_high)) {
      const auto a = remeasureRecord(record, band->first, band->second, why);
      if (!a) return std::nullopt;
      return a->angle_deg;
    }
  }
  const nlohmann::json* v = find(record, name);
  if (!v || !v->is_number()) {
    why = "the record has no number '" + name + "'";
    return std::nullopt;
  }
  return v->get<double>();
}

}  // namespace seeddem::metering::diagnosis
