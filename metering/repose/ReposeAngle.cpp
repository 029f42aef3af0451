#include "metering/repose/ReposeAngle.hpp"

#include "dem/Types.hpp"
#include "metering/plot/PngWriter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>

namespace seeddem::metering {
namespace {

using dem::InputError;

constexpr double kDeg = 180.0 / std::numbers::pi;

/// Raster size guard: filled flags (1 B) plus labels (4 B) per pixel.
constexpr double kMaxPixels = 6.0e7;

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(3);
  s << metres * 1e3 << " mm";
  return s.str();
}

Eigen::Vector2d viewU(double azimuth_deg) {
  // e_u = d x z with d = (cos t, sin t, 0): (sin t, -cos t).
  const double t = azimuth_deg / kDeg;
  return {std::sin(t), -std::cos(t)};
}

/// Connected-component labelling (8-connectivity) of the components that
/// touch the floor row; returns the label image (0 = not on a floor
/// component) and the label of the largest one (0 if none).
struct Components {
  std::vector<std::int32_t> label;
  std::int32_t main = 0;
};

Components floorComponents(const Silhouette& s) {
  Components out;
  out.label.assign(s.filled.size(), 0);
  std::vector<std::int32_t> stack;
  std::int32_t next = 0;
  long best_size = 0;
  for (int c0 = 0; c0 < s.width; ++c0) {
    if (!s.at(c0, 0) || out.label[c0] != 0) continue;
    const std::int32_t id = ++next;
    long size = 0;
    out.label[c0] = id;
    stack.push_back(c0);
    while (!stack.empty()) {
      const std::int32_t p = stack.back();
      stack.pop_back();
      ++size;
      const int r = p / s.width, c = p % s.width;
      for (int dr = -1; dr <= 1; ++dr) {
        const int rr = r + dr;
        if (rr < 0 || rr >= s.height) continue;
        for (int dc = -1; dc <= 1; ++dc) {
          const int cc = c + dc;
          if (cc < 0 || cc >= s.width) continue;
          const std::int32_t q = rr * s.width + cc;
          if (s.filled[q] && out.label[q] == 0) {
            out.label[q] = id;
            stack.push_back(q);
          }
        }
      }
    }
    if (size > best_size) {
      best_size = size;
      out.main = id;
    }
  }
  return out;
}

struct LineFit {
  double slope = 0, intercept = 0, r2 = 0;
};

/// Ordinary least squares h = intercept + slope * u (centred sums for
/// round-off); r2 = 1 - SS_res / SS_tot.
LineFit fitLine(const std::vector<double>& u, const std::vector<double>& h) {
  const double n = static_cast<double>(u.size());
  double mu = 0, mh = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    mu += u[i];
    mh += h[i];
  }
  mu /= n;
  mh /= n;
  double suu = 0, suh = 0, shh = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    suu += (u[i] - mu) * (u[i] - mu);
    suh += (u[i] - mu) * (h[i] - mh);
    shh += (h[i] - mh) * (h[i] - mh);
  }
  LineFit f;
  f.slope = suu > 0 ? suh / suu : 0;
  f.intercept = mh - f.slope * mu;
  const double ss_res = shh - f.slope * suh;
  f.r2 = shh > 0 ? 1.0 - ss_res / shh : 0;
  return f;
}

// --- picture ----------------------------------------------------------------

using Rgb = std::array<std::uint8_t, 3>;
constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kPile{70, 70, 70};           // main silhouette
constexpr Rgb kSpeck{190, 190, 190};       // filled but not part of the main silhouette
constexpr Rgb kBoundary{0, 90, 255};       // boundary outside the band
constexpr Rgb kBoundaryFit{230, 0, 0};     // boundary points used in the fit
constexpr Rgb kLine{0, 180, 0};            // fitted lines
constexpr Rgb kBand{255, 150, 0};          // band limits
constexpr Rgb kAxis{200, 0, 200};          // pile axis

