#pragma once
// Multi-sphere models of the three Zhengdan 958 seed shapes of the source
// paper ("Particle motion of coated corn seed accumulation process based on
// discrete element method", Table 1, Fig. 5 and Fig. 6; its numbers are
// listed in docs/paper.md): their characteristic sizes, per-seed size
// sampling and clump construction. The construction is documented in
// docs/seeds.md.
//
// Sizes are in metres. Table 1 names: W1 upper (tip/apex) width, W2 lower
// (crown/base) width, T1/T2 upper/lower thickness, H height (length),
// D1/D2 vertical/horizontal diameter.
#include "dem/ClumpTemplate.hpp"
#include "dem/Random.hpp"
#include "dem/Types.hpp"

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace seeddem::dem {

enum class SeedShape { HorseTooth, Prism, Spheroid };

/// "horse-tooth", "prism", "spherical".
std::string_view toString(SeedShape shape);
/// Accepts horse-tooth | horse_tooth | horsetooth, prism, spherical | spheroid |
/// sphere-like (case-sensitive); nullopt otherwise.
std::optional<SeedShape> parseSeedShape(std::string_view name);
/// "horse-tooth | prism | spherical", for error messages.
std::string seedShapeNames();

/// Characteristic sizes of one seed [m], laid out like the columns of
/// Table 1. Which fields a shape uses:
///   horse-tooth: w1, w2, h and the constant thickness T = t1 = t2;
///   prism:       w1, w2, t1, t2, h;
///   spheroid:    d1 (along the body's symmetry axis), d2 (equatorial).
/// Unused fields are 0.
struct SeedSizes {
  SeedShape shape = SeedShape::HorseTooth;
  double w1 = 0.0;  ///< [m] upper width W1 (horse-tooth tip, prism apex)
  double w2 = 0.0;  ///< [m] lower width W2 (horse-tooth crown, prism base)
  double t1 = 0.0;  ///< [m] upper thickness T1 (horse-tooth: T)
  double t2 = 0.0;  ///< [m] lower thickness T2 (horse-tooth: T)
  double h = 0.0;   ///< [m] height H (the seed's length)
  double d1 = 0.0;  ///< [m] vertical diameter D1 (spheroid)
  double d2 = 0.0;  ///< [m] horizontal diameter D2 (spheroid)
};

/// Table 1 means [m]: horse-tooth W1 6.9, W2 9.5, T 5.2, H 13.3 mm; prism
/// W1 4.8, W2 8.2, T1 4.6, T2 5.6, H 12.5 mm; spheroid D1 8.8, D2 8.6 mm.
SeedSizes tableOneSizes(SeedShape shape);

/// One fitted normal distribution of Fig. 5, N(mean, sd) [m].
struct SizeDistribution {
  std::string_view quantity;  ///< "W2", "T", "T2", "D1", "D2"
  double mean = 0.0;          ///< [m]
  double sd = 0.0;            ///< [m] standard deviation (see docs/seeds.md on the paper's N(mu, sigma^2))
};

/// The paper's fitted distributions, in the order sampleSizes() draws them:
/// horse-tooth W2 (9.42, 0.42), T (6.34, 0.55); prism W2 (8.47, 0.47),
/// T2 (6.36, 0.51); spheroid D1 (8.82, 0.51), D2 (9.08, 0.81) [mm].
std::span<const SizeDistribution> fittedDistributions(SeedShape shape);

/// Clamp of the sampled value: [mean - kSizeClampSigmas sd, mean + kSizeClampSigmas sd].
inline constexpr double kSizeClampSigmas = 3.0;

/// Per-seed sizes sampled from the fitted normal distributions.
/// The fits' means differ from Table 1 (e.g. horse-tooth T 6.34 vs 5.2 mm),
/// and the clumps are built to Table 1 (as the paper does), so for each
/// fitted quantity X a relative factor s = X / mu_fit is drawn, with X ~
/// N(mu_fit, sd_fit) clamped to mu_fit +- 3 sd_fit, and applied to the
/// Table 1 size: size = s x Table-1 size. Sizes without a fit follow the
/// factor of the fitted size at the same end and in the same direction, so
/// the taper ratios of Table 1 are kept:
///   horse-tooth: w2, w1 x s_W2; t1 = t2 x s_T; h fixed;
///   prism:       w2, w1 x s_W2; t2, t1 x s_T2; h fixed;
///   spheroid:    d1 x s_D1; d2 x s_D2.
/// Draw order is that of fittedDistributions(); the result is a function of
/// the Rng state only.
SeedSizes sampleSizes(SeedShape shape, Rng& rng);

/// How finely the horse-tooth and prism clumps resolve the seed surface
/// (docs/seeds.md, "Clump resolution"). The defaults are the documented
/// layouts; finer settings add spheres, so smaller bumps, and cost more per
/// contact. The spheroid ignores it (its construction has no rows).
struct ClumpResolution {
  /// Largest centre spacing of neighbouring spheres in a row, as a fraction
  /// of their diameter. The valley between two neighbours is then at most
  /// rowValleyDepth(row_spacing) x r deep (0.2 r at the default 0.6).
  double row_spacing = 0.6;
  /// Rows inserted between each pair of consecutive rows of the layout, with
  /// height, width and sphere diameter interpolated linearly (0: the paper's
  /// five levels; 1 halves the row-to-row spacing along H).
  int extra_rows = 0;
  bool operator==(const ClumpResolution&) const = default;
};
inline constexpr double kMinRowSpacing = 0.1;  ///< finer would mean > 10 spheres per diameter
inline constexpr double kMaxRowSpacing = 1.0;  ///< coarser would leave gaps between neighbours
inline constexpr int kMaxExtraRows = 8;
/// Throws InputError (naming the field and the accepted range) for
/// row_spacing outside [kMinRowSpacing, kMaxRowSpacing] or extra_rows
/// outside [0, kMaxExtraRows].
void validateClumpResolution(const ClumpResolution& res);
/// Depth of the valley between two equal spheres whose centres are
/// row_spacing diameters apart, in units of their radius: 1 - sqrt(1 - s^2)
/// (0.2 at s = 0.6).
double rowValleyDepth(double row_spacing);

/// Builds the clump of one seed (docs/seeds.md). The spheres are laid out in
/// a build frame (z along H from the crown/base at z = 0, x across the width,
/// y across the thickness) and the template is then moved to its principal
/// frame by ClumpTemplate::fromSpheres, i.e. body x is the long axis.
/// Throws InputError for a size that is not finite and > 0, a shape
/// mismatch (sizes.shape != shape), a horse-tooth with t1 != t2, or a
/// horse-tooth/prism shorter (h) than it is thick.
/// `name` defaults to toString(shape).
/// `res` selects the surface resolution of horse-tooth and prism clumps
/// (validated as validateClumpResolution does).
ClumpTemplate buildSeed(SeedShape shape, const SeedSizes& sizes, std::string name = {},
                        const ClumpResolution& res = {}, double rel_tol = 1e-4);

/// Geometry of a built seed against the sizes it was built from.
struct ShapeReport {
  SeedShape shape = SeedShape::HorseTooth;
  std::string name;
  int sphere_count = 0;
  double min_sphere_diameter = 0.0;   ///< [m]
  double max_sphere_diameter = 0.0;   ///< [m]
  double volume = 0.0;                ///< [m^3] union volume of the clump
  double volume_error = 0.0;          ///< [m^3] integration error estimate
  double inertia_error = 0.0;         ///< [m^5] integration error estimate (max abs entry)
  /// [m^3] volume of the idealised body the sizes describe: horse-tooth
  /// trapezoid slab H T (W1+W2)/2; prism H x mean of the linearly tapering
  /// rectangle W(z) T(z); spheroid pi/6 D1 D2^2. Sphere clumps have rounded
  /// edges, so volume/envelope_volume < 1 is expected.
  double envelope_volume = 0.0;
  double equivalent_diameter = 0.0;   ///< [m] volume-equivalent sphere diameter
  Vec3 unit_inertia = Vec3::Zero();   ///< [m^5] principal moments per unit density
  /// Bounding-box extent of the clump along each principal (body) axis [m].
  std::array<double, 3> extents{};
  /// Target size matched to each body axis by rank (largest extent <->
  /// largest target) and its Table 1 name ("H", "W2", "T", "T2", "D1", "D2").
  std::array<double, 3> target_extents{};
  std::array<std::string_view, 3> target_names{};
  std::array<double, 3> extent_rel_error{};  ///< (extent - target) / target
  double max_abs_extent_rel_error = 0.0;
};

ShapeReport shapeReport(SeedShape shape, const SeedSizes& sizes, const ClumpTemplate& clump);

/// Multi-line, human-readable report in mm, mm^3 and percent.
std::string formatShapeReport(const ShapeReport& report);

}  // namespace seeddem::dem
