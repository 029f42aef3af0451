// seeddem command line. Subcommands:
//   seeddem run SCENARIO.toml [--threads N] [--output FILE] [--quiet]
//   seeddem shapes [--sampled N --seed K]   shape report of the seed clump models
//   seeddem timestep SCENARIO.toml          time-step estimates only
// Exit status: 0 success, 2 bad input (message on stderr), 1 internal error.
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"
#include "metering/Runner.hpp"
#include "metering/Scenario.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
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
