#pragma once
// Rigid multi-sphere bodies ("clumps"). A template is stored once; body
// instances index it (DEM-Engine style templates plus SoA instances).
#include "dem/Types.hpp"

#include <span>
#include <string>
#include <vector>

namespace seeddem::dem {

/// One sphere of a clump: centre [m] and radius [m] in some frame.
struct SphereSpec {
  Vec3 center = Vec3::Zero();
  double radius = 0.0;
};

/// Geometric mass properties of the union of a set of spheres (overlaps
/// counted once), per unit density.
struct UnionMassProperties {
  double volume = 0.0;                  ///< [m^3]
  Vec3 centroid = Vec3::Zero();         ///< [m], in the input frame
  Mat3 inertia = Mat3::Zero();          ///< [m^5] second moment about the centroid (x density = kg m^2)
  double volume_error = 0.0;            ///< [m^3] estimated absolute error of `volume`
  double inertia_error = 0.0;           ///< [m^5] estimated absolute error (max abs entry) of `inertia`
};

/// Volume, centroid and inertia tensor of the union of spheres by numerical
/// integration. `rel_tol` is the requested relative accuracy of the volume and
/// inertia; the returned *_error fields are the estimates actually reached.
UnionMassProperties computeUnionMassProperties(std::span<const SphereSpec> spheres,
                                               double rel_tol = 1e-4);

/// A clump in its principal frame: the centroid is at the origin and the
/// axes are the principal axes of inertia, so the inertia tensor is diagonal.
struct ClumpTemplate {
  std::string name;
  std::vector<SphereSpec> spheres;      ///< in the principal (body) frame
  double volume = 0.0;                  ///< [m^3] of the union
  Vec3 unit_inertia = Vec3::Zero();     ///< [m^5] principal moments per unit density
  double bounding_radius = 0.0;         ///< [m] max |c| + r over spheres
  /// Rotation from the principal frame to the frame the spheres were given in,
  /// and the centroid in that input frame: x_input = input_centroid + input_rotation * x_body.
  Quat input_rotation = Quat::Identity();
  Vec3 input_centroid = Vec3::Zero();
  double volume_error = 0.0;            ///< [m^3] integration error estimate (0 for one sphere)
  double inertia_error = 0.0;           ///< [m^5] estimated max abs error of the unit inertia tensor (0 for one sphere)

  /// Builds the template from spheres in any frame. A single sphere uses the
  /// closed forms; more spheres use computeUnionMassProperties(). Throws
  /// InputError for an empty list or a non-positive/non-finite radius.
  static ClumpTemplate fromSpheres(std::string name, std::vector<SphereSpec> spheres,
                                   double rel_tol = 1e-4);

  /// Volume-equivalent sphere radius [m].
  double equivalentRadius() const;
  double minSphereRadius() const;
  double maxSphereRadius() const;
};

}  // namespace seeddem::dem
