#pragma once
// The runs of a diagnosis: one experiment of the measured-data file, under
// one model, with one random seed. A run is a pure function of its key (the
// experiment's own run key: settings, parameter file by content, seed), so
// its record is stored under that key in the runs folder and found again by
// any later diagnosis, synthesis or machine that asks for the same run.
#include "metering/diagnosis/MeasuredData.hpp"
#include "metering/diagnosis/Model.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace seeddem::metering::diagnosis {

struct RunRequest {
  size_t experiment = 0;       ///< index into MeasuredData::experiments
  const Model* model = nullptr;
  std::uint64_t seed = 1;
  std::string label;           ///< for progress lines ("base", "seed_seed_friction=0.3")
};

struct RunOutcome {
  nlohmann::json record;       ///< the run's record (null if it failed)
  std::string file;            ///< where it is stored
  std::string error;           ///< why it failed (not settled, an exception, ...)
  bool reused = false;         ///< found in the runs folder
  double wall_time_s = 0.0;
};

struct RunOptions {
  std::filesystem::path runs_dir;  ///< records and parameter files; empty: a temporary folder
  int jobs = 0;                    ///< runs at once (0: all cores), one thread each
  bool quiet = false;
  /// A stand-in for the experiments: the record of experiment `e` under
  /// model `m` with random seed `seed`, computed instead of simulated. For
  /// tests of the method on a known response (docs/diagnosis.md, "The
  /// method on a known response"); empty: the real experiments. Its records
  /// are neither stored nor reused, and every request counts as a run made.
  std::function<nlohmann::json(const Experiment& e, const Model& m, std::uint64_t seed)> surrogate;
};

/// Executes run requests in parallel (std::thread workers, each run on one
/// OpenMP thread), reusing
/// records found in the runs folder. Counts the runs it made and reused.
class Runner {
 public:
  Runner(const MeasuredData& data, RunOptions opt);
  ~Runner();
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  /// Runs every request (each distinct run once) and returns the outcomes in
  /// request order. A bad configuration (dem::InputError) stops the batch and
  /// is rethrown; a run that fails otherwise is an outcome with `error`.
  std::vector<RunOutcome> run(const std::vector<RunRequest>& requests);

  /// The parameter file of `m` (written once under the runs folder, named by
  /// its content).
  std::filesystem::path paramsFile(const Model& m);

  int made() const { return made_; }
  int reused() const { return reused_; }
  /// Reused records written by another build (code_version differs).
  int reusedFromOtherBuilds() const { return other_version_; }
  double wallTime() const { return wall_; }  ///< [s] summed over the runs made

 private:
  const MeasuredData& data_;
  RunOptions opt_;
  std::filesystem::path dir_;
  bool temporary_ = false;
  int made_ = 0, reused_ = 0, other_version_ = 0;
  double wall_ = 0.0;
};

/// Value of observable `name` in a record of experiment `e` under model `m`:
/// "angle_deg" of a repose run is re-measured from the stored silhouettes
/// when the experiment's angle_band or the model's differs from the run's;
/// every other name is a numeric key of the record (dots for nested keys).
/// Empty, with the reason in `why`, for a run that did not settle or a
/// record without that key.
std::optional<double> observableValue(const Experiment& e, const Model& m, const nlohmann::json& record,
                                      const std::string& name, std::string& why);

}  // namespace seeddem::metering::diagnosis
