#pragma once
// The x-y charts of SvgPlot.hpp rasterised to an 8-bit RGB PNG, for tools
// that want a picture rather than SVG: the same frame (chartFrame: margins,
// axis ranges, value -> pixel mapping), bands, grid, axes, lines, markers
// with error bars, and minimal text (a built-in 5x7 pixel font, upper case:
// title, axis labels, tick values, legend). Markers and lines are drawn in
// their solid colours (no transparency), clipped to the plot area; the
// legend is drawn under the data so that it never hides a point.
#include "metering/plot/SvgPlot.hpp"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace seeddem::metering {

/// The chart as chart.width x chart.height RGB bytes, rows from the top.
std::vector<std::uint8_t> rasterizeChart(const SvgChart& chart);

/// Writes rasterizeChart(chart) as PNG. Throws dem::InputError naming the file.
void writeChartPng(const std::filesystem::path& file, const SvgChart& chart);

}  // namespace seeddem::metering
