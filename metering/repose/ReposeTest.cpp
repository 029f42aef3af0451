#include "metering/repose/ReposeTest.hpp"

#include "metering/experiment/Checkpoint.hpp"
#include "metering/experiment/CoreShare.hpp"
#include "metering/experiment/Parameters.hpp"
#include "metering/experiment/RestCriterion.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/experiment/TimeStepProbe.hpp"
#include "metering/io/DataPath.hpp"
#include "metering/io/ParseNumber.hpp"

#include "dem/BinaryIO.hpp"
#include "dem/Inserter.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "metering/io/SimulationOutput.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/plot/SvgPlot.hpp"
#include "metering/Version.hpp"
#include "metering/scenario/WallFactory.hpp"

#include <H5Cpp.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <set>
#include <span>
#include <type_traits>

namespace seeddem::metering {
namespace {

/// First string of a repose restart file (--checkpoint).
const std::string kCheckpointMagic = "seeddem repose checkpoint 1";

using dem::InputError;
using dem::Vec3;

/// A seed whose centre is inside the tube's bore and above its bottom edge [m]: not part of the pile.
bool inTube(const Vec3& x, double tube_inner_radius, double tube_bottom) {
  return x.head<2>().norm() < tube_inner_radius && x.z() > tube_bottom;
}


/// Seed shapes in insertion order: exact counts by largest remainder, shuffled.
std::vector<dem::SeedShape> shapeSequence(const ReposeConfig& cfg, dem::Rng& rng) {
  std::vector<dem::SeedShape> out;
  if (cfg.shape != "mix") {
    auto s = dem::parseSeedShape(cfg.shape);
    if (!s)
      throw InputError("repose: unknown shape '" + cfg.shape + "' (expected " + dem::seedShapeNames() + ", mix or " +
                       kSphereShape + ")");
    out.assign(static_cast<size_t>(cfg.seeds), *s);
    return out;
  }
  if (cfg.mix_ratio.size() != 3) throw InputError("repose: the mix ratio needs three weights (horse-tooth:prism:spherical)");
  const double total = cfg.mix_ratio[0] + cfg.mix_ratio[1] + cfg.mix_ratio[2];
  if (!(total > 0.0) || *std::min_element(cfg.mix_ratio.begin(), cfg.mix_ratio.end()) < 0.0)
    throw InputError("repose: mix ratio weights must be >= 0 with a positive sum");
  // The experiments' shared mix (the same draws as before it was shared).
  return experiment::shapeSequence(cfg.seeds, {cfg.mix_ratio[0], cfg.mix_ratio[1], cfg.mix_ratio[2]}, rng);
}

/// The materials a repose run uses: its seed shapes' (a "sphere" run the
/// spherical seeds', a mix those of positive weight) and plexiglass.
std::set<std::string> usedMaterials(const ReposeConfig& cfg) {
  std::set<std::string> out{"plexiglass"};
  const char* shape_names[3] = {"horse-tooth", "prism", "spherical"};
  for (size_t k = 0; k < 3; ++k) {
    const std::string s = shape_names[k];
    bool used = true;
    if (cfg.shape == kSphereShape) used = s == "spherical";
    else if (cfg.shape == "mix") used = k >= cfg.mix_ratio.size() || cfg.mix_ratio[k] > 0.0;
    else if (const auto shape = dem::parseSeedShape(cfg.shape)) used = s == dem::toString(*shape);
    if (used) out.insert(s);
  }
  return out;
}

/// pair(a,b).rolling_friction = mu, given by `origin` (a shorthand).
experiment::Setting rollingSetting(const std::string& a, const std::string& b, double mu, const std::string& origin) {
  experiment::Setting s;
  try {
    s.parameter = experiment::parseParameter("pair(" + a + "," + b + ").rolling_friction");
  } catch (const InputError& e) {
    throw InputError(origin + ": " + e.what());
  }
  s.number = mu;
  s.origin = origin;
  return s;
}

/// The parameter file's settings of cfg.parameters (pairs, materials).
std::vector<experiment::Setting> fileSettings(const ReposeConfig& cfg) {
  std::vector<experiment::Setting> out;
  for (const auto& s : cfg.parameters)
    if (s.parameter.inParameterFile()) out.push_back(s);
  return out;
}

}  // namespace

std::span<const experiment::Target> reposeSettingTargets() {
  using experiment::Target;
  static constexpr Target kTargets[] = {Target::PairValue, Target::PairModel,      Target::MaterialValue,
                                        Target::SizeScale, Target::ThicknessScale, Target::LiftSpeed};
  return kTargets;
}

void addReposeSetting(ReposeConfig& cfg, const std::string& text) {
  experiment::Setting s = experiment::parseSetting(text, reposeSettingTargets(), "seeddem repose");
  for (const auto& t : cfg.parameters)
    if (t.parameter.text == s.parameter.text)
      throw InputError(s.origin + ": " + s.parameter.text + " is set twice (also by " + t.origin + ")");
  using experiment::Target;
  switch (s.parameter.target) {
    case Target::SizeScale: cfg.seed_scale.size = s.number; break;
    case Target::ThicknessScale:
      cfg.seed_scale.thickness[static_cast<size_t>(experiment::mixIndex(*dem::parseSeedShape(s.parameter.a)))] =
          s.number;
      break;
    case Target::LiftSpeed: cfg.lift_speed = s.number; break;
    default: break;  // the parameter file's: applied by reposeMaterials
  }
  cfg.parameters.push_back(std::move(s));
}

dem::MaterialTable reposeMaterials(const ReposeConfig& cfg) {
  const std::filesystem::path file = cfg.params.empty() ? dataFile("metering/params/paper.toml") : cfg.params;
  dem::MaterialTable mt = loadMaterials(file);
  const char* shape_names[3] = {"horse-tooth", "prism", "spherical"};
  // The seed materials this run can use: a "sphere" run only the spherical
  // seeds', a single shape its own, a mix those of positive weight.
  const std::set<std::string> used = usedMaterials(cfg);
  for (const char* s : shape_names)
    if (used.count(s) && !mt.find(s)) throw InputError("repose: the parameter file must define material '" + std::string(s) + "'");
  if (!mt.find("plexiglass")) throw InputError("repose: the parameter file must define material 'plexiglass'");
  // --mu-r, --mu-r-pair and --set: settings of the parameter file, through
  // the registry (one code path); none: the file as loaded.
  std::vector<experiment::Setting> settings;
  if (cfg.mu_r) {
    const std::string origin = fmt::format("--mu-r {:g}", *cfg.mu_r);
    if (cfg.shape == "mix") {
      for (const char* s : shape_names)
        if (mt.find(s)) settings.push_back(rollingSetting(s, s, *cfg.mu_r, origin));
    } else if (cfg.shape == kSphereShape) {
      // the spheres are of the spherical seeds' material
      settings.push_back(rollingSetting("spherical", "spherical", *cfg.mu_r, origin));
    } else {
      const auto shape = dem::parseSeedShape(cfg.shape);
      if (!shape)
        throw InputError("repose: unknown shape '" + cfg.shape + "' (expected " + dem::seedShapeNames() + ", mix or " +
                         kSphereShape + ")");
      const std::string n(dem::toString(*shape));
      settings.push_back(rollingSetting(n, n, *cfg.mu_r, origin));
    }
  }
  for (const auto& [a, b, mu] : cfg.pair_mu_r) {
    if (!(mu >= 0.0)) throw InputError("repose: pair rolling friction must be >= 0");
    settings.push_back(rollingSetting(a, b, mu, fmt::format("--mu-r-pair {}:{}={:g}", a, b, mu)));
  }
  const std::vector<experiment::Setting> set = fileSettings(cfg);
  settings.insert(settings.end(), set.begin(), set.end());
  if (settings.empty() && cfg.stiffness_scale == 1.0) return mt;
  if (!settings.empty()) {
    experiment::Model m = experiment::loadModel(file);
    for (const auto& s : set) {
      experiment::checkSettingUsed(m, s, used);  // a --set that changes nothing this run uses is refused
      if (cfg.stiffness_scale != 1.0 && s.parameter.target == experiment::Target::MaterialValue &&
          s.parameter.key == "shear_modulus")
        for (const auto& x : experiment::addressedMaterials(m, s.parameter))
          if (x != "plexiglass")
            throw InputError(s.origin + ": --stiffness-scale " + fmt::format("{:g}", cfg.stiffness_scale) +
                             " would multiply the shear modulus of " + x +
                             " that this sets; give the modulus you want with --set alone");
    }
    experiment::applySettings(m, settings);
    mt = experiment::materialTable(m);
  }
  if (cfg.stiffness_scale != 1.0) {
    dem::MaterialTable scaled;
    for (int i = 0; i < mt.size(); ++i) {
      dem::Material m = mt.material(i);
      if (m.name != "plexiglass") m.shear_modulus *= cfg.stiffness_scale;
      scaled.addMaterial(m);
    }
    for (int i = 0; i < mt.size(); ++i)
      for (int j = i; j < mt.size(); ++j)
        if (mt.hasPair(i, j)) scaled.setPair(i, j, mt.pair(i, j).params);
    mt = std::move(scaled);
  }
  return mt;
}

std::vector<std::tuple<std::string, std::string, double>> rollingFrictionTable(const dem::MaterialTable& mt) {
  const char* shape_names[3] = {"horse-tooth", "prism", "spherical"};
  std::vector<std::tuple<std::string, std::string, double>> out;
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      const auto a = mt.find(shape_names[i]), b = mt.find(shape_names[j]);
      if (a && b && mt.hasPair(*a, *b))
        out.emplace_back(shape_names[i], shape_names[j], mt.pair(*a, *b).params.rolling_friction);
    }
  return out;
}

