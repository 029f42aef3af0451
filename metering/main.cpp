// seeddem command line. Subcommands:
//   seeddem run SCENARIO.toml [--threads N] [--output FILE] [--quiet]
//   seeddem shapes [--sampled N --seed K]   shape report of the seed clump models
//   seeddem timestep SCENARIO.toml          time-step estimates only
//   seeddem repose [--shape S --seeds N --mu-r X --set NAME=VALUE --seed K --json F]   angle-of-repose test
//   seeddem calibrate repose --shape S --mu-r LIST --measured M --replicates R [--json F]
//   seeddem summarize repose PATH... [--json F] [--lift-svg F]  tables of repose run records
//   seeddem mesh repose|seed-meter --dir DIR    parametric device meshes
//   seeddem seedbox [--device F --mix H:P:S --seeds N --seed K --json F --png F]   seed-box drop test
//   seeddem compare features --measured F --runs DIR [--runs DIR2]              L1/L2 against measurement
// Exit status: 0 success, 2 bad input (message on stderr), 1 internal error,
// 3 calibration ran but the fit does not reach the measured angle.
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "geometry/MeshGenerators.hpp"
#include "metering/calibration/Calibration.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeSummary.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/scenario/Runner.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/Version.hpp"
#include "metering/app/Commands.hpp"
#include "metering/io/DataPath.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

using namespace seeddem;

namespace {

/// "--mu-r-pair A:B=VALUE" entries.
std::vector<std::tuple<std::string, std::string, double>> parsePairOverrides(const std::vector<std::string>& items) {
  std::vector<std::tuple<std::string, std::string, double>> out;
  for (const auto& p : items) {
    const auto colon = p.find(':'), eq = p.find('=');
    if (colon == std::string::npos || eq == std::string::npos || eq < colon)
      throw dem::InputError("--mu-r-pair '" + p + "': expected SHAPE:SHAPE=VALUE");
    const auto v = metering::parseSweep(p.substr(eq + 1), "--mu-r-pair");
    if (v.size() != 1) throw dem::InputError("--mu-r-pair '" + p + "': expected one value");
    out.emplace_back(p.substr(0, colon), p.substr(colon + 1, eq - colon - 1), v.front());
  }
  return out;
}

/// Fails early on an output file that cannot be written, without leaving an
/// empty file behind.
void checkWritable(const std::string& f) {
  if (f.empty()) return;
  const bool existed = std::filesystem::exists(f);
  if (!std::ofstream(f, std::ios::app)) throw dem::InputError(f + ": cannot write this file");
  if (!existed) std::filesystem::remove(f);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"seeddem: DEM simulation of corn seeds in pneumatic seed-metering devices"};
  app.set_version_flag("--version", metering::codeVersion());
  app.require_subcommand(1);

  auto* run = app.add_subcommand("run", "run a scenario file (TOML; keys in docs/usage.md)");
  std::string scenario_file, output;
  int threads = -1;
  bool quiet = false;
  run->add_option("scenario", scenario_file, "scenario file")->required();
  run->add_option("-t,--threads", threads, "OpenMP threads (overrides [simulation] threads; 0 = automatic: all cores alone, shared with other live seeddem runs)");
  run->add_option("-o,--output", output, "HDF5 output file (overrides [simulation] output)");
  run->add_flag("-q,--quiet", quiet, "no progress output");
  metering::RunOptions run_opt;
  run->add_option("--checkpoint", run_opt.checkpoint, "restart file, replaced atomically every --checkpoint-every");
  run->add_option("--checkpoint-every", run_opt.checkpoint_every,
                  "[s] simulated time between restart files (0: a twentieth of the duration)")
      ->capture_default_str();
  run->add_option("--resume", run_opt.resume,
                  "continue the run that wrote this restart file (same scenario and options; its output's .partial.h5)");

  auto* shapes = app.add_subcommand("shapes", "print the shape report of the three seed clump models");
  int sampled = 0;
  std::uint64_t seed = 1;
  shapes->add_option("--sampled", sampled, "also report N seeds with sizes sampled from the fitted distributions");
  shapes->add_option("--seed", seed, "random seed for --sampled");
  dem::ClumpResolution shapes_clump;
  shapes->add_option("--clump-spacing", shapes_clump.row_spacing, "largest in-row centre spacing / sphere diameter")
      ->capture_default_str();
  shapes->add_option("--clump-extra-rows", shapes_clump.extra_rows, "rows inserted between the layout's rows")
      ->capture_default_str();

  auto* ts = app.add_subcommand("timestep", "print the Rayleigh / Hertz time-step estimates of a scenario");
  std::string ts_file;
  ts->add_option("scenario", ts_file, "scenario file")->required();

