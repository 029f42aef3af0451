#pragma once
// Minimal x-y chart writer (SVG 1.1, no dependencies): lines, markers with
// optional vertical error bars, horizontal and vertical bands, axes with
// "nice" ticks, labels and a legend. Used for the calibration figure (paper
// Fig. 10) and the repose flow series (Figs. 13-14).
#include <filesystem>
#include <string>
#include <vector>

namespace seeddem::metering {

struct SvgSeries {
  enum class Style { Line, Markers, LineMarkers } style = Style::Line;
  std::string label;             ///< legend entry; empty = none
  std::string color = "#1f77b4";
  std::vector<double> x, y;
  std::vector<double> y_err;     ///< optional symmetric error bars (same size as y)
  double width = 1.5;            ///< line width / marker radius [px]
  bool dashed = false;
};

struct SvgBand {
  bool horizontal = true;        ///< y range across the chart; else an x range
  double from = 0.0, to = 0.0;
  double line = 0.0;             ///< a centre line inside the band
  bool has_line = false;
  std::string color = "#cccccc";
  std::string label;
};

struct SvgChart {
  std::string title, x_label, y_label;
  std::vector<SvgSeries> series;
  std::vector<SvgBand> bands;
  int width = 720, height = 480;  ///< [px]
  /// Axis ranges; unset (lo >= hi) = from the data with 5 % margins.
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
};

/// Where the chart draws: margins, plot area and axis ranges (the data's
/// with 5 % margins where the chart sets none) [px]. Shared by the SVG and
/// the PNG renderer (ChartPng.hpp), so both put a value at the same place.
struct ChartFrame {
  double L = 80, R = 20, T = 40, B = 60;  ///< margins: left, right, top (20 without a title), bottom
  double W = 0, H = 0, pw = 0, ph = 0;    ///< image and plot area size
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  ///< axis ranges
  double X(double v) const { return L + (v - x0) / (x1 - x0) * pw; }
  double Y(double v) const { return T + (1.0 - (v - y0) / (y1 - y0)) * ph; }
};
ChartFrame chartFrame(const SvgChart& chart);

/// Renders the chart as SVG text.
std::string renderSvg(const SvgChart& chart);

/// Writes renderSvg(chart) to file. Throws dem::InputError if it cannot be written.
void writeSvg(const std::filesystem::path& file, const SvgChart& chart);

/// Tick values covering [lo, hi] with a 1-2-5 step, about `target` of them.
std::vector<double> niceTicks(double lo, double hi, int target = 6);
/// Text of tick value v on an axis with tick spacing `step`: enough decimals
/// to tell neighbouring ticks apart (the SVG and the PNG charts).
std::string tickLabel(double v, double step);

}  // namespace seeddem::metering
