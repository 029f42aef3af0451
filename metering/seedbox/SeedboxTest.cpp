#include "metering/seedbox/SeedboxTest.hpp"

#include "dem/BinaryIO.hpp"
#include "dem/Inserter.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "metering/repose/ReposeTest.hpp"  // fileDigest, rollingFrictionTable, CheckpointError
#include "metering/scenario/Scenario.hpp"
#include "metering/io/SimulationOutput.hpp"
#include "metering/Version.hpp"
#include "metering/scenario/WallFactory.hpp"
#include "metering/experiment/Checkpoint.hpp"
#include "metering/experiment/CoreShare.hpp"
#include "metering/experiment/Parameters.hpp"
#include "metering/experiment/RestCriterion.hpp"
#include "metering/experiment/TimeStepProbe.hpp"
#include "metering/io/DataPath.hpp"
#include "metering/seedbox/SeedboxPicture.hpp"

#include <spdlog/spdlog.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <set>
#include <type_traits>

namespace seeddem::metering::seedbox {

using dem::InputError;
using dem::Vec3;

namespace {

/// First string of a seed-box restart file (--checkpoint).
const std::string kCheckpointMagic = "seeddem seedbox checkpoint 1";

std::filesystem::path devicePath(const SeedboxConfig& c) {
  return c.device.empty() ? dataFile("meshes/seed_meter/device.toml") : c.device;
}
std::filesystem::path paramsPath(const SeedboxConfig& c) {
  return c.params.empty() ? dataFile("metering/params/paper.toml") : c.params;
}

void positiveFinite(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) throw InputError(std::string("seedbox: ") + what + " must be a finite number > 0");
}

}  // namespace

std::span<const experiment::Target> seedboxSettingTargets() {
  using experiment::Target;
  static constexpr Target kTargets[] = {Target::PairValue, Target::PairModel, Target::MaterialValue,
                                        Target::SizeScale, Target::ThicknessScale};
  return kTargets;
}

void addSeedboxSetting(SeedboxConfig& cfg, const std::string& text) {
  experiment::Setting s = experiment::parseSetting(text, seedboxSettingTargets(), "seeddem seedbox");
  for (const auto& t : cfg.parameters)
    if (t.parameter.text == s.parameter.text)
      throw InputError(s.origin + ": " + s.parameter.text + " is set twice (also by " + t.origin + ")");
  using experiment::Target;
  if (s.parameter.target == Target::SizeScale) cfg.seed_scale.size = s.number;
  if (s.parameter.target == Target::ThicknessScale)
    cfg.seed_scale.thickness[static_cast<size_t>(experiment::mixIndex(*dem::parseSeedShape(s.parameter.a)))] = s.number;
  cfg.parameters.push_back(std::move(s));
}

dem::MaterialTable seedboxMaterials(const SeedboxConfig& cfg) {
  dem::MaterialTable mt = loadMaterials(paramsPath(cfg));
  for (const auto s : experiment::kMixShapes)
    if (!mt.find(std::string(dem::toString(s))))
      throw InputError(paramsPath(cfg).string() + ": the parameter file must define material '" +
                       std::string(dem::toString(s)) + "'");
  std::vector<experiment::Setting> set;
  for (const auto& s : cfg.parameters)
    if (s.parameter.inParameterFile()) set.push_back(s);
  if (!set.empty()) {
    // What the drop uses: the seeds of a positive weight and the device parts' materials.
    std::set<std::string> used;
    for (size_t k = 0; k < experiment::kMixShapes.size(); ++k)
      if (cfg.mix[k] > 0.0) used.insert(std::string(dem::toString(experiment::kMixShapes[k])));
    for (const auto& p : loadDevice(devicePath(cfg)).parts) used.insert(p.material);
    experiment::Model m = experiment::loadModel(paramsPath(cfg));
    for (const auto& s : set) {
      experiment::checkSettingUsed(m, s, used);
      if (cfg.stiffness_scale != 1.0 && s.parameter.target == experiment::Target::MaterialValue &&
          s.parameter.key == "shear_modulus")
        for (const auto& x : experiment::addressedMaterials(m, s.parameter))
          if (experiment::isSeedMaterial(x))
            throw InputError(s.origin + ": --stiffness-scale " + fmt::format("{:g}", cfg.stiffness_scale) +
                             " would multiply the shear modulus of " + x +
                             " that this sets; give the modulus you want with --set alone");
    }
    experiment::applySettings(m, set);
    mt = experiment::materialTable(m);
  }
  if (cfg.stiffness_scale == 1.0) return mt;
  dem::MaterialTable scaled;
  for (int i = 0; i < mt.size(); ++i) {
    dem::Material m = mt.material(i);
    for (const auto s : experiment::kMixShapes)
      if (m.name == dem::toString(s)) m.shear_modulus *= cfg.stiffness_scale;
    scaled.addMaterial(m);
  }
  for (int i = 0; i < mt.size(); ++i)
    for (int j = i; j < mt.size(); ++j)
      if (mt.hasPair(i, j)) scaled.setPair(i, j, mt.pair(i, j).params);
  return scaled;
}

