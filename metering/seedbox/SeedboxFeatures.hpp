#pragma once
// Feature sizes of the settled seeds in the seed box (the paper's L1 and L2,
// "key feature sizes of the distributions of two major populations", which
// it does not define; ours, docs/seedbox.md):
//
// View: the side view, looking along +x through the box's side wall, so the
// image plane is (d, z) with d = plate_face_y - y [m] the distance from the
// plate's seed face towards the cover. Every sub-sphere is projected as a
// disc; the silhouette's top T(d) is taken per column of `pixel` width.
// Free surface: a straight line T(d) ~ a + b d fitted by least squares over
// the columns between `edge_margin` from the plate and from the cover, with
// columns whose residual exceeds trim_k robust sd (1.4826 MAD, at least
// min_scale) dropped and the line refitted (trim_iterations times), so that a
// stray seed on top of the bed or a gap does not move it.
//   L1 = the fitted surface's height above the floor's low edge (floor_low_z,
//        where the floor meets the plate) at the plate face, d = 0 [mm];
//   L2 = the same at the cover, d = depth [mm].
// Also: the surface's angle to the horizontal (positive: higher at the
// plate), its rms roughness about the line, and the profile itself.
#include "dem/Types.hpp"

#include <string>
#include <vector>

namespace seeddem::metering::seedbox {

inline constexpr const char* kFeatureVersion =
    "seedbox-features 1: side view along x; L1, L2 = trimmed least-squares free surface height above the floor's "
    "low edge at the plate face and at the cover";

struct FeatureSettings {
  double pixel = 0.25e-3;       ///< [m] column width of the side-view silhouette
  double edge_margin = 2e-3;    ///< [m] columns this close to the plate or the cover are not fitted
  double trim_k = 2.5;          ///< residual limit in robust sd
  double min_scale = 0.5e-3;    ///< [m] floor of the robust sd (a perfectly flat bed has MAD 0)
  int trim_iterations = 3;
  int min_columns = 20;         ///< fewest fitted columns for a result
};

/// The frame the features are measured in [m].
struct BoxFrame {
  double plate_face_y = 0.0;
  double depth = 0.0;           ///< plate face to cover
  double floor_low_z = 0.0;
};

struct SeedboxFeatures {
  bool ok = false;
  std::string error;            ///< why there is no result
  double L1_mm = 0.0, L2_mm = 0.0;
  double surface_angle_deg = 0.0;  ///< atan of the fitted slope; > 0: the surface is higher at the plate
  double surface_rms_mm = 0.0;     ///< rms of the kept columns about the line
  int columns = 0, columns_fitted = 0;
  /// No fitted column within 10 % of the depth from the cover: L2 is the
  /// line extrapolated to the cover, not a surface seen there.
  bool L2_extrapolated = false;
  double slope = 0.0;           ///< dT/dd of the fitted line (dimensionless, + = rising towards the cover)
  double top_at_plate_m = 0.0;  ///< fitted T at d = 0 [m, world z]
  std::vector<double> d_mm, top_mm;  ///< the profile (top NaN where a column is empty), top above floor_low_z
  std::vector<unsigned char> fitted; ///< per column: 1 if kept in the final fit
};

/// Measures sphere centres `x` [m] and radii `r` [m] (all sub-spheres of the
/// seeds to count). Spheres outside 0 <= d <= depth are ignored.
SeedboxFeatures measureSeedbox(const std::vector<dem::Vec3>& x, const std::vector<double>& r, const BoxFrame& frame,
                               const FeatureSettings& s = {});

}  // namespace seeddem::metering::seedbox
