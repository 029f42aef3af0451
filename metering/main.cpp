// seeddem command line. Subcommands:
//   seeddem run SCENARIO.toml [--threads N] [--output FILE] [--quiet]
//   seeddem shapes [--sampled N --seed K]   shape report of the seed clump models
//   seeddem timestep SCENARIO.toml          time-step estimates only
// Exit status: 0 success, 2 bad input (message on stderr), 1 internal error.
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "geometry/MeshGenerators.hpp"
#include "metering/ReposeTest.hpp"
#include "metering/Runner.hpp"
#include "metering/Scenario.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
#include <iostream>

using namespace seeddem;

int main(int argc, char** argv) {
  CLI::App app{"seeddem: DEM simulation of corn seeds in pneumatic seed-metering devices"};
  app.require_subcommand(1);

  auto* run = app.add_subcommand("run", "run a scenario file (TOML; keys in docs/usage.md)");
  std::string scenario_file, output;
  int threads = -1;
  bool quiet = false;
  run->add_option("scenario", scenario_file, "scenario file")->required();
  run->add_option("-t,--threads", threads, "OpenMP threads (overrides [simulation] threads; 0 = all cores)");
  run->add_option("-o,--output", output, "HDF5 output file (overrides [simulation] output)");
  run->add_flag("-q,--quiet", quiet, "no progress output");

  auto* shapes = app.add_subcommand("shapes", "print the shape report of the three seed clump models");
  int sampled = 0;
  std::uint64_t seed = 1;
  shapes->add_option("--sampled", sampled, "also report N seeds with sizes sampled from the fitted distributions");
  shapes->add_option("--seed", seed, "random seed for --sampled");

  auto* ts = app.add_subcommand("timestep", "print the Rayleigh / Hertz time-step estimates of a scenario");
  std::string ts_file;
  ts->add_option("scenario", ts_file, "scenario file")->required();

  auto* repose = app.add_subcommand("repose", "angle-of-repose test by cylinder lifting (docs/validation.md)");
  metering::ReposeConfig rc;
  double mu_r = -1.0;
  std::vector<std::string> pair_mu;
  std::string json_file, png_dir;
  repose->add_option("--shape", rc.shape, "horse-tooth | prism | spherical | mix")->capture_default_str();
  repose->add_option("--mix", rc.mix_ratio, "mix ratio horse-tooth prism spherical")->expected(3)->capture_default_str();
  repose->add_option("--seeds", rc.seeds, "number of seeds")->capture_default_str();
  repose->add_option("--mu-r", mu_r, "seed-seed rolling friction of the chosen shape (all shapes for mix)");
  repose->add_option("--mu-r-pair", pair_mu, "inter-shape rolling friction, e.g. horse-tooth:prism=0.0092 (repeatable)");
  repose->add_option("--seed", rc.seed, "random seed")->capture_default_str();
  repose->add_option("--lift-speed", rc.lift_speed, "cylinder lift speed [m/s]")->capture_default_str();
  repose->add_option("--params", rc.params, "materials and pairs file (default metering/params/paper.toml)");
  repose->add_option("--cylinder", rc.cylinder, "tube mesh (default meshes/repose/cylinder.stl)");
  repose->add_option("--rate", rc.rate, "seed generation rate [1/s]")->capture_default_str();
  repose->add_option("--time-limit", rc.time_limit, "simulated time limit [s]")->capture_default_str();
  repose->add_option("--stiffness-scale", rc.stiffness_scale, "multiply the seed shear modulus (reduced-stiffness option)")
      ->capture_default_str();
  repose->add_option("--time-step", rc.time_step, "time step [s] (default: recommended)");
  repose->add_option("-t,--threads", rc.threads, "OpenMP threads (0 = all cores)");
  repose->add_option("--json", json_file, "write the results as JSON");
  repose->add_option("--png-dir", png_dir, "write one side-view PNG per azimuth here");
  repose->add_option("-o,--output", rc.output, "HDF5 file: final state and time series");
  repose->add_flag("-q,--quiet", rc.quiet, "no progress output");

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
  mesh_meter->add_option("--rpm", mp.plate_speed_rpm, "plate speed written to device.toml")->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) {
      const metering::Scenario s = metering::loadScenario(scenario_file);
      metering::RunOptions opt;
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
        const auto t = dem::buildSeed(shape, sz);
        std::cout << dem::formatShapeReport(dem::shapeReport(shape, sz, t)) << "\n";
      }
      dem::Rng rng(seed);
      for (int k = 0; k < sampled; ++k)
        for (auto shape : {dem::SeedShape::HorseTooth, dem::SeedShape::Prism, dem::SeedShape::Spheroid}) {
          const auto sz = dem::sampleSizes(shape, rng);
          std::cout << dem::formatShapeReport(dem::shapeReport(shape, sz, dem::buildSeed(shape, sz))) << "\n";
        }
    } else if (*repose) {
      if (mu_r >= 0.0) rc.mu_r = mu_r;
      for (const auto& p : pair_mu) {
        const auto colon = p.find(':'), eq = p.find('=');
        if (colon == std::string::npos || eq == std::string::npos || eq < colon)
          throw dem::InputError("--mu-r-pair '" + p + "': expected SHAPE:SHAPE=VALUE");
        rc.pair_mu_r.emplace_back(p.substr(0, colon), p.substr(colon + 1, eq - colon - 1), std::stod(p.substr(eq + 1)));
      }
      rc.angle.png_dir = png_dir;
      // Fail on an unwritable JSON path before the run, not after it.
      if (!json_file.empty() && !std::ofstream(json_file)) throw dem::InputError(json_file + ": cannot write the JSON file");
      const auto r = metering::runRepose(rc);
      const std::string js = metering::reposeJson(rc, r);
      if (!json_file.empty()) std::ofstream(json_file) << js << "\n";
      if (r.angle_error.empty())
        std::printf("angle of repose %.2f deg (sd %.2f over %zu sides), pile height %.1f mm, base radius %.1f mm; %s at "
                    "t = %.3f s; %ld steps in %.1f s wall\n",
                    r.angle.angle_deg, r.angle.angle_sd_deg, r.angle.sides.size(), r.angle.pile_height * 1e3,
                    r.angle.base_radius * 1e3, r.settled ? "at rest" : "NOT settled", r.settled ? r.settle_time : 0.0,
                    r.steps, r.wall_time);
      else
        std::printf("no angle: %s\n", r.angle_error.c_str());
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
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