void validateSeedboxConfig(const SeedboxConfig& cfg) {
  if (cfg.seeds < 1 || cfg.seeds > 1000000) throw InputError("seedbox: --seeds must be between 1 and 1e6");
  cfg.seed_scale.validate();
  positiveFinite(cfg.rate, "--rate [seeds/s]");
  if (!(cfg.insert_speed >= 0.0) || !std::isfinite(cfg.insert_speed)) throw InputError("seedbox: --insert-speed must be >= 0 m/s");
  positiveFinite(cfg.rest_speed, "the rest speed [m/s]");
  positiveFinite(cfg.sample_interval, "the sample interval [s]");
  positiveFinite(cfg.time_limit, "--time-limit [s]");
  positiveFinite(cfg.stall_limit, "the stall limit [s]");
  positiveFinite(cfg.stiffness_scale, "--stiffness-scale");
  if (static_cast<double>(cfg.seeds) / cfg.rate >= cfg.time_limit)
    throw InputError("seedbox: generating " + std::to_string(cfg.seeds) + " seeds at " + std::to_string(cfg.rate) +
                     " seeds/s takes longer than --time-limit " + std::to_string(cfg.time_limit) + " s");
  if (cfg.plate_rpm && !std::isfinite(*cfg.plate_rpm)) throw InputError("seedbox: --plate-rpm must be finite");
  if (!cfg.checkpoint.empty()) positiveFinite(cfg.checkpoint_every, "--checkpoint-every [s]");
  if ((cfg.stop_at || cfg.wall_limit != 0.0) && cfg.checkpoint.empty())
    throw InputError("seedbox: stopping early (--stop-at, --wall-limit) needs --checkpoint FILE to continue from");
  if (cfg.stop_at) positiveFinite(*cfg.stop_at, "--stop-at [s]");
  if (std::filesystem::path(cfg.output).extension() == ".xmf")
    throw InputError("seedbox: -o " + cfg.output + ": name the .h5 file (its .xmf companion is written next to it)");
  if (!(cfg.wall_limit >= 0.0) || !std::isfinite(cfg.wall_limit))
    throw InputError("seedbox: --wall-limit must be >= 0 s");
  double total = 0.0;
  for (double w : cfg.mix) {
    if (!(w >= 0.0) || !std::isfinite(w)) throw InputError("seedbox: mix weights must be >= 0");
    total += w;
  }
  if (!(total > 0.0)) throw InputError("seedbox: the mix weights sum to zero");
}

nlohmann::json seedboxTestKey(const SeedboxConfig& c) {
  nlohmann::json k;
  k["experiment"] = "seedbox";
  k["seeds"] = c.seeds;
  k["mix"] = c.mix;
  k["rate"] = c.rate;
  k["insert_speed"] = c.insert_speed;
  k["plate_rpm"] = c.plate_rpm ? nlohmann::json(*c.plate_rpm) : nlohmann::json(nullptr);
  k["stiffness_scale"] = c.stiffness_scale;
  k["rest_speed"] = c.rest_speed;
  k["sample_interval"] = c.sample_interval;
  k["time_limit"] = c.time_limit;
  if (!c.seed_scale.isDefault()) k["seed_scale"] = c.seed_scale.toJson();  // only when set: earlier keys stay
  // --set of the parameter file's values, likewise only when there are any.
  if (const auto set = experiment::settingsJson(c.parameters, true); !set.empty()) k["parameters_set"] = set;
  k["features"] = {c.features.pixel, c.features.edge_margin, c.features.trim_k, c.features.min_scale,
                   c.features.trim_iterations, c.features.min_columns};
  // Input files by content: the parameter file, the device file and every mesh it names.
  k["params"] = fileDigest(paramsPath(c));
  k["device"] = fileDigest(devicePath(c));
  try {
    for (const auto& p : loadDevice(devicePath(c)).parts) k["meshes"].push_back(fileDigest(p.file));
  } catch (const InputError&) {
    k["meshes"] = "unreadable";
  }
  return k;
}

