#pragma once
// Tables of repose run records (`seeddem repose --json`): the records are
// grouped by the test they ran (everything recorded except the random seed,
// the time limit and the run's bookkeeping),
// and each group gets the mean angle, the scatter between its piles and its
// standard error. Groups that differ only in the lift speed by a factor of
// two are compared: the 95 % interval of the change (same-fill pairs where
// there are two or more, else independent piles with the pooled sd) against
// the +-1 deg tolerance of docs/validation.md, as a command (`seeddem
// summarize repose`). Runs that
// differ from the defaults only in a lift-phase setting are compared with the
// default runs of the same fills.
#include "dem/SeedShapes.hpp"
#include "metering/stats/Statistics.hpp"
#include "metering/plot/SvgPlot.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace seeddem::metering {

/// What one repose record says about its test and its pile.
struct ReposeRecord {
  std::string file;
  std::string shape;               ///< canonical name, "mix", or "sphere" (kSphereShape)
  /// [m] `sphere_diameter_m` of a "sphere" record (one sphere per seed);
  /// empty for every other shape. Part of the test: records of other
  /// diameters, and spherical-seed records, are other tests.
  std::optional<double> sphere_diameter_m;
  std::vector<double> mix_ratio;   ///< fractions (sum 1) for a mix, empty otherwise
  long seeds = 0;
  std::uint64_t seed = 0;
  double lift_speed = 0.0;         ///< [m/s]
  double stiffness_scale = 1.0;
  dem::ClumpResolution clump;      ///< the default for records without the key
  /// Seed-seed rolling friction of the pairs that can occur in this test
  /// (both shapes present), as (a, b, mu_r) with a <= b, sorted.
  std::vector<std::tuple<std::string, std::string, double>> rolling_friction;
  /// True when the record has no table and it was taken from the parameter
  /// file (with its "mu_r" key applied): right for runs made with that file.
  bool rolling_from_params = false;
  std::optional<double> angle_deg;  ///< empty when the run could not measure a pile
  double side_sd_deg = 0.0;         ///< spread over the sides of this one pile
  double height_mm = 0.0, radius_mm = 0.0;
  bool settled = false;
  /// Seeds left in the rising tube at the end (`seeds_carried_by_tube`: carried
  /// up, not part of the pile and its angle); 0 for records before the key.
  int carried = 0;
  long steps = 0;
  /// Steps from the lift on (`lift_time_step.steps`: runs with the adaptive or a scaled lift step).
  std::optional<long> lift_steps;
  /// When the lift started [s] (`lift_start_s`): equal in runs of one fill.
  std::optional<double> lift_start_s;
  double wall_time_s = 0.0;
  std::string code_version;         ///< "not recorded" for records before the key
  /// The rest of the test (reposeScenarioDigest: parameter file, tube, fill,
  /// rest criterion, angle settings). Records before the key are taken to
  /// have run the defaults with the parameter file given to the reader.
  std::string scenario_digest;
  bool scenario_recorded = false;
  /// The record names the build that made it and the scenario it ran: it
  /// can be pooled with others of the same test. Records made before those
  /// keys are left out of summaries and fits unless asked for
  /// (`--include-unidentified`), since they would be pooled as if they had
  /// run the default scenario.
  bool identified() const { return scenario_recorded && code_version != "not recorded"; }
  bool default_scenario = true;     ///< digest equals that of the defaults (label shows it otherwise)
  /// Keys of the record's `scenario` that differ from the defaults' (or that
  /// only one of them has), sorted; shown in the label. Empty when the record
  /// has no `scenario` or it is the default.
  std::vector<std::string> scenario_changes;
  /// The record's value of each of `scenario_changes` as compact JSON
  /// ("absent" where only the defaults have the key), e.g. "0.99" for
  /// lift_step_factor: shown in the label after the key.
  std::vector<std::string> scenario_change_values;
};

/// A JSON file to read as a run record; `listed` when it was found by
/// listing a folder (skip what is not a record) rather than named (an error).
struct RecordFile {
  std::filesystem::path file;
  bool listed = false;
};

/// The record files of files and folders (every *.json of a folder, sorted),
/// each once: a file named and also found in a named folder counts as named.
/// Throws dem::InputError for a missing path or a folder without .json files.
std::vector<RecordFile> listRecordFiles(const std::vector<std::filesystem::path>& from);

