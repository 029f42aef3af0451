#pragma once
// Runs a scenario: builds the solver, advances it for the scenario's
// duration, writes HDF5 frames at the output interval and logs progress.
#include "dem/TimeStep.hpp"
#include "metering/scenario/Scenario.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>

namespace seeddem::metering {

struct RunOptions {
  int threads = -1;         ///< overrides [simulation] threads when >= 0
  std::string output;       ///< overrides [simulation] output when non-empty
  bool quiet = false;       ///< no progress lines
  /// Restart file (experiment/Checkpoint.hpp), replaced atomically every
  /// checkpoint_every of simulated time; empty = none.
  std::string checkpoint;
  double checkpoint_every = 0.0;  ///< [s] simulated; 0 = a twentieth of the duration
  /// Continue the run that wrote this restart file (the same scenario, the
  /// same output): the state, the step count and the HDF5 output's partial
  /// file are restored, and the run ends bitwise as an uninterrupted one.
  std::string resume;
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
  long resumed_at_step = -1;  ///< the step a resume continued from (-1: not resumed)
  std::size_t checkpoints = 0;  ///< restart files written by this process
};

/// The identity of a scenario run for its restart files: the scenario
/// file's and mesh files' digests, the output settings and the step, as
/// canonical JSON text. A restart file continues only the run of its key.
std::string runKey(const Scenario& s, double time_step);

/// A run that went unstable (non-finite energy): exit status 5 of `seeddem run`.
struct UnstableRunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Throws dem::InputError for bad input (before any stepping where possible)
/// and for a restart file of another run, another build or a damaged one.
RunSummary runScenario(const Scenario& s, const RunOptions& opt = {});

}  // namespace seeddem::metering