nlohmann::json seedboxRunKey(const SeedboxConfig& c) {
  nlohmann::json k = seedboxTestKey(c);
  k["seed"] = c.seed;
  return k;
}

SeedboxResult runSeedbox(const SeedboxConfig& cfg) {
  validateSeedboxConfig(cfg);
  const auto t_start = std::chrono::steady_clock::now();
  const Device dev = loadDevice(devicePath(cfg));
  const dem::MaterialTable mt = seedboxMaterials(cfg);
  const std::vector<WallSpec> walls = deviceWalls(dev, mt, cfg.plate_rpm);
  for (const auto& w : walls)
    for (const auto s : experiment::kMixShapes)
      if (!mt.hasPair(mt.index(std::string(dem::toString(s))), w.material))
        throw InputError(paramsPath(cfg).string() + ": no [[pairs]] entry for " + std::string(dem::toString(s)) +
                         " against " + mt.material(w.material).name + " (" + w.where + ")");

  dem::Rng rng(cfg.seed);
  const std::vector<dem::SeedShape> order = experiment::shapeSequence(cfg.seeds, cfg.mix, rng);
  dem::SimulationConfig sc;
  sc.threads = cfg.threads;
  dem::Simulation sim(mt, sc);
  // An automatic thread count (0) follows the live seeddem runs
  // (experiment/CoreShare.hpp), rechecked at every sample below.
  experiment::CoreShare share(cfg.threads);
  share.apply(sim);
  std::vector<int> templates, materials, shape_index;
  double r_bound = 0.0;
  SeedboxResult res;
  for (dem::SeedShape s : order) {
    const std::string name(dem::toString(s));
    templates.push_back(sim.addTemplate(dem::buildSeed(s, cfg.seed_scale.apply(dem::sampleSizes(s, rng)), name)));
    materials.push_back(mt.index(name));
    size_t k = 0;
    while (experiment::kMixShapes[k] != s) ++k;
    shape_index.push_back(static_cast<int>(k));
    r_bound = std::max(r_bound, sim.clumpTemplate(templates.back()).bounding_radius);
  }
  for (const auto& w : walls) sim.addWall(makeMeshWall(w));

  // Time step: a two-body probe of the lightest seed against the largest
  // sub-sphere at the speed of a seed falling from the top of the inlet to
  // the floor's low edge (as the repose test does).
  const double fall = dev.inlet.max.z() - dev.floor_low_z;
  const double v_impact = cfg.insert_speed + std::sqrt(2.0 * 9.81 * std::max(0.0, fall));
  {
    const auto est = experiment::probeTimeStep(sim, templates, materials, walls.front().material, v_impact);
    res.time_step = est.recommended;
    if (!cfg.quiet) spdlog::info("seedbox: {}", est.describe());
  }
  sim.setTimeStep(res.time_step, v_impact);

  // Insertion region: the inlet, shrunk by the largest seed's bounding
  // radius in x and y so that no seed is generated through a wall.
  dem::InsertionPlan plan;
  plan.region.shape = dem::InsertionRegion::Shape::Box;
  plan.region.lo = dev.inlet.min + Vec3(r_bound, r_bound, 0.0);
  plan.region.hi = dev.inlet.max - Vec3(r_bound, r_bound, 0.0);
  if ((plan.region.lo.array() >= plan.region.hi.array()).head<2>().any())
    throw InputError(dev.source.string() + ": [inlet]: narrower than one seed (" + std::to_string(2e3 * r_bound) +
                     " mm) in x or y");
  plan.rate = cfg.rate;
  plan.velocity = Vec3(0, 0, -cfg.insert_speed);
  dem::Rng place_rng(dem::Rng::mix(cfg.seed, 1));
  size_t next = 0;
  double last_insert = 0.0;
  auto insertDue = [&] {
    const auto due = static_cast<size_t>(std::floor(sim.time() * cfg.rate + 1e-9)) + 1;
    while (next < templates.size() && next < due) {
      dem::InsertionPlan one = plan;
      one.templates = {templates[next]};
      one.material = materials[next];
      one.seed = place_rng.next();
      dem::Inserter ins(one);
      if (ins.apply(sim) == 0) break;  // inlet full for now: retry
      ++next;
      last_insert = sim.time();
    }
  };

  // Rest is checked only once the last seed could have reached the floor
  // (free fall from the top of the inlet), not the moment it is generated.
  const double min_settle = std::sqrt(2.0 * std::max(0.0, fall) / 9.81);
  const long sample_every = std::max(1L, std::lround(cfg.sample_interval / res.time_step));
  const long max_steps = static_cast<long>(std::ceil(cfg.time_limit / res.time_step));
  bool filled = false;

  // Restart files (experiment/Checkpoint.hpp): the loop's own state (every
  // variable above that the loop changes), the rest-check series and the
  // solver's state (Simulation::saveState). The seeds' shapes, sizes and
  // templates are rebuilt from the random seed above, as in the first part.
  double wall_before = 0.0;  // [s] wall time of the run before a resume
  long steps_at_start = 0;   // for the progress rate
  double next_checkpoint = cfg.checkpoint_every;
  static_assert(sizeof(bool) == 1);
  auto loopState = [&](auto&& f) {
    f(filled);
    f(next);
    f(last_insert);
    f(place_rng);
    f(next_checkpoint);
    f(res.fill_end);
    f(res.fill_steps);
    f(res.fill_wall_time);
  };
  auto seriesVectors = [&](auto&& f) {
    f(res.series_time);
    f(res.series_energy_speed);
  };
  const std::string run_key =
      cfg.checkpoint.empty() && cfg.resume.empty() ? std::string() : seedboxRunKey(cfg).dump();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(); };
  auto writeCheckpoint = [&] {
    experiment::writeCheckpoint(cfg.checkpoint, kCheckpointMagic, run_key, wall_before + elapsed(),
                                [&](std::ostream& o) {
                                  loopState([&](const auto& v) { dem::bin::put(o, v); });
                                  seriesVectors([&](const auto& v) { dem::bin::putVec(o, v); });
                                  sim.saveState(o);
                                });
  };
  if (!cfg.resume.empty()) {
    std::ifstream in(cfg.resume, std::ios::binary);
    if (!in) throw CheckpointError(cfg.resume + ": cannot read the checkpoint: " + std::strerror(errno));
    try {
      wall_before = experiment::readCheckpointHeader(in, kCheckpointMagic, "seed-box", run_key);
      loopState([&](auto& v) {
        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>) {  // a byte that must be 0 or 1
          std::uint8_t byte = 0;
          dem::bin::get(in, byte, "the loop state");
          if (byte > 1) throw InputError("damaged loop state");
          v = byte != 0;
        } else {
          dem::bin::get(in, v, "the loop state");
        }
      });
      const auto max_samples = static_cast<std::uint64_t>(max_steps / sample_every) + 16;
      seriesVectors([&](auto& v) { dem::bin::getVec(in, v, "the time series", max_samples); });
      if (res.series_time.size() != res.series_energy_speed.size()) throw InputError("damaged time series");
      if (next > templates.size()) throw InputError("more seeds generated than the run has");
      // The seeds generated so far, in generation order (their state is overwritten next).
      for (size_t b = 0; b < next; ++b) {
        dem::BodyInit bi;
        bi.template_id = templates[b];
        bi.material = materials[b];
        sim.addBody(bi);
      }
      sim.loadState(in);
      if (in.peek() != std::char_traits<char>::eof()) throw InputError("damaged: bytes after the solver state");
    } catch (const InputError& e) {  // includes the solver's loadState checks
      throw CheckpointError(cfg.resume + ": " + e.what());
    }
    steps_at_start = sim.stepCount();
    if (!cfg.quiet)
      spdlog::info("seedbox: resumed from {} at t = {:.3f} s ({} steps, {} of {} seeds)", cfg.resume, sim.time(),
                   sim.stepCount(), next, templates.size());
  }

  // Progress: an estimate of the wall time left. Before the run can end (the
  // fill and the fall of the last seed) a lower bound; after it, the time for
  // v_E to fall to the rest speed at its decay rate over the last 0.05 s.
  const double fill_time = static_cast<double>(templates.size() - 1) / cfg.rate;  // [s] the last seed is due
  auto remaining = [&](double t, double v_e, double steps_per_s) -> std::string {
    const double wall_per_s = 1.0 / (res.time_step * steps_per_s);  // [s wall per s simulated]
    const double earliest = (filled ? res.fill_end : std::max(t, fill_time)) + min_settle;
    if (t < earliest)
      return fmt::format("at least {:.0f} s left (rest checked from t = {:.2f} s)", (earliest - t) * wall_per_s,
                         earliest);
    const auto back = static_cast<size_t>(std::max(1L, std::lround(0.05 / cfg.sample_interval)));
    const size_t n = res.series_time.size();
    if (n <= back) return "time left unknown";
    const double t0 = res.series_time[n - 1 - back], v0 = res.series_energy_speed[n - 1 - back];
    if (!(v_e < v0) || !(v_e > 0.0)) return "time left unknown (v_E not falling)";
    const double t_rest = t + std::log(v_e / cfg.rest_speed) * (t - t0) / std::log(v0 / v_e);
    return fmt::format("about {:.0f} s left (v_E trend: at rest near t = {:.2f} s)",
                       (std::min(t_rest, cfg.time_limit) - t) * wall_per_s, t_rest);
  };
  auto last_log = std::chrono::steady_clock::now();
  for (long k = sim.stepCount(); k < max_steps; ++k) {
    if (!filled && (k % 8) == 0) {
      insertDue();
      if (next == templates.size()) {
        filled = true;
        res.fill_end = sim.time();
        res.fill_steps = sim.stepCount();
        res.fill_wall_time = wall_before + elapsed();
      } else if (sim.time() - last_insert > cfg.stall_limit) {
        throw InputError("seedbox: no seed could be placed in the inlet for " + std::to_string(cfg.stall_limit) +
                         " s (" + std::to_string(next) + " of " + std::to_string(templates.size()) +
                         " generated): the box is full up to the inlet; fewer seeds or a larger device");
      }
    }
    sim.step();
    if (k % sample_every != 0) continue;
    // Between steps: the results do not depend on the thread count, so a
    // changed share may apply mid-run (recounted at most once a second).
    share.apply(sim);
    const double t = sim.time(), v_e = experiment::energySpeed(sim);
    if (!std::isfinite(v_e))
      throw std::runtime_error("seedbox: the simulation became unstable (non-finite kinetic energy) at t = " +
                               std::to_string(t) + " s");
    res.series_time.push_back(t);
    res.series_energy_speed.push_back(v_e);
    if (filled && t - res.fill_end >= min_settle && v_e < cfg.rest_speed) {
      res.settled = true;
      res.settle_time = t;
      break;
    }
    if (!cfg.quiet && std::chrono::steady_clock::now() - last_log > std::chrono::seconds(10)) {
      last_log = std::chrono::steady_clock::now();
      const double rate = static_cast<double>(sim.stepCount() - steps_at_start) / elapsed();
      spdlog::info("seedbox: t = {:.3f} s, {} of {} seeds, v_E {:.2e} m/s (rest below {:.1e}), {:.0f} steps/s, {}", t,
                   next, templates.size(), v_e, cfg.rest_speed, rate, remaining(t, v_e, rate));
    }
    if (!cfg.checkpoint.empty()) {
      const bool stop = (cfg.stop_at && t >= *cfg.stop_at) || (cfg.wall_limit > 0.0 && elapsed() >= cfg.wall_limit);
      if (stop || t >= next_checkpoint) {
        while (next_checkpoint <= t) next_checkpoint += cfg.checkpoint_every;
        writeCheckpoint();
      }
      if (stop) {
        res.stopped = true;
        break;
      }
    }
  }
  if (res.stopped) {
    res.steps = sim.stepCount();
    res.seeds = static_cast<long>(next);
    res.wall_time = wall_before + elapsed();
    res.stop_message = fmt::format("stopped at t = {:.3f} s with a checkpoint in {}", sim.time(), cfg.checkpoint);
    if (!cfg.quiet) spdlog::info("seedbox: {}", res.stop_message);
    return res;
  }
  res.steps = sim.stepCount();
  res.seeds = static_cast<long>(next);
  for (size_t b = 0; b < next; ++b) ++res.seeds_by_shape[shape_index[b]];  // the seeds generated

  // Where the seeds are: escaped the chamber, through the floor, or in the bed.
  const auto& B = sim.bodies();
  const auto& S = sim.spheres();
  const double tan_floor = std::tan(dev.floor_angle_deg * std::numbers::pi / 180.0);
  std::vector<Vec3> xs;
  std::vector<double> rs;
  for (size_t b = 0; b < B.size(); ++b) {
    const Vec3& x = B.x[b];
    const double d = dev.plate_face_y - x.y();
    const double floor_z = dev.floor_low_z + d * tan_floor;
    const bool in_box = x.x() > dev.chamber.min.x() && x.x() < dev.chamber.max.x() && x.y() > dev.chamber.min.y() &&
                        x.y() < dev.plate_face_y && x.z() < dev.inlet.max.z();
    if (!in_box) ++res.seeds_outside;
    if (in_box && x.z() < floor_z) ++res.seeds_below_floor;
    res.final_bodies.push_back({x.x(), x.y(), x.z(), static_cast<double>(shape_index[b])});
    if (!in_box) continue;
    for (int32_t s = B.first_sphere[b]; s < B.first_sphere[b] + B.sphere_count[b]; ++s) {
      xs.push_back(S.x[static_cast<size_t>(s)]);
      rs.push_back(S.radius[static_cast<size_t>(s)]);
    }
  }
  const BoxFrame frame{dev.plate_face_y, dev.depth(), dev.floor_low_z};
  res.features = measureSeedbox(xs, rs, frame, cfg.features);
  if (!cfg.png.empty()) {
    std::vector<int> sphere_shape;
    for (size_t b = 0; b < B.size(); ++b)
      for (int32_t s = 0; s < B.sphere_count[b]; ++s) sphere_shape.push_back(shape_index[b]);
    std::vector<Vec3> all_x(S.x.begin(), S.x.end());
    std::vector<double> all_r(S.radius.begin(), S.radius.end());
    writeSeedboxPicture(cfg.png, dev, all_x, all_r, sphere_shape, res.features);
    res.png = cfg.png;
  }
  if (!cfg.output.empty()) {
    {
      std::vector<dem::ContactRecord> contacts;
      auto w = openTrajectory(cfg.output, sim);
      w->setAttribute("test", "seedbox");
      w->setAttribute("seed", static_cast<long long>(cfg.seed));
      w->setAttribute("seeds", static_cast<long long>(res.seeds));
      w->setAttribute("mix", experiment::mixText(cfg.mix));
      w->setAttribute("time_step_s", res.time_step);
      w->setAttribute("steps", static_cast<long long>(res.steps));
      w->setAttribute("settled", static_cast<long long>(res.settled ? 1 : 0));
      w->setAttribute("settle_time_s", res.settle_time);
      w->setAttribute("fill_end_s", res.fill_end);
      w->setAttribute("rest_speed_m_s", cfg.rest_speed);
      w->setAttribute("features_version", std::string(kFeatureVersion));
      if (res.features.ok) {
        w->setAttribute("L1_mm", res.features.L1_mm);
        w->setAttribute("L2_mm", res.features.L2_mm);
        w->setAttribute("surface_angle_deg", res.features.surface_angle_deg);
      }
      writeState(*w, sim, true, contacts);
      w->close();
    }
    std::vector<int> body_shape(shape_index.begin(), shape_index.begin() + static_cast<std::ptrdiff_t>(B.size()));
    appendDatasets(cfg.output, "/series",
                   {{"time", res.series_time, "s", "simulated time of each rest check"},
                    {"energy_speed", res.series_energy_speed, "m/s",
                     "kinetic-energy speed sqrt(2 E_kin / M), translation and rotation (the rest criterion)"}});
    appendDatasets(cfg.output, "/seedbox",
                   {{"shape", body_shape, "1", "seed shape per body: 0 horse-tooth, 1 prism, 2 spherical"}});
  }
  res.wall_time = wall_before + elapsed();
  return res;
}

