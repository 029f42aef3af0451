#pragma once
// Blow-up detection (issue 23, item 5): a check a run loop calls every few
// steps. It finds a body whose state is not finite, a body moving faster than
// a stated limit, or a contact whose overlap exceeds a stated fraction of
// the smaller sphere radius. For the first problem it finds it names the
// body, the time, the contact the body is in and the likely cause:
//   - TimeStep: the step in use is above the stability limit
//     (min(Rayleigh, 0.2 x Hertz contact time), dem/TimeStep.hpp) at the
//     speeds the run has now, so contacts are no longer resolved;
//   - InsertionOverlap: the overlap was there at the run's start (the
//     bodies were placed overlapping), so its stored energy is released;
//   - WallPierced: a sphere pressed into a wall by at least its own radius,
//     i.e. through its surface (a mesh with a hole or a gap, a wall moving
//     faster than the step resolves, or a body placed through it);
//   - Unknown: none of those tests holds (the message gives the numbers).
#include "dem/Simulation.hpp"

#include <limits>
#include <optional>
#include <string>

namespace seeddem::dem {

struct StabilityLimits {
  /// Largest body speed accepted [m/s]; <= 0 switches the speed check off.
  double max_speed = 0.0;
  /// Largest overlap accepted, as a fraction of the smaller sphere radius of
  /// the two bodies [-]. Hertz contacts at impact speeds of a few m/s
  /// stay below 1-2 % of the radius with the project's materials; 0.25 is
  /// well beyond anything a resolved contact reaches.
  double max_overlap_fraction = 0.25;
};

struct Instability {
  enum class Kind { NonFinite, Speed, Overlap };
  enum class Cause { TimeStep, InsertionOverlap, WallPierced, Unknown };
  static constexpr int kNoPartner = std::numeric_limits<int>::min();

  Kind kind = Kind::NonFinite;
  Cause cause = Cause::Unknown;
  long step = 0;
  double time = 0.0;          ///< [s]
  int body = -1;              ///< the body found first
  int partner = kNoPartner;   ///< its deepest contact: a body, or wall k as -1-k
  double speed = 0.0;         ///< [m/s] of the body (the largest finite one for NonFinite)
  double overlap = 0.0;       ///< [m] of that contact
  double radius = 0.0;        ///< [m] the smaller sphere radius of the contact's bodies
  double time_step = 0.0;     ///< [s] in use
  double critical = 0.0;      ///< [s] the stability limit at the speeds now
  std::string message;        ///< all of the above in words, with what to change
};

const char* causeName(Instability::Cause c);

/// Checks the state after the last step. `start_step` is the step count the
/// run started from: a too-deep contact found there (before any step) is an
/// insertion overlap. Returns the first problem found (non-finite state
/// before speed before overlap), or nothing. Cost: one pass over the bodies
/// and, for the overlap check, over the active contacts.
std::optional<Instability> checkStability(const Simulation& sim, const StabilityLimits& limits, long start_step);

}  // namespace seeddem::dem
