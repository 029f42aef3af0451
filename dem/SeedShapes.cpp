// Seed sizes and multi-sphere seed models (docs/seeds.md).
#include "dem/SeedShapes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace seeddem::dem {
namespace {

constexpr double kMm = 1e-3;  // [m] per mm

// The paper's Fig. 5 fits, N(mean, sd) in mm (docs/paper.md, "Fig. 5 and
// equation (20)"; docs/seeds.md on reading the second number as the sd).
constexpr std::array<SizeDistribution, 2> kHorseToothFits{{
    {"W2", 9.42 * kMm, 0.42 * kMm},
    {"T", 6.34 * kMm, 0.55 * kMm},
}};
constexpr std::array<SizeDistribution, 2> kPrismFits{{
    {"W2", 8.47 * kMm, 0.47 * kMm},
    {"T2", 6.36 * kMm, 0.51 * kMm},
}};
constexpr std::array<SizeDistribution, 2> kSpheroidFits{{
    {"D1", 8.82 * kMm, 0.51 * kMm},
    {"D2", 9.08 * kMm, 0.81 * kMm},
}};

// --- Row layout parameters (docs/seeds.md) --------------------------------
// The largest centre spacing of neighbouring spheres in a row is
// ClumpResolution::row_spacing (default 0.6 d: valleys at most 0.2 r deep).
// A row whose centre span (width - d) is below this fraction of its width is
// one sphere (its width is then d, at most 5 % short): two spheres that
// close would add little but a second contact.
constexpr double kSingleSphereSpan = 0.05;
// Horse-tooth upper-row diameters relative to the thickness T: the paper
// uses 4 mm and 2 mm with T = 5.2 mm (Fig. 6 text).
constexpr double kHorseToothRow4 = 4.0 / 5.2;
constexpr double kHorseToothRow5 = 2.0 / 5.2;
// Spheroid: relative difference of D1 and D2 below which the seed is one
// sphere of diameter (D1 + D2)/2 (bounding-box error <= 0.5 %): three nearly
// coincident spheres would triple every contact.
constexpr double kSingleSphereSpheroid = 0.01;

void requirePositive(double v, const char* what, SeedShape shape) {
  if (!std::isfinite(v) || !(v > 0.0)) {
    std::ostringstream os;
    os << toString(shape) << " seed: size " << what << " = " << v
       << " m; it must be finite and > 0";
    throw InputError(os.str());
  }
}

// Appends one row of equal spheres of diameter d, centred on x = 0 at height
// z, spanning the width w along x (outer sphere surfaces at x = +-w/2), with
// centre spacing at most `spacing` x d.
void addRow(std::vector<SphereSpec>& out, double z, double w, double d, double spacing) {
  const double span = w - d;  // distance between the outermost centres
  if (span < kSingleSphereSpan * w) {
    out.push_back({Vec3(0.0, 0.0, z), 0.5 * d});
    return;
  }
  const int n = static_cast<int>(std::ceil(span / (spacing * d) - 1e-12)) + 1;
  for (int i = 0; i < n; ++i) {
    const double x = -0.5 * span + span * i / (n - 1);
    out.push_back({Vec3(x, 0.0, z), 0.5 * d});
  }
}

// One row of the paper's layout: height z, width w, sphere diameter d [m].
struct RowKnot {
  double z, w, d;
};

// Lays out the rows `knots` (bottom to top) and, between each consecutive
// pair, res.extra_rows rows with z, w and d interpolated linearly. With
// extra_rows = 0 these are the knots themselves.
std::vector<SphereSpec> layRows(const std::vector<RowKnot>& knots, const ClumpResolution& res) {
  std::vector<SphereSpec> out;
  const int sub = res.extra_rows + 1;
  for (std::size_t k = 0; k < knots.size(); ++k) {
    const int parts = k + 1 < knots.size() ? sub : 1;
    for (int i = 0; i < parts; ++i) {
      const double f = static_cast<double>(i) / sub;
      const RowKnot& a = knots[k];
      const RowKnot& b = k + 1 < knots.size() ? knots[k + 1] : knots[k];
      addRow(out, a.z + (b.z - a.z) * f, a.w + (b.w - a.w) * f, a.d + (b.d - a.d) * f, res.row_spacing);
    }
  }
  return out;
}

// Horse-tooth (Fig. 6a): five rows along H, crown (width W2) at z = 0, tip
// (width W1) at z = H. Rows 1-3 have diameter T (the full thickness), row 4
// 4/5.2 T and row 5 (tip) 2/5.2 T. Row k (k = 0..4) spans the width
// W2 + (W1 - W2) k/4 and sits at z_k = d1/2 + k (H - d1/2 - d5/2)/4, so the
// clump touches z = 0 and z = H.
std::vector<SphereSpec> horseToothSpheres(const SeedSizes& s, const ClumpResolution& res) {
  const double T = s.t2;
  const std::array<double, 5> d{T, T, T, kHorseToothRow4 * T, kHorseToothRow5 * T};
  const double z0 = 0.5 * d[0], z4 = s.h - 0.5 * d[4];
  std::vector<RowKnot> knots;
  for (int k = 0; k < 5; ++k) {
    const double f = k / 4.0;
    knots.push_back({z0 + f * (z4 - z0), s.w2 + (s.w1 - s.w2) * f, d[static_cast<std::size_t>(k)]});
  }
  return layRows(knots, res);
}

// Prism (Fig. 6c): four rows whose diameter is the local thickness, tapering
// linearly from the base (z = 0: thickness T2, width W2) to the upper end
// (thickness T1, width W1), and one apex sphere of diameter T1/2 (2.3 mm for
// Table 1, the paper's d10) touching z = H. Row k (k = 0..3, f = k/3) has
// d_k = T2 + (T1 - T2) f and spans W2 + (W1 - W2) f; the five levels
// (four rows + apex) are evenly spaced from d_0/2 to H - T1/4. The apex is
// a row of width T1/2, i.e. one sphere.
std::vector<SphereSpec> prismSpheres(const SeedSizes& s, const ClumpResolution& res) {
  const double d_apex = 0.5 * s.t1;
  const double z0 = 0.5 * s.t2, z_apex = s.h - 0.5 * d_apex;
  std::vector<RowKnot> knots;
  for (int k = 0; k < 4; ++k) {
    const double f = k / 3.0;
    knots.push_back({z0 + (z_apex - z0) * k / 4.0, s.w2 + (s.w1 - s.w2) * f, s.t2 + (s.t1 - s.t2) * f});
  }
  knots.push_back({z_apex, d_apex, d_apex});
  return layRows(knots, res);
}

// Spheroid (Fig. 6b), a body of revolution about z with polar diameter D1
// and equatorial diameter D2, centred at the origin:
//  - |D1 - D2| <= 1 % of the larger: one sphere of diameter (D1 + D2)/2;
//  - prolate (D1 > D2): a central sphere of diameter D2 and two end spheres
//    along z whose radius is the spheroid's polar radius of curvature
//    a^2/c (a = D2/2, c = D1/2), placed so that they touch z = +-D1/2;
//  - oblate (D1 < D2): a central sphere of diameter D1 and a ring of four
//    spheres in the x-y plane whose radius is the equatorial meridian
//    radius of curvature c^2/a, placed so that they touch x, y = +-D2/2.
// In both cases only one sphere reaches each extreme, so a flat wall at a
// pole or at the equator touches one sphere, not several.
std::vector<SphereSpec> spheroidSpheres(const SeedSizes& s) {
  const double c = 0.5 * s.d1, a = 0.5 * s.d2;
  std::vector<SphereSpec> out;
  if (std::abs(s.d1 - s.d2) <= kSingleSphereSpheroid * std::max(s.d1, s.d2)) {
    out.push_back({Vec3::Zero(), 0.25 * (s.d1 + s.d2)});
  } else if (c > a) {
    const double re = a * a / c;
    out.push_back({Vec3::Zero(), a});
    out.push_back({Vec3(0.0, 0.0, -(c - re)), re});
    out.push_back({Vec3(0.0, 0.0, c - re), re});
  } else {
    const double re = c * c / a;
    const double rho = a - re;
    out.push_back({Vec3::Zero(), c});
    out.push_back({Vec3(rho, 0.0, 0.0), re});
    out.push_back({Vec3(0.0, rho, 0.0), re});
    out.push_back({Vec3(-rho, 0.0, 0.0), re});
    out.push_back({Vec3(0.0, -rho, 0.0), re});
  }
  return out;
}

void validate(SeedShape shape, const SeedSizes& s) {
  if (s.shape != shape) {
    throw InputError(std::string("seed sizes are for shape '") + std::string(toString(s.shape)) +
                     "' but a '" + std::string(toString(shape)) + "' seed was requested");
  }
  switch (shape) {
    case SeedShape::HorseTooth:
      requirePositive(s.w1, "W1", shape);
      requirePositive(s.w2, "W2", shape);
      requirePositive(s.t2, "T", shape);
      requirePositive(s.h, "H", shape);
      if (std::abs(s.t1 - s.t2) > 1e-12) {
        std::ostringstream os;
        os << "horse-tooth seed: the thickness is one value T; set t1 = t2 (got t1 = " << s.t1
           << " m, t2 = " << s.t2 << " m)";
        throw InputError(os.str());
      }
      if (s.h < s.t2) throw InputError("horse-tooth seed: H must be at least the thickness T");
      break;
    case SeedShape::Prism:
      requirePositive(s.w1, "W1", shape);
      requirePositive(s.w2, "W2", shape);
      requirePositive(s.t1, "T1", shape);
      requirePositive(s.t2, "T2", shape);
      requirePositive(s.h, "H", shape);
      if (s.h < std::max(s.t1, s.t2)) {
        throw InputError("prism seed: H must be at least the thicknesses T1 and T2");
      }
      break;
    case SeedShape::Spheroid:
      requirePositive(s.d1, "D1", shape);
      requirePositive(s.d2, "D2", shape);
      break;
  }
}

// Factor s = X / mu with X ~ N(mu, sd) clamped to mu +- 3 sd.
double drawFactor(const SizeDistribution& dist, Rng& rng) {
  const double x = std::clamp(rng.normal(dist.mean, dist.sd), dist.mean - kSizeClampSigmas * dist.sd,
                              dist.mean + kSizeClampSigmas * dist.sd);
  return x / dist.mean;
}

}  // namespace

