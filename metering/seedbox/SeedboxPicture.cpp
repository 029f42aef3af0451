#include "metering/seedbox/SeedboxPicture.hpp"

#include "metering/plot/PngWriter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace seeddem::metering::seedbox {

namespace {

using Rgb = std::array<std::uint8_t, 3>;

struct Canvas {
  int w = 0, h = 0;
  double px = 0.25e-3, d0 = 0.0, z1 = 0.0;  // left edge (d) and top edge (z) [m]
  std::vector<std::uint8_t> rgb;
  void put(int i, int j, const Rgb& c) {
    if (i < 0 || j < 0 || i >= w || j >= h) return;
    const size_t k = 3 * (static_cast<size_t>(j) * static_cast<size_t>(w) + static_cast<size_t>(i));
    rgb[k] = c[0], rgb[k + 1] = c[1], rgb[k + 2] = c[2];
  }
  int col(double d) const { return static_cast<int>(std::floor((d - d0) / px)); }
  int row(double z) const { return static_cast<int>(std::floor((z1 - z) / px)); }
  void line(double da, double za, double db, double zb, const Rgb& c, int thick = 1) {
    const int n = 1 + static_cast<int>(std::hypot(db - da, zb - za) / (0.5 * px));
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const int i = col(da + t * (db - da)), j = row(za + t * (zb - za));
      for (int a = -thick / 2; a <= thick / 2; ++a)
        for (int b = -thick / 2; b <= thick / 2; ++b) put(i + a, j + b, c);
    }
  }
  void disc(double d, double z, double r, const Rgb& c) {
    const int i0 = col(d - r), i1 = col(d + r), j0 = row(z + r), j1 = row(z - r);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double dc = d0 + (i + 0.5) * px - d, zc = z1 - (j + 0.5) * px - z;
        if (dc * dc + zc * zc <= r * r) put(i, j, c);
      }
  }
  /// 5x7 glyphs for the labels ('L', '1', '2'), `s` pixels per dot, top-left at (i, j).
  void text(const std::string& s, int i, int j, int scale, const Rgb& c) {
    auto rows = [](char ch) -> std::array<const char*, 7> {
      switch (ch) {
        case 'L': return {"10000", "10000", "10000", "10000", "10000", "10000", "11111"};
        case '1': return {"00100", "01100", "00100", "00100", "00100", "00100", "01110"};
        case '2': return {"01110", "10001", "00001", "00010", "00100", "01000", "11111"};
        default: return {"00000", "00000", "00000", "00000", "00000", "00000", "00000"};
      }
    };
    for (char ch : s) {
      const auto g = rows(ch);
      for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 5; ++x)
          if (g[static_cast<size_t>(y)][x] == '1')
            for (int a = 0; a < scale; ++a)
              for (int b = 0; b < scale; ++b) put(i + x * scale + a, j + y * scale + b, c);
      i += 6 * scale;
    }
  }
};

}  // namespace

void writeSeedboxPicture(const std::string& path, const Device& dev, const std::vector<dem::Vec3>& x,
                         const std::vector<double>& r, const std::vector<int>& shape, const SeedboxFeatures& f) {
  const double depth = dev.depth(), margin = 12e-3;
  const double tan_floor = std::tan(dev.floor_angle_deg * std::numbers::pi / 180.0);
  Canvas cv;
  cv.d0 = -margin;
  cv.z1 = dev.chamber.max.z() + margin;
  const double z0 = dev.floor_low_z - margin;
  cv.w = static_cast<int>(std::ceil((depth + 2 * margin) / cv.px));
  cv.h = static_cast<int>(std::ceil((cv.z1 - z0) / cv.px));
  cv.rgb.assign(3 * static_cast<size_t>(cv.w) * static_cast<size_t>(cv.h), 255);
  const Rgb colours[3] = {{230, 140, 30}, {40, 90, 200}, {40, 160, 70}};
  for (size_t k = 0; k < x.size(); ++k)
    cv.disc(dev.plate_face_y - x[k].y(), x[k].z(), r[k], colours[std::clamp(shape[k], 0, 2)]);
  const Rgb grey{90, 90, 90}, light{170, 170, 170}, red{210, 20, 20}, black{0, 0, 0};
  cv.line(0.0, dev.floor_low_z, 0.0, dev.chamber.max.z(), grey, 5);                  // plate face
  cv.line(depth, dev.floor_low_z + depth * tan_floor, depth, dev.chamber.max.z(), light, 3);  // cover
  cv.line(0.0, dev.floor_low_z, depth, dev.floor_low_z + depth * tan_floor, grey, 3);  // floor
  if (f.ok) {
    const double a = f.top_at_plate_m, b = f.slope;
    cv.line(0.0, a, depth, a + b * depth, red, 3);
    // L1 at the plate, L2 at the cover: bars from the floor's low edge.
    const double xl1 = -6e-3, xl2 = depth + 6e-3;
    cv.line(xl1, dev.floor_low_z, xl1, dev.floor_low_z + 1e-3 * f.L1_mm, black, 3);
    cv.line(xl2, dev.floor_low_z, xl2, dev.floor_low_z + 1e-3 * f.L2_mm, black, 3);
    for (double xl : {xl1, xl2}) cv.line(xl - 2e-3, dev.floor_low_z, xl + 2e-3, dev.floor_low_z, black, 3);
    cv.line(xl1 - 2e-3, a, xl1 + 2e-3, a, black, 3);
    cv.line(xl2 - 2e-3, a + b * depth, xl2 + 2e-3, a + b * depth, black, 3);
    cv.text("L1", cv.col(xl1) - 20, cv.row(dev.floor_low_z + 0.5e-3 * f.L1_mm), 3, black);
    cv.text("L2", cv.col(xl2) - 12, cv.row(dev.floor_low_z + 0.5e-3 * f.L2_mm) - 30, 3, black);
  }
  writePngRgb(path, cv.w, cv.h, cv.rgb);
}

}  // namespace seeddem::metering::seedbox