nlohmann::json seedboxRecord(const SeedboxConfig& cfg, const SeedboxResult& r) {
  nlohmann::json j;
  j["code_version"] = codeVersion();
  nlohmann::json key = seedboxTestKey(cfg);  // reads the device once for both keys
  j["test_key"] = experiment::keyDigest(key);
  key["seed"] = cfg.seed;                     // = seedboxRunKey(cfg)
  j["run_key"] = key;
  j["device_file"] = devicePath(cfg).string();
  j["params_file"] = paramsPath(cfg).string();
  j["seed"] = cfg.seed;
  j["seeds"] = r.seeds;
  j["mix"] = experiment::mixText(cfg.mix);
  j["seeds_by_shape"] = {{"horse-tooth", r.seeds_by_shape[0]},
                         {"prism", r.seeds_by_shape[1]},
                         {"spherical", r.seeds_by_shape[2]}};
  j["rate_per_s"] = cfg.rate;
  j["insert_speed_m_s"] = cfg.insert_speed;
  j["plate_rpm"] = cfg.plate_rpm ? nlohmann::json(*cfg.plate_rpm) : nlohmann::json(0.0);
  j["stiffness_scale"] = cfg.stiffness_scale;
  if (!cfg.parameters.empty()) j["parameters_set"] = experiment::settingsJson(cfg.parameters);  // every --set
  j["settled"] = r.settled;
  j["settle_time_s"] = r.settle_time;
  j["fill_end_s"] = r.fill_end;
  // Wall time by phase: the fill, then the last seeds' fall and the settling.
  // (A run stopped before the last seed was generated is all fill.)
  const bool fill_done = r.fill_steps > 0;
  const double t_end = r.steps * r.time_step;
  const double fill_t = fill_done ? r.fill_end : t_end, fill_wall = fill_done ? r.fill_wall_time : r.wall_time;
  const long fill_n = fill_done ? r.fill_steps : r.steps;
  j["phases"] = {{"fill", {{"simulated_s", fill_t}, {"steps", fill_n}, {"wall_s", fill_wall}}},
                 {"fall_and_settle",
                  {{"simulated_s", t_end - fill_t}, {"steps", r.steps - fill_n}, {"wall_s", r.wall_time - fill_wall}}}};
  j["rest_criterion"] = "sqrt(2 E_kin / M) < rest_speed_m_s after the last seed was generated; E_kin translational + "
                        "rotational, M total seed mass";
  j["rest_speed_m_s"] = cfg.rest_speed;
  j["steps"] = r.steps;
  j["time_step_s"] = r.time_step;
  j["wall_time_s"] = r.wall_time;
  j["seeds_outside_box"] = r.seeds_outside;
  j["seeds_below_floor"] = r.seeds_below_floor;
  const auto& f = r.features;
  j["features_version"] = kFeatureVersion;
  j["features_ok"] = f.ok;
  if (f.ok) {
    j["L1_mm"] = f.L1_mm;
    j["L2_mm"] = f.L2_mm;
    j["surface_angle_deg"] = f.surface_angle_deg;
    j["surface_rms_mm"] = f.surface_rms_mm;
    j["columns_fitted"] = f.columns_fitted;
    j["L2_extrapolated"] = f.L2_extrapolated;
  } else {
    j["L1_mm"] = nullptr;
    j["L2_mm"] = nullptr;
    j["features_error"] = f.error;
  }
  const auto mt = seedboxMaterials(cfg);  // with the --set values (the stiffness scale leaves mu_r)
  nlohmann::json rf = nlohmann::json::array();
  for (const auto& [a, b, mu] : rollingFrictionTable(mt)) rf.push_back({{"pair", {a, b}}, {"mu_r", mu}});
  j["rolling_friction"] = rf;
  if (!r.png.empty()) j["png"] = r.png;
  return j;
}

}  // namespace seeddem::metering::seedbox