  auto* repose = app.add_subcommand("repose", "angle-of-repose test by cylinder lifting (docs/validation.md)");
  metering::ReposeConfig rc;
  double mu_r = -1.0;
  std::vector<std::string> pair_mu;
  std::string json_file, png_dir;
  repose->add_option("--shape", rc.shape, "horse-tooth | prism | spherical | mix | sphere (one sphere per seed)")
      ->capture_default_str();
  repose->add_option("--diameter", rc.sphere_diameter,
                     "sphere diameter [m] of --shape sphere (default 8.8e-3; material: the spherical seeds')");
  std::string angle_band;
  repose->add_option("--angle-band", angle_band,
                     "fit band of the angle, LOW:HIGH in % of the pile height (default 20:80; docs/repose_angle.md)");
  repose->add_option("--mix", rc.mix_ratio, "mix ratio horse-tooth prism spherical")->expected(3)->capture_default_str();
  repose->add_option("--seeds", rc.seeds, "number of seeds")->capture_default_str();
  repose->add_option("--mu-r", mu_r,
                     "seed-seed rolling friction of the chosen shape (all shapes for mix): pair(S,S).rolling_friction");
  repose->add_option("--mu-r-pair", pair_mu,
                     "inter-shape rolling friction, e.g. horse-tooth:prism=0.0092 (repeatable): pair(A,B).rolling_friction");
  std::vector<std::string> repose_set;
  repose->add_option("--set", repose_set,
                     "set a parameter by name, NAME=VALUE (repeatable): pair(A,B).static_friction | rolling_friction | "
                     "restitution | cohesion_energy_density | rolling_damping | rolling_model, material(X).shear_modulus "
                     "| density, seeds.size_scale, seeds.thickness_scale(SHAPE), procedure.lift_speed; A, B, X: a "
                     "material, seed or wall (docs/usage.md)")
      ->take_all()
      ->expected(1);
  repose->add_option("--seed", rc.seed, "random seed")->capture_default_str();
  auto* repose_lift = repose->add_option("--lift-speed", rc.lift_speed, "cylinder lift speed [m/s]")->capture_default_str();
  repose->add_option("--params", rc.params, "materials and pairs file (default metering/params/paper.toml)");
  repose->add_option("--cylinder", rc.cylinder, "tube mesh (default meshes/repose/cylinder.stl)");
  repose->add_option("--rate", rc.rate, "seed generation rate [1/s]")->capture_default_str();
  repose->add_option("--carried-limit", rc.carried_limit,
                     "seeds carried up by the tube (stuck on it) that may be left out of the pile")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  repose->add_option("--time-limit", rc.time_limit, "simulated time limit [s]")->capture_default_str();
  repose->add_option("--clump-spacing", rc.clump.row_spacing,
                     "horse-tooth/prism clumps: largest in-row centre spacing / sphere diameter (docs/seeds.md)")
      ->capture_default_str();
  repose->add_option("--clump-extra-rows", rc.clump.extra_rows,
                     "horse-tooth/prism clumps: rows inserted between the layout's rows (docs/seeds.md)")
      ->capture_default_str();
  repose->add_option("--stiffness-scale", rc.stiffness_scale, "multiply the seed shear modulus (reduced-stiffness option)")
      ->capture_default_str();
  auto* repose_size = repose->add_option("--size-scale", rc.seed_scale.size,
                                         "multiply every sampled seed size and the sphere diameter (a diagnosis's size_scale)")
                          ->capture_default_str();
  std::vector<double> thickness_scale;
  auto* repose_thick = repose->add_option("--thickness-scale", thickness_scale,
                     "multiply the thickness of horse-tooth, prism, spherical (H P S; a diagnosis's thickness_scale)")
      ->expected(3);
  repose->add_option("--time-step", rc.time_step, "time step [s] (default: recommended)");
  std::string lift_step = "fill";
  repose->add_option("--lift-step", lift_step,
                     "step in the lift: fill (the fill's step) | adaptive (recomputed from the seeds' speeds, docs/theory.md)")
      ->check(CLI::IsMember({"fill", "adaptive"}))
      ->capture_default_str();
  repose->add_option("--lift-step-factor", rc.lift_step_factor,
                     "fixed step from the lift on = F x the fill's step (0.99: a perturbation of the lift alone)")
      ->capture_default_str();
  repose->add_option("-t,--threads", rc.threads, "OpenMP threads (0 = automatic: all cores alone, shared with other live seeddem runs)");
  repose->add_option("--skin", rc.skin, "neighbour-list skin [m] (default 0.4 x smallest sphere radius)");
  repose->add_option("--json", json_file, "write the results as JSON");
  repose->add_option("--png-dir", png_dir, "write one side-view PNG per azimuth here");
  std::string svg_dir;
  repose->add_option("--svg-dir", svg_dir, "write the flow figures (energies, seeds in the tube, speed, radial mix) here");
  repose->add_option("-o,--output", rc.output, "HDF5 file: final state and time series");
  repose->add_option("--checkpoint", rc.checkpoint, "restart file, rewritten every --checkpoint-every simulated seconds");
  repose->add_option("--checkpoint-every", rc.checkpoint_every, "[s] simulated time between checkpoints")
      ->capture_default_str();
  repose->add_option("--resume", rc.resume, "continue from this checkpoint (same build and settings)")
      ->check(CLI::ExistingFile);
  repose->add_option("--stop-at", rc.stop_at, "[s] stop with a checkpoint at this simulated time (exit status 4)");
  repose->add_option("--wall-limit", rc.wall_limit, "[s] stop with a checkpoint after this much wall time (exit status 4)");
  repose->add_flag("-q,--quiet", rc.quiet, "no progress output");

