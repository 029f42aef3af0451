// Tests for metering::measureReposeAngle: exact rasterisation, recovery of
// the known angle of synthetic sphere cones (30 deg, 20 deg, and a pile with
// 20 deg on one half and 30 deg on the other), insensitivity to the number
// of azimuths and the pixel size, the speck rule, the error paths and the
// PNG pictures. The numbers quoted in docs/repose_angle.md come from here:
// each test prints its measured values on stdout as "[repose] ..." lines.
#include "metering/repose/ReposeAngle.hpp"
#include "metering/repose/ReposeTest.hpp"

#include "dem/Random.hpp"
#include "dem/Types.hpp"
#include "metering/plot/PngWriter.hpp"

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace seeddem::metering {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

struct Pile {
  std::vector<Vector3d> c;
  std::vector<double> r;
  void add(const Vector3d& x, double rad) {
    c.push_back(x);
    r.push_back(rad);
  }
};

/// A right circular cone pile of apex height `H` [m] above the floor z = 0,
/// axis at `axis`, built from spheres of radius `rad` [m]:
///  - a surface layer of spheres tangent to the cone surface from inside
///    (centre = surface point - rad * outward normal), at random positions
///    uniform by area, about one per (0.8 rad)^2 of surface: the silhouette
///    of the pile then touches the cone's triangular outline, i.e. the
///    surface a camera would see;
///  - the interior filled with a jittered cubic lattice (spacing 2 rad,
///    jitter +-0.25 rad) of spheres lying wholly inside the cone;
///  - one sphere inscribed in the apex.
/// `angle_of(phi)` gives the cone angle [rad] for the azimuth phi of a
/// point (x = rho cos phi, y = rho sin phi), so two half-cones of different
/// angle share the apex. Spheres below the floor are dropped.
/// Variant `bumpy`: the surface spheres get random radii in [rad/2, 2 rad]
/// and sit with their tops on the cone surface (centre = surface point -
/// radius * z), so the silhouette is bumpy and pokes out of the cone by up
/// to radius (1/cos a - 1), as a pile of unequal seeds would.
Pile makeCone(double H, double rad, const std::function<double(double)>& angle_of, std::uint64_t seed,
              Vector2d axis = Vector2d::Zero(), bool bumpy = false) {
  Pile p;
  dem::Rng rng(seed);
  auto inside_cone = [&](double x, double y, double z) {
    const double rho = std::hypot(x, y), a = angle_of(std::atan2(y, x));
    const double R = H / std::tan(a);
    // perpendicular distance from (rho, z) into the cone below its surface
    return z >= rad && ((R - rho) * std::tan(a) - z) * std::cos(a) >= rad;
  };
  // Surface layer. Sample per azimuth bin so each half gets its own area.
  const double spacing = 0.8 * rad;
  const int bins = 720;
  for (int b = 0; b < bins; ++b) {
    const double phi0 = 2 * kPi * b / bins, dphi = 2 * kPi / bins;
    const double a = angle_of(phi0 + 0.5 * dphi);
    const double R = H / std::tan(a), L = R / std::cos(a);
    const double area = 0.5 * dphi * R * L;  // lateral area of the wedge
    const int n = static_cast<int>(std::lround(area / (spacing * spacing)));
    for (int i = 0; i < n; ++i) {
      const double phi = phi0 + dphi * rng.uniform();
      const double rho_s = R * std::sqrt(rng.uniform());  // uniform by area
      const double rs = bumpy ? rng.uniform(0.5 * rad, 2 * rad) : rad;
      const double rho_c = bumpy ? rho_s : rho_s - rs * std::sin(a);
      const double z_c = (R - rho_s) * std::tan(a) - (bumpy ? rs : rs * std::cos(a));
      if (rho_c < 0 || z_c < rs) continue;
      p.add({axis.x() + rho_c * std::cos(phi), axis.y() + rho_c * std::sin(phi), z_c}, rs);
    }
  }
  // Interior lattice.
  const double Rmax = H / std::tan(std::min(angle_of(0.0), angle_of(kPi)));
  const double d = 2 * rad;
  for (double z = rad; z < H; z += d)
    for (double x = -Rmax; x <= Rmax; x += d)
      for (double y = -Rmax; y <= Rmax; y += d) {
        const double xj = x + 0.25 * rad * rng.uniform(-1, 1), yj = y + 0.25 * rad * rng.uniform(-1, 1);
        const double zj = z + 0.25 * rad * rng.uniform(0, 1);
        if (inside_cone(xj, yj, zj)) p.add({axis.x() + xj, axis.y() + yj, zj}, rad);
      }
  // Apex: the inscribed sphere on the axis (the smaller angle sets it).
  // Its centre is rad / cos(a) below the apex (half apex angle 90 deg - a);
  // the steeper half, the narrower one near the apex, sets it.
  const double a_max = std::max(angle_of(0.0), angle_of(kPi));
  p.add({axis.x(), axis.y(), H - rad / std::cos(a_max)}, rad);
  return p;
}

std::function<double(double)> constantAngle(double deg) {
  return [deg](double) { return deg * kDeg; };
}

/// Expected silhouette top of makeCone: the apex sphere's top.
double apexTop(double H, double rad, double deg) { return H - rad / std::cos(deg * kDeg) + rad; }

/// Expected silhouette toe of makeCone: the outer edge of a sphere resting
/// on the floor and tangent to the cone (centre line of the tangent spheres
/// z = (R - rho) tan a - rad / cos a, at z = rad).
double toeOf(double H, double rad, double deg) {
  const double a = deg * kDeg;
  return H / std::tan(a) - rad * (1 + 1 / std::cos(a)) / std::tan(a) + rad;
}

ReposeAngleResult measure(const Pile& p, ReposeAngleOptions o = {}) { return measureReposeAngle(p.c, p.r, o); }

/// Options with the axis given (at the origin unless said otherwise).
ReposeAngleOptions atAxis(int azimuths = 8, double pixel = 0.25e-3, Vector2d axis = Vector2d::Zero()) {
  ReposeAngleOptions o;
  o.azimuths = azimuths;
  o.pixel = pixel;
  o.axis = axis;
  return o;
}

void print(const char* what, const ReposeAngleResult& r) {
  double lo = 1e9, hi = -1e9, r2min = 1;
  for (const ReposeSide& s : r.sides) {
    lo = std::min(lo, s.angle_deg);
    hi = std::max(hi, s.angle_deg);
    r2min = std::min(r2min, s.r2);
  }
  std::printf("[repose] %-34s angle %.3f +- %.3f deg (sides %.3f..%.3f, min R2 %.5f), H %.3f mm, base %.3f mm "
              "(line %.3f mm)\n",
              what, r.angle_deg, r.angle_sd_deg, lo, hi, r2min, r.pile_height * 1e3, r.base_radius * 1e3,
              r.base_radius_line * 1e3);
}

// ---------------------------------------------------------------------------

TEST(ReposeAngle, RasterisationMatchesPixelCentreInDiskExactly) {
  // Two spheres at awkward positions, one partly below the floor, and one
  // whose disk passes exactly through pixel centres (integer multiples).
  const double p = 0.25e-3;
  std::vector<Vector3d> c = {{0.00123, 0.0, 0.00217}, {-0.0031, 0.0, 0.0004}, {0.002, 0.0, 0.002 + 0.5 * p}};
  std::vector<double> r = {0.00111, 0.0009, 4 * p};
  for (double az : {0.0, 37.0}) {
    const Vector2d axis(0.0002, -0.0001);
    const Silhouette s = renderSilhouette(c, r, az, axis, 0.0, p);
    ASSERT_GT(s.width, 0);
    const Vector2d eu(std::sin(az * kDeg), -std::cos(az * kDeg));
    long filled = 0, expected = 0;
    for (int row = 0; row < s.height; ++row)
      for (int col = 0; col < s.width; ++col) {
        const double u = (static_cast<double>(s.first_column) + col + 0.5) * p, h = (row + 0.5) * p;
        bool in = false;
        for (std::size_t i = 0; i < c.size(); ++i) {
          const double du = u - eu.dot(c[i].head<2>() - axis), dh = h - c[i].z();
          in = in || du * du + dh * dh <= r[i] * r[i];
        }
        ASSERT_EQ(s.at(col, row), in) << "az " << az << " col " << col << " row " << row;
        filled += s.at(col, row);
        expected += in;
      }
    EXPECT_EQ(filled, expected);
    EXPECT_GT(filled, 50);
    // The image encloses every disk with a margin of empty pixels.
    for (int row = 0; row < s.height; ++row) EXPECT_FALSE(s.at(0, row) || s.at(s.width - 1, row));
    for (int col = 0; col < s.width; ++col) EXPECT_FALSE(s.at(col, s.height - 1));
  }
}

TEST(ReposeAngle, RecoversThirtyDegreeCone) {
  const double H = 0.023, rad = 1e-3;  // R = 39.8 mm
  const Pile p = makeCone(H, rad, constantAngle(30), 1);
  const auto r = measure(p, atAxis());
  print("cone 30 deg (K 8, p 0.25 mm)", r);
  std::printf("[repose] cone 30 deg: %zu spheres\n", p.c.size());
  ASSERT_EQ(r.sides.size(), 16u);
  EXPECT_NEAR(r.angle_deg, 30.0, 0.5);
  for (const ReposeSide& s : r.sides) {
    EXPECT_NEAR(s.angle_deg, 30.0, 1.0) << "az " << s.azimuth_deg << " side " << s.side;
    EXPECT_GT(s.r2, 0.99);
    EXPECT_GT(s.points, 50);
  }
  EXPECT_LT(r.angle_sd_deg, 0.5);
  EXPECT_NEAR(r.pile_height, apexTop(H, rad, 30), 0.25e-3);
  // The fitted line meets the floor at the cone's base radius; the
  // silhouette ends at the last sphere resting on the floor.
  const double R = H / std::tan(30 * kDeg);
  EXPECT_NEAR(r.base_radius_line, R, 0.5e-3);
  EXPECT_LT(r.base_radius, toeOf(H, rad, 30) + 0.25e-3);
  EXPECT_GT(r.base_radius, toeOf(H, rad, 30) - 0.5e-3);
}

TEST(ReposeAngle, RecoversTwentyDegreeConeWithDefaultAxis) {
  const double H = 0.0146, rad = 1e-3;  // R = 40.1 mm
  const Vector2d axis(0.12, -0.05);
  const Pile p = makeCone(H, rad, constantAngle(20), 2, axis);
  const auto r = measure(p);  // axis from the floor spheres' centroid
  print("cone 20 deg (default axis)", r);
  EXPECT_NEAR((r.axis - axis).norm(), 0.0, 1e-3);
  EXPECT_NEAR(r.angle_deg, 20.0, 0.5);
  for (const ReposeSide& s : r.sides) {
    EXPECT_NEAR(s.angle_deg, 20.0, 1.0) << "az " << s.azimuth_deg << " side " << s.side;
    EXPECT_GT(s.r2, 0.98);
  }
  EXPECT_NEAR(r.pile_height, apexTop(H, rad, 20), 0.25e-3);
  EXPECT_NEAR(r.base_radius_line, H / std::tan(20 * kDeg), 0.8e-3);
  EXPECT_LT(r.base_radius, toeOf(H, rad, 20) + 0.25e-3);
  EXPECT_GT(r.base_radius, toeOf(H, rad, 20) - 0.5e-3);
}

TEST(ReposeAngle, RecoversAngleOfBumpyPolydisperseCones) {
  // Surface spheres of 0.5-2 mm radius with their tops on the cone.
  for (double deg : {20.0, 30.0}) {
    const double H = 0.040 * std::tan(deg * kDeg), rad = 1e-3;
    const Pile p = makeCone(H, rad, constantAngle(deg), 9, Vector2d::Zero(), /*bumpy=*/true);
    const auto r = measure(p, atAxis());
    char what[64];
    std::snprintf(what, sizeof what, "bumpy cone %.0f deg", deg);
    print(what, r);
    EXPECT_NEAR(r.angle_deg, deg, 0.5);
    EXPECT_NEAR(r.pile_height, H, 0.3e-3);
    for (const ReposeSide& s : r.sides) EXPECT_NEAR(s.angle_deg, deg, 1.5) << "az " << s.azimuth_deg;
  }
}

TEST(ReposeAngle, InsensitiveToAzimuthsAndPixelSize) {
  const double H = 0.023, rad = 1e-3;
  const Pile p = makeCone(H, rad, constantAngle(30), 3);
  std::vector<double> angles;
  for (int k : {4, 8, 16}) {
    const auto r = measure(p, atAxis(k));
    char what[64];
    std::snprintf(what, sizeof what, "cone 30 deg, K %d, p 0.25 mm", k);
    print(what, r);
    angles.push_back(r.angle_deg);
  }
  for (double px : {0.5e-3, 0.125e-3}) {
    const auto r = measure(p, atAxis(8, px));
    char what[64];
    std::snprintf(what, sizeof what, "cone 30 deg, K 8, p %.3f mm", px * 1e3);
    print(what, r);
    angles.push_back(r.angle_deg);
  }
  const auto [lo, hi] = std::minmax_element(angles.begin(), angles.end());
  std::printf("[repose] spread over K 4/8/16 and p 0.5/0.25/0.125 mm: %.3f deg\n", *hi - *lo);
  EXPECT_LE(*hi - *lo, 0.5);
  for (double a : angles) EXPECT_NEAR(a, 30.0, 0.5);
}

TEST(ReposeAngle, RecoversDifferentAnglesPerSide) {
  // x > 0: 30 deg half-cone; x < 0: 20 deg half-cone; same apex (H 20 mm).
  const double H = 0.020, rad = 1e-3;
  const Pile p = makeCone(H, rad, [](double phi) { return (std::cos(phi) > 0 ? 30.0 : 20.0) * kDeg; }, 4);
  const auto r = measure(p, atAxis(2));
  print("half-cones 20/30 deg (K 2)", r);
  ASSERT_EQ(r.sides.size(), 4u);
  // View 90 deg looks along +y; +u = (1, 0) = +x: left is the 20 deg half,
  // right the 30 deg half.
  const ReposeSide &left90 = r.sides[2], &right90 = r.sides[3];
  ASSERT_EQ(left90.azimuth_deg, 90.0);
  ASSERT_EQ(left90.side, -1);
  EXPECT_NEAR(left90.angle_deg, 20.0, 0.5);
  EXPECT_NEAR(right90.angle_deg, 30.0, 0.5);
  EXPECT_NEAR(right90.line_toe_distance, H / std::tan(30 * kDeg), 0.5e-3);
  EXPECT_NEAR(left90.line_toe_distance, H / std::tan(20 * kDeg), 0.8e-3);
  // View 0 looks along +x: the wider 20 deg half hides the 30 deg half on
  // both sides.
  EXPECT_NEAR(r.sides[0].angle_deg, 20.0, 0.5);
  EXPECT_NEAR(r.sides[1].angle_deg, 20.0, 0.5);
}

TEST(ReposeAngle, IgnoresSpecksNotConnectedToThePileOnTheFloor) {
  const double H = 0.023, rad = 1e-3;
  Pile p = makeCone(H, rad, constantAngle(30), 5);
  const auto clean = measure(p, atAxis(4));
  // A seed in the air above the apex and one that rolled far away on the floor.
  p.add({0.001, 0.0, H + 0.02}, 1.5e-3);
  p.add({0.08, 0.03, rad}, rad);
  const auto dirty = measure(p, atAxis(4));
  EXPECT_DOUBLE_EQ(dirty.angle_deg, clean.angle_deg);
  EXPECT_DOUBLE_EQ(dirty.pile_height, clean.pile_height);
  EXPECT_DOUBLE_EQ(dirty.base_radius, clean.base_radius);
  // ... and the picture grew to include them (they are drawn as specks).
  EXPECT_GT(dirty.views[0].height, clean.views[0].height);
}

TEST(ReposeAngle, FlatSingleLayerIsAClearInputError) {
  // One hexagonal layer of 1 mm spheres on the floor, 30 mm across.
  Pile p;
  const double rad = 1e-3;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      const double x = (i + 0.5 * (j & 1)) * 2 * rad, y = j * std::sqrt(3.0) * rad;
      if (std::hypot(x, y) < 0.03) p.add({x, y, rad}, rad);
    }
  try {
    measure(p);
    FAIL() << "a single layer must not give an angle";
  } catch (const dem::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("single layer"), std::string::npos) << msg;
    EXPECT_NE(msg.find("2 mm high"), std::string::npos) << msg;
  }
}

