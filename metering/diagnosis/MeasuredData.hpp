#pragma once
// The measured-data file of a diagnosis (docs/diagnosis.md): what a lab
// measured, in the units and names of the run records, and the experiments'
// settings with the names of the command-line options.
//
//   [model]
//   params = "metering/params/paper.toml"
//
//   [[experiments]]
//   name = "horse-tooth piles"          # optional; default "<type> <i>"
//   type = "repose"                     # repose | seedbox
//   shape = "horse-tooth"               # repose: shape or mix; seeds, lift_speed, ...
//   [experiments.measured]
//   angle_deg = [24.7, 25.9, 26.2, 24.7, 25.2]   # replicate values
//   pile_height_mm = 50.1                        # a mean only ...
//   pile_height_mm_sd = 1.2                      # ... with its sd (one test)
//
// Relative paths (params, device, cylinder) are resolved against the file's
// folder, then the working directory, then the source tree.
#include <toml++/toml.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace seeddem::metering::diagnosis {

struct Observable {
  std::string name;            ///< record key, e.g. "angle_deg"
  std::vector<double> values;  ///< replicate values (one value with a given sd: n = 1)
  double mean = 0.0, sd = 0.0;
  int n = 0;
  bool sd_given = false;       ///< sd from `<name>_sd`: taken as known (infinite dof)
  int line = 0;                ///< in the measured file
  /// Variance of the measured mean [unit^2].
  double varianceOfMean() const { return sd * sd / n; }
  double dof() const { return sd_given ? std::numeric_limits<double>::infinity() : n - 1.0; }
};

struct Experiment {
  std::string name;
  std::string type;            ///< "repose" | "seedbox"
  toml::table settings;        ///< every key but type, name and measured (a copy: no source lines)
  /// The experiment's table in the parsed file (source lines for messages);
  /// null for an experiment built in code. Kept alive by MeasuredData::doc.
  const toml::table* source = nullptr;
  /// The table to read settings from: `source` where there is one.
  const toml::table& table() const { return source ? *source : settings; }
  std::vector<Observable> measured;
  int line = 0;
};

struct MeasuredData {
  std::shared_ptr<const toml::table> doc;  ///< the parsed file (Experiment::source points into it)
  std::filesystem::path file;
  std::filesystem::path params;  ///< resolved [model].params
  std::vector<Experiment> experiments;
  /// Observables in (experiment, observable) order.
  size_t observableCount() const;
};

/// Settings an experiment type accepts (its command-line option names).
const std::vector<std::string>& settingNames(const std::string& type);
/// Observables a lab can measure for a type (used to recommend measurements).
const std::vector<std::string>& labObservables(const std::string& type);

/// Reads and checks a measured-data file: InputError with file, line, key
/// and what was expected (unknown type or setting, fewer than two values
/// without an `_sd`, non-finite values, no experiment).
MeasuredData loadMeasuredData(const std::filesystem::path& file);

/// Resolves a relative path of the file (its folder, the working directory,
/// the source tree; the first that exists, else the folder's).
std::filesystem::path resolvePath(const std::filesystem::path& measured_file, const std::string& p);

/// The file text of `d` with `values[e][o]` as the replicate values of
/// observable o of experiment e (what `synthesize` writes: the settings and
/// the model as given, nothing else).
std::string measuredText(const MeasuredData& d, const std::vector<std::vector<std::vector<double>>>& values,
                         const std::string& params_text_path);

}  // namespace seeddem::metering::diagnosis