/// RGB canvas in raster coordinates (column c, row r from the floor up).
struct Canvas {
  int width, height;
  std::vector<std::uint8_t> rgb;
  Canvas(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3, 255) {}
  void set(int c, int r, const Rgb& col) {
    if (c < 0 || c >= width || r < 0 || r >= height) return;
    const std::size_t i = (static_cast<std::size_t>(height - 1 - r) * width + c) * 3;  // PNG rows top down
    rgb[i] = col[0];
    rgb[i + 1] = col[1];
    rgb[i + 2] = col[2];
  }
  void dot(int c, int r, const Rgb& col, int half) {
    for (int dr = -half; dr <= half; ++dr)
      for (int dc = -half; dc <= half; ++dc) set(c + dc, r + dr, col);
  }
  void segment(double c0, double r0, double c1, double r1, const Rgb& col, int half) {
    const int n = static_cast<int>(std::ceil(std::max(std::abs(c1 - c0), std::abs(r1 - r0)))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      dot(static_cast<int>(std::lround(c0 + t * (c1 - c0))), static_cast<int>(std::lround(r0 + t * (r1 - r0))), col,
          half);
    }
  }
};

}  // namespace

Silhouette renderSilhouette(std::span<const Eigen::Vector3d> centers, std::span<const double> radii,
                            double azimuth_deg, const Eigen::Vector2d& axis, double floor_z, double pixel) {
  const Eigen::Vector2d eu = viewU(azimuth_deg);
  const std::size_t n = centers.size();
  std::vector<double> uc(n), hc(n);
  double umin = std::numeric_limits<double>::infinity(), umax = -umin, hmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    uc[i] = eu.dot(centers[i].head<2>() - axis);
    hc[i] = centers[i].z() - floor_z;
    if (hc[i] + radii[i] <= 0) continue;  // entirely below the floor
    umin = std::min(umin, uc[i] - radii[i]);
    umax = std::max(umax, uc[i] + radii[i]);
    hmax = std::max(hmax, hc[i] + radii[i]);
  }
  Silhouette s;
  s.pixel = pixel;
  if (!(umax > umin)) return s;  // nothing above the floor
  // One empty column of margin on each side and one empty row on top, so
  // every filled region is enclosed by background in the picture.
  s.first_column = static_cast<long>(std::floor(umin / pixel)) - 1;
  const long last_column = static_cast<long>(std::ceil(umax / pixel)) + 1;
  const double cols = static_cast<double>(last_column - s.first_column);
  const double rows = std::ceil(hmax / pixel) + 1;
  if (cols * rows > kMaxPixels) {
    std::ostringstream m;
    m << "repose angle: the silhouette raster would be " << cols << " x " << rows << " pixels at pixel size "
      << mm(pixel) << " (the spheres span " << mm(umax - umin) << " horizontally, " << mm(hmax)
      << " above the floor); use a larger pixel or remove spheres far from the pile";
    throw InputError(m.str());
  }
  s.width = static_cast<int>(cols);
  s.height = static_cast<int>(rows);
  s.filled.assign(static_cast<std::size_t>(s.width) * s.height, 0);

  // Exact rasterisation: pixel (c, r) is filled iff its centre
  // (uk, hr) = ((first_column + c + 0.5) p, (r + 0.5) p) satisfies
  // (uk - uc)^2 + (hr - hc)^2 <= rad^2. Per row the span of columns is solved
  // in closed form and then corrected by one-pixel steps against that same
  // predicate, so round-off in the square root cannot add or drop a pixel.
  const double u0 = static_cast<double>(s.first_column);
  for (std::size_t i = 0; i < n; ++i) {
    const double rad = radii[i], rad2 = rad * rad;
    if (hc[i] + rad <= 0) continue;
    const int r_lo = std::max(0, static_cast<int>(std::ceil((hc[i] - rad) / pixel - 0.5)));
    const int r_hi = std::min(s.height - 1, static_cast<int>(std::floor((hc[i] + rad) / pixel - 0.5)));
    for (int r = r_lo; r <= r_hi; ++r) {
      const double dh = (r + 0.5) * pixel - hc[i];
      const double w2 = rad2 - dh * dh;
      if (w2 < 0) continue;
      const double w = std::sqrt(w2);
      auto inside = [&](long c) {
        const double du = (u0 + static_cast<double>(c) + 0.5) * pixel - uc[i];
        return du * du + dh * dh <= rad2;
      };
      long c_lo = static_cast<long>(std::ceil((uc[i] - w) / pixel - 0.5 - u0));
      long c_hi = static_cast<long>(std::floor((uc[i] + w) / pixel - 0.5 - u0));
      while (c_lo <= c_hi && !inside(c_lo)) ++c_lo;
      while (inside(c_lo - 1)) --c_lo;
      while (c_hi >= c_lo && !inside(c_hi)) --c_hi;
      while (inside(c_hi + 1)) ++c_hi;
      c_lo = std::max(c_lo, 0L);
      c_hi = std::min(c_hi, static_cast<long>(s.width - 1));
      if (c_lo > c_hi) continue;
      unsigned char* row = s.filled.data() + static_cast<std::size_t>(r) * s.width;
      std::fill(row + c_lo, row + c_hi + 1, static_cast<unsigned char>(1));
    }
  }
  return s;
}