std::string_view toString(SeedShape shape) {
  switch (shape) {
    case SeedShape::HorseTooth: return "horse-tooth";
    case SeedShape::Prism: return "prism";
    case SeedShape::Spheroid: return "spherical";
  }
  return "unknown";
}

std::optional<SeedShape> parseSeedShape(std::string_view name) {
  if (name == "horse-tooth" || name == "horse_tooth" || name == "horsetooth") return SeedShape::HorseTooth;
  if (name == "prism") return SeedShape::Prism;
  if (name == "spherical" || name == "spheroid" || name == "sphere-like") return SeedShape::Spheroid;
  return std::nullopt;
}

std::string seedShapeNames() { return "horse-tooth | prism | spherical"; }

SeedSizes tableOneSizes(SeedShape shape) {
  SeedSizes s;
  s.shape = shape;
  switch (shape) {
    case SeedShape::HorseTooth:
      s.w1 = 6.9 * kMm;
      s.w2 = 9.5 * kMm;
      s.t1 = s.t2 = 5.2 * kMm;
      s.h = 13.3 * kMm;
      break;
    case SeedShape::Prism:
      s.w1 = 4.8 * kMm;
      s.w2 = 8.2 * kMm;
      s.t1 = 4.6 * kMm;
      s.t2 = 5.6 * kMm;
      s.h = 12.5 * kMm;
      break;
    case SeedShape::Spheroid:
      s.d1 = 8.8 * kMm;
      s.d2 = 8.6 * kMm;
      break;
  }
  return s;
}

