// `seeddem compare features --png`: the compare plot rasterised. The marker
// positions are computed here from the chart's documented frame (720 x 480
// px, margins left 80, right 20, top 40 with a title, bottom 60; x from 0.5
// to n + 0.5, y from the data with 5 % margins), not from the renderer.
#include "metering/seedbox/Compare.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using namespace seeddem::metering;
using seedbox::FeatureRow;

FeatureRow row(const std::string& name, double sim, double sd, double meas, const std::string& runs) {
  FeatureRow r;
  r.name = name;
  r.unit = "mm";
  r.runs = runs;
  r.n_sim = 3;
  r.n_meas = 1;
  r.sim_mean = sim;
  r.sim_sd = sd;
  r.meas_mean = meas;
  return r;
}

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  std::array<int, 3> at(int x, int y) const {
    const size_t k = 3 * (static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x));
    return {rgb[k], rgb[k + 1], rgb[k + 2]};
  }
};

Image readPng(const std::string& file) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  Image out;
  if (!png_image_begin_read_from_file(&img, file.c_str())) return out;
  img.format = PNG_FORMAT_RGB;
  out.rgb.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, out.rgb.data(), 0, nullptr)) return out;
  out.w = static_cast<int>(img.width);
  out.h = static_cast<int>(img.height);
  return out;
}

}  // namespace

TEST(ComparePng, MarkersAndErrorBarsSitWhereTheAxesPutTheValues) {
  const auto dir = std::filesystem::temp_directory_path() / "seeddem_compare_png";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Two features, two folders ("before", "after").
  const std::vector<std::vector<FeatureRow>> sets{
      {row("L1_mm", 70.0, 1.0, 31.12, "before"), row("L2_mm", 124.0, 3.0, 50.02, "before")},
      {row("L1_mm", 40.0, 2.0, 31.12, "after"), row("L2_mm", 55.0, 0.5, 50.02, "after")}};
  const auto file = (dir / "cmp.png").string();
  seedbox::writeComparePng(file, sets);
  ASSERT_TRUE(std::filesystem::exists(file));
  const Image im = readPng(file);
  ASSERT_EQ(im.w, 720);
  ASSERT_EQ(im.h, 480);

  // The frame, independently of the renderer.
  const double L = 80, T = 40, pw = 720 - 80 - 20, ph = 480 - 40 - 60;
  const double x0 = 0.5, x1 = 2.5;
  double lo = 1e300, hi = -1e300;
  for (const auto& rows : sets)
    for (const auto& r : rows) {
      lo = std::min({lo, r.sim_mean - *r.sim_sd, r.meas_mean});
      hi = std::max({hi, r.sim_mean + *r.sim_sd, r.meas_mean});
    }
  const double y0 = lo - 0.05 * (hi - lo), y1 = hi + 0.05 * (hi - lo);
  auto X = [&](double v) { return L + (v - x0) / (x1 - x0) * pw; };
  auto Y = [&](double v) { return T + (1.0 - (v - y0) / (y1 - y0)) * ph; };
  auto pixel = [&](double x, double y) { return im.at(static_cast<int>(std::floor(X(x))), static_cast<int>(std::floor(Y(y)))); };

  const std::array<int, 3> orange{0xff, 0x7f, 0x0e}, blue{0x1f, 0x77, 0xb4}, black{0, 0, 0}, white{255, 255, 255};
  for (size_t k = 0; k < 2; ++k) {
    const double xf = k + 1.0;
    EXPECT_EQ(pixel(xf, sets[0][k].meas_mean), black) << "measured marker, feature " << k;
    EXPECT_EQ(pixel(xf - 0.12, sets[0][k].sim_mean), orange) << "before, feature " << k;
    EXPECT_EQ(pixel(xf + 0.12, sets[1][k].sim_mean), blue) << "after, feature " << k;
  }
  // Error bars: 3 mm of sd on L2 before spans 3 mm each way, well outside the
  // 8 px marker (1 mm is about 3.5 px here); at 0.9 sd the bar, beyond it none.
  const double px_per_mm = ph / (y1 - y0);
  ASSERT_GT(0.9 * 3.0 * px_per_mm, 8.0 + 1.0);
  EXPECT_EQ(pixel(2.0 - 0.12, 124.0 + 0.9 * 3.0), orange);
  EXPECT_EQ(pixel(2.0 - 0.12, 124.0 - 0.9 * 3.0), orange);
  EXPECT_NE(pixel(2.0 - 0.12, 124.0 - 1.0 * 3.0 - 12.0 / px_per_mm), orange);
  // Away from every point the plot is background (white or a grid line).
  const auto empty = pixel(1.5, 0.5 * (lo + hi));
  EXPECT_TRUE(empty == white || empty == (std::array<int, 3>{0xe5, 0xe5, 0xe5}));
  // The values moved: the markers follow (the plot is not a fixed picture).
  auto moved = sets;
  moved[1][0].sim_mean = 60.0;
  seedbox::writeComparePng(file, moved);
  const Image im2 = readPng(file);
  ASSERT_EQ(im2.w, 720);
  EXPECT_NE(im2.at(static_cast<int>(X(1.12)), static_cast<int>(Y(40.0))), blue);
  EXPECT_EQ(im2.at(static_cast<int>(X(1.12)), static_cast<int>(Y(60.0))), blue);
  std::filesystem::remove_all(dir);
}

TEST(ComparePng, AnUnwritablePathIsAnInputErrorNamingIt) {
  const std::vector<std::vector<FeatureRow>> sets{{row("L1_mm", 70.0, 1.0, 31.12, "before")}};
  try {
    seedbox::writeComparePng("/nonexistent_dir_seeddem/x.png", sets);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_seeddem/x.png"), std::string::npos) << e.what();
  }
}
