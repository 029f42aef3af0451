#pragma once
// Angle of repose of a settled pile, measured the way the physical test
// measures it (source paper, Fig. 8: side photograph -> binarised image ->
// boundary line -> fitted straight line): the spheres are rendered as binary
// orthographic side-view silhouettes from several azimuths, the upper
// boundary of each side is extracted column by column, and a least-squares
// line is fitted to the boundary inside a height band away from the peak
// and the toe. Method, definitions and tested accuracy: docs/repose_angle.md.
//
// Conventions. View k looks horizontally along d = (cos t, sin t, 0),
// t = k * 180 deg / azimuths. The image plane holds the vertical axis and
// the horizontal direction e_u = d x z = (sin t, -cos t, 0), i.e. +u is to
// the right of a camera looking along d with z up. u is measured from the
// pile axis; columns with u < 0 are side -1 ("left"), u > 0 side +1
// ("right"). Heights h are measured from the floor z = floor_z. SI units.
#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace seeddem::metering {

struct ReposeAngleOptions {
  int azimuths = 8;         ///< number of views over [0, 180) deg; each view gives two sides
  double pixel = 0.25e-3;   ///< [m] square pixel size of the silhouette raster
  double band_low = 0.2;    ///< fit band, lower limit as a fraction of the pile height
  double band_high = 0.8;   ///< fit band, upper limit as a fraction of the pile height
  /// [m] world (x, y) of the vertical pile axis. Default: the centroid of the
  /// sphere centres whose lowest point is within one largest-sphere diameter
  /// of the floor. Pass the cylinder axis for a repose test.
  std::optional<Eigen::Vector2d> axis;
  double floor_z = 0;       ///< [m] height of the floor plane
  int min_points = 20;      ///< fewest boundary columns in the band per side for a fit
  /// The pile must be at least this many largest-sphere diameters high
  /// (one layer = 1, two close-packed layers = 1.8, three = 2.6).
  double min_height_diameters = 2.5;
  std::string png_dir;      ///< write one PNG per view here (created if needed); empty = none
  std::string png_prefix = "repose";  ///< file name: <prefix>_az<deg>.png, e.g. repose_az022.5.png
};

/// One side of one view.
struct ReposeSide {
  double azimuth_deg = 0;   ///< view azimuth t [deg]
  int side = 0;             ///< -1 left (u < 0), +1 right (u > 0)
  /// atan(-side * slope) [deg]: positive when the boundary falls away from
  /// the axis (a pile); negative would mean it rises outward.
  double angle_deg = 0;
  double r2 = 0;            ///< coefficient of determination of the line fit
  int points = 0;           ///< boundary columns inside the band (fit points)
  double slope = 0;         ///< dh/du of the fitted line h = intercept + slope*u [1]
  double intercept = 0;     ///< [m] height of the fitted line at the axis
  double toe_distance = 0;  ///< [m] axis to the outer edge of the last silhouette column of this side
  double line_toe_distance = 0;  ///< [m] axis to where the fitted line meets the floor
};

/// One rendered view.
struct ReposeView {
  double azimuth_deg = 0;   ///< [deg]
  int width = 0, height = 0;  ///< [pixel] raster (and PNG) size
  double pile_height = 0;   ///< [m] highest boundary point of this view above the floor
  std::string png;          ///< written file, empty if none
};

/// What a record stores to re-measure a pile without re-running it: per view
/// the top row of the main silhouette in each column (the boundary the band
/// fit uses), so that any band gives exactly the angle measureReposeAngle
/// would give on the original state with that band.
struct ViewProfile {
  double azimuth_deg = 0;   ///< [deg]
  long first_column = 0;    ///< column c has its centre at u = (first_column + c + 0.5) pixel
  std::vector<int> top;     ///< per column: the top filled row of the main component, -1 if none
};

struct ReposeAngleResult {
  std::vector<ReposeSide> sides;  ///< 2 * azimuths entries, per view: left then right
  std::vector<ReposeView> views;  ///< azimuths entries
  double angle_deg = 0;           ///< mean of the sides' angles [deg]
  double angle_sd_deg = 0;        ///< sample standard deviation over the sides [deg]
  double pile_height = 0;         ///< [m] max over views of the silhouette's top above the floor
  double base_radius = 0;         ///< [m] mean over sides of toe_distance
  double base_radius_line = 0;    ///< [m] mean over sides of line_toe_distance
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();  ///< [m] axis used (given or computed)
  std::vector<std::string> png_files;  ///< written PNGs, one per view
  std::vector<ViewProfile> profiles;   ///< per view, for re-measuring (remeasureReposeAngle)
  double pixel = 0;                    ///< [m] of the profiles
  double largest_radius = 0;           ///< [m] largest sphere radius (min_height_diameters refers to it)
};

/// Measures the angle of repose of the spheres (centres [m] world, radii [m];
/// pass clumps as their sub-spheres). Throws dem::InputError for empty or
/// mismatched input, non-finite values, non-positive radii, bad options, no
/// silhouette on the floor, a pile lower than min_height_diameters largest
/// diameters (e.g. a repose test that collapsed into a single layer) or a
/// side with fewer than min_points boundary columns inside the band.
/// Throws std::runtime_error if a PNG cannot be written.
ReposeAngleResult measureReposeAngle(std::span<const Eigen::Vector3d> centers, std::span<const double> radii,
                                     const ReposeAngleOptions& opt = {});

/// The angle measured again from stored profiles with other options (the
/// band, min_points, min_height_diameters; not the azimuths or the pixel,
/// which the profiles fix; no PNG). Same errors as measureReposeAngle.
ReposeAngleResult remeasureReposeAngle(const std::vector<ViewProfile>& profiles, double pixel, double largest_radius,
                                       const ReposeAngleOptions& opt);

/// The binary silhouette of one view, as used by measureReposeAngle
/// (exposed for tests and pictures). Column c has its centre at
/// u = (first_column + c + 0.5) * pixel, row r at h = (r + 0.5) * pixel
/// above the floor; a pixel is filled iff its centre lies inside (or on)
/// the projected disk of some sphere. Spheres entirely below the floor are
/// skipped; parts below the floor are cut off.
struct Silhouette {
  int width = 0, height = 0;
  long first_column = 0;
  double pixel = 0;                 ///< [m]
  std::vector<unsigned char> filled;  ///< row-major, row 0 = the row at the floor; 1 = filled
  bool at(int c, int r) const { return filled[static_cast<std::size_t>(r) * width + c] != 0; }
};

/// Renders the silhouette for view azimuth `azimuth_deg` about `axis`
/// (inputs as for measureReposeAngle, not re-validated).
Silhouette renderSilhouette(std::span<const Eigen::Vector3d> centers, std::span<const double> radii,
                            double azimuth_deg, const Eigen::Vector2d& axis, double floor_z, double pixel);

}  // namespace seeddem::metering
