#include "metering/Runner.hpp"

#include "metering/SimulationOutput.hpp"
#include "metering/experiment/CoreShare.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

namespace seeddem::metering {

RunSummary runScenario(const Scenario& s_in, const RunOptions& opt) {
  Scenario s = s_in;
  if (opt.threads >= 0) s.config.threads = opt.threads;
  if (!opt.output.empty()) s.output = opt.output;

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

  // Open the output before any stepping so a bad path fails immediately.
  std::unique_ptr<Hdf5Writer> writer;
  std::vector<dem::ContactRecord> contacts;
  if (!s.output.empty()) {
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

  const double dt = sim.timeStep();
  const long total = static_cast<long>(std::ceil(s.duration / dt - 1e-9));
  const long every = s.output_interval > 0.0 ? std::max(1L, std::lround(s.output_interval / dt)) : total;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_report = t0;
  // Frame 0 holds the initial state; contacts are those of the (not yet run) first step.
  writeFrame();
  for (long k = 1; k <= total; ++k) {
    sim.step();
    if (k % every == 0 || k == total) writeFrame();
    if ((k & 255) == 0 && !std::isfinite(sim.kineticEnergy())) {
      if (writer) writer->close();  // keep every frame written so far
      throw std::runtime_error("the simulation became unstable at t = " + std::to_string(sim.time()) +
                               " s (non-finite kinetic energy); try a smaller time_step");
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
        const double rate = static_cast<double>(k) / el;
        spdlog::info("t = {:.4g} s ({:.1f} %), {} steps, {:.0f} steps/s, {} contacts, KE {:.3e} J, ETA {:.0f} s",
                     sim.time(), 100.0 * static_cast<double>(k) / static_cast<double>(total), k, rate,
                     sim.activeContactCount(), sim.kineticEnergy(), static_cast<double>(total - k) / rate);
      }
    }
  }
  if (writer) writer->close();

  RunSummary r;
  r.steps = sim.stepCount();
  r.simulated_time = sim.time();
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
