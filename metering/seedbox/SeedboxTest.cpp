#include "metering/seedbox/SeedboxTest.hpp"

#include "dem/Inserter.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "metering/ReposeTest.hpp"  // fileDigest, rollingFrictionTable
#include "metering/Scenario.hpp"
#include "metering/Version.hpp"
#include "metering/WallFactory.hpp"
#include "metering/experiment/RestCriterion.hpp"
#include "metering/experiment/TimeStepProbe.hpp"
#include "metering/seedbox/SeedboxPicture.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <numbers>

namespace seeddem::metering::seedbox {

using dem::InputError;
using dem::Vec3;

namespace {

std::filesystem::path sourcePath(const char* rel) { return std::filesystem::path(SEEDDEM_SOURCE_DIR) / rel; }
std::filesystem::path devicePath(const SeedboxConfig& c) {
  return c.device.empty() ? sourcePath("meshes/seed_meter/device.toml") : c.device;
}
std::filesystem::path paramsPath(const SeedboxConfig& c) {
  return c.params.empty() ? sourcePath("metering/params/paper.toml") : c.params;
}

void positiveFinite(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) throw InputError(std::string("seedbox: ") + what + " must be a finite number > 0");
}

/// The seed materials (one per shape) and the walls' materials, with the
/// seed shear moduli scaled by `scale`.
dem::MaterialTable seedboxMaterials(const SeedboxConfig& cfg) {
  dem::MaterialTable mt = loadMaterials(paramsPath(cfg));
  for (const auto s : experiment::kMixShapes)
    if (!mt.find(std::string(dem::toString(s))))
      throw InputError(paramsPath(cfg).string() + ": the parameter file must define material '" +
                       std::string(dem::toString(s)) + "'");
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

}  // namespace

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
  auto last_log = std::chrono::steady_clock::now();
  bool filled = false;
  for (long k = 0; k < max_steps; ++k) {
    if (!filled && (k % 8) == 0) {
      insertDue();
      if (next == templates.size()) {
        filled = true;
        res.fill_end = sim.time();
      } else if (sim.time() - last_insert > cfg.stall_limit) {
        throw InputError("seedbox: no seed could be placed in the inlet for " + std::to_string(cfg.stall_limit) +
                         " s (" + std::to_string(next) + " of " + std::to_string(templates.size()) +
                         " generated): the box is full up to the inlet; fewer seeds or a larger device");
      }
    }
    sim.step();
    if (k % sample_every != 0) continue;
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
      const double wall = std::chrono::duration<double>(last_log - t_start).count();
      const double rate = static_cast<double>(sim.stepCount()) / wall;
      spdlog::info("seedbox: t = {:.3f} s, {} of {} seeds, v_E {:.2e} m/s, {:.0f} steps/s", t, next, templates.size(),
                   v_e, rate);
    }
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
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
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
  j["settled"] = r.settled;
  j["settle_time_s"] = r.settle_time;
  j["fill_end_s"] = r.fill_end;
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
  const auto mt = loadMaterials(paramsPath(cfg));
  nlohmann::json rf = nlohmann::json::array();
  for (const auto& [a, b, mu] : rollingFrictionTable(mt)) rf.push_back({{"pair", {a, b}}, {"mu_r", mu}});
  j["rolling_friction"] = rf;
  if (!r.png.empty()) j["png"] = r.png;
  return j;
}

}  // namespace seeddem::metering::seedbox
