#include "metering/plot/SvgPlot.hpp"

#include "dem/Types.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

namespace seeddem::metering {
namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

}  // namespace

std::string tickLabel(double v, double step) {
  // Enough decimals to tell neighbouring ticks apart.
  int dec = 0;
  if (step > 0.0 && step < 1.0) dec = static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (std::abs(v) < 1e-12 * std::max(1.0, step)) v = 0.0;
  char b[32];
  if (step > 0.0 && (step < 1e-3 || std::abs(v) >= 1e6)) std::snprintf(b, sizeof b, "%.3g", v);
  else std::snprintf(b, sizeof b, "%.*f", dec, v);
  return b;
}

std::vector<double> niceTicks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  const double k0 = std::ceil(lo / step - 1e-9), k1 = std::floor(hi / step + 1e-9);
  if (!(k1 - k0 < 1000.0)) return t;  // degenerate range for the magnitude: no ticks
  for (double k = k0; k <= k1; k += 1.0) t.push_back(k * step);
  return t;
}

ChartFrame chartFrame(const SvgChart& c) {
  ChartFrame f;
  f.T = c.title.empty() ? 20 : 40;
  f.W = c.width, f.H = c.height, f.pw = f.W - f.L - f.R, f.ph = f.H - f.T - f.B;
  double x0 = c.x_min, x1 = c.x_max, y0 = c.y_min, y1 = c.y_max;
  if (!(x1 > x0) || !(y1 > y0)) {
    double ax = std::numeric_limits<double>::infinity(), bx = -ax, ay = ax, by = -ax;
    for (const auto& s : c.series)
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const double e = i < s.y_err.size() ? std::abs(s.y_err[i]) : 0.0;
        ax = std::min(ax, s.x[i]);
        bx = std::max(bx, s.x[i]);
        ay = std::min(ay, s.y[i] - e);
        by = std::max(by, s.y[i] + e);
      }
    for (const auto& b : c.bands) {
      if (b.horizontal) {
        ay = std::min(ay, std::min(b.from, b.to));
        by = std::max(by, std::max(b.from, b.to));
      } else {
        ax = std::min(ax, std::min(b.from, b.to));
        bx = std::max(bx, std::max(b.from, b.to));
      }
    }
    if (!std::isfinite(ax)) ax = 0, bx = 1, ay = 0, by = 1;
    if (bx <= ax) bx = ax + 1, ax -= 1;
    if (by <= ay) by = ay + 1, ay -= 1;
    if (!(x1 > x0)) x0 = ax - 0.05 * (bx - ax), x1 = bx + 0.05 * (bx - ax);
    if (!(y1 > y0)) y0 = ay - 0.05 * (by - ay), y1 = by + 0.05 * (by - ay);
  }
  f.x0 = x0, f.x1 = x1, f.y0 = y0, f.y1 = y1;
  return f;
}

