#include "metering/seedbox/SeedboxFeatures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace seeddem::metering::seedbox {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<long>(m)));
}

}  // namespace

SeedboxFeatures measureSeedbox(const std::vector<dem::Vec3>& x, const std::vector<double>& r, const BoxFrame& f,
                               const FeatureSettings& s) {
  SeedboxFeatures out;
  const int n = std::max(1, static_cast<int>(std::ceil(f.depth / s.pixel)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> top(static_cast<size_t>(n), -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < x.size(); ++i) {
    const double d = f.plate_face_y - x[i].y(), rad = r[i];
    if (d < 0.0 || d > f.depth) continue;
    const int c0 = std::max(0, static_cast<int>(std::floor((d - rad) / s.pixel)));
    const int c1 = std::min(n - 1, static_cast<int>(std::floor((d + rad) / s.pixel)));
    for (int c = c0; c <= c1; ++c) {
      const double dc = (c + 0.5) * s.pixel - d;  // column centre relative to the disc
      if (std::abs(dc) > rad) continue;
      top[static_cast<size_t>(c)] = std::max(top[static_cast<size_t>(c)], x[i].z() + std::sqrt(rad * rad - dc * dc));
    }
  }
  out.columns = n;
  out.d_mm.resize(static_cast<size_t>(n));
  out.top_mm.resize(static_cast<size_t>(n));
  out.fitted.assign(static_cast<size_t>(n), 0);
  std::vector<int> cand;
  for (int c = 0; c < n; ++c) {
    const double d = (c + 0.5) * s.pixel;
    out.d_mm[static_cast<size_t>(c)] = d * 1e3;
    const bool empty = !std::isfinite(top[static_cast<size_t>(c)]);
    out.top_mm[static_cast<size_t>(c)] = empty ? nan : (top[static_cast<size_t>(c)] - f.floor_low_z) * 1e3;
    if (!empty && d >= s.edge_margin && d <= f.depth - s.edge_margin) cand.push_back(c);
  }
  if (static_cast<int>(cand.size()) < s.min_columns) {
    out.error = "the side view has " + std::to_string(cand.size()) + " filled columns away from the walls (need " +
                std::to_string(s.min_columns) + "): no bed to measure";
    return out;
  }
  // Trimmed least squares of T(d) = a + b d.
  std::vector<int> keep = cand;
  double a = 0.0, b = 0.0;
  for (int it = 0; it <= s.trim_iterations; ++it) {
    double sd = 0, st = 0, sdd = 0, sdt = 0;
    for (int c : keep) {
      const double d = (c + 0.5) * s.pixel, t = top[static_cast<size_t>(c)];
      sd += d, st += t, sdd += d * d, sdt += d * t;
    }
    const double m = static_cast<double>(keep.size());
    const double den = m * sdd - sd * sd;
    b = den > 0.0 ? (m * sdt - sd * st) / den : 0.0;
    a = (st - b * sd) / m;
    if (it == s.trim_iterations) break;
    std::vector<double> res;
    for (int c : cand) res.push_back(top[static_cast<size_t>(c)] - (a + b * (c + 0.5) * s.pixel));
    std::vector<double> absdev;
    const double med = median(res);
    for (double v : res) absdev.push_back(std::abs(v - med));
    const double scale = std::max(s.min_scale, 1.4826 * median(absdev));
    std::vector<int> next;
    for (size_t k = 0; k < cand.size(); ++k)
      if (std::abs(res[k]) <= s.trim_k * scale) next.push_back(cand[k]);
    if (static_cast<int>(next.size()) < s.min_columns) break;
    keep = std::move(next);
  }
  double ss = 0.0;
  for (int c : keep) {
    const double e = top[static_cast<size_t>(c)] - (a + b * (c + 0.5) * s.pixel);
    ss += e * e;
    out.fitted[static_cast<size_t>(c)] = 1;
  }
  out.columns_fitted = static_cast<int>(keep.size());
  out.L2_extrapolated = (keep.back() + 0.5) * s.pixel < 0.9 * f.depth;  // keep is in column order
  out.surface_rms_mm = std::sqrt(ss / static_cast<double>(keep.size())) * 1e3;
  out.slope = b;
  out.top_at_plate_m = a;
  out.L1_mm = (a - f.floor_low_z) * 1e3;
  out.L2_mm = (a + b * f.depth - f.floor_low_z) * 1e3;
  out.surface_angle_deg = -std::atan(b) * 180.0 / std::numbers::pi;
  out.ok = true;
  return out;
}

}  // namespace seeddem::metering::seedbox