ReposeResult runRepose(const ReposeConfig& cfg) {
  if (cfg.seeds < 1 || cfg.seeds > 1000000) throw InputError("repose: --seeds must be between 1 and 1e6");
  dem::validateClumpResolution(cfg.clump);
  if (!(cfg.lift_speed > 0.0) || !std::isfinite(cfg.lift_speed)) throw InputError("repose: lift speed must be > 0 m/s");
  if (!(cfg.stiffness_scale > 0.0 && cfg.stiffness_scale <= 1.0))
    throw InputError("repose: stiffness scale must lie in (0, 1]");
  if (cfg.mu_r && !(*cfg.mu_r >= 0.0)) throw InputError("repose: --mu-r must be >= 0");
  auto positiveFinite = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(std::string("repose: ") + what + " must be a finite number > 0");
  };
  positiveFinite(cfg.time_limit, "--time-limit [s]");
  positiveFinite(cfg.rate, "--rate [1/s]");
  positiveFinite(cfg.rest_speed, "the rest speed [m/s]");
  positiveFinite(cfg.clearance, "the tube clearance [m]");
  positiveFinite(cfg.sample_interval, "the sample interval [s]");
  positiveFinite(cfg.tube_inner_radius, "the tube inner radius [m]");
  if (!(cfg.insert_speed >= 0.0) || !std::isfinite(cfg.insert_speed)) throw InputError("repose: insert speed must be >= 0");
  if (!(cfg.fill_top > cfg.fill_bottom && cfg.fill_bottom >= 0.0)) throw InputError("repose: need 0 <= fill_bottom < fill_top");
  if (cfg.time_step) positiveFinite(*cfg.time_step, "--time-step [s]");
  if (cfg.time_step && cfg.adaptive_lift_step)
    throw InputError("repose: --lift-step adaptive recomputes the step in the lift; it cannot be combined with --time-step");
  if (cfg.lift_step_check < 1) throw InputError("repose: the lift-step check interval must be >= 1 step");
  positiveFinite(cfg.lift_step_factor, "--lift-step-factor");
  if (cfg.lift_step_factor != 1.0 && cfg.adaptive_lift_step)
    throw InputError("repose: --lift-step-factor scales the fixed lift step; it cannot be combined with --lift-step adaptive");
  if (!cfg.checkpoint.empty()) positiveFinite(cfg.checkpoint_every, "--checkpoint-every [s]");
  cfg.seed_scale.validate();
  const bool spheres_only = cfg.shape == kSphereShape;
  if (cfg.sphere_diameter && !spheres_only)
    throw InputError("repose: --diameter sets the sphere diameter of --shape sphere; --shape " + cfg.shape +
                     " takes its seed sizes from the paper's fitted distributions (docs/seeds.md)");
  if (spheres_only) {
    const double d = *sphereDiameter(cfg) * cfg.seed_scale.size;  // as generated
    positiveFinite(d, "--diameter [m]");
    // The insertion region's diameter (the bore less 0.5 mm on each side).
    if (d >= 2.0 * cfg.tube_inner_radius - 1e-3)
      throw InputError(fmt::format("repose: --diameter {:.4g} m does not fit in the tube (inner diameter {:.4g} m)", d,
                                   2.0 * cfg.tube_inner_radius));
  }
  if ((cfg.stop_at || cfg.wall_limit != 0.0) && cfg.checkpoint.empty())
    throw InputError("repose: stopping early (--stop-at, --wall-limit) needs --checkpoint FILE to continue from");
  if (cfg.stop_at) positiveFinite(*cfg.stop_at, "--stop-at [s]");
  if (!(cfg.wall_limit >= 0.0) || !std::isfinite(cfg.wall_limit)) throw InputError("repose: --wall-limit must be >= 0 s");
  const auto t_start = std::chrono::steady_clock::now();

  // Materials: one per seed shape (rolling friction per shape and pair).
  const dem::MaterialTable mt = reposeMaterials(cfg);

  dem::Rng rng(cfg.seed);
  // "sphere": no seed shapes (one sphere template for every seed, nothing sampled).
  const std::vector<dem::SeedShape> order = spheres_only ? std::vector<dem::SeedShape>{} : shapeSequence(cfg, rng);
  dem::SimulationConfig sc;
  sc.threads = cfg.threads;
  if (!(cfg.skin >= 0.0) || !std::isfinite(cfg.skin)) throw InputError("repose: --skin must be >= 0 m");
  sc.skin = cfg.skin;
  dem::Simulation sim(mt, sc);
  // An automatic thread count (0) follows the live seeddem runs
  // (experiment/CoreShare.hpp), rechecked at every sample below.
  experiment::CoreShare share(cfg.threads);
  share.apply(sim);
  std::vector<int> templates;
  std::vector<std::string> shape_of;
  if (spheres_only) {
    const double radius = 0.5 * *sphereDiameter(cfg) * cfg.seed_scale.size;
    const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres(kSphereShape, {{Vec3::Zero(), radius}}));
    templates.assign(static_cast<size_t>(cfg.seeds), t);
    shape_of.assign(static_cast<size_t>(cfg.seeds), kSphereShape);
  }
  for (dem::SeedShape s : order) {
    templates.push_back(sim.addTemplate(dem::buildSeed(s, cfg.seed_scale.apply(dem::sampleSizes(s, rng)), std::string(dem::toString(s)), cfg.clump)));
    shape_of.emplace_back(dem::toString(s));
  }
  // Body material per seed: its shape's ("sphere": the spherical seeds').
  std::vector<int> materials;
  for (const auto& s : shape_of) materials.push_back(mt.index(s == kSphereShape ? std::string("spherical") : s));
  const int plexi = mt.index("plexiglass");
  WallSpec tube;
  tube.type = WallSpec::Type::Mesh;
  tube.file = cfg.cylinder.empty() ? dataFile("meshes/repose/cylinder.stl") : cfg.cylinder;
  tube.material = plexi;
  tube.where = "repose cylinder";
  sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), plexi));
  const int tube_id = sim.addWall(makeMeshWall(tube));

  // Time step from a two-body probe of the lightest seed at the impact speed
  // of a seed falling from the top of the insertion slab.
  const double v_impact = cfg.insert_speed + std::sqrt(2.0 * 9.81 * cfg.fill_top);
  double dt = 0.0;
  {
    const auto est = experiment::probeTimeStep(sim, templates, materials, plexi, v_impact);
    dt = cfg.time_step ? *cfg.time_step : est.recommended;
    if (cfg.time_step && *cfg.time_step > est.critical)
      throw InputError("repose: time step " + std::to_string(*cfg.time_step) + " s exceeds the stability limit " +
                       std::to_string(est.critical) + " s");
    // Checked here, not after the fill: a lift step above the stability
    // limit would otherwise end the run once the fill is done.
    if (cfg.lift_step_factor * dt > est.critical)
      throw InputError(fmt::format("repose: --lift-step-factor {}: a lift step of {:.4g} s exceeds the stability limit "
                                   "{:.4g} s (at most {:.3g} x the fill's step {:.4g} s)",
                                   cfg.lift_step_factor, cfg.lift_step_factor * dt, est.critical, est.critical / dt, dt));
    if (cfg.time_step && *cfg.time_step > est.recommended && !cfg.quiet)
      spdlog::warn("repose: time step {} s is above the recommended {} s", *cfg.time_step, est.recommended);
    if (!cfg.quiet) spdlog::info("repose: {}", est.describe());
  }
  sim.setTimeStep(dt, v_impact);

  dem::InsertionPlan plan;
  plan.region.shape = dem::InsertionRegion::Shape::Cylinder;
  plan.region.center = Vec3(0, 0, cfg.fill_bottom);
  plan.region.radius = cfg.tube_inner_radius - 0.5e-3;
  plan.region.height = cfg.fill_top - cfg.fill_bottom;
  plan.templates = templates;
  plan.material = -1;
  plan.rate = cfg.rate;
  plan.velocity = Vec3(0, 0, -cfg.insert_speed);
  plan.seed = dem::Rng::mix(cfg.seed, 1);
  // Per-shape materials: insert through one plan per body material would
  // reorder bodies; instead insert with a per-body material lookup (`materials`).

  ReposeResult res;
  res.rolling_friction = rollingFrictionTable(mt);
  res.seeds = cfg.seeds;
  res.shapes = shape_of;
  res.time_step = dt;
  enum class Phase { Fill, Settle, Lift, Rest, Done } phase = Phase::Fill;
  size_t next = 0;
  double last_insert = 0.0;  // [s] when the last seed was placed
  double held_since = -1.0;  // [s] since when the only seeds left in the rising tube rise with it (-1: not)
  dem::Rng place_rng(plan.seed);
  const long sample_every = std::max(1L, std::lround(cfg.sample_interval / dt));
  const long max_steps = static_cast<long>(std::ceil(cfg.time_limit / dt));
  auto last_log = std::chrono::steady_clock::now();
  dem::Motion lift;
  // Insertion, one body at a time so that each gets its own material.
  auto insertDue = [&] {
    const auto due = static_cast<size_t>(std::floor(sim.time() * cfg.rate + 1e-9)) + 1;
    while (next < templates.size() && next < due) {
      dem::InsertionPlan one = plan;
      one.templates = {templates[next]};
      one.material = materials[next];
      one.seed = place_rng.next();
      one.start = 0.0;
      dem::Inserter ins(one);
      if (ins.apply(sim) == 0) break;  // region full for now: retry next step
      ++next;
      last_insert = sim.time();
    }
  };
  // A lift step other than the fill's (adaptive, or scaled by
  // lift_step_factor): sampling and the time limit go by simulated time from
  // the lift on (with the fill's step they go by step count, as before).
  bool adaptive = false, timed = false;
  double next_sample = 0.0;
  double max_dt = 0.0;  // [s] largest step the estimate can give (the Rayleigh bound), set at the lift
  auto adaptStep = [&] {
    const double horizon = cfg.lift_step_check * max_dt;
    // The sum: a loaded contact can release its stored energy into a body that already moves.
    const double v = sim.approachSpeedBound(horizon) + sim.overlapEquivalentSpeed();
    if (!std::isfinite(v)) return;  // a wall without a motion bound or a body that blew up: keep the step
    const auto est = sim.estimateTimeStep(v);
    sim.setTimeStep(est.recommended, v);
    if (res.lift_step_min == 0.0 || est.recommended < res.lift_step_min) {
      res.lift_step_min = est.recommended;
      res.lift_step_speed = v;
    }
    res.lift_step_max = std::max(res.lift_step_max, est.recommended);
  };
  long lift_k = 0;
  // Restart files: the loop's own state (every variable above that the loop
  // changes), the time series and the solver's state (Simulation::saveState).
  double wall_before = 0.0;  // [s] wall time of the run before a resume
  long steps_at_start = 0;   // for the progress rate
  double next_checkpoint = cfg.checkpoint_every;
  static_assert(sizeof(bool) == 1);
  auto loopState = [&](auto&& f) {
    f(phase);
    f(next);
    f(last_insert);
    f(held_since);
    f(place_rng);
    f(lift);
    f(adaptive);
    f(timed);
    f(next_sample);
    f(max_dt);
    f(lift_k);
    f(next_checkpoint);
    f(res.fill_end);
    f(res.lift_start);
    f(res.lift_steps);
    f(res.lift_step_min);
    f(res.lift_step_max);
    f(res.lift_step_speed);
  };
  auto seriesVectors = [&](auto&& f) {
    f(res.series.time);
    f(res.series.kinetic);
    f(res.series.potential);
    f(res.series.mean_speed);
    f(res.series.inside);
    f(res.series.inserted);
  };
  const std::string run_key = reposeRunKey(cfg);
  auto writeCheckpoint = [&] {
    const double wall = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    experiment::writeCheckpoint(cfg.checkpoint, kCheckpointMagic, run_key, wall, [&](std::ostream& o) {
      loopState([&](const auto& v) { dem::bin::put(o, v); });
      seriesVectors([&](const auto& v) { dem::bin::putVec(o, v); });
      sim.saveState(o);
    });
  };
  if (!cfg.resume.empty()) {
    std::ifstream in(cfg.resume, std::ios::binary);
    if (!in) throw CheckpointError(cfg.resume + ": cannot read the checkpoint: " + std::strerror(errno));
    const std::string where = cfg.resume + ": ";
    try {
      wall_before = experiment::readCheckpointHeader(in, kCheckpointMagic, "repose", run_key);
      loopState([&](auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {  // a byte that must be 0 or 1
          std::uint8_t byte = 0;
          dem::bin::get(in, byte, "the loop state");
          if (byte > 1) throw InputError("damaged loop state");
          v = byte != 0;
        } else if constexpr (std::is_same_v<T, Phase>) {
          std::underlying_type_t<Phase> raw{};
          dem::bin::get(in, raw, "the loop state");
          if (raw < 0 || raw > static_cast<std::underlying_type_t<Phase>>(Phase::Done))
            throw InputError("damaged loop state");
          v = static_cast<Phase>(raw);
        } else {
          dem::bin::get(in, v, "the loop state");
        }
      });
      const std::uint64_t max_samples =
          static_cast<std::uint64_t>(std::max<double>(static_cast<double>(max_steps), cfg.time_limit / cfg.sample_interval)) + 16;
      seriesVectors([&](auto& v) { dem::bin::getVec(in, v, "the time series", max_samples); });
      if (next > templates.size()) throw InputError("more seeds generated than the run has");
      // The seeds generated so far, in generation order (their state is overwritten next).
      for (size_t b = 0; b < next; ++b) {
        dem::BodyInit bi;
        bi.template_id = templates[b];
        bi.material = materials[b];
        sim.addBody(bi);
      }
      sim.loadState(in);
    } catch (const InputError& e) {  // includes the solver's loadState checks
      throw CheckpointError(where + e.what());
    }
    if (phase == Phase::Lift || phase == Phase::Rest) sim.setWallMotion(tube_id, lift);
    steps_at_start = sim.stepCount();
    if (!cfg.quiet)
      spdlog::info("repose: resumed from {} at t = {:.3f} s ({} steps, {} seeds)", cfg.resume, sim.time(),
                   sim.stepCount(), next);
  }
  for (long k = sim.stepCount(); phase != Phase::Done && (timed ? sim.time() < cfg.time_limit : k < max_steps); ++k) {
    if (phase == Phase::Fill && (k % 8) == 0) {
      insertDue();
      if (next == templates.size()) {
        phase = Phase::Settle;
        res.fill_end = sim.time();
      }
    }
    if (adaptive && (lift_k++ % cfg.lift_step_check) == 0) adaptStep();
    sim.step();
    if (timed) {
      if (sim.time() < next_sample) continue;
      while (next_sample <= sim.time()) next_sample += cfg.sample_interval;
    } else if (k % sample_every != 0) {
      continue;
    }
    // Between steps: the results do not depend on the thread count, so a
    // changed share may apply mid-run (recounted at most once a second).
    share.apply(sim);
    // Time series and phase changes, every sample_interval.
    const double t = sim.time();
    const double tube_bottom = lift.displacement(t).z();
    const auto& B = sim.bodies();
    const bool lifting = phase == Phase::Lift;
    const TubeCount tc = countTubeSeeds(B, sim.spheres(), cfg.tube_inner_radius, tube_bottom,
                                        lifting ? lift.velocity : Vec3::Zero());
    const int inside = tc.inside;
    const double top = tc.top;
    double speed = 0.0;
    for (size_t b = 0; b < B.size(); ++b) speed += B.v[b].norm();
    res.series.time.push_back(t);
    res.series.kinetic.push_back(sim.kineticEnergy());
    res.series.potential.push_back(sim.potentialEnergy());
    res.series.mean_speed.push_back(B.size() ? speed / static_cast<double>(B.size()) : 0.0);
    res.series.inside.push_back(inside);
    res.series.inserted.push_back(static_cast<int>(B.size()));
    const double v_e = experiment::energySpeed(sim);  // the rest criterion (RestCriterion.hpp)
    // Generation stalled: seeds are due, none could be placed for
    // settle_limit and the seeds in the tube are at rest, so no room will
    // open in the insertion slab (very high rolling friction, too many seeds
    // for the column). End the run as not settled with the reason instead of
    // waiting for the time limit (a calibration leaves such a run out).
    if (phase == Phase::Fill && v_e < cfg.rest_speed && t - last_insert > cfg.settle_limit &&
        static_cast<double>(next) < t * cfg.rate) {
      res.fill_error = fmt::format(
          "repose: only {} of {} seeds could be generated: none could be placed in the insertion slab ({:.0f}-{:.0f} "
          "mm above the floor) for {:.1f} s while the seeds in the tube were at rest (t = {:.2f} s); use fewer "
          "seeds or less rolling friction (mu_r)",
          next, templates.size(), 1e3 * cfg.fill_bottom, 1e3 * cfg.fill_top, t - last_insert, t);
      spdlog::warn("{}", res.fill_error);
      phase = Phase::Done;
      break;
    }
    if (phase == Phase::Settle && (v_e < cfg.rest_speed || t - res.fill_end > cfg.settle_limit)) {
      lift.velocity = Vec3(0, 0, cfg.lift_speed);
      lift.translation_start = t;
      sim.setWallMotion(tube_id, lift);
      res.lift_start = t;
      phase = Phase::Lift;
      if (cfg.adaptive_lift_step || cfg.lift_step_factor != 1.0) {
        timed = true;
        next_sample = t + cfg.sample_interval;
        res.lift_steps = -sim.stepCount();
      }
      if (cfg.adaptive_lift_step) {
        adaptive = true;
        max_dt = dem::TimeStepEstimate::kRecommendedFraction * sim.estimateTimeStep(1.0).rayleigh;
      } else if (cfg.lift_step_factor != 1.0) {
        // Judged against the fill's impact speed: a larger step warns here
        // although the lift's contacts are far slower (docs/theory.md).
        const std::string note = sim.setTimeStep(cfg.lift_step_factor * dt, v_impact);
        if (!note.empty() && !cfg.quiet) spdlog::warn("repose: lift step: {} (at the fill's impact speed)", note);
        res.lift_step_min = res.lift_step_max = sim.timeStep();
      }
      if (!cfg.quiet) spdlog::info("repose: fill at rest at t = {:.3f} s (v_E {:.2e} m/s), lifting at {} m/s", t, v_e, cfg.lift_speed);
    } else if (phase == Phase::Lift &&
               liftCanEnd(tc, tube_bottom > top + cfg.clearance, cfg.carried_limit, t, held_since)) {
      // All seeds out of the tube, or the few left in it carried up with it
      // for carried_window (stuck: they would never come out), and the tube
      // clear of the pile. (More seeds jammed in the tube keep it lifting
      // until the time limit: reported as not settled.)
      lift.translation_stop = t;
      sim.setWallMotion(tube_id, lift);
      phase = Phase::Rest;
      if (!cfg.quiet) spdlog::info("repose: tube clear of the pile at t = {:.3f} s, {} seeds still inside", t, inside);
      if (inside > 0)
        spdlog::warn("repose: {} seed(s) rose with the tube for {:.2f} s (carried up, stuck on it): the lift ends; "
                     "seeds still in the tube at the end are left out of the pile",
                     inside, kCarriedWindow);
    } else if (phase == Phase::Rest && v_e < cfg.rest_speed) {
      res.settled = true;
      res.settle_time = t;
      phase = Phase::Done;
    }
    if (!cfg.quiet) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_log).count() > 10.0) {
        last_log = now;
        // In the lift: how far the tube has risen against the top of the
        // seeds outside it (the lift ends once the bottom edge is clear of it).
        const std::string where =
            phase == Phase::Lift
                ? fmt::format(", tube up {:.1f} mm, pile top {:.1f} mm", 1e3 * tube_bottom, 1e3 * std::max(top, 0.0))
                : std::string();
        spdlog::info("repose: t = {:.3f} s, {} seeds, v_E {:.2e} m/s, {} inside the tube{}, {:.0f} steps/s{}", t,
                     B.size(), v_e, inside, where,
                     static_cast<double>(sim.stepCount() - steps_at_start) /
                         std::chrono::duration<double>(now - t_start).count(),
                     timed ? fmt::format(", step {:.3g} s", sim.timeStep()) : std::string());
      }
    }
    if (!cfg.checkpoint.empty() && phase != Phase::Done) {
      const bool stop =
          (cfg.stop_at && t >= *cfg.stop_at) ||
          (cfg.wall_limit > 0.0 &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() >= cfg.wall_limit);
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
    res.wall_time = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    res.angle_error = fmt::format("stopped at t = {:.3f} s with a checkpoint in {}", sim.time(), cfg.checkpoint);
    if (!cfg.quiet) spdlog::info("repose: {}", res.angle_error);
    return res;
  }
  res.steps = sim.stepCount();
  if (timed) res.lift_steps += res.steps;
  if (adaptive) {
    if (!cfg.quiet)
      spdlog::info("repose: adaptive lift step {:.3g} to {:.3g} s (the smallest at an impact speed of {:.3g} m/s), {} steps from the lift on",
                   res.lift_step_min, res.lift_step_max, res.lift_step_speed, res.lift_steps);
  }
  res.rebuilds = sim.neighborRebuilds();
  res.spheres = static_cast<int>(sim.spheres().size());
  if (!sim.spheres().radius.empty()) {
    const auto [lo, hi] = std::minmax_element(sim.spheres().radius.begin(), sim.spheres().radius.end());
    res.sphere_radius_min = *lo;
    res.sphere_radius_max = *hi;
  }
  if (!res.settled && res.fill_error.empty() && !cfg.quiet)
    spdlog::warn("repose: not at rest within the time limit of {} s (reported as not settled)", cfg.time_limit);

  ReposeAngleOptions ao = cfg.angle;
  ao.axis = Eigen::Vector2d::Zero();
  ao.floor_z = 0.0;
  // The pile is what is outside the tube: seeds left in it are not measured.
  std::vector<Vec3> pile_x;
  std::vector<double> pile_r;
  {
    const auto& B = sim.bodies();
    const auto& S = sim.spheres();
    const double tube_bottom = lift.displacement(sim.time()).z();
    // Before the lift every seed is in the tube (no pile, none carried); after
    // it, seeds still in the tube were carried up and are not in the pile.
    const bool lifted = res.lift_start > 0.0;
    for (size_t b = 0; b < B.size(); ++b) {
      if (inTube(B.x[b], cfg.tube_inner_radius, tube_bottom)) {
        res.radial_distance.push_back(lifted ? std::numeric_limits<double>::quiet_NaN() : B.x[b].head<2>().norm());
        if (lifted) ++res.carried;
        continue;
      }
      res.radial_distance.push_back(B.x[b].head<2>().norm());
      for (int32_t k = B.first_sphere[b]; k < B.first_sphere[b] + B.sphere_count[b]; ++k) {
        pile_x.push_back(S.x[static_cast<size_t>(k)]);
        pile_r.push_back(S.radius[static_cast<size_t>(k)]);
      }
    }
  }
  if (!res.fill_error.empty()) {
    res.angle_error = res.fill_error;  // no pile: the fill never finished
  } else {
    try {
      res.angle = measureReposeAngle(pile_x, pile_r, ao);
    } catch (const InputError& e) {
      res.angle_error = e.what();
      if (!cfg.quiet) spdlog::warn("repose: angle not measurable: {}", e.what());
    }
  }
  res.wall_time = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  if (!cfg.output.empty()) {
    {
      std::vector<dem::ContactRecord> contacts;
      auto w = openTrajectory(cfg.output, sim);
      w->setAttribute("test", "repose");
      w->setAttribute("shape", cfg.shape);
      w->setAttribute("seed", static_cast<long long>(cfg.seed));
      w->setAttribute("lift_speed_m_s", cfg.lift_speed);
      if (spheres_only) w->setAttribute("sphere_diameter_m", *sphereDiameter(cfg));
      w->setAttribute("time_step_s", dt);  // of the fill (and of the whole run with the fill's step in the lift)
      if (cfg.adaptive_lift_step) {
        w->setAttribute("lift_time_step", "adaptive");
        w->setAttribute("lift_time_step_min_s", res.lift_step_min);
        w->setAttribute("lift_time_step_max_s", res.lift_step_max);
        w->setAttribute("lift_steps", static_cast<long long>(res.lift_steps));
      } else if (cfg.lift_step_factor != 1.0) {
        w->setAttribute("lift_time_step", "fill step x lift_step_factor");
        w->setAttribute("lift_step_factor", cfg.lift_step_factor);
        w->setAttribute("lift_steps", static_cast<long long>(res.lift_steps));
      }
      writeState(*w, sim, true, contacts);
      w->close();
    }
    // Flow behaviour time series (paper Figs. 13-14) in /series.
    H5::H5File file(cfg.output, H5F_ACC_RDWR);
    H5::Group g = file.createGroup("/series");
    auto put = [&](const char* name, const std::vector<double>& v, const char* unit) {
      hsize_t n = v.size();
      H5::DataSpace sp(1, &n);
      H5::DataSet d = g.createDataSet(name, H5::PredType::NATIVE_DOUBLE, sp);
      if (n) d.write(v.data(), H5::PredType::NATIVE_DOUBLE);
      H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
      d.createAttribute("units", st, H5::DataSpace(H5S_SCALAR)).write(st, std::string(unit));
    };
    auto toD = [](const std::vector<int>& v) { return std::vector<double>(v.begin(), v.end()); };
    put("time", res.series.time, "s");
    put("kinetic_energy", res.series.kinetic, "J");
    put("potential_energy", res.series.potential, "J");
    put("mean_speed", res.series.mean_speed, "m/s");
    put("seeds_inside_tube", toD(res.series.inside), "1");
    put("seeds_generated", toD(res.series.inserted), "1");
  }
  return res;
}