/// Reads one record. Throws dem::InputError naming the file and the key for
/// anything that is not a `seeddem repose --json` record. `params` resolves
/// the rolling friction of records without a table (empty = the paper file).
ReposeRecord readReposeRecord(const std::filesystem::path& file, const std::filesystem::path& params = {});

/// Reads record files and folders of them (every *.json, sorted). In a
/// folder, calibration summaries and files that are not run records are
/// skipped with a warning; a file named on its own must be a record. A file
/// named twice is read once.
std::vector<ReposeRecord> readReposeRecords(const std::vector<std::filesystem::path>& from,
                                            const std::filesystem::path& params = {});

/// Records left out of a summary or a fit, and why (counts per reason).
struct UnidentifiedRecords {
  int no_code_version = 0, no_scenario_digest = 0, total = 0;  ///< a record may lack both
  /// "N of M records ... left out" or "" when none; names the flag that keeps them.
  std::string message(size_t of, const std::string& flag = "--include-unidentified") const;
};
/// Removes the records that are not identified() (unless `keep`), counting them.
UnidentifiedRecords dropUnidentified(std::vector<ReposeRecord>& records, bool keep = false);

/// Records of one test: the same shape (and mix; for "sphere" the
/// diameter), seed count, lift speed, stiffness, clump, rolling friction and
/// scenario digest.
struct ReposeGroup {
  std::vector<size_t> members;  ///< indices into the records, by random seed
  std::string label;            ///< e.g. "horse-tooth, mu_r 0.0042, lift 0.01 m/s"
  int measured = 0;             ///< members at rest with an angle: the statistics use these only
  double mean_deg = 0.0;        ///< mean of the pile angles
  std::optional<double> sd_deg; ///< sd between piles (n - 1), when two or more
  std::optional<double> se_deg; ///< sd / sqrt(n)
  double side_sd_deg = 0.0;     ///< mean of the piles' own side sd
  double height_mm = 0.0, radius_mm = 0.0;  ///< means
  int settled = 0;
  int carried = 0;              ///< seeds left in the tube, summed over the measured piles
};

/// Groups in order of first appearance; members sorted by random seed.
std::vector<ReposeGroup> groupReposeRecords(const std::vector<ReposeRecord>& records);

/// Two groups that differ only in the lift speed, the slow one at half the
/// speed of the fast one: does halving change the angle by less than the
/// replicate scatter (the criterion of docs/validation.md), and is the
/// change resolved against its own standard error?
struct LiftSpeedHalving {
  size_t fast = 0, slow = 0;       ///< group indices
  double change_deg = 0.0;         ///< mean(slow) - mean(fast), piles at rest
  std::optional<double> scatter_deg;    ///< pooled sd between piles of the two groups
  std::optional<double> change_se_deg;  ///< standard error of the change
  /// |change| < pooled sd; empty when neither group has two piles.
  std::optional<bool> within_scatter;
  /// Degrees of freedom of the pooled sd (sum of n - 1 over the groups with
  /// two or more piles) and the two-sided p of t = change / se on them.
  int dof = 0;
  std::optional<double> p_value;
  /// p < 0.05 (Student's t, not the normal 2-se rule: with 3 degrees of
  /// freedom |t| must exceed 3.18): the change itself is resolved; empty as
  /// above, and when every pile of both groups gave the same angle (se 0).
  std::optional<bool> resolved;
  /// Random seeds at both speeds share the fill (the lift starts from the
  /// same state): their mean paired change, and how many pairs.
  int paired = 0;
  double paired_change_deg = 0.0;
  /// |mean same-fill change| < pooled sd: the criterion on the change that
  /// halving makes to the same fills (the fill's own scatter taken out);
  /// empty without pairs or without a pooled sd.
  std::optional<bool> paired_within_scatter;
  /// 95 % interval of the change (change -/+ t(0.975, dof) se, pooled sd)
  /// and of the mean same-fill change (paired t on paired - 1 dof, from
  /// two pairs on); empty without scatter.
  std::optional<std::pair<double, double>> change_ci_deg, paired_ci_deg;
  /// The criterion as an interval statement: the change is within
  /// +-liftSpeedTolerance() with 95 % confidence (true), the whole interval
  /// lies beyond it (false), or neither (empty: not decided; whether the
  /// change is resolved from zero is `resolved`). Decided on the
  /// same-fill interval where there are two or more pairs (less scatter),
  /// else on the independent-pile interval.
  std::optional<bool> quasi_static;
  bool decided_on_pairs = false;
};