std::string renderSvg(const SvgChart& c) {
  const ChartFrame f = chartFrame(c);
  const double L = f.L, T = f.T, W = f.W, H = f.H, pw = f.pw, ph = f.ph;
  const double x0 = f.x0, x1 = f.x1, y0 = f.y0, y1 = f.y1;
  auto X = [&](double v) { return f.X(v); };
  auto Y = [&](double v) { return f.Y(v); };

  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << c.width << "\" height=\"" << c.height
    << "\" viewBox=\"0 0 " << c.width << ' ' << c.height << "\" font-family=\"sans-serif\" font-size=\"13\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!c.title.empty())
    o << "<text x=\"" << num(W / 2) << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" << esc(c.title)
      << "</text>\n";
  o << "<defs><clipPath id=\"plot\"><rect x=\"" << num(L) << "\" y=\"" << num(T) << "\" width=\"" << num(pw)
    << "\" height=\"" << num(ph) << "\"/></clipPath></defs>\n";
  // Bands below the data.
  o << "<g clip-path=\"url(#plot)\">\n";
  for (const auto& b : c.bands) {
    const double a = std::min(b.from, b.to), e = std::max(b.from, b.to);
    if (b.horizontal)
      o << "<rect x=\"" << num(L) << "\" y=\"" << num(Y(e)) << "\" width=\"" << num(pw) << "\" height=\""
        << num(Y(a) - Y(e)) << "\" fill=\"" << b.color << "\" fill-opacity=\"0.35\"/>\n";
    else
      o << "<rect x=\"" << num(X(a)) << "\" y=\"" << num(T) << "\" width=\"" << num(X(e) - X(a)) << "\" height=\""
        << num(ph) << "\" fill=\"" << b.color << "\" fill-opacity=\"0.35\"/>\n";
    if (b.has_line) {
      if (b.horizontal)
        o << "<line x1=\"" << num(L) << "\" x2=\"" << num(L + pw) << "\" y1=\"" << num(Y(b.line)) << "\" y2=\""
          << num(Y(b.line)) << "\" stroke=\"" << b.color << "\" stroke-width=\"1.5\"/>\n";
      else
        o << "<line y1=\"" << num(T) << "\" y2=\"" << num(T + ph) << "\" x1=\"" << num(X(b.line)) << "\" x2=\""
          << num(X(b.line)) << "\" stroke=\"" << b.color << "\" stroke-width=\"1.5\"/>\n";
    }
  }
  o << "</g>\n";
  // Grid, ticks and labels.
  const auto xt = niceTicks(x0, x1), yt = niceTicks(y0, y1);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ys = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double v : xt)
    o << "<line x1=\"" << num(X(v)) << "\" x2=\"" << num(X(v)) << "\" y1=\"" << num(T) << "\" y2=\"" << num(T + ph)
      << "\" stroke=\"#e5e5e5\"/>\n<text x=\"" << num(X(v)) << "\" y=\"" << num(T + ph + 18)
      << "\" text-anchor=\"middle\">" << tickLabel(v, xs) << "</text>\n";
  for (double v : yt)
    o << "<line x1=\"" << num(L) << "\" x2=\"" << num(L + pw) << "\" y1=\"" << num(Y(v)) << "\" y2=\"" << num(Y(v))
      << "\" stroke=\"#e5e5e5\"/>\n<text x=\"" << num(L - 6) << "\" y=\"" << num(Y(v) + 4)
      << "\" text-anchor=\"end\">" << tickLabel(v, ys) << "</text>\n";
  o << "<rect x=\"" << num(L) << "\" y=\"" << num(T) << "\" width=\"" << num(pw) << "\" height=\"" << num(ph)
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  o << "<text x=\"" << num(L + pw / 2) << "\" y=\"" << num(H - 16) << "\" text-anchor=\"middle\">" << esc(c.x_label)
    << "</text>\n";
  o << "<text transform=\"translate(18," << num(T + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
    << esc(c.y_label) << "</text>\n";
  // Data.
  o << "<g clip-path=\"url(#plot)\">\n";
  for (const auto& s : c.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.style != SvgSeries::Style::Markers && n > 1) {
      o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"" << num(s.width) << "\""
        << (s.dashed ? " stroke-dasharray=\"6,4\"" : "") << " points=\"";
      for (size_t i = 0; i < n; ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) o << num(X(s.x[i])) << ',' << num(Y(s.y[i])) << ' ';
      o << "\"/>\n";
    }
    if (s.style != SvgSeries::Style::Line)
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        if (i < s.y_err.size() && s.y_err[i] > 0.0)
          o << "<line x1=\"" << num(X(s.x[i])) << "\" x2=\"" << num(X(s.x[i])) << "\" y1=\""
            << num(Y(s.y[i] - s.y_err[i])) << "\" y2=\"" << num(Y(s.y[i] + s.y_err[i])) << "\" stroke=\"" << s.color
            << "\" stroke-width=\"1.5\"/>\n";
        o << "<circle cx=\"" << num(X(s.x[i])) << "\" cy=\"" << num(Y(s.y[i])) << "\" r=\""
          << num(std::max(2.0, s.width * 2.0)) << "\" fill=\"" << s.color << "\" fill-opacity=\"0.8\"/>\n";
      }
  }
  o << "</g>\n";
  // Legend (top left inside the plot).
  double ly = T + 18;
  for (const auto& s : c.series) {
    if (s.label.empty()) continue;
    o << "<line x1=\"" << num(L + 10) << "\" x2=\"" << num(L + 34) << "\" y1=\"" << num(ly - 4) << "\" y2=\""
      << num(ly - 4) << "\" stroke=\"" << s.color << "\" stroke-width=\"3\""
      << (s.dashed ? " stroke-dasharray=\"6,4\"" : "") << "/>\n<text x=\"" << num(L + 40) << "\" y=\"" << num(ly)
      << "\">" << esc(s.label) << "</text>\n";
    ly += 18;
  }
  for (const auto& b : c.bands) {
    if (b.label.empty()) continue;
    o << "<rect x=\"" << num(L + 10) << "\" y=\"" << num(ly - 11) << "\" width=\"24\" height=\"10\" fill=\"" << b.color
      << "\" fill-opacity=\"0.5\"/>\n<text x=\"" << num(L + 40) << "\" y=\"" << num(ly) << "\">" << esc(b.label)
      << "</text>\n";
    ly += 18;
  }
  o << "</svg>\n";
  return o.str();
}

void writeSvg(const std::filesystem::path& file, const SvgChart& chart) {
  std::ofstream f(file);
  if (!f) throw dem::InputError(file.string() + ": cannot write the SVG file");
  f << renderSvg(chart);
  if (!f) throw dem::InputError(file.string() + ": write failed");
}

}  // namespace seeddem::metering