namespace {
std::uint64_t fnv1a(std::uint64_t h, unsigned char c) { return (h ^ c) * 1099511628211ull; }
std::string hex16(std::uint64_t h) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}
constexpr std::uint64_t kFnvBasis = 1469598103934665603ull;
/// FNV-1a 64 of a text as 16 hex digits.
std::string textDigest(const std::string& text) {
  std::uint64_t h = kFnvBasis;
  for (char ch : text) h = fnv1a(h, static_cast<unsigned char>(ch));
  return hex16(h);
}
}  // namespace

std::string fileDigest(const std::filesystem::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) return "unreadable";
  std::uint64_t h = kFnvBasis;
  for (char ch; f.get(ch);) h = fnv1a(h, static_cast<unsigned char>(ch));
  return hex16(h);
}

namespace {
/// The parameter file as loaded (no --mu-r, pair overrides or stiffness
/// scale; with the --set values of pairs and materials, so that a run with
/// them is another scenario), without the seed-seed rolling friction that
/// the record carries in its own table: comments, layout and the calibrated
/// values do not split tests that are the same.
std::string materialsText(const ReposeConfig& c) {
  ReposeConfig plain;
  plain.params = c.params;
  plain.parameters = c.parameters;
  plain.shape = c.shape;  // the materials the run needs (the text is the file's either way)
  plain.mix_ratio = c.mix_ratio;
  const dem::MaterialTable mt = reposeMaterials(plain);
  const auto seed_shape = [&](int m) {
    const std::string& n = mt.material(m).name;
    return n == "horse-tooth" || n == "prism" || n == "spherical";
  };
  std::string t;
  char b[256];
  for (int m = 0; m < mt.size(); ++m) {
    const auto& mat = mt.material(m);
    std::snprintf(b, sizeof b, "material %s %.17g %.17g %.17g\n", mat.name.c_str(), mat.density, mat.shear_modulus,
                  mat.poisson_ratio);
    t += b;
  }
  for (int i = 0; i < mt.size(); ++i)
    for (int j = i; j < mt.size(); ++j) {
      if (!mt.hasPair(i, j)) continue;
      const auto& p = mt.pair(i, j).params;
      const double mu_r = seed_shape(i) && seed_shape(j) ? 0.0 : p.rolling_friction;
      std::snprintf(b, sizeof b, "pair %s %s %.17g %.17g %.17g %d %.17g\n", mt.material(i).name.c_str(),
                    mt.material(j).name.c_str(), p.restitution, p.static_friction, mu_r,
                    static_cast<int>(p.rolling_model), p.rolling_damping);
      t += b;
      // Only when on, so that the digests of runs without cohesion stay as they were.
      if (p.cohesion_energy_density != 0.0) {
        std::snprintf(b, sizeof b, "cohesion %s %s %.17g\n", mt.material(i).name.c_str(), mt.material(j).name.c_str(),
                      p.cohesion_energy_density);
        t += b;
      }
    }
  return t;
}
}  // namespace

