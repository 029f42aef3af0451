#pragma once
// Walls are anything spheres touch that is not another particle: analytic
// planes here, triangle meshes in geometry/. The solver only sees this
// interface, so dem/ needs no mesh or file format.
#include "dem/Motion.hpp"
#include "dem/Types.hpp"

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace seeddem::dem {

/// One sphere–wall contact found by a wall's narrowphase.
struct WallContact {
  int32_t sphere = -1;        ///< global sphere index
  int32_t wall = -1;          ///< index of the wall in the simulation (set by the solver)
  int64_t patch = 0;          ///< id of the smooth surface patch touched; the tangential
                              ///< history is kept per (sphere, wall, patch)
  Vec3 point = Vec3::Zero();  ///< contact point on the wall surface [m]
  Vec3 normal = Vec3::UnitZ();///< unit normal, pointing from the wall towards the sphere centre
  double overlap = 0.0;       ///< penetration depth [m], > 0
  Vec3 wall_velocity = Vec3::Zero();  ///< velocity of the wall material at `point` [m/s]
  Vec3 wall_angular_velocity = Vec3::Zero();  ///< wall's angular velocity [rad/s] (relative rolling)
};

/// Read-only view of the spheres the wall has to test.
struct SphereView {
  std::span<const Vec3> position;  ///< sphere centres [m]
  std::span<const double> radius;  ///< [m]
};

class Wall {
 public:
  virtual ~Wall() = default;
  /// Material index (into the MaterialTable) of the wall surface.
  virtual int material() const = 0;
  /// Moves the wall to time t [s] (prescribed motion). Called once per step before contacts().
  virtual void setTime(double t) = 0;
  /// Appends contacts of spheres [begin, end) to `out`, ordered by sphere,
  /// then patch. Must be thread-safe for disjoint ranges (const, no scratch in members).
  virtual void contacts(const SphereView& spheres, int32_t begin, int32_t end,
                        std::vector<WallContact>& out) const = 0;
  /// Short human-readable description for logs.
  virtual std::string describe() const = 0;

  /// Replaces the prescribed motion (e.g. the repose cylinder starts lifting
  /// once the fill has settled: a motion whose start lies in the future).
  /// The pose must be continuous: the new motion should not move the wall at
  /// the current time. Walls that cannot move throw InputError.
  virtual void setMotion(const Motion& /*motion*/) { throw InputError("wall '" + describe() + "' cannot move"); }

  /// Upper bound [m] on how far any point of the wall surface moves between
  /// times t0 and t1 (t0 <= t1). The solver keeps a Verlet-style candidate
  /// list of spheres near each wall and queries only those while
  /// sphere displacement + this bound stays below skin/2. 0 for a static
  /// wall; infinity (the default) means "unknown": the wall is then queried
  /// for all spheres every step.
  virtual double displacementBound(double /*t0*/, double /*t1*/) const {
    return std::numeric_limits<double>::infinity();
  }
  /// contacts() for an explicit ascending list of sphere indices. The default
  /// calls contacts() once per sphere; walls with a costly setup per call may override.
  virtual void contactsFor(const SphereView& spheres, std::span<const int32_t> list,
                           std::vector<WallContact>& out) const {
    for (int32_t i : list) contacts(spheres, i, i + 1, out);
  }
  /// Called by the solver (serially) after it rebuilt this wall's candidate
  /// list: `list` (ascending) holds the spheres that contactsFor() will be
  /// asked about until the next call, each of which moves less than `margin`
  /// relative to the wall surface meanwhile. A wall may keep per-sphere
  /// broadphase results found with radius + margin; it must stay exact if a
  /// sphere moves farther. Default: nothing kept.
  virtual void prepareCandidates(const SphereView& /*spheres*/, std::span<const int32_t> /*list*/, double /*margin*/) {}
};

}  // namespace seeddem::dem