std::span<const SizeDistribution> fittedDistributions(SeedShape shape) {
  switch (shape) {
    case SeedShape::HorseTooth: return kHorseToothFits;
    case SeedShape::Prism: return kPrismFits;
    case SeedShape::Spheroid: return kSpheroidFits;
  }
  return {};
}

SeedSizes sampleSizes(SeedShape shape, Rng& rng) {
  SeedSizes s = tableOneSizes(shape);
  const auto fits = fittedDistributions(shape);
  const double f0 = drawFactor(fits[0], rng);
  const double f1 = drawFactor(fits[1], rng);
  switch (shape) {
    case SeedShape::HorseTooth:  // f0: W2, f1: T
    case SeedShape::Prism:       // f0: W2, f1: T2
      s.w1 *= f0;
      s.w2 *= f0;
      s.t1 *= f1;
      s.t2 *= f1;
      break;
    case SeedShape::Spheroid:    // f0: D1, f1: D2
      s.d1 *= f0;
      s.d2 *= f1;
      break;
  }
  return s;
}

void validateClumpResolution(const ClumpResolution& res) {
  if (!(res.row_spacing >= kMinRowSpacing && res.row_spacing <= kMaxRowSpacing)) {
    std::ostringstream os;
    os << "clump row spacing " << res.row_spacing << " (centre spacing / sphere diameter): expected a number in ["
       << kMinRowSpacing << ", " << kMaxRowSpacing << "]";
    throw InputError(os.str());
  }
  if (res.extra_rows < 0 || res.extra_rows > kMaxExtraRows) {
    throw InputError("clump extra rows " + std::to_string(res.extra_rows) + ": expected an integer in [0, " +
                     std::to_string(kMaxExtraRows) + "]");
  }
}