TubeCount countTubeSeeds(const dem::BodyArrays& B, const dem::SphereArrays& S, double tube_inner_radius,
                         double tube_bottom, const Vec3& tube_velocity) {
  TubeCount c;
  // A free seed in the bore above the pile falls; one that rises with the
  // tube is held by it (v_z above a tenth of the tube's upward speed).
  const double rise = 0.1 * tube_velocity.z();  // [m/s]
  for (size_t b = 0; b < B.size(); ++b) {
    if (inTube(B.x[b], tube_inner_radius, tube_bottom)) {
      ++c.inside;  // still in the (rising) tube: not part of the pile
      if (rise > 0.0 && B.v[b].z() > rise) ++c.carried;
      continue;
    }
    for (int32_t k = B.first_sphere[b]; k < B.first_sphere[b] + B.sphere_count[b]; ++k)
      c.top = std::max(c.top, S.x[static_cast<size_t>(k)].z() + S.radius[static_cast<size_t>(k)]);
  }
  return c;
}

bool liftCanEnd(const TubeCount& c, bool tube_clear, int carried_limit, double t, double& held_since) {
  const bool held = tube_clear && c.inside > 0 && c.inside <= carried_limit && c.carried == c.inside;
  if (!held) held_since = -1.0;
  else if (held_since < 0.0) held_since = t;
  return tube_clear && (c.inside == 0 || (held && t - held_since >= kCarriedWindow - 1e-12));
}

