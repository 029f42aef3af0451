#include "metering/plot/ChartPng.hpp"

#include "dem/Types.hpp"
#include "metering/plot/PngWriter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace seeddem::metering {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

/// "#rrggbb" -> bytes; anything else is black.
Rgb parseColor(const std::string& s) {
  unsigned r = 0, g = 0, b = 0;
  if (s.size() == 7 && s[0] == '#' && std::sscanf(s.c_str() + 1, "%2x%2x%2x", &r, &g, &b) == 3)
    return {static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g), static_cast<std::uint8_t>(b)};
  return {0, 0, 0};
}

/// 5x7 glyphs, one byte per row (bit 4 = left column).
std::array<std::uint8_t, 7> glyph(char c) {
  if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  switch (c) {
    case '0': return {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E};
    case '1': return {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E};
    case '2': return {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F};
    case '3': return {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E};
    case '4': return {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02};
    case '5': return {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E};
    case '6': return {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E};
    case '7': return {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08};
    case '8': return {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E};
    case '9': return {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C};
    case 'A': return {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11};
    case 'B': return {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E};
    case 'C': return {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E};
    case 'D': return {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C};
    case 'E': return {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F};
    case 'F': return {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10};
    case 'G': return {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F};
    case 'H': return {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11};
    case 'I': return {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E};
    case 'J': return {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C};
    case 'K': return {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11};
    case 'L': return {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F};
    case 'M': return {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11};
    case 'N': return {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11};
    case 'O': return {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E};
    case 'P': return {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10};
    case 'Q': return {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D};
    case 'R': return {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11};
    case 'S': return {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E};
    case 'T': return {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04};
    case 'U': return {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E};
    case 'V': return {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04};
    case 'W': return {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A};
    case 'X': return {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11};
    case 'Y': return {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04};
    case 'Z': return {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F};
    case '.': return {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C};
    case ',': return {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08};
    case '-': return {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00};
    case '+': return {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00};
    case ':': return {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00};
    case '(': return {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02};
    case ')': return {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08};
    case '[': return {0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E};
    case ']': return {0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E};
    case '/': return {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00};
    case '%': return {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03};
    case '_': return {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F};
    case '=': return {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00};
    case '\'': return {0x04, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00};
    case '"': return {0x0A, 0x0A, 0x00, 0x00, 0x00, 0x00, 0x00};
    case '*': return {0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00};
    case '<': return {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02};
    case '>': return {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08};
    case ' ': return {};
    default: return {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04};  // '?'
  }
}