TEST(ReposeAngle, TooFewBoundaryColumnsIsAClearInputError) {
  // A column of four stacked spheres: high enough, but only a few columns
  // per side.
  Pile p;
  for (int k = 0; k < 4; ++k) p.add({0, 0, 1e-3 + 2e-3 * k}, 1e-3);
  try {
    measure(p);
    FAIL() << "a tower is not a pile";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("boundary columns"), std::string::npos) << e.what();
  }
}

TEST(ReposeAngle, RejectsBadInput) {
  const std::vector<Vector3d> c = {{0, 0, 1e-3}};
  const std::vector<double> r = {1e-3};
  EXPECT_THROW(measureReposeAngle({}, {}, {}), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, std::vector<double>{1e-3, 1e-3}, {}), dem::InputError);
  EXPECT_THROW(measureReposeAngle(std::vector<Vector3d>{{0, NAN, 1e-3}}, r, {}), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, std::vector<double>{0.0}, {}), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, std::vector<double>{INFINITY}, {}), dem::InputError);
  auto bad = [&](const std::function<void(ReposeAngleOptions&)>& change) {
    ReposeAngleOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.azimuths = 0; })), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.pixel = 0; })), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.pixel = NAN; })), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.band_low = 0.8, o.band_high = 0.2; })), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.axis = Vector2d(NAN, 0); })), dem::InputError);
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.min_points = 2; })), dem::InputError);
  // Floor far below every sphere: nothing touches it.
  EXPECT_THROW(measureReposeAngle(c, r, bad([](auto& o) { o.floor_z = -1.0; })), dem::InputError);
  // A raster that would not fit in memory.
  EXPECT_THROW(measureReposeAngle(std::vector<Vector3d>{{0, 0, 1e-3}, {50, 0, 1e-3}}, std::vector<double>{1e-3, 1e-3},
                                  atAxis(8, 1e-5)),
               dem::InputError);
}