std::string reposeScenario(const ReposeConfig& c) {
  nlohmann::json k;
  k["materials"] = textDigest(materialsText(c));
  k["tube_mesh"] = fileDigest(c.cylinder.empty() ? dataFile("meshes/repose/cylinder.stl") : c.cylinder);
  k["tube_inner_radius_m"] = c.tube_inner_radius;
  k["fill_m"] = {c.fill_bottom, c.fill_top};
  k["rate_per_s"] = c.rate;
  k["insert_speed_m_s"] = c.insert_speed;
  k["rest_speed_m_s"] = c.rest_speed;
  k["settle_limit_s"] = c.settle_limit;
  k["clearance_m"] = c.clearance;
  k["time_step_s"] = c.time_step ? nlohmann::json(*c.time_step) : nlohmann::json("recommended");
  // Only when on, so that records made before the option keep their digest.
  if (c.adaptive_lift_step) k["lift_time_step"] = {{"adaptive_check_steps", c.lift_step_check}};
  if (c.lift_step_factor != 1.0) k["lift_step_factor"] = c.lift_step_factor;  // likewise
  if (c.carried_limit != ReposeConfig{}.carried_limit) k["carried_limit"] = c.carried_limit;
  k["sample_interval_s"] = c.sample_interval;  // also when the lift starts and rest is checked
  k["angle"] = {{"azimuths", c.angle.azimuths},
                {"pixel_m", c.angle.pixel},
                {"band", {c.angle.band_low, c.angle.band_high}},
                {"min_points", c.angle.min_points},
                {"min_height_diameters", c.angle.min_height_diameters}};
  if (!c.seed_scale.isDefault()) k["seed_scale"] = c.seed_scale.toJson();  // only when set: earlier digests stay
  return k.dump();  // keys sorted: canonical
}