struct Canvas {
  int w = 0, h = 0;
  std::vector<std::uint8_t> rgb;
  // Clip rectangle [cx0, cx1) x [cy0, cy1) in pixels.
  int cx0 = 0, cy0 = 0, cx1 = 0, cy1 = 0;
  void put(int i, int j, const Rgb& c) {
    if (i < cx0 || j < cy0 || i >= cx1 || j >= cy1) return;
    const size_t k = 3 * (static_cast<size_t>(j) * static_cast<size_t>(w) + static_cast<size_t>(i));
    rgb[k] = c[0], rgb[k + 1] = c[1], rgb[k + 2] = c[2];
  }
  void blend(int i, int j, const Rgb& c, double a) {
    if (i < cx0 || j < cy0 || i >= cx1 || j >= cy1) return;
    const size_t k = 3 * (static_cast<size_t>(j) * static_cast<size_t>(w) + static_cast<size_t>(i));
    for (size_t q = 0; q < 3; ++q)
      rgb[k + q] = static_cast<std::uint8_t>(std::lround((1.0 - a) * rgb[k + q] + a * c[q]));
  }
  void noClip() { cx0 = 0, cy0 = 0, cx1 = w, cy1 = h; }
  /// A segment between points in chart coordinates [px, continuous], `thick` pixels wide.
  void line(double xa, double ya, double xb, double yb, const Rgb& c, double width = 1.0) {
    const int thick = std::max(1, static_cast<int>(std::lround(width)));
    const int n = 1 + static_cast<int>(2.0 * std::hypot(xb - xa, yb - ya));
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const int i = static_cast<int>(std::floor(xa + t * (xb - xa) - 0.5 * (thick - 1)));
      const int j = static_cast<int>(std::floor(ya + t * (yb - ya) - 0.5 * (thick - 1)));
      for (int a = 0; a < thick; ++a)
        for (int b = 0; b < thick; ++b) put(i + a, j + b, c);
    }
  }
  /// Every pixel whose centre lies within r of (x, y).
  void disc(double x, double y, double r, const Rgb& c) {
    for (int j = static_cast<int>(std::floor(y - r)); j <= static_cast<int>(std::ceil(y + r)); ++j)
      for (int i = static_cast<int>(std::floor(x - r)); i <= static_cast<int>(std::ceil(x + r)); ++i) {
        const double dx = i + 0.5 - x, dy = j + 0.5 - y;
        if (dx * dx + dy * dy <= r * r) put(i, j, c);
      }
  }
  void rect(double xa, double ya, double xb, double yb, const Rgb& c, double alpha) {
    for (int j = static_cast<int>(std::floor(ya)); j < static_cast<int>(std::ceil(yb)); ++j)
      for (int i = static_cast<int>(std::floor(xa)); i < static_cast<int>(std::ceil(xb)); ++i) blend(i, j, c, alpha);
  }
  static int textWidth(const std::string& s) {
    int n = 0;
    for (unsigned char ch : s)
      if (ch < 0x80 || ch >= 0xC0) ++n;  // one glyph per character (UTF-8 continuation bytes skipped)
    return 6 * n - (n > 0 ? 1 : 0);
  }
  /// Text with its top-left corner at pixel (i, j).
  void text(const std::string& s, int i, int j, const Rgb& c) {
    for (unsigned char ch : s) {
      if (ch >= 0x80 && ch < 0xC0) continue;
      const auto g = glyph(ch < 0x80 ? static_cast<char>(ch) : '?');
      for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 5; ++x)
          if (g[static_cast<size_t>(y)] & (0x10 >> x)) put(i + x, j + y, c);
      i += 6;
    }
  }
};

}  // namespace