double rowValleyDepth(double row_spacing) {
  // Centres 2 s r apart: the valley floor is s r from each centre.
  return 1.0 - std::sqrt(1.0 - row_spacing * row_spacing);
}

ClumpTemplate buildSeed(SeedShape shape, const SeedSizes& sizes, std::string name, const ClumpResolution& res,
                        double rel_tol) {
  validate(shape, sizes);
  validateClumpResolution(res);
  std::vector<SphereSpec> spheres;
  switch (shape) {
    case SeedShape::HorseTooth: spheres = horseToothSpheres(sizes, res); break;
    case SeedShape::Prism: spheres = prismSpheres(sizes, res); break;
    case SeedShape::Spheroid: spheres = spheroidSpheres(sizes); break;
  }
  if (name.empty()) name = std::string(toString(shape));
  return ClumpTemplate::fromSpheres(std::move(name), std::move(spheres), rel_tol);
}

ShapeReport shapeReport(SeedShape shape, const SeedSizes& sizes, const ClumpTemplate& clump) {
  validate(shape, sizes);
  ShapeReport r;
  r.shape = shape;
  r.name = clump.name;
  r.sphere_count = static_cast<int>(clump.spheres.size());
  r.min_sphere_diameter = 2.0 * clump.minSphereRadius();
  r.max_sphere_diameter = 2.0 * clump.maxSphereRadius();
  r.volume = clump.volume;
  r.volume_error = clump.volume_error;
  r.inertia_error = clump.inertia_error;
  r.equivalent_diameter = 2.0 * clump.equivalentRadius();
  r.unit_inertia = clump.unit_inertia;

  std::array<std::pair<double, std::string_view>, 3> targets{};
  switch (shape) {
    case SeedShape::HorseTooth:
      r.envelope_volume = sizes.h * sizes.t2 * 0.5 * (sizes.w1 + sizes.w2);
      targets = {{{sizes.h, "H"}, {std::max(sizes.w1, sizes.w2), sizes.w2 >= sizes.w1 ? "W2" : "W1"},
                  {sizes.t2, "T"}}};
      break;
    case SeedShape::Prism: {
      // ∫0^1 (W2 + dW f)(T2 + dT f) df = W2 T2 + (W2 dT + T2 dW)/2 + dW dT/3.
      const double dW = sizes.w1 - sizes.w2, dT = sizes.t1 - sizes.t2;
      r.envelope_volume =
          sizes.h * (sizes.w2 * sizes.t2 + 0.5 * (sizes.w2 * dT + sizes.t2 * dW) + dW * dT / 3.0);
      targets = {{{sizes.h, "H"}, {std::max(sizes.w1, sizes.w2), sizes.w2 >= sizes.w1 ? "W2" : "W1"},
                  {std::max(sizes.t1, sizes.t2), sizes.t2 >= sizes.t1 ? "T2" : "T1"}}};
      break;
    }
    case SeedShape::Spheroid:
      r.envelope_volume = std::numbers::pi / 6.0 * sizes.d1 * sizes.d2 * sizes.d2;
      targets = {{{sizes.d1, "D1"}, {sizes.d2, "D2"}, {sizes.d2, "D2"}}};
      break;
  }

  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const SphereSpec& s : clump.spheres) {
      lo = std::min(lo, s.center[k] - s.radius);
      hi = std::max(hi, s.center[k] + s.radius);
    }
    r.extents[static_cast<std::size_t>(k)] = hi - lo;
  }
  // Match by rank: the k-th largest extent against the k-th largest target
  // (stable, so equal targets keep their listed order).
  std::array<int, 3> axis_rank{0, 1, 2};
  std::stable_sort(axis_rank.begin(), axis_rank.end(),
                   [&](int a, int b) { return r.extents[static_cast<std::size_t>(a)] > r.extents[static_cast<std::size_t>(b)]; });
  std::stable_sort(targets.begin(), targets.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t i = 0; i < 3; ++i) {
    const auto ax = static_cast<std::size_t>(axis_rank[i]);
    r.target_extents[ax] = targets[i].first;
    r.target_names[ax] = targets[i].second;
    r.extent_rel_error[ax] = (r.extents[ax] - targets[i].first) / targets[i].first;
    r.max_abs_extent_rel_error = std::max(r.max_abs_extent_rel_error, std::abs(r.extent_rel_error[ax]));
  }
  return r;
}