namespace {

/// The two sides' line fits of one view from its boundary rows (the part of
/// the measurement that re-measuring repeats). `in_band` marks the fitted columns.
std::array<ReposeSide, 2> fitSides(const std::vector<int>& top, long first_column, double p, double H, double az,
                                 const ReposeAngleOptions& opt, std::array<std::vector<char>, 2>& in_band) {
  const double h_lo = opt.band_low * H, h_hi = opt.band_high * H;
  const double column_u0 = static_cast<double>(first_column) + 0.5;
  const int width = static_cast<int>(top.size());
  std::array<ReposeSide, 2> sides;
  for (int si = 0; si < 2; ++si) {
    const int side = si == 0 ? -1 : 1;
    std::vector<double> u, h;
    in_band[si].assign(width, 0);
    int outer = -1;  // outermost column of the main silhouette on this side
    for (int c = 0; c < width; ++c) {
      const double uk = (column_u0 + c) * p;
      if (top[c] < 0 || side * uk <= 0) continue;
      if (outer < 0 || side * (c - outer) > 0) outer = c;
      const double hk = (top[c] + 1) * p;
      if (hk >= h_lo && hk <= h_hi) {
        u.push_back(uk);
        h.push_back(hk);
        in_band[si][c] = 1;
      }
    }
    ReposeSide& rs = sides[si];
    rs.azimuth_deg = az;
    rs.side = side;
    rs.points = static_cast<int>(u.size());
    if (rs.points < opt.min_points) {
      std::ostringstream m;
      m << "repose angle: view " << az << " deg, " << (side < 0 ? "left" : "right") << " side has only "
        << rs.points << " boundary columns between " << mm(h_lo) << " and " << mm(h_hi)
        << " (band " << opt.band_low << "-" << opt.band_high << " of the pile height " << mm(H) << "), "
        << opt.min_points << " are needed: the pile is too small or too flat for pixel size " << mm(p)
        << " (or the axis is off the pile)";
      throw InputError(m.str());
    }
    const LineFit f = fitLine(u, h);
    rs.slope = f.slope;
    rs.intercept = f.intercept;
    rs.r2 = f.r2;
    rs.angle_deg = std::atan(-side * f.slope) * kDeg;
    // Toe: outer pixel edge of the outermost main-silhouette column.
    rs.toe_distance = outer < 0 ? 0 : side * (column_u0 + outer + 0.5 * side) * p;
    rs.line_toe_distance = f.slope != 0 ? side * (-f.intercept / f.slope) : std::numeric_limits<double>::infinity();
  }
  return sides;
}

/// Mean and sd of the side angles, mean toe distances.
void sideStatistics(ReposeAngleResult& res) {
  const double n = static_cast<double>(res.sides.size());
  double sum = 0, toe = 0, line_toe = 0;
  for (const ReposeSide& s : res.sides) {
    sum += s.angle_deg;
    toe += s.toe_distance;
    line_toe += s.line_toe_distance;
  }
  res.angle_deg = sum / n;
  double ss = 0;
  for (const ReposeSide& s : res.sides) ss += (s.angle_deg - res.angle_deg) * (s.angle_deg - res.angle_deg);
  res.angle_sd_deg = std::sqrt(ss / (n - 1));  // n = 2 * azimuths >= 2
  res.base_radius = toe / n;
  res.base_radius_line = line_toe / n;
}

/// The pile must stand min_height_diameters largest diameters high.
void checkPileHeight(double H, double r_max, double az, const ReposeAngleOptions& opt) {
  if (H >= opt.min_height_diameters * 2 * r_max) return;
  std::ostringstream m;
  m << "repose angle: the pile is only " << mm(H) << " high (view " << az << " deg), " << H / (2 * r_max)
    << " largest-sphere diameters (" << mm(2 * r_max) << "); at least " << opt.min_height_diameters
    << " are needed to fit a slope. The repose test probably collapsed into a single layer "
       "(a lift that is too fast, or too little rolling friction).";
  throw InputError(m.str());
}

void checkBand(const ReposeAngleOptions& opt) {
  if (!(opt.band_low >= 0 && opt.band_low < opt.band_high && opt.band_high <= 1))
    throw InputError("repose angle: need 0 <= band_low < band_high <= 1");
  if (opt.min_points < 3) throw InputError("repose angle: min_points must be >= 3");
  if (!std::isfinite(opt.min_height_diameters) || opt.min_height_diameters < 0)
    throw InputError("repose angle: min_height_diameters must be >= 0");
}

}  // namespace

