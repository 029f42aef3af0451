#pragma once
// The DEM solver: rigid clumps of spheres, Hertz–Mindlin (no slip) contacts
// with rolling resistance, Verlet neighbour list on a cell grid, walls behind
// the dem::Wall interface. No global state: everything a run depends on is
// in this object, so a run is a function of (inputs, random seed).
//
// One step (see docs/architecture.md):
//   1. walls move to t            2. neighbour list rebuilt if a sphere moved > skin/2
//   3. sphere-sphere pair forces  4. sphere-wall contacts and forces (3 and 4 in one parallel region)
//   per body, in one parallel pass:
//   5. per-sphere reduction       6. per-body reduction (+ gravity)
//   7. integrate the body         8. its spheres' world positions; then t += dt
// Forces are computed per contact and reduced in a fixed order, so the state
// is bitwise identical for any number of OpenMP threads.
#include "dem/ClumpTemplate.hpp"
#include "dem/ContactRecord.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/NeighborList.hpp"
#include "dem/TimeStep.hpp"
#include "dem/Types.hpp"
#include "dem/Wall.hpp"

#include <iosfwd>
#include <memory>
#include <vector>

namespace seeddem::dem {

struct SimulationConfig {
  Vec3 gravity{0.0, 0.0, -9.81};  ///< [m/s^2]
  /// Verlet skin [m]; <= 0 means 0.4 x the smallest sphere radius.
  double skin = 0.0;
  int threads = 0;                ///< OpenMP threads; 0 = OpenMP default
};

/// Initial state of one body.
struct BodyInit {
  int template_id = -1;
  int material = -1;
  Vec3 position = Vec3::Zero();          ///< centre of mass [m]
  Quat orientation = Quat::Identity();   ///< body (principal) frame -> world
  Vec3 velocity = Vec3::Zero();          ///< [m/s]
  Vec3 angular_velocity = Vec3::Zero();  ///< world frame [rad/s]
  bool fixed = false;                    ///< if true the body never moves (infinite mass)
};

/// Hot per-body state (SoA). Angular momentum L (world) is the integrated
/// rotational variable; omega is derived from it.
struct BodyArrays {
  std::vector<Vec3> x, v, omega, L, force, torque;
  std::vector<Quat> q;
  std::vector<double> mass, inv_mass;
  std::vector<Vec3> inertia;   ///< principal moments [kg m^2]
  std::vector<int32_t> templ, material, first_sphere, sphere_count;
  std::vector<uint8_t> fixed;
  size_t size() const { return x.size(); }
};

/// Per-sphere state (SoA).
struct SphereArrays {
  std::vector<Vec3> x;          ///< world centre [m]
  std::vector<Vec3> offset;     ///< centre in the body frame [m]
  std::vector<double> radius;   ///< [m]
  std::vector<int32_t> body, material;
  // No per-sphere force arrays: the reduction sums each sphere's contacts
  // straight into its body (two 24-byte stores per sphere and step saved);
  // per-contact forces are in collectContacts().
  size_t size() const { return x.size(); }
};

class Simulation {
 public:
  Simulation(MaterialTable materials, SimulationConfig config = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  int addTemplate(ClumpTemplate t);
  const ClumpTemplate& clumpTemplate(int id) const { return templates_.at(static_cast<size_t>(id)); }
  int templateCount() const { return static_cast<int>(templates_.size()); }
  /// Adds a body; returns its index. Throws InputError on bad input.
  int addBody(const BodyInit& b);
  /// Adds a wall; returns its index (reported as body -1-index in contacts).
  int addWall(std::unique_ptr<Wall> w);
  const Wall& wall(int i) const { return *walls_.at(static_cast<size_t>(i)); }
  /// Replaces wall i's prescribed motion from now on (Wall::setMotion).
  void setWallMotion(int i, const Motion& m);
  int wallCount() const { return static_cast<int>(walls_.size()); }

  /// Step size estimates for the current bodies and materials.
  /// `max_impact_speed` [m/s] <= 0 means: estimate from current speeds and gravity.
  TimeStepEstimate estimateTimeStep(double max_impact_speed = 0.0) const;
  /// Sets dt [s]. Throws InputError if dt exceeds the stability limit of the
  /// estimate; returns a warning text (empty if none) if it exceeds the
  /// recommended fraction.
  std::string setTimeStep(double dt, double max_impact_speed = 0.0);
  double timeStep() const { return dt_; }
  /// Estimate [m/s] of the largest normal approach speed of any contact, now
  /// and over the next `horizon` (> 0) seconds: 2 (max over bodies of |v| +
  /// |omega| bounding radius, plus |g| horizon) plus the mean speed of the
  /// fastest wall over the horizon (displacementBound / horizon). A bound for
  /// the current state; over the horizon contacts can still pass speed on
  /// (a heavier seed to a lighter one, sliding turned into rolling, a moving
  /// wall, released overlap energy), which the factor 2 and the step's own
  /// safety factor cover in practice. Infinity if a body's speed or a wall's
  /// bound is not finite.
  double approachSpeedBound(double horizon) const;
  /// Largest speed [m/s] at which a Hertz impact of the contact's two bodies
  /// would reach the overlap an active contact has now (infinity if not finite):
  /// v = sqrt(16 E* sqrt(R*) delta^(5/2) / (15 m*)) (the inverse of
  /// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), Johnson 1985, §11.4).
  /// A loaded contact in a pile at rest is then treated as the impact that
  /// would press it as deep. 0 without contacts.
  double overlapEquivalentSpeed() const;

  /// Checks that every material pair that can meet (body-body, body-wall) is
  /// defined; throws InputError naming the pair otherwise. step() calls it once.
  void validate() const;

  void step();
  void run(long steps) { for (long i = 0; i < steps; ++i) step(); }

  double time() const { return time_; }
  long stepCount() const { return steps_; }
  const BodyArrays& bodies() const { return bodies_; }
  const SphereArrays& spheres() const { return spheres_; }
  const MaterialTable& materials() const { return materials_; }
  const SimulationConfig& config() const { return config_; }
  /// Changes the OpenMP thread count (results do not depend on it).
  void setThreads(int threads);
  int threads() const;
  /// Overwrites a body's velocities (e.g. to set up a test); also sets L.
  void setBodyVelocity(int b, const Vec3& v, const Vec3& omega);

  double kineticEnergy() const;    ///< translational + rotational [J]
  double potentialEnergy() const;  ///< -sum m g.x [J] (zero at the origin)
  /// Active contacts of the last step, sphere pairs first (sorted), then walls.
  void collectContacts(std::vector<ContactRecord>& out) const;
  size_t activeContactCount() const;
  long neighborRebuilds() const { return rebuilds_; }
  /// Deterministic 64-bit hash of the full body state (positions, velocities,
  /// orientations, angular momenta), for determinism tests.
  uint64_t stateHash() const;

  /// Checkpoint of the evolving state: time, step count, step size, body
  /// positions, velocities, orientations and angular momenta, sphere
  /// positions and the contact history (sphere pairs and wall contacts).
  /// Binary, for this build only (a restart file, not an archive).
  void saveState(std::ostream& out) const;
  /// Restores saveState's state into a simulation set up the same way (the
  /// same templates, bodies in the same order, walls and materials; wall
  /// motions are the caller's). Throws InputError on a mismatch or a short
  /// read. The neighbour list is rebuilt at the next step with the history
  /// carried over; results do not depend on when it was built, so the run
  /// continues bitwise as if it had not stopped (tested).
  void loadState(std::istream& in);

 private:
  struct Impl;
  MaterialTable materials_;
  SimulationConfig config_;
  std::vector<ClumpTemplate> templates_;
  BodyArrays bodies_;
  SphereArrays spheres_;
  std::vector<std::unique_ptr<Wall>> walls_;
  std::unique_ptr<Impl> impl_;
  double dt_ = 0.0;
  double time_ = 0.0;
  long steps_ = 0;
  long rebuilds_ = 0;
  bool validated_ = false;

  void loadStateUnchecked(std::istream& in);  ///< loadState without the message prefix
  void computeForces();
  /// Wall contacts and forces of block b of spheres; returns the active count.
  size_t wallBlockContacts(int32_t b, const SphereView& view);
  void advanceBodies();
};

}  // namespace seeddem::dem