std::vector<std::uint8_t> rasterizeChart(const SvgChart& c) {
  if (c.width <= 0 || c.height <= 0) throw std::invalid_argument("rasterizeChart: chart size must be positive");
  const ChartFrame f = chartFrame(c);
  Canvas cv;
  cv.w = c.width, cv.h = c.height;
  cv.rgb.assign(3 * static_cast<size_t>(cv.w) * static_cast<size_t>(cv.h), 255);
  const Rgb black{0, 0, 0}, grid{0xe5, 0xe5, 0xe5};
  const int px0 = static_cast<int>(std::floor(f.L)), py0 = static_cast<int>(std::floor(f.T));
  const int px1 = static_cast<int>(std::ceil(f.L + f.pw)), py1 = static_cast<int>(std::ceil(f.T + f.ph));
  auto clipPlot = [&] { cv.cx0 = px0, cv.cy0 = py0, cv.cx1 = px1, cv.cy1 = py1; };

  // Bands, grid and the legend under the data.
  clipPlot();
  for (const auto& b : c.bands) {
    const double a = std::min(b.from, b.to), e = std::max(b.from, b.to);
    const Rgb col = parseColor(b.color);
    if (b.horizontal) cv.rect(f.L, f.Y(e), f.L + f.pw, f.Y(a), col, 0.35);
    else cv.rect(f.X(a), f.T, f.X(e), f.T + f.ph, col, 0.35);
    if (b.has_line) {
      if (b.horizontal) cv.line(f.L, f.Y(b.line), f.L + f.pw, f.Y(b.line), col, 1.5);
      else cv.line(f.X(b.line), f.T, f.X(b.line), f.T + f.ph, col, 1.5);
    }
  }
  const auto xt = niceTicks(f.x0, f.x1), yt = niceTicks(f.y0, f.y1);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ys = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double v : xt) cv.line(f.X(v), f.T, f.X(v), f.T + f.ph, grid);
  for (double v : yt) cv.line(f.L, f.Y(v), f.L + f.pw, f.Y(v), grid);
  cv.noClip();
  double ly = f.T + 18;
  for (const auto& s : c.series) {
    if (s.label.empty()) continue;
    cv.line(f.L + 10, ly - 4, f.L + 34, ly - 4, parseColor(s.color), 3.0);
    cv.text(s.label, static_cast<int>(f.L + 40), static_cast<int>(ly - 8), black);
    ly += 18;
  }
  for (const auto& b : c.bands) {
    if (b.label.empty()) continue;
    cv.rect(f.L + 10, ly - 11, f.L + 34, ly - 1, parseColor(b.color), 0.5);
    cv.text(b.label, static_cast<int>(f.L + 40), static_cast<int>(ly - 8), black);
    ly += 18;
  }
  // Tick labels, frame, title and axis labels (the y label above the axis: no rotated text).
  for (double v : xt) {
    const std::string t = tickLabel(v, xs);
    cv.text(t, static_cast<int>(f.X(v)) - Canvas::textWidth(t) / 2, static_cast<int>(f.T + f.ph + 8), black);
  }
  for (double v : yt) {
    const std::string t = tickLabel(v, ys);
    cv.text(t, static_cast<int>(f.L - 6) - Canvas::textWidth(t), static_cast<int>(f.Y(v)) - 3, black);
  }
  cv.line(f.L, f.T, f.L + f.pw, f.T, black);
  cv.line(f.L, f.T + f.ph, f.L + f.pw, f.T + f.ph, black);
  cv.line(f.L, f.T, f.L, f.T + f.ph, black);
  cv.line(f.L + f.pw, f.T, f.L + f.pw, f.T + f.ph, black);
  if (!c.title.empty()) cv.text(c.title, static_cast<int>(f.W / 2) - Canvas::textWidth(c.title) / 2, 8, black);
  cv.text(c.x_label, static_cast<int>(f.L + f.pw / 2) - Canvas::textWidth(c.x_label) / 2,
          static_cast<int>(f.H - 22), black);
  cv.text(c.y_label, 6, static_cast<int>(f.T) - 11, black);

  // Data, clipped to the plot area: lines, then per point its error bar and marker.
  clipPlot();
  for (const auto& s : c.series) {
    const Rgb col = parseColor(s.color);
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.style != SvgSeries::Style::Markers)
      for (size_t i = 1; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.x[i - 1]) ||
            !std::isfinite(s.y[i - 1]))
          continue;
        if (s.dashed) {
          // 6 px on, 4 px off along the segment.
          const double xa = f.X(s.x[i - 1]), ya = f.Y(s.y[i - 1]), xb = f.X(s.x[i]), yb = f.Y(s.y[i]);
          const double len = std::hypot(xb - xa, yb - ya);
          for (double d = 0.0; d < len; d += 10.0) {
            const double e = std::min(len, d + 6.0);
            cv.line(xa + (xb - xa) * d / len, ya + (yb - ya) * d / len, xa + (xb - xa) * e / len,
                    ya + (yb - ya) * e / len, col, s.width);
          }
        } else {
          cv.line(f.X(s.x[i - 1]), f.Y(s.y[i - 1]), f.X(s.x[i]), f.Y(s.y[i]), col, s.width);
        }
      }
    if (s.style != SvgSeries::Style::Line)
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        if (i < s.y_err.size() && s.y_err[i] > 0.0)
          cv.line(f.X(s.x[i]), f.Y(s.y[i] - s.y_err[i]), f.X(s.x[i]), f.Y(s.y[i] + s.y_err[i]), col, 2.0);
        cv.disc(f.X(s.x[i]), f.Y(s.y[i]), std::max(2.0, s.width * 2.0), col);
      }
  }
  return cv.rgb;
}

void writeChartPng(const std::filesystem::path& file, const SvgChart& chart) {
  const auto rgb = rasterizeChart(chart);
  try {
    writePngRgb(file.string(), chart.width, chart.height, rgb);
  } catch (const std::exception& e) {
    throw dem::InputError(file.string() + ": cannot write the PNG file: " + e.what());
  }
}

}  // namespace seeddem::metering