ReposeAngleResult remeasureReposeAngle(const std::vector<ViewProfile>& profiles, double pixel, double largest_radius,
                                       const ReposeAngleOptions& opt) {
  checkBand(opt);
  if (profiles.empty()) throw InputError("repose angle: no stored views to re-measure");
  if (!(pixel > 0.0) || !(largest_radius > 0.0)) throw InputError("repose angle: stored pixel and radius must be > 0");
  ReposeAngleResult res;
  res.pixel = pixel;
  res.largest_radius = largest_radius;
  for (const ViewProfile& v : profiles) {
    const int top_max = v.top.empty() ? -1 : *std::max_element(v.top.begin(), v.top.end());
    if (top_max < 0) throw InputError("repose angle: a stored view has no silhouette");
    const double H = (top_max + 1) * pixel;
    checkPileHeight(H, largest_radius, v.azimuth_deg, opt);
    std::array<std::vector<char>, 2> in_band;
    for (const ReposeSide& rs : fitSides(v.top, v.first_column, pixel, H, v.azimuth_deg, opt, in_band))
      res.sides.push_back(rs);
    ReposeView view;
    view.azimuth_deg = v.azimuth_deg;
    view.width = static_cast<int>(v.top.size());
    view.pile_height = H;
    res.views.push_back(view);
    res.pile_height = std::max(res.pile_height, H);
  }
  res.profiles = profiles;
  sideStatistics(res);
  return res;
}