/// [deg] The lift-speed tolerance: halving the speed must change the mean
/// angle by less than this, with 95 % confidence. Below the smallest
/// difference between the shapes in the paper's Table 2 (1.34 deg, prism -
/// spherical), so that a lift-speed effect cannot pass for a shape effect.
constexpr double liftSpeedTolerance() { return 1.0; }

std::vector<LiftSpeedHalving> liftSpeedHalvings(const std::vector<ReposeRecord>& records,
                                                const std::vector<ReposeGroup>& groups);

/// Scenario keys that act only after the fill (`--lift-step`): runs that
/// differ from the defaults only in these start their lift from the same fill
/// as a default run with the same random seed.
inline const std::vector<std::string>& liftPhaseKeys() {
  static const std::vector<std::string> keys{"lift_time_step", "lift_step_factor"};
  return keys;
}

/// Same-fill comparison of a lift-phase setting: a group of the default
/// scenario and a group of the same test (shape, seeds, lift speed, ...) whose
/// scenario differs from the defaults only in lift-phase keys, paired by
/// random seed. Does the setting move the pile by less than the replicate
/// scatter of the default runs?
struct LiftPhaseComparison {
  size_t base = 0, changed = 0;                   ///< group indices
  std::vector<std::string> keys;                  ///< the scenario keys that differ
  /// Records (base, changed) of one random seed, both at rest with an angle,
  /// whose lift started at the same time where both record it (one fill);
  /// each record in at most one pair.
  std::vector<std::pair<size_t, size_t>> pairs;
  double mean_change_deg = 0.0;                   ///< mean of angle(changed) - angle(base) over the pairs
  std::optional<double> change_sd_deg;            ///< sd of the paired changes (two or more pairs)
  std::optional<double> scatter_deg;              ///< sd between piles of the base group (two or more at rest)
  std::optional<bool> within_scatter;             ///< |mean change| < scatter
  /// Steps from the lift on, base runs / changed runs, over the pairs; empty
  /// unless every changed run records its lift steps (the fill, the same in
  /// both runs of a pair, is then taken off the base run's total).
  std::optional<double> lift_step_ratio;
  /// Whole-run wall time, base / changed, over the pairs; empty unless every
  /// run of the pairs records one.
  std::optional<double> wall_ratio;
};

/// Every (default group, lift-phase group) of one test with at least one pair.
std::vector<LiftPhaseComparison> liftPhaseComparisons(const std::vector<ReposeRecord>& records,
                                                      const std::vector<ReposeGroup>& groups);

/// Every same-fill change of one lift-phase setting (one changed scenario,
/// by digest), pooled over the tests it was run in, and whether their mean is
/// resolved from zero (Student's t on n - 1 degrees of freedom, p < 0.05).
/// In order of first appearance in `comparisons`.
struct PooledLiftPhaseChange {
  std::string digest;                 ///< the changed runs' scenario digest
  size_t group = 0;                   ///< the changed group of the first comparison (for its label)
  std::vector<std::string> keys;      ///< lift-phase keys that differ from the defaults
  std::vector<double> changes_deg;    ///< angle(changed) - angle(default), one per pair
  MeanTest test;
};
std::vector<PooledLiftPhaseChange> pooledLiftPhaseChanges(const std::vector<ReposeRecord>& records,
                                                          const std::vector<ReposeGroup>& groups,
                                                          const std::vector<LiftPhaseComparison>& comparisons);

/// Angle of repose versus lift speed (the lift-speed study as a figure): one
/// colour per test run at two or more lift speeds (groups that differ only
/// in the lift speed), each pile at rest as a small marker and the group
/// means joined, with error bars of the sd between piles (none for one
/// pile). No series when no test has two lift speeds.
SvgChart liftSpeedChart(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups);

/// Markdown tables (groups, the halvings, the lift-phase comparisons) for the terminal and docs.
std::string summaryMarkdown(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups,
                            const std::vector<LiftSpeedHalving>& halvings,
                            const std::vector<LiftPhaseComparison>& comparisons = {});

/// The same as JSON.
std::string summaryJson(const std::vector<ReposeRecord>& records, const std::vector<ReposeGroup>& groups,
                        const std::vector<LiftSpeedHalving>& halvings,
                        const std::vector<LiftPhaseComparison>& comparisons = {});

}  // namespace seeddem::metering