std::string reposeRunKey(const ReposeConfig& c) {
  nlohmann::json k;
  k["shape"] = c.shape;
  k["mix_ratio"] = c.mix_ratio;
  k["seeds"] = c.seeds;
  k["seed"] = c.seed;
  k["lift_speed"] = c.lift_speed;
  k["fill"] = {c.fill_bottom, c.fill_top, c.rate, c.insert_speed};
  k["rest_speed"] = c.rest_speed;
  k["settle_limit"] = c.settle_limit;
  k["clearance"] = c.clearance;
  k["time_limit"] = c.time_limit;
  k["stiffness_scale"] = c.stiffness_scale;
  // Only when not the default, so keys of runs made before the option stay valid.
  if (const auto clump = effectiveClump(c); clump != dem::ClumpResolution{})
    k["clump"] = {clump.row_spacing, clump.extra_rows};
  k["time_step"] = c.time_step ? *c.time_step : 0.0;
  if (c.adaptive_lift_step) k["lift_step"] = {"adaptive", c.lift_step_check};  // only when on, as the clump
  if (c.carried_limit != ReposeConfig{}.carried_limit) k["carried_limit"] = c.carried_limit;  // likewise
  if (c.lift_step_factor != 1.0) k["lift_step_factor"] = c.lift_step_factor;  // likewise
  k["mu_r"] = c.mu_r ? *c.mu_r : -1.0;
  for (const auto& [a, b, mu] : c.pair_mu_r) k["pairs"].push_back({a, b, mu});
  k["skin"] = c.skin;
  k["sample_interval"] = c.sample_interval;
  k["angle"] = {c.angle.azimuths, c.angle.pixel, c.angle.band_low, c.angle.band_high, c.angle.min_points,
                c.angle.min_height_diameters};
  // Input files by content (FNV-1a 64 of the bytes).
  k["params"] = fileDigest(c.params.empty() ? dataFile("metering/params/paper.toml") : c.params);
  k["cylinder"] = fileDigest(c.cylinder.empty() ? dataFile("meshes/repose/cylinder.stl") : c.cylinder);
  k["tube_inner_radius"] = c.tube_inner_radius;
  // Only for the sphere shape, so that every other run's key stays as it was.
  if (const auto d = sphereDiameter(c)) k["sphere_diameter"] = *d;
  if (!c.seed_scale.isDefault()) k["seed_scale"] = c.seed_scale.toJson();  // likewise: only when set
  // --set of the parameter file's values (pairs, materials), likewise only
  // when there are any; the seeds' and the lift speed's are their own keys.
  if (const auto set = experiment::settingsJson(c.parameters, true); !set.empty()) k["parameters_set"] = set;
  return k.dump();
}