ReposeAngleResult measureReposeAngle(std::span<const Eigen::Vector3d> centers, std::span<const double> radii,
                                     const ReposeAngleOptions& opt) {
  // --- validation ------------------------------------------------------------
  if (centers.empty()) throw InputError("repose angle: no spheres given");
  if (centers.size() != radii.size()) {
    std::ostringstream m;
    m << "repose angle: " << centers.size() << " centres but " << radii.size() << " radii";
    throw InputError(m.str());
  }
  double r_max = 0;
  for (std::size_t i = 0; i < centers.size(); ++i) {
    if (!centers[i].allFinite() || !std::isfinite(radii[i]) || !(radii[i] > 0)) {
      std::ostringstream m;
      m << "repose angle: sphere " << i << " has a non-finite centre or a non-positive/non-finite radius";
      throw InputError(m.str());
    }
    r_max = std::max(r_max, radii[i]);
  }
  if (opt.azimuths < 1) throw InputError("repose angle: azimuths must be >= 1");
  if (!std::isfinite(opt.pixel) || !(opt.pixel > 0)) throw InputError("repose angle: pixel size must be > 0");
  if (!(opt.band_low >= 0 && opt.band_low < opt.band_high && opt.band_high <= 1))
    throw InputError("repose angle: need 0 <= band_low < band_high <= 1");
  if (!std::isfinite(opt.floor_z)) throw InputError("repose angle: floor_z must be finite");
  if (opt.axis && !opt.axis->allFinite()) throw InputError("repose angle: axis must be finite");
  if (opt.min_points < 3) throw InputError("repose angle: min_points must be >= 3");
  if (!std::isfinite(opt.min_height_diameters) || opt.min_height_diameters < 0)
    throw InputError("repose angle: min_height_diameters must be >= 0");

  ReposeAngleResult res;

  // --- axis ------------------------------------------------------------------
  if (opt.axis) {
    res.axis = *opt.axis;
  } else {
    // Centroid of the spheres whose lowest point is within one largest
    // diameter (2 r_max) of the floor: the pile's footprint.
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    long count = 0;
    for (std::size_t i = 0; i < centers.size(); ++i) {
      const double bottom = centers[i].z() - radii[i] - opt.floor_z;
      if (bottom <= 2 * r_max && centers[i].z() + radii[i] > opt.floor_z) {
        sum += centers[i].head<2>();
        ++count;
      }
    }
    if (count == 0)
      throw InputError("repose angle: no sphere lies within one diameter of the floor at z = " + mm(opt.floor_z) +
                       "; is floor_z right?");
    res.axis = sum / static_cast<double>(count);
  }

  // --- views -----------------------------------------------------------------
  const double p = opt.pixel;
  if (!opt.png_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.png_dir, ec);
    if (ec) throw InputError("repose angle: cannot create PNG directory '" + opt.png_dir + "': " + ec.message());
  }

  for (int k = 0; k < opt.azimuths; ++k) {
    const double az = 180.0 * k / opt.azimuths;
    const Silhouette s = renderSilhouette(centers, radii, az, res.axis, opt.floor_z, p);
    const Components comp = s.width > 0 ? floorComponents(s) : Components{};
    if (comp.main == 0)
      throw InputError("repose angle: no silhouette touches the floor at z = " + mm(opt.floor_z) +
                       "; is floor_z right?");

    // Upper boundary: per column the highest pixel of the main (largest
    // floor-touching) component; its height is the top edge of that pixel,
    // h = (row + 1) p, the midpoint between the last filled and the first
    // empty pixel centre.
    std::vector<int> top(s.width, -1);
    int top_max = -1;
    for (int c = 0; c < s.width; ++c) {
      for (int r = s.height - 1; r >= 0; --r) {
        if (comp.label[static_cast<std::size_t>(r) * s.width + c] == comp.main) {
          top[c] = r;
          break;
        }
      }
      top_max = std::max(top_max, top[c]);
    }
    ReposeView view;
    view.azimuth_deg = az;
    view.width = s.width;
    view.height = s.height;
    view.pile_height = (top_max + 1) * p;
    const double H = view.pile_height;
    checkPileHeight(H, r_max, az, opt);
    const double h_lo = opt.band_low * H, h_hi = opt.band_high * H;
    const double column_u0 = static_cast<double>(s.first_column) + 0.5;
    std::array<std::vector<char>, 2> in_band;
    const std::array<ReposeSide, 2> sides = fitSides(top, s.first_column, p, H, az, opt, in_band);
    for (const ReposeSide& rs : sides) res.sides.push_back(rs);

    if (!opt.png_dir.empty()) {
      Canvas cv(s.width, s.height);
      for (int r = 0; r < s.height; ++r)
        for (int c = 0; c < s.width; ++c) {
          const std::size_t i = static_cast<std::size_t>(r) * s.width + c;
          if (s.filled[i]) cv.set(c, r, comp.label[i] == comp.main ? kPile : kSpeck);
        }
      // Band limits (dashed, orange) and the axis (dashed, magenta).
      const int rb_lo = static_cast<int>(std::lround(h_lo / p - 0.5)), rb_hi = static_cast<int>(std::lround(h_hi / p - 0.5));
      for (int c = 0; c < s.width; ++c)
        if (c % 10 < 6) {
          cv.set(c, rb_lo, kBand);
          cv.set(c, rb_hi, kBand);
        }
      const int c_axis = static_cast<int>(-s.first_column);  // column whose left edge is u = 0
      for (int r = 0; r < s.height; ++r)
        if (r % 10 < 6) cv.set(c_axis, r, kAxis);
      // Boundary three pixels wide (red where fitted, blue elsewhere), then
      // the fitted lines one pixel wide on top, from the floor to the axis.
      for (int c = 0; c < s.width; ++c) {
        if (top[c] < 0) continue;
        const bool used = in_band[0][c] || in_band[1][c];
        cv.dot(c, top[c], used ? kBoundaryFit : kBoundary, 1);
      }
      for (const ReposeSide& rs : sides) {
        const double u_floor = rs.slope != 0 ? -rs.intercept / rs.slope : rs.side * 1e9;
        const double u_a = std::clamp(u_floor, (s.first_column) * p, (s.first_column + s.width) * p);
        auto col = [&](double u) { return u / p - column_u0; };
        auto row = [&](double u) { return (rs.intercept + rs.slope * u) / p - 0.5; };
        cv.segment(col(u_a), row(u_a), col(0), row(0), kLine, 0);
      }
      char name[64];
      std::snprintf(name, sizeof name, "_az%05.1f.png", az);
      view.png = (std::filesystem::path(opt.png_dir) / (opt.png_prefix + name)).string();
      writePngRgb(view.png, cv.width, cv.height, cv.rgb);
      res.png_files.push_back(view.png);
    }
    res.views.push_back(view);
    res.profiles.push_back({az, s.first_column, top});
    res.pile_height = std::max(res.pile_height, H);
  }

  // --- statistics over all sides -------------------------------------------
  sideStatistics(res);
  res.pixel = p;
  res.largest_radius = r_max;
  return res;
}

}  // namespace seeddem::metering