std::string formatShapeReport(const ShapeReport& r) {
  constexpr double mm = 1e3, mm3 = 1e9, mm5 = 1e15;
  char buf[256];
  std::string out;
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    out += buf;
  };
  out += std::string(toString(r.shape)) + " seed '" + r.name + "':";
  line(" %d spheres, diameters %.2f-%.2f mm\n", r.sphere_count, r.min_sphere_diameter * mm,
       r.max_sphere_diameter * mm);
  line("  volume %.2f mm^3 (integration error <= %.2g mm^3), envelope %.2f mm^3 (ratio %.3f)\n",
       r.volume * mm3, r.volume_error * mm3, r.envelope_volume * mm3, r.volume / r.envelope_volume);
  line("  volume-equivalent diameter %.3f mm\n", r.equivalent_diameter * mm);
  line("  principal moments per unit density %.1f, %.1f, %.1f mm^5 (error <= %.2g mm^5)\n",
       r.unit_inertia[0] * mm5, r.unit_inertia[1] * mm5, r.unit_inertia[2] * mm5, r.inertia_error * mm5);
  out += "  bounding box in the principal frame vs target:\n";
  for (std::size_t k = 0; k < 3; ++k) {
    double pct = 100.0 * r.extent_rel_error[k];
    if (std::abs(pct) < 0.005) pct = 0.0;  // no "-0.00 %" from rounding
    line("    body %c: %7.3f mm  vs %-2s %7.3f mm  (%+.2f %%)\n", static_cast<char>('x' + k),
         r.extents[k] * mm, std::string(r.target_names[k]).c_str(), r.target_extents[k] * mm, pct);
  }
  line("  max |extent deviation| %.2f %%\n", 100.0 * r.max_abs_extent_rel_error);
  return out;
}

}  // namespace seeddem::dem