std::string reposeScenarioDigest(const ReposeConfig& cfg) {
  return textDigest(reposeScenario(cfg));
}

std::optional<double> sphereDiameter(const ReposeConfig& cfg) {
  if (cfg.shape != kSphereShape) return std::nullopt;
  return cfg.sphere_diameter.value_or(kDefaultSphereDiameter);
}

dem::ClumpResolution effectiveClump(const ReposeConfig& cfg) {
  bool rows = false;
  if (cfg.shape == "mix") rows = cfg.mix_ratio.size() == 3 && (cfg.mix_ratio[0] > 0.0 || cfg.mix_ratio[1] > 0.0);
  else if (const auto s = dem::parseSeedShape(cfg.shape)) rows = *s != dem::SeedShape::Spheroid;
  return rows ? cfg.clump : dem::ClumpResolution{};
}

std::string reposeJson(const ReposeConfig& cfg, const ReposeResult& r) { return reposeRecord(cfg, r).dump(2); }

nlohmann::json reposeRecord(const ReposeConfig& cfg, const ReposeResult& r) {
  nlohmann::json j;
  j["code_version"] = codeVersion();
  j["rest_criterion"] = "sqrt(2 E_kin / M) < rest_speed_m_s; E_kin translational + rotational, M total seed mass";
  j["shape"] = cfg.shape;
  if (const auto d = sphereDiameter(cfg)) j["sphere_diameter_m"] = *d;  // one sphere per seed, this diameter
  if (!cfg.seed_scale.isDefault()) j["seed_scale"] = cfg.seed_scale.toJson();
  j["seed"] = cfg.seed;
  j["seeds"] = r.seeds;
  j["spheres"] = r.spheres;
  j["lift_speed_m_s"] = cfg.lift_speed;
  if (cfg.mu_r) j["mu_r"] = *cfg.mu_r;
  if (!cfg.parameters.empty()) j["parameters_set"] = experiment::settingsJson(cfg.parameters);  // every --set
  for (const auto& [a, b, mu] : r.rolling_friction) j["rolling_friction"].push_back({{"pair", {a, b}}, {"mu_r", mu}});
  if (cfg.shape == "mix") j["mix_ratio"] = cfg.mix_ratio;
  j["stiffness_scale"] = cfg.stiffness_scale;
  const dem::ClumpResolution clump = effectiveClump(cfg);
  j["clump"] = {{"row_spacing", clump.row_spacing}, {"extra_rows", clump.extra_rows}};
  j["scenario"] = nlohmann::json::parse(reposeScenario(cfg));
  j["scenario_digest"] = reposeScenarioDigest(cfg);
  j["time_limit_s"] = cfg.time_limit;
  j["time_step_s"] = r.time_step;
  if (cfg.adaptive_lift_step) {
    j["lift_time_step"] = {{"policy", "adaptive"},
                           {"check_steps", cfg.lift_step_check},
                           {"min_s", r.lift_step_min},
                           {"max_s", r.lift_step_max},
                           {"speed_at_min_m_s", r.lift_step_speed},
                           {"steps", r.lift_steps}};
  } else if (cfg.lift_step_factor != 1.0) {
    j["lift_time_step"] = {{"policy", "fill step x factor"},
                           {"factor", cfg.lift_step_factor},
                           {"step_s", r.lift_step_max},
                           {"steps", r.lift_steps}};
  }
  j["steps"] = r.steps;
  j["neighbor_rebuilds"] = r.rebuilds;
  if (cfg.skin > 0.0) j["skin_m"] = cfg.skin;
  j["wall_time_s"] = r.wall_time;
  j["settled"] = r.settled;
  j["seeds_carried_by_tube"] = r.carried;
  j["settle_time_s"] = r.settle_time;
  j["lift_start_s"] = r.lift_start;
  j["fill_end_s"] = r.fill_end;
  if (r.angle_error.empty()) {
    j["angle_deg"] = r.angle.angle_deg;
    j["angle_sd_deg"] = r.angle.angle_sd_deg;
    std::vector<double> a;
    for (const auto& s : r.angle.sides) a.push_back(s.angle_deg);
    j["angles_deg"] = a;
    j["pile_height_mm"] = r.angle.pile_height * 1e3;
    j["pile_radius_mm"] = r.angle.base_radius * 1e3;
    j["png_files"] = r.angle.png_files;
    // What re-measuring with another band needs (remeasureRecord): per view
    // the top row of the main silhouette in every column.
    j["silhouettes"] = silhouettesJson(r.angle);
  } else {
    j["angle_deg"] = nullptr;
    j["angle_error"] = r.angle_error;
  }
  // Radial distribution per shape (does the spherical fraction rise towards the edge?).
  nlohmann::json radial;
  for (const char* s : {"horse-tooth", "prism", "spherical", kSphereShape}) {
    std::vector<double> d;
    for (size_t b = 0; b < r.radial_distance.size(); ++b)
      if (r.shapes[b] == s && std::isfinite(r.radial_distance[b])) d.push_back(r.radial_distance[b] * 1e3);
    if (d.empty()) continue;
    std::sort(d.begin(), d.end());
    const double n = static_cast<double>(d.size());
    const double mean = std::accumulate(d.begin(), d.end(), 0.0) / n;
    double ss = 0.0;
    for (double x : d) ss += (x - mean) * (x - mean);
    radial[s] = {{"count", d.size()}, {"mean_mm", mean}, {"median_mm", d[d.size() / 2]}};
    if (d.size() >= 2) {
      // Spread of the seeds' distances and the standard error of their mean
      // (seeds taken as independent: a lower bound on the true error).
      const double sd = std::sqrt(ss / (n - 1.0));
      radial[s]["sd_mm"] = sd;
      radial[s]["se_mm"] = sd / std::sqrt(n);
    }
  }
  j["radial_distance"] = radial;
  const RadialProfile prof = radialProfile(r);
  nlohmann::json rings;
  std::vector<double> edges_mm;
  for (double e : prof.edges) edges_mm.push_back(e * 1e3);
  rings["edges_mm"] = edges_mm;
  for (size_t s = 0; s < prof.shapes.size(); ++s) {
    std::vector<double> f;
    for (size_t k = 0; k + 1 < prof.edges.size(); ++k) f.push_back(prof.fraction(s, k));
    rings["count"][prof.shapes[s]] = prof.counts[s];
    rings["fraction"][prof.shapes[s]] = f;
  }
  j["radial_profile"] = rings;
  return j;
}

double RadialProfile::fraction(size_t s, size_t k) const {
  int total = 0;
  for (const auto& c : counts) total += c[k];
  return total > 0 ? static_cast<double>(counts[s][k]) / total : 0.0;
}