TEST(ReposeAngle, WritesOnePngPerViewWithSilhouetteBoundaryAndLines) {
  const fs::path dir = fs::temp_directory_path() / ("seeddem_repose_png_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const double H = 0.023, rad = 1e-3;
  const Pile p = makeCone(H, rad, constantAngle(30), 6);
  ReposeAngleOptions o = atAxis(3);
  o.png_dir = (dir / "sub").string();
  const auto r = measure(p, o);
  ASSERT_EQ(r.png_files.size(), 3u);
  EXPECT_EQ(fs::path(r.png_files[1]).filename().string(), "repose_az060.0.png");
  for (std::size_t k = 0; k < r.views.size(); ++k) {
    const ReposeView& v = r.views[k];
    ASSERT_EQ(v.png, r.png_files[k]);
    ASSERT_TRUE(fs::exists(v.png));
    // Signature and IHDR, read byte by byte here (independent of libpng).
    std::ifstream in(v.png, std::ios::binary);
    unsigned char b[24];
    in.read(reinterpret_cast<char*>(b), 24);
    ASSERT_EQ(in.gcount(), 24);
    const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    EXPECT_TRUE(std::equal(sig, sig + 8, b));
    EXPECT_EQ(std::string(reinterpret_cast<char*>(b + 12), 4), "IHDR");
    const auto be32 = [&](int i) { return (b[i] << 24) | (b[i + 1] << 16) | (b[i + 2] << 8) | b[i + 3]; };
    EXPECT_EQ(be32(16), v.width);
    EXPECT_EQ(be32(20), v.height);
    const PngHeader h = readPngHeader(v.png);
    EXPECT_EQ(h.width, v.width);
    EXPECT_EQ(h.height, v.height);
    EXPECT_EQ(h.bit_depth, 8);
    EXPECT_EQ(h.color_type, 2);
    // The raster covers the pile (two toes wide, one pile height high) plus
    // one empty pixel of margin on each side and on top, at 0.25 mm.
    EXPECT_NEAR(v.width * 0.25e-3, 2 * toeOf(H, rad, 30) + 0.5e-3, 1e-3);
    EXPECT_NEAR(v.height * 0.25e-3, r.pile_height + 0.25e-3, 0.5e-3);
  }
  // Decode one picture: a pile pixel near the floor at the axis is dark
  // grey, the top corners are background white, and red boundary and green
  // line pixels are present.
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&img, r.png_files[0].c_str()));
  img.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(img));
  ASSERT_TRUE(png_image_finish_read(&img, nullptr, rgb.data(), 0, nullptr));
  const int W = static_cast<int>(img.width), Ht = static_cast<int>(img.height);
  auto px = [&](int x, int y) { return std::vector<int>(rgb.begin() + 3 * (y * W + x), rgb.begin() + 3 * (y * W + x) + 3); };
  EXPECT_EQ(px(W / 2 + 5, Ht - 3), (std::vector<int>{70, 70, 70}));
  EXPECT_EQ(px(0, 0), (std::vector<int>{255, 255, 255}));
  EXPECT_EQ(px(W - 1, 0), (std::vector<int>{255, 255, 255}));
  long red = 0, green = 0;
  for (int i = 0; i < W * Ht; ++i) {
    red += rgb[3 * i] == 230 && rgb[3 * i + 1] == 0 && rgb[3 * i + 2] == 0;
    green += rgb[3 * i] == 0 && rgb[3 * i + 1] == 180 && rgb[3 * i + 2] == 0;
  }
  EXPECT_GT(red, 50);
  EXPECT_GT(green, 200);
  fs::remove_all(dir);
}

