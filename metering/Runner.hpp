#pragma once
// Runs a scenario: builds the solver, advances it for the scenario's
// duration, writes HDF5 frames at the output interval and logs progress.
#include "dem/TimeStep.hpp"
#include "metering/Scenario.hpp"

#include <string>

namespace seeddem::metering {

struct RunOptions {
  int threads = -1;         ///< overrides [simulation] threads when >= 0
  std::string output;       ///< overrides [simulation] output when non-empty
  bool quiet = false;       ///< no progress lines
};

struct RunSummary {
  long steps = 0;
  double simulated_time = 0.0;   ///< [s]
  double wall_time = 0.0;        ///< [s]
  double time_step = 0.0;        ///< [s]
  dem::TimeStepEstimate estimate;
  size_t bodies = 0, spheres = 0, contacts = 0;
  double kinetic_energy = 0.0, potential_energy = 0.0;  ///< at the end [J]
  size_t frames = 0;
  long neighbor_rebuilds = 0;
  int threads = 1;  ///< the most threads used at once (an automatic count follows the core share)
};

/// Throws dem::InputError for bad input (before any stepping where possible).
RunSummary runScenario(const Scenario& s, const RunOptions& opt = {});

}  // namespace seeddem::metering
