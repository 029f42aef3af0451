#pragma once
// Rate-controlled particle insertion (the paper's "generated 300 mm above the
// floor at 500 seeds/s"): bodies from a queue are placed at random positions
// and orientations inside a region, only where they overlap no existing
// sphere. Deterministic for a given seed.
#include "dem/Random.hpp"
#include "dem/Simulation.hpp"

#include <vector>

namespace seeddem::dem {

/// Vertical cylinder (axis along z) or axis-aligned box [m].
struct InsertionRegion {
  enum class Shape { Cylinder, Box } shape = Shape::Cylinder;
  Vec3 center = Vec3::Zero();  ///< cylinder: centre of the bottom face
  double radius = 0.0;         ///< cylinder
  double height = 0.0;         ///< cylinder
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  ///< box
};

struct InsertionPlan {
  InsertionRegion region;
  std::vector<int> templates;    ///< one entry per body to insert, in insertion order
  int material = -1;
  double rate = 500.0;           ///< [bodies/s]
  double start = 0.0;            ///< [s]
  Vec3 velocity = Vec3::Zero();  ///< initial velocity [m/s]
  int attempts_per_body = 200;   ///< random placements tried per body and call
  std::uint64_t seed = 1;
};

class Inserter {
 public:
  explicit Inserter(InsertionPlan plan);
  /// Inserts the bodies that are due at sim.time(). A body that finds no free
  /// place stays queued for the next call (the region is full for now).
  /// Returns the number inserted by this call.
  int apply(Simulation& sim);
  bool done() const { return next_ >= plan_.templates.size(); }
  size_t inserted() const { return next_; }
  size_t total() const { return plan_.templates.size(); }
  long failedAttempts() const { return failed_; }
  /// Time [s] at which the last body went in (NaN before).
  double finishTime() const { return finish_time_; }

 private:
  InsertionPlan plan_;
  Rng rng_;
  size_t next_ = 0;
  long failed_ = 0;
  double finish_time_;
  bool tryPlace(Simulation& sim, int template_id);
};

/// Uniformly random rotation (Shoemake 1992).
Quat randomRotation(Rng& rng);

}  // namespace seeddem::dem