  // seeddem calibrate repose: mu_r sweep x replicates, fit, inversion at the measured angle.
  auto* calibrate = app.add_subcommand("calibrate", "calibrate rolling friction against measurements (docs/calibration.md)");
  calibrate->require_subcommand(1);
  auto* cal = calibrate->add_subcommand("repose", "calibrate mu_r of a shape (or a shape pair) against a measured angle of repose");
  metering::CalibrationConfig cc;
  std::string cal_mu, cal_measured, cal_pair, cal_fit = "linear", cal_json, cal_params_out, cal_svg, cal_runs;
  std::vector<std::string> cal_pair_mu;
  cal->add_option("--shape", cc.base.shape, "horse-tooth | prism | spherical (intra-shape mu_r)")->capture_default_str();
  cal->add_option("--pair", cal_pair, "calibrate an inter-shape mu_r instead, e.g. horse-tooth:prism (50:50 mix)");
  cal->add_option("--mu-r", cal_mu, "sweep: comma list (0.001,0.003,0.005) or range FROM:TO:COUNT (with --from: keep these)");
  std::vector<std::string> cal_from;
  cal->add_option("--from", cal_from,
                  "fit runs already made instead of running: `seeddem repose --json` records or folders of them");
  std::string cal_angle_band;
  cal->add_option("--angle-band", cal_angle_band,
                  "angle fit band LOW:HIGH in % of the pile height; with --from the records are re-measured with it");
  cal->add_flag("--include-unidentified", cc.include_unidentified,
                "with --from: also fit records without a code_version or scenario_digest (as the default scenario)");
  cal->add_option("--measured", cal_measured,
                  "measured angle [deg]: MEAN+-SD[/N], a comma list of test values, or table2:SHAPE")
      ->required();
  cal->add_option("--replicates", cc.replicates, "runs per mu_r value (random seeds first-seed, first-seed + 1, ...)")
      ->capture_default_str();
  cal->add_option("--first-seed", cc.first_seed, "random seed of the first replicate")->capture_default_str();
  cal->add_option("--fit", cal_fit, "linear | quadratic")->capture_default_str();
  std::string cal_interval = "fieller";
  cal->add_option("--interval", cal_interval,
                  "interval: fieller (exact inverse interval) | wald (linearised at the solution)")
      ->check(CLI::IsMember({"fieller", "wald"}))
      ->capture_default_str();
  cal->add_option("--level", cc.interval.level, "two-sided confidence of the interval (k = Student-t quantile)")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 0.9999));
  cal->add_option("--coverage", cc.interval.coverage,
                  "explicit coverage factor k instead of the t quantile of the effective dof");
  cal->add_option("--jobs", cc.jobs, "runs at once (0 = one per core; each run then uses one thread)")->capture_default_str();
  cal->add_option("--runs-dir", cal_runs, "keep one JSON per run here; finished runs are reused (resume)");
  cal->add_option("--checkpoint-every", cc.checkpoint_every,
                  "[s] simulated; with --runs-dir each run keeps a checkpoint there and continues from it (0 = none)")
      ->capture_default_str();
  cal->add_option("--wall-limit", cc.wall_limit,
                  "[s] stop the runs with their checkpoints after this much wall time, no fit (exit status 4); "
                  "the same command continues");
  cal->add_option("--seeds", cc.base.seeds, "seeds per run")->capture_default_str();
  cal->add_option("--lift-speed", cc.base.lift_speed, "cylinder lift speed [m/s]")->capture_default_str();
  std::string cal_lift_step = "fill";
  cal->add_option("--lift-step", cal_lift_step, "step in the lift: fill | adaptive (as for repose)")
      ->check(CLI::IsMember({"fill", "adaptive"}))
      ->capture_default_str();
  cal->add_option("--params", cc.base.params, "materials and pairs file (default metering/params/paper.toml)");
  cal->add_option("--mu-r-pair", cal_pair_mu, "fixed inter-shape rolling friction, e.g. horse-tooth:prism=0.0092");
  cal->add_option("--clump-spacing", cc.base.clump.row_spacing, "clump in-row spacing / diameter (docs/seeds.md)")
      ->capture_default_str();
  cal->add_option("--clump-extra-rows", cc.base.clump.extra_rows, "clump rows inserted between rows (docs/seeds.md)")
      ->capture_default_str();
  cal->add_option("--stiffness-scale", cc.base.stiffness_scale, "multiply the seed shear modulus")->capture_default_str();
  cal->add_option("--rate", cc.base.rate, "seed generation rate [1/s]")->capture_default_str();
  cal->add_option("--time-limit", cc.base.time_limit, "simulated time limit per run [s]")->capture_default_str();
  cal->add_option("--carried-limit", cc.base.carried_limit,
                  "seeds carried up by the tube that may be left out of a pile (as for repose)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cal->add_option("-t,--threads", cc.base.threads, "OpenMP threads per run when --jobs 1 (0 = automatic: all cores alone, shared with other live seeddem runs)");
  cal->add_option("--json", cal_json, "write the calibration summary as JSON");
  cal->add_option("--write-params", cal_params_out, "write the parameter file with the calibrated mu_r");
  cal->add_option("--svg", cal_svg, "write the angle-vs-mu_r figure (paper Fig. 10)");
  cal->add_flag("-q,--quiet", cc.quiet, "no progress output");

  // seeddem summarize repose PATH... : replicate tables of run records
  auto* summarize = app.add_subcommand("summarize", "tables of run records already made (docs/validation.md)");
  summarize->require_subcommand(1);
  auto* sum_repose = summarize->add_subcommand(
      "repose", "group `seeddem repose --json` records by test: mean angle, scatter between piles, lift-speed halvings");
  std::vector<std::string> sum_from;
  std::string sum_params, sum_json, sum_shape;
  sum_repose->add_option("PATH", sum_from, "run records or folders of them")->required();
  sum_repose->add_option("--shape", sum_shape, "only this shape (horse-tooth | prism | spherical | mix)");
  sum_repose->add_option("--params", sum_params,
                         "parameter file the runs without a rolling-friction table used (default the paper's)");
  sum_repose->add_option("--json", sum_json, "write the tables as JSON");
  std::string sum_angle_band;
  sum_repose->add_option("--angle-band", sum_angle_band,
                         "re-measure every record with this fit band, LOW:HIGH in % of the pile height");
  bool sum_include_unidentified = false;
  sum_repose->add_flag("--include-unidentified", sum_include_unidentified,
                       "also pool records without a code_version or scenario_digest (as the default scenario)");
  std::string sum_lift_svg;
  sum_repose->add_option("--lift-svg", sum_lift_svg,
                         "write the angle versus lift speed of every test run at two or more speeds (SVG)");

  // seeddem mesh repose|seed-meter --dir DIR [parameters in mm / deg / rpm]
  auto* mesh = app.add_subcommand("mesh", "write the parametric device meshes (STL, mm; docs/geometry.md)");
  mesh->require_subcommand(1);
  auto* mesh_repose = mesh->add_subcommand("repose", "repose cylinder and floor plate");
  auto* mesh_meter = mesh->add_subcommand("seed-meter", "seed plate, seed box, cover and device.toml");
  std::string mesh_dir;
  geometry::ReposeMeshParams rp;
  double rp_id = rp.inner_diameter * 1e3, rp_wall = rp.wall_thickness * 1e3, rp_h = rp.height * 1e3;
  mesh_repose->add_option("--dir", mesh_dir, "output folder")->required();
  mesh_repose->add_option("--inner-diameter", rp_id, "cylinder inner diameter [mm]")->capture_default_str();
  mesh_repose->add_option("--wall-thickness", rp_wall, "cylinder wall [mm]")->capture_default_str();
  mesh_repose->add_option("--height", rp_h, "cylinder height [mm]")->capture_default_str();
  mesh_repose->add_option("--segments", rp.segments, "facets around")->capture_default_str();
  geometry::SeedMeterParams mp;
  double mp_d = mp.plate_diameter * 1e3, mp_t = mp.plate_thickness * 1e3, mp_hd = mp.hole_diameter * 1e3,
         mp_hr = mp.hole_circle_radius * 1e3, mp_floor = mp.floor_angle_deg;
  mesh_meter->add_option("--dir", mesh_dir, "output folder")->required();
  mesh_meter->add_option("--plate-diameter", mp_d, "seed plate diameter [mm]")->capture_default_str();
  mesh_meter->add_option("--plate-thickness", mp_t, "seed plate thickness [mm]")->capture_default_str();
  mesh_meter->add_option("--holes", mp.hole_count, "suction holes")->capture_default_str();
  mesh_meter->add_option("--hole-diameter", mp_hd, "suction hole diameter [mm]")->capture_default_str();
  mesh_meter->add_option("--hole-circle-radius", mp_hr, "radius of the hole circle [mm]")->capture_default_str();
  mesh_meter->add_option("--floor-angle", mp_floor, "seed box floor inclination [deg]")->capture_default_str();
  double mp_depth = mp.chamber_depth * 1e3, mp_width = mp.chamber_width * 1e3;
  mesh_meter->add_option("--chamber-depth", mp_depth, "seed box inner depth, plate face to cover [mm]")->capture_default_str();
  mesh_meter->add_option("--chamber-width", mp_width, "seed box inner width [mm]")->capture_default_str();
  mesh_meter->add_option("--rpm", mp.plate_speed_rpm, "plate speed written to device.toml")->capture_default_str();

  const metering::app::Subcommand seedbox_cmd = metering::app::addSeedboxCommand(app);
  const metering::app::Subcommand compare_cmd = metering::app::addCompareCommand(app);
  const metering::app::Subcommand diagnose_cmd = metering::app::addDiagnoseCommand(app);
  const metering::app::Subcommand synthesize_cmd = metering::app::addSynthesizeCommand(app);
  const metering::app::Subcommand data_dir_cmd = metering::app::addDataDirCommand(app);

  CLI11_PARSE(app, argc, argv);
  try {
    if (seedbox_cmd.selected()) return seedbox_cmd.run();
    if (compare_cmd.selected()) return compare_cmd.run();
    if (diagnose_cmd.selected()) return diagnose_cmd.run();
    if (synthesize_cmd.selected()) return synthesize_cmd.run();
    if (data_dir_cmd.selected()) return data_dir_cmd.run();
    if (*run) {
      const metering::Scenario s = metering::loadScenario(scenario_file);
      metering::RunOptions opt = run_opt;
      opt.threads = threads;
      opt.output = output;
      opt.quiet = quiet;
      const auto r = metering::runScenario(s, opt);
      std::printf(
          "done: %ld steps of %.4g s (%.4g s simulated) in %.3f s wall on %d threads: %.0f steps/s, %.3g "
          "sphere-steps/s; %zu contacts at the end; KE %.4e J; %zu frames written%s%s\n",
          r.steps, r.time_step, r.simulated_time, r.wall_time, r.threads, static_cast<double>(r.steps) / r.wall_time,
          static_cast<double>(r.steps) * static_cast<double>(r.spheres) / r.wall_time, r.contacts, r.kinetic_energy,
          r.frames, s.output.empty() && output.empty() ? "" : " to ", output.empty() ? s.output.c_str() : output.c_str());
    } else if (*shapes) {
      for (auto shape : {dem::SeedShape::HorseTooth, dem::SeedShape::Prism, dem::SeedShape::Spheroid}) {
        const auto sz = dem::tableOneSizes(shape);
        const auto t = dem::buildSeed(shape, sz, {}, shapes_clump);
        std::cout << dem::formatShapeReport(dem::shapeReport(shape, sz, t)) << "\n";
      }
      dem::Rng rng(seed);
      for (int k = 0; k < sampled; ++k)
        for (auto shape : {dem::SeedShape::HorseTooth, dem::SeedShape::Prism, dem::SeedShape::Spheroid}) {
          const auto sz = dem::sampleSizes(shape, rng);
          std::cout << dem::formatShapeReport(dem::shapeReport(shape, sz, dem::buildSeed(shape, sz, {}, shapes_clump)))
                    << "\n";
        }
    } else if (*repose) {
      if (mu_r >= 0.0) rc.mu_r = mu_r;
      rc.pair_mu_r = parsePairOverrides(pair_mu);
      rc.angle.png_dir = png_dir;
      if (!angle_band.empty()) std::tie(rc.angle.band_low, rc.angle.band_high) = metering::parseAngleBand(angle_band);
      // Fail on unwritable outputs before the run, not after it.
      checkWritable(json_file);
      if (!svg_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(svg_dir, ec);
        if (ec) throw dem::InputError(svg_dir + ": cannot create the figure folder: " + ec.message());
      }
      rc.adaptive_lift_step = lift_step == "adaptive";
      if (!thickness_scale.empty())
        std::copy(thickness_scale.begin(), thickness_scale.end(), rc.seed_scale.thickness.begin());
      // --set NAME=VALUE through the parameter registry; those of the
      // parameter file are checked against it here, before the run.
      for (const auto& text : repose_set) {
        metering::addReposeSetting(rc, text);
        const auto& s = rc.parameters.back();
        using metering::experiment::Target;
        const CLI::Option* same = s.parameter.target == Target::SizeScale        ? repose_size
                                  : s.parameter.target == Target::ThicknessScale ? repose_thick
                                  : s.parameter.target == Target::LiftSpeed      ? repose_lift
                                                                                 : nullptr;
        if (same && same->count() > 0)
          throw dem::InputError(s.origin + ": " + same->get_name() + " sets it too; give one of them");
      }
      if (!rc.parameters.empty()) (void)metering::reposeMaterials(rc);
      const auto r = metering::runRepose(rc);
      if (r.stopped) {
        std::printf("%s; to continue, run the same command with --resume %s (without --stop-at, or with a later one)\n",
                    r.angle_error.c_str(), rc.checkpoint.c_str());
        return 4;
      }
      if (!json_file.empty()) metering::writeReposeRecord(json_file, rc, r);
      if (!svg_dir.empty())
        for (const auto& f : metering::writeReposeFigures(svg_dir, rc, r)) std::printf("wrote %s\n", f.c_str());
      if (r.angle_error.empty())
        std::printf("angle of repose %.2f deg (sd %.2f over %zu sides), pile height %.1f mm, base radius %.1f mm; %s at "
                    "t = %.3f s; %ld steps in %.1f s wall\n",
                    r.angle.angle_deg, r.angle.angle_sd_deg, r.angle.sides.size(), r.angle.pile_height * 1e3,
                    r.angle.base_radius * 1e3, r.settled ? "at rest" : "NOT settled", r.settled ? r.settle_time : 0.0,
                    r.steps, r.wall_time);
      else
        std::printf("no angle: %s\n", r.angle_error.c_str());
    } else if (*calibrate) {
      if (cal_mu.empty() && cal_from.empty()) throw dem::InputError("calibrate repose: give --mu-r (the sweep) or --from (runs already made)");
      cc.base.adaptive_lift_step = cal_lift_step == "adaptive";
      if (!cal_mu.empty()) cc.mu_r = metering::parseSweep(cal_mu);
      cc.measured = metering::parseMeasuredAngle(cal_measured);
      if (cal_fit == "linear") cc.degree = 1;
      else if (cal_fit == "quadratic") cc.degree = 2;
      else throw dem::InputError("--fit '" + cal_fit + "': expected linear or quadratic");
      cc.interval.method = metering::parseIntervalMethod(cal_interval);
      if (!cal_angle_band.empty()) {
        // With --from: re-measure the records; otherwise: the runs' own band.
        const auto band = metering::parseAngleBand(cal_angle_band);
        if (!cal_from.empty()) cc.remeasure_band = band;
        else std::tie(cc.base.angle.band_low, cc.base.angle.band_high) = band;
      }
      if (!cal_pair.empty()) {
        const auto colon = cal_pair.find(':');
        if (colon == std::string::npos) throw dem::InputError("--pair '" + cal_pair + "': expected SHAPE:SHAPE");
        cc.pair = std::make_pair(cal_pair.substr(0, colon), cal_pair.substr(colon + 1));
      }
      cc.base.pair_mu_r = parsePairOverrides(cal_pair_mu);
      cc.runs_dir = cal_runs;
      for (const auto& f : {cal_json, cal_params_out, cal_svg}) checkWritable(f);
      const auto [pa, pb] = metering::calibratedPair(cc);
      {
        // The calibrated pair must exist in the parameter file before hours of runs.
        const auto mt = metering::loadMaterials(cc.base.params.empty()
                                                    ? metering::dataFile("metering/params/paper.toml")
                                                    : cc.base.params);
        if (!mt.find(pa) || !mt.find(pb) || !mt.hasPair(mt.index(pa), mt.index(pb)))
          throw dem::InputError("calibrate: the parameter file has no pair " + pa + ":" + pb);
      }
      const auto t0 = std::chrono::steady_clock::now();
      std::optional<metering::CalibrationResult> from_res;
      if (!cal_from.empty()) {
        if (!cal_runs.empty())
          throw dem::InputError("calibrate: --from reads run records, --runs-dir makes them; to fit a runs folder, give it to --from");
        auto runs = metering::loadCalibrationRuns(cc, std::vector<std::filesystem::path>(cal_from.begin(), cal_from.end()));
        cc.mu_r = metering::sweepValues(runs);
        if (!cc.quiet)
          for (const auto& r : runs) {
            if (r.ok)
              spdlog::info("calibrate: {}: mu_r {} seed {}: {:.2f} deg", r.source, r.mu_r, r.seed, r.angle_deg);
            else
              spdlog::warn("calibrate: {}: mu_r {} seed {}: left out: {}", r.source, r.mu_r, r.seed, r.error);
          }
        from_res = metering::fitCalibration(cc, std::move(runs));
      }
      const auto res = from_res ? *from_res : metering::runCalibration(cc, [&](int done, int total, const metering::CalibrationRun& r) {
        if (cc.quiet) return;
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (r.ok)
          spdlog::info("calibrate: run {}/{} mu_r {} seed {}: {:.2f} deg{} ({:.0f} s elapsed)", done, total, r.mu_r,
                       r.seed, r.angle_deg, r.reused ? " (reused)" : r.resumed ? " (continued from its checkpoint)" : "",
                       el);
        else if (r.stopped)
          spdlog::info("calibrate: run {}/{} mu_r {} seed {}: {} ({:.0f} s elapsed)", done, total, r.mu_r, r.seed,
                       r.error, el);
        else
          spdlog::warn("calibrate: run {}/{} mu_r {} seed {}: left out: {} ({:.0f} s elapsed)", done, total, r.mu_r,
                       r.seed, r.error, el);
      });
      const std::string js = metering::calibrationJson(cc, res);
      if (!cal_json.empty()) std::ofstream(cal_json) << js << "\n";
      if (res.stopped > 0) {
        spdlog::info("calibrate: {}", res.inversion_error);
        return 4;
      }
      if (res.fit.coef.empty()) {
        std::fprintf(stderr, "error: %s\n", res.inversion_error.c_str());
        return 3;
      }
      if (!cal_svg.empty()) metering::writeCalibrationSvg(cal_svg, cc, res);
      // "a + b mu_r [+ c mu_r^2]" with the sign folded into the operator ("30.45 - 716.3 mu_r").
      std::string fit_text;
      {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.4g", res.fit.coef[0]);
        fit_text = buf;
        const char* powers[] = {"", " mu_r", " mu_r^2"};
        for (int k = 1; k <= res.fit.degree; ++k) {
          const double c = res.fit.coef[static_cast<std::size_t>(k)];
          std::snprintf(buf, sizeof buf, " %c %.4g%s", c < 0.0 ? '-' : '+', std::abs(c), powers[k]);
          fit_text += buf;
        }
      }
      std::printf("fit: angle = %s, R^2 = %.3f, residual sd %.2f deg (%d dof)\n", fit_text.c_str(), res.fit.r2,
                  res.fit.residual_sd, res.fit.dof);
      if (res.rise && res.rise->p)
        std::printf("rise: slope %.4g +- %.3g deg per unit mu_r at mu_r %.4g (t = %.2f, two-sided p = %.3g, %d dof)\n",
                    res.rise->slope, res.rise->se, res.rise->at, *res.rise->t, *res.rise->p, res.fit.dof);
      if (!res.inversion) {
        std::fflush(stdout);  // the fit line first, then why there is no answer
        std::fprintf(stderr, "error: %s\n", res.inversion_error.c_str());
        return 3;
      }
      const auto& inv = *res.inversion;
      std::string k_text;
      {
        char buf[96];
        if (inv.coverage_from_t)
          std::snprintf(buf, sizeof buf, "%s %.0f %%, k = t(%.4g dof) = %.3g", metering::toString(inv.options.method),
                        100.0 * inv.options.level, inv.dof, inv.coverage);
        else
          std::snprintf(buf, sizeof buf, "%s, k = %.3g (--coverage)", metering::toString(inv.options.method),
                        inv.coverage);
        k_text = buf;
      }
      std::printf("calibrated mu_r(%s%s%s) = %.4g, interval [%s%.4g, %.4g%s] (%s, angle uncertainty %.2f deg)%s\n",
                  pa.c_str(), pa == pb ? "" : "-", pa == pb ? "" : pb.c_str(), inv.mu_r, inv.low_bounded ? "" : "<",
                  inv.low, inv.high, inv.high_bounded ? "" : "+", k_text.c_str(), inv.angle_uncertainty,
                  inv.extrapolated ? "; EXTRAPOLATED beyond the sweep" : "");
      if (inv.at_zero) {
        std::fflush(stdout);
        spdlog::warn("calibrate: the fitted angle at mu_r = 0 is above the measured angle, but within its interval: "
                     "the point estimate is clipped to mu_r = 0; the data do not show that the pile is too steep");
      }
      if (!res.increasing) {
        std::fflush(stdout);
        spdlog::warn("calibrate: the mean angle does not rise with mu_r over this sweep: the scatter between runs "
                     "hides the effect of mu_r here (more replicates or a wider sweep), so this value is not a "
                     "calibration");
      }
      if (!cal_params_out.empty()) {
        char note[384];
        const auto clump = metering::effectiveClump(metering::calibrationRunConfig(cc, inv.mu_r, cc.first_seed));
        char clump_note[128] = "";
        if (clump != dem::ClumpResolution{})
          std::snprintf(clump_note, sizeof clump_note,
                        "; for clumps built with --clump-spacing %.4g --clump-extra-rows %d (use the same)",
                        clump.row_spacing, clump.extra_rows);
        std::snprintf(note, sizeof note,
                      "mu_r(%s, %s) = %.6g, interval [%.6g, %.6g], measured %.3g +- %.3g deg (n = %d)%s", pa.c_str(),
                      pb.c_str(), inv.mu_r, inv.low, inv.high, cc.measured.mean, cc.measured.sd, cc.measured.n,
                      clump_note);
        const auto src = cc.base.params.empty()
                             ? metering::dataFile("metering/params/paper.toml")
                             : cc.base.params;
        metering::writeCalibratedParams(src, cal_params_out, pa, pb, inv.mu_r, note);
        std::printf("wrote %s\n", cal_params_out.c_str());
      }
    } else if (*summarize) {
      checkWritable(sum_json);
      checkWritable(sum_lift_svg);
      std::vector<std::filesystem::path> from(sum_from.begin(), sum_from.end());
      auto records = metering::readReposeRecords(from, sum_params);
      const size_t read = records.size();
      const auto unidentified = metering::dropUnidentified(records, sum_include_unidentified);
      if (!sum_include_unidentified && unidentified.total > 0)
        std::cout << unidentified.message(read) << ".\n\n";
      if (!sum_angle_band.empty()) {
        // Every pile measured again with this band from its stored silhouettes.
        const auto [lo, hi] = metering::parseAngleBand(sum_angle_band);
        size_t left_out = 0;
        std::string first_why;
        std::erase_if(records, [&](metering::ReposeRecord& r) {
          if (!r.angle_deg) return false;  // no angle in the first place: counted as such below
          const auto j = metering::readReposeRecordFile(r.file).json;
          std::string why;
          const auto a = metering::remeasureRecord(j, lo, hi, why);
          if (!a) {
            if (first_why.empty()) first_why = r.file + ": " + why;
            ++left_out;
            return true;
          }
          r.angle_deg = a->angle_deg;
          r.side_sd_deg = a->angle_sd_deg;
          r.height_mm = a->pile_height * 1e3;
          return false;
        });
        std::cout << "Angles re-measured with the band " << sum_angle_band << " % of the pile height from the stored "
                  << "silhouettes; " << left_out << " record" << (left_out == 1 ? "" : "s")
                  << " left out (first: " << (first_why.empty() ? std::string("none") : first_why) << ").\n\n";
        if (records.empty()) throw dem::InputError("summarize: no record can be re-measured with --angle-band");
      }
      if (records.empty()) throw dem::InputError("summarize: no identified records among the files given");
      if (!sum_shape.empty()) {
        std::string want = sum_shape;
        if (want != "mix" && want != metering::kSphereShape) {
          const auto k = dem::parseSeedShape(want);
          if (!k)
            throw dem::InputError("--shape '" + sum_shape + "': expected horse-tooth, prism, spherical, mix or sphere");
          want = std::string(dem::toString(*k));
        }
        std::erase_if(records, [&](const metering::ReposeRecord& r) { return r.shape != want; });
        if (records.empty()) throw dem::InputError("summarize: no " + want + " records among the files given");
      }
      const auto groups = metering::groupReposeRecords(records);
      const auto halvings = metering::liftSpeedHalvings(records, groups);
      const auto comparisons = metering::liftPhaseComparisons(records, groups);
      std::cout << metering::summaryMarkdown(records, groups, halvings, comparisons);
      if (std::any_of(records.begin(), records.end(), [](const auto& r) { return r.rolling_from_params; }))
        std::cout << "\nRecords without a rolling-friction table take it from the parameter file"
                  << (sum_params.empty() ? " (the paper's)" : " " + sum_params) << " and their mu_r key.\n";
      if (const auto legacy = std::count_if(records.begin(), records.end(),
                                            [](const auto& r) { return !r.scenario_recorded; }))
        std::cout << "\n" << legacy << " of " << records.size()
                  << " records have no scenario digest (made before the key): taken as the default fill, tube, rest "
                     "criterion and angle settings with the parameter file "
                  << (sum_params.empty() ? std::string("(the paper's)") : sum_params) << ".\n";
      if (!sum_json.empty()) {
        std::ofstream out(sum_json);
        auto j = nlohmann::json::parse(metering::summaryJson(records, groups, halvings, comparisons));
        j["remeasured_angle_band_pct"] = sum_angle_band.empty() ? nlohmann::json(nullptr) : nlohmann::json(sum_angle_band);
        j["include_unidentified"] = sum_include_unidentified;
        j["unidentified_left_out"] = sum_include_unidentified ? 0 : unidentified.total;
        out << j.dump(2);
        if (!out.flush()) throw dem::InputError(sum_json + ": cannot write this file");
        std::printf("wrote %s\n", sum_json.c_str());
      }
      if (!sum_lift_svg.empty()) {
        const auto chart = metering::liftSpeedChart(records, groups);
        if (chart.series.empty())
          throw dem::InputError("--lift-svg: no test among these records was run at two or more lift speeds");
        metering::writeSvg(sum_lift_svg, chart);
        std::printf("wrote %s\n", sum_lift_svg.c_str());
      }
    } else if (*mesh) {
      if (*mesh_repose) {
        rp.inner_diameter = rp_id * 1e-3;
        rp.wall_thickness = rp_wall * 1e-3;
        rp.height = rp_h * 1e-3;
        geometry::writeReposeMeshes(mesh_dir, rp);
        std::printf("wrote %s/cylinder.stl and %s/floor.stl\n", mesh_dir.c_str(), mesh_dir.c_str());
      } else {
        mp.plate_diameter = mp_d * 1e-3;
        mp.plate_thickness = mp_t * 1e-3;
        mp.hole_diameter = mp_hd * 1e-3;
        mp.hole_circle_radius = mp_hr * 1e-3;
        mp.floor_angle_deg = mp_floor;
        mp.chamber_depth = mp_depth * 1e-3;
        mp.chamber_width = mp_width * 1e-3;
        geometry::writeSeedMeter(mesh_dir, mp);
        std::printf("wrote %s/{plate,seed_box,cover}.stl and %s/device.toml\n", mesh_dir.c_str(), mesh_dir.c_str());
      }
    } else if (*ts) {
      const metering::Scenario s = metering::loadScenario(ts_file);
      const dem::Simulation sim = metering::buildSimulation(s);
      std::cout << sim.estimateTimeStep(s.max_impact_speed).describe() << "\nstep in use: " << sim.timeStep()
                << " s\n";
    }
  } catch (const dem::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const metering::UnstableRunError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 5;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