TEST(ReposeAngle, ThousandSeedSizedPileOfFifteenThousandSpheres) {
  // About the size of a 1000-seed pile of horse-tooth clumps (~15 sub-
  // spheres of 2.6 mm radius each): H 45 mm, 25 deg, 2.6 mm spheres.
  const double H = 0.045, rad = 2.6e-3;
  Pile p = makeCone(H, rad, constantAngle(25), 7);
  // Pad to 15 000 spheres with jittered copies inside (hidden, but they
  // cost rasterisation time like real interior spheres).
  dem::Rng rng(8);
  const std::size_t n0 = p.c.size();
  while (p.c.size() < 15000) {
    const Vector3d x = p.c[rng.uniformInt(n0)];
    p.add({0.9 * x.x(), 0.9 * x.y(), std::max(rad, 0.9 * x.z())}, rad);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = measure(p, atAxis());
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print("15000 spheres, 25 deg, r 2.6 mm", r);
  std::printf("[repose] 15000 spheres, K 8, p 0.25 mm: %.3f s (%d x %d px per view)\n", t, r.views[0].width,
              r.views[0].height);
  EXPECT_NEAR(r.angle_deg, 25.0, 1.0);  // the time is printed, not asserted (issue 23)
}

TEST(ReposeAngle, RemeasuringStoredProfilesWithAnotherBandEqualsMeasuringTheStateWithIt) {
  // A pile with 20 deg on one half and 30 deg on the other (so that the band
  // matters), measured with the default band; its stored profiles then
  // re-measured with other bands must give exactly what measuring the
  // spheres with those bands gives, side by side, bit for bit.
  const Pile p = makeCone(0.020, 1e-3, [](double phi) { return (std::cos(phi) > 0 ? 30.0 : 20.0) * kDeg; }, 5);
  const auto stored = measure(p, atAxis(2));
  ASSERT_EQ(stored.profiles.size(), 2u);
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{{0.0, 1.0}, {0.05, 0.95}, {0.1, 0.5}, {0.2, 0.8}}) {
    ReposeAngleOptions o = atAxis(2);
    o.band_low = lo;
    o.band_high = hi;
    const auto direct = measure(p, o);
    const auto again = remeasureReposeAngle(stored.profiles, stored.pixel, stored.largest_radius, o);
    EXPECT_EQ(again.angle_deg, direct.angle_deg) << lo << ":" << hi;
    EXPECT_EQ(again.angle_sd_deg, direct.angle_sd_deg);
    EXPECT_EQ(again.pile_height, direct.pile_height);
    ASSERT_EQ(again.sides.size(), direct.sides.size());
    for (size_t k = 0; k < direct.sides.size(); ++k) {
      EXPECT_EQ(again.sides[k].angle_deg, direct.sides[k].angle_deg) << k;
      EXPECT_EQ(again.sides[k].points, direct.sides[k].points) << k;
    }
    std::printf("[repose] band %.0f-%.0f %%: %.3f deg\n", 100 * lo, 100 * hi, direct.angle_deg);
  }
  // The band changes the angle of this pile (the comparison above can fail).
  ReposeAngleOptions whole = atAxis(2);
  whole.band_low = 0.0;
  whole.band_high = 1.0;
  EXPECT_NE(remeasureReposeAngle(stored.profiles, stored.pixel, stored.largest_radius, whole).angle_deg,
            stored.angle_deg);
  // A band too narrow for min_points is the same error as measuring.
  ReposeAngleOptions thin = atAxis(2);
  thin.band_low = 0.50;
  thin.band_high = 0.501;
  EXPECT_THROW(remeasureReposeAngle(stored.profiles, stored.pixel, stored.largest_radius, thin), dem::InputError);
  EXPECT_THROW(measure(p, thin), dem::InputError);

  // Through a run record: the silhouettes as `repose --json` writes them,
  // parsed back from text, re-measured with 0-100 %: the direct value again.
  nlohmann::json record;
  record["angle_deg"] = stored.angle_deg;
  record["silhouettes"] = silhouettesJson(stored);
  const auto text = record.dump();
  std::string why;
  const auto from_record = remeasureRecord(nlohmann::json::parse(text), 0.0, 1.0, why);
  ASSERT_TRUE(from_record) << why;
  EXPECT_EQ(from_record->angle_deg, measure(p, whole).angle_deg);
  // A record made before the key: not re-measurable, and it says why.
  EXPECT_FALSE(remeasureRecord(nlohmann::json{{"angle_deg", 25.0}}, 0.0, 1.0, why));
  EXPECT_NE(why.find("no stored silhouettes"), std::string::npos) << why;
  EXPECT_EQ(parseAngleBand("20:80"), (std::pair<double, double>{0.2, 0.8}));
  EXPECT_EQ(parseAngleBand("0:100"), (std::pair<double, double>{0.0, 1.0}));
  for (const char* bad : {"80:20", "20", "x:80", "0:101"}) EXPECT_THROW(parseAngleBand(bad), dem::InputError) << bad;
}

}  // namespace
}  // namespace seeddem::metering
