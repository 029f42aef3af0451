#include "metering/scenario/Runner.hpp"

#include "dem/BinaryIO.hpp"
#include "dem/Stability.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/io/SimulationOutput.hpp"
#include "metering/experiment/Checkpoint.hpp"
#include "metering/experiment/CoreShare.hpp"

#include <nlohmann/json.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

namespace seeddem::metering {

namespace {
/// First string of a scenario run's restart file.
const std::string kRunCheckpointMagic = "seeddem run checkpoint 1";
}  // namespace

std::string runKey(const Scenario& s, double time_step) {
  nlohmann::json k;
  k["experiment"] = "run";
  k["scenario"] = fileDigest(s.source);  // every key of the file, physics and output
  nlohmann::json meshes = nlohmann::json::array();
  for (const auto& w : s.walls)
    if (w.type == WallSpec::Type::Mesh) meshes.push_back(fileDigest(w.file));
  k["meshes"] = meshes;
  k["output"] = s.output;
  k["time_step"] = time_step;
  return k.dump();
}

RunSummary runScenario(const Scenario& s_in, const RunOptions& opt) {
  Scenario s = s_in;
  if (opt.threads >= 0) s.config.threads = opt.threads;
  if (!opt.output.empty()) s.output = opt.output;
  if (!opt.checkpoint.empty() && !(opt.checkpoint_every >= 0.0 && std::isfinite(opt.checkpoint_every)))
    throw dem::InputError("--checkpoint-every: expected a time >= 0 [s] (0 = a twentieth of the duration)");
  const double checkpoint_every = opt.checkpoint_every > 0.0 ? opt.checkpoint_every : s.duration / 20.0;

  std::string warning;
  dem::Simulation sim = [&] {
    try {
      return buildSimulation(s, &warning);
    } catch (const dem::InputError& e) {
      throw dem::InputError(s.source.string() + ": " + e.what());
    }
  }();
  // An automatic thread count (0) follows the live seeddem runs
  // (experiment/CoreShare.hpp); an explicit one is kept. Both register.
  experiment::CoreShare share(s.config.threads);
  share.apply(sim);
  int threads_used = sim.threads();
  const auto est = sim.estimateTimeStep(s.max_impact_speed);
  if (!opt.quiet) {
    spdlog::info("{}: {} bodies, {} spheres, {} walls, {} templates", s.source.string(), sim.bodies().size(),
                 sim.spheres().size(), sim.wallCount(), sim.templateCount());
    spdlog::info("{}", est.describe());
    spdlog::info("time step {:.4g} s{}, {} steps for {:.4g} s", sim.timeStep(), s.time_step ? "" : " (recommended)",
                 static_cast<long>(std::ceil(s.duration / sim.timeStep() - 1e-9)), s.duration);
  }
  if (!warning.empty()) spdlog::warn("{}: simulation.time_step: {}", s.source.string(), warning);

  // Restart files: the loop's state (the step index, the next checkpoint
  // time, the output's frame and contact-row counts) and the solver's.
  const double dt = sim.timeStep();
  const std::string run_key = runKey(s, dt);
  long k0 = 0;
  double next_checkpoint = checkpoint_every;
  std::uint64_t frames_done = 0, rows_done = 0;
  double wall_before = 0.0;
  RunSummary r;
  if (!opt.resume.empty()) {
    std::ifstream in(opt.resume, std::ios::binary);
    if (!in) throw dem::InputError(opt.resume + ": cannot read the checkpoint: " + std::strerror(errno));
    try {
      wall_before = experiment::readCheckpointHeader(in, kRunCheckpointMagic, "run", run_key);
      dem::bin::get(in, k0, "the loop state");
      dem::bin::get(in, next_checkpoint, "the loop state");
      dem::bin::get(in, frames_done, "the loop state");
      dem::bin::get(in, rows_done, "the loop state");
      if (k0 < 0 || !(next_checkpoint > 0.0)) throw dem::InputError("damaged loop state");
      sim.loadState(in);
      if (sim.stepCount() != k0) throw dem::InputError("damaged loop state (step count)");
    } catch (const dem::InputError& e) {
      throw dem::InputError(opt.resume + ": " + e.what());
    }
    r.resumed_at_step = k0;
    if (!opt.quiet) spdlog::info("resumed from {} at t = {:.4g} s (step {})", opt.resume, sim.time(), k0);
  }

  // Open the output before any stepping so a bad path fails immediately.
  std::unique_ptr<Hdf5Writer> writer;
  std::vector<dem::ContactRecord> contacts;
  if (!s.output.empty() && k0 > 0) {
    writer = std::make_unique<Hdf5Writer>(Hdf5Writer::resume(s.output, sim.bodies().size(), frames_done, rows_done,
                                                             OutputOptions{s.output_contacts, true}));
  } else if (!s.output.empty()) {
    writer = openTrajectory(s.output, sim, OutputOptions{s.output_contacts, true});
    writer->setAttribute("scenario", s.source.string());
    writer->setAttribute("duration_s", s.duration);
    writer->setAttribute("time_step_s", sim.timeStep());
    writer->setAttribute("rayleigh_time_step_s", est.rayleigh);
    writer->setAttribute("hertz_contact_time_s", est.hertz);
    writer->setAttribute("seed", static_cast<long long>(s.seed));
    writer->setAttribute("gravity_z", s.config.gravity.z());
    writer->setAttribute("bodies", static_cast<long long>(sim.bodies().size()));
    writer->setAttribute("spheres", static_cast<long long>(sim.spheres().size()));
    std::string mats;
    for (int m = 0; m < s.materials.size(); ++m) mats += (m ? "," : "") + s.materials.material(m).name;
    writer->setAttribute("materials", mats);
  }
  auto writeFrame = [&] {
    if (writer) writeState(*writer, sim, s.output_contacts, contacts);
  };

  const long total = static_cast<long>(std::ceil(s.duration / dt - 1e-9));
  const long every = s.output_interval > 0.0 ? std::max(1L, std::lround(s.output_interval / dt)) : total;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_report = t0;
  // Blow-ups (dem/Stability.hpp): checked before the first step (overlaps
  // the bodies start with) and every 16 steps: a non-finite state, a body
  // faster than 10 x the impact speed the step was chosen for (at least
  // 50 m/s), an overlap beyond 25 % of the smaller sphere radius.
  dem::StabilityLimits limits;
  limits.max_speed = std::max(50.0, 10.0 * est.max_impact_speed);
  const auto checkStable = [&] {
    if (auto bad = dem::checkStability(sim, limits, k0)) {
      // The writer's destructor leaves the partial file, marked incomplete,
      // with every frame written so far.
      throw UnstableRunError(s.source.string() + ": " + bad->message +
                             (writer ? " (the frames so far are in " + Hdf5Writer::partialPath(s.output) + ")" : ""));
    }
  };
  checkStable();
  // Frame 0 holds the initial state; contacts are those of the (not yet run) first step.
  if (k0 == 0) writeFrame();
  for (long k = k0 + 1; k <= total; ++k) {
    sim.step();
    if ((k & 15) == 0 || k == total) checkStable();
    if (k % every == 0 || k == total) writeFrame();
    // After the frame of this step, so the restart file counts it.
    if (!opt.checkpoint.empty() && k < total && sim.time() >= next_checkpoint) {
      while (next_checkpoint <= sim.time()) next_checkpoint += checkpoint_every;
      const double wall = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::uint64_t frames = writer ? writer->frames() : 0, rows = writer ? writer->contactRows() : 0;
      experiment::writeCheckpoint(opt.checkpoint, kRunCheckpointMagic, run_key, wall, [&](std::ostream& o) {
        dem::bin::put(o, k);
        dem::bin::put(o, next_checkpoint);
        dem::bin::put(o, frames);
        dem::bin::put(o, rows);
        sim.saveState(o);
      });
      ++r.checkpoints;
    }
    if ((k & 255) == 0) {
      // Between steps: the results do not depend on the thread count, so a
      // changed share may apply mid-run (recounted at most once a second).
      share.apply(sim);
      threads_used = std::max(threads_used, sim.threads());
    }
    if (!opt.quiet && s.progress_interval > 0.0 && (k & 255) == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_report).count() >= s.progress_interval) {
        last_report = now;
        const double el = std::chrono::duration<double>(now - t0).count();
        const double rate = static_cast<double>(k - k0) / el;
        spdlog::info("t = {:.4g} s ({:.1f} %), {} steps, {:.0f} steps/s, {} contacts, KE {:.3e} J, ETA {:.0f} s",
                     sim.time(), 100.0 * static_cast<double>(k) / static_cast<double>(total), k, rate,
                     sim.activeContactCount(), sim.kineticEnergy(), static_cast<double>(total - k) / rate);
      }
    }
  }
  if (writer) writer->close();

  r.steps = sim.stepCount();
  r.simulated_time = sim.time();
  r.wall_time = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.time_step = dt;
  r.estimate = est;
  r.bodies = sim.bodies().size();
  r.spheres = sim.spheres().size();
  r.contacts = sim.activeContactCount();
  r.kinetic_energy = sim.kineticEnergy();
  r.potential_energy = sim.potentialEnergy();
  r.frames = writer ? writer->frames() : 0;
  r.neighbor_rebuilds = sim.neighborRebuilds();
  r.threads = threads_used;
  return r;
}

}  // namespace seeddem::metering
