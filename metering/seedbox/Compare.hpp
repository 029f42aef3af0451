#pragma once
// `seeddem compare features`: simulated feature sizes (run records of one or
// two folders, "before" and "after") against measured ones (a small TOML
// file: metering/params/table4.toml), as Table-4-style rows.
#include "metering/plot/SvgPlot.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace seeddem::metering::seedbox {

struct MeasuredFeature {
  std::string name;            ///< a key of the run records, e.g. "L1_mm"
  std::vector<double> values;  ///< repeated measurements
  std::optional<double> sd;    ///< stated sd where only a mean is known
  std::string unit;
};

/// Reads [[features]] name, values, unit, optional sd. InputError with file:line: key.
std::vector<MeasuredFeature> loadMeasuredFeatures(const std::filesystem::path& file);

struct FeatureRow {
  std::string name, unit, runs;   ///< runs: the folder
  int n_sim = 0, n_meas = 0;
  int n_unsettled = 0;            ///< records of runs not at rest, left out of the simulated mean
  double sim_mean = 0.0, meas_mean = 0.0;
  std::optional<double> sim_sd, meas_sd;   ///< n - 1; measured: the stated sd for one value
  double difference_pct = 0.0;              ///< 100 (sim - meas) / meas
  /// Welch t test of the difference (two-sided p < 0.05); empty when neither
  /// side has a scatter to test against.
  std::optional<double> p;
  std::optional<bool> resolved;
  bool measured_scatter_known = false;
};

/// Rows for every measured feature found in the records of `runs` (every
/// `seeddem seedbox --json` record in the folder; incomplete or foreign
/// records are refused naming the file; records of different test keys in
/// one folder are refused: they are not replicates).
std::vector<FeatureRow> compareFeatures(const std::vector<MeasuredFeature>& measured, const std::filesystem::path& runs);

std::string compareMarkdown(const std::vector<std::vector<FeatureRow>>& sets);
nlohmann::json compareJson(const std::vector<std::vector<FeatureRow>>& sets);

/// Simulated against measured per feature, like the paper's Fig. 17d/e: the
/// measured value (black) and each folder's mean with its sd between runs
/// as a bar (first folder orange, "before"; second blue, "after"); features
/// along x in the measured file's order (x = 1, 2, ...; the folders' means
/// at x - 0.12 and x + 0.12). SVG.
void writeCompareSvg(const std::filesystem::path& file, const std::vector<std::vector<FeatureRow>>& sets);
/// The same chart as PNG (ChartPng.hpp: the same frame and colours; markers
/// solid, text in a small pixel font).
void writeComparePng(const std::filesystem::path& file, const std::vector<std::vector<FeatureRow>>& sets);
/// The chart both draw (SvgPlot.hpp): 720 x 480 px, x from 0.5 to the
/// number of features + 0.5, y from the data with 5 % margins.
SvgChart compareChart(const std::vector<std::vector<FeatureRow>>& sets);

}  // namespace seeddem::metering::seedbox