RadialProfile radialProfile(const ReposeResult& r, double bin) {
  RadialProfile p;
  if (!(bin > 0.0)) throw InputError("radial profile: the ring width must be > 0");
  double rmax = 0.0;
  for (double d : r.radial_distance)
    if (std::isfinite(d)) rmax = std::max(rmax, d);
  const auto rings = static_cast<size_t>(std::floor(rmax / bin)) + 1;
  for (size_t k = 0; k <= rings; ++k) p.edges.push_back(bin * static_cast<double>(k));
  for (const char* s : {"horse-tooth", "prism", "spherical", kSphereShape})
    if (std::find(r.shapes.begin(), r.shapes.end(), s) != r.shapes.end()) p.shapes.emplace_back(s);
  p.counts.assign(p.shapes.size(), std::vector<int>(rings, 0));
  for (size_t b = 0; b < r.radial_distance.size() && b < r.shapes.size(); ++b) {
    if (!std::isfinite(r.radial_distance[b]) || r.radial_distance[b] < 0.0) continue;
    const auto s = static_cast<size_t>(std::find(p.shapes.begin(), p.shapes.end(), r.shapes[b]) - p.shapes.begin());
    if (s == p.shapes.size()) continue;  // a name that is no shape of the test
    const auto k = std::min(rings - 1, static_cast<size_t>(r.radial_distance[b] / bin));
    ++p.counts[s][k];
  }
  return p;
}

std::vector<std::string> writeReposeFigures(const std::filesystem::path& dir, const ReposeConfig& cfg,
                                            const ReposeResult& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create the figure folder: " + ec.message());
  std::vector<std::string> files;
  char what_c[160];
  std::snprintf(what_c, sizeof what_c, "%s, %d seeds, lift %.3g m/s, seed %llu", cfg.shape.c_str(), r.seeds,
                cfg.lift_speed, static_cast<unsigned long long>(cfg.seed));
  std::string what = what_c;
  if (const auto d = sphereDiameter(cfg)) what += fmt::format(", diameter {:.4g} mm", 1e3 * *d);
  auto marks = [&](SvgChart& c) {
    // Lift start and the end of the run as vertical lines.
    for (double t : {r.lift_start, r.settled ? r.settle_time : -1.0}) {
      if (t <= 0.0) continue;
      SvgBand b;
      b.horizontal = false;
      b.from = b.to = b.line = t;
      b.has_line = true;
      b.color = "#888888";
      c.bands.push_back(b);
    }
  };
  // One chart per quantity group, all versus the sampled time.
  auto series = [&](const char* label, const auto& values, double scale, const char* color, bool dashed) {
    SvgSeries e;
    e.label = label;
    e.color = color;
    e.dashed = dashed;
    e.x = r.series.time;
    for (const auto& v : values) e.y.push_back(scale * static_cast<double>(v));
    return e;
  };
  auto timeChart = [&](const std::string& title, const char* y_label, const char* file, std::vector<SvgSeries> s) {
    SvgChart c;
    c.title = title + " (" + what + ")";
    c.x_label = "time [s]";
    c.y_label = y_label;
    c.series = std::move(s);
    marks(c);
    files.push_back((dir / file).string());
    writeSvg(files.back(), c);
  };
  timeChart("Energies", "energy [mJ]", "repose_energy.svg",
            {series("potential energy (floor = 0)", r.series.potential, 1e3, "#1f77b4", false),
             series("kinetic energy", r.series.kinetic, 1e3, "#d62728", false)});
  timeChart("Seeds inside the tube and generated", "seeds", "repose_inside.svg",
            {series("inside the tube", r.series.inside, 1.0, "#1f77b4", false),
             series("generated", r.series.inserted, 1.0, "#2ca02c", true)});
  timeChart("Mean seed speed", "mean speed [m/s]", "repose_speed.svg",
            {series("mean speed", r.series.mean_speed, 1.0, "#1f77b4", false)});
  const RadialProfile prof = radialProfile(r);
  if (prof.shapes.size() > 1) {
    SvgChart c;
    c.title = "Shape fractions versus distance from the axis (" + what + ")";
    char xl[96];
    std::snprintf(xl, sizeof xl, "distance from the tube axis [mm] (%.3g mm rings)", (prof.edges[1] - prof.edges[0]) * 1e3);
    c.x_label = xl;
    c.y_label = "fraction of the seeds in the ring";
    const char* colors[3] = {"#1f77b4", "#ff7f0e", "#2ca02c"};
    for (size_t s = 0; s < prof.shapes.size(); ++s) {
      SvgSeries e;
      e.style = SvgSeries::Style::LineMarkers;
      e.label = prof.shapes[s];
      e.color = colors[s % 3];
      for (size_t k = 0; k + 1 < prof.edges.size(); ++k) {
        int n = 0;
        for (const auto& cs : prof.counts) n += cs[k];
        if (n < 5) continue;  // too few seeds in the ring for a fraction
        e.x.push_back(0.5e3 * (prof.edges[k] + prof.edges[k + 1]));
        e.y.push_back(prof.fraction(s, k));
      }
      c.series.push_back(e);
    }
    c.y_min = 0.0;
    c.y_max = 1.0;
    files.push_back((dir / "repose_radial.svg").string());
    writeSvg(files.back(), c);
  }
  return files;
}

}  // namespace seeddem::metering

namespace seeddem::metering {

nlohmann::json silhouettesJson(const ReposeAngleResult& a) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : a.profiles)
    views.push_back({{"azimuth_deg", v.azimuth_deg}, {"first_column", v.first_column}, {"top", v.top}});
  return {{"pixel_m", a.pixel}, {"largest_radius_m", a.largest_radius}, {"views", views}};
}

std::pair<double, double> parseAngleBand(const std::string& text) { return experiment::parsePercentBand(text); }

std::optional<ReposeAngleResult> remeasureRecord(const nlohmann::json& j, double band_low, double band_high,
                                                 std::string& why) {
  if (!j.contains("silhouettes") || !j["silhouettes"].is_object()) {
    why = j.contains("angle_error") ? "no angle was measured" : "no stored silhouettes (made before 2026-12-19)";
    return std::nullopt;
  }
  try {
    const auto& s = j["silhouettes"];
    std::vector<ViewProfile> views;
    for (const auto& v : s.at("views"))
      views.push_back(
          {v.at("azimuth_deg").get<double>(), v.at("first_column").get<long>(), v.at("top").get<std::vector<int>>()});
    ReposeAngleOptions opt;
    // The record's own settings of everything but the band.
    if (j.contains("scenario") && j["scenario"].is_object() && j["scenario"].contains("angle")) {
      const auto& a = j["scenario"]["angle"];
      opt.min_points = a.value("min_points", opt.min_points);
      opt.min_height_diameters = a.value("min_height_diameters", opt.min_height_diameters);
    }
    opt.band_low = band_low;
    opt.band_high = band_high;
    return remeasureReposeAngle(views, s.at("pixel_m").get<double>(), s.at("largest_radius_m").get<double>(), opt);
  } catch (const InputError& e) {
    why = e.what();
    return std::nullopt;
  } catch (const nlohmann::json::exception& e) {
    why = std::string("damaged 'silhouettes': ") + e.what();
    return std::nullopt;
  }
}

}  // namespace seeddem::metering
