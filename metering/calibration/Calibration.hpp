#pragma once
// Rolling-friction calibration against a measured angle of repose (the
// paper's Fig. 10 workflow, docs/calibration.md): sweep mu_r, run R
// replicate repose tests per value with different random seeds, fit the
// angle as a polynomial in mu_r over all replicate values, and invert the fit
// at the measured angle. The reported interval combines the measurement's
// standard error and the fit's standard error (which carries the replicate
// scatter); by default it is the exact inverse (Fieller-type) interval at
// 95 % with the Student-t quantile of the Welch-Satterthwaite degrees of
// freedom (docs/calibration.md, "Interval").
//
// The numerical parts (fit, inversion, parsing) are free functions so that
// they can be tested against closed forms without running simulations.
#include "metering/repose/ReposeTest.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace seeddem::metering {

/// A measured angle of repose [deg]: replicate values, or mean and sd over n tests.
struct MeasuredAngle {
  double mean = 0.0;
  double sd = 0.0;
  int n = 1;
  std::vector<double> values;  ///< raw replicate values if given
  /// Standard error of the mean [deg].
  double standardError() const { return n > 0 ? sd / std::sqrt(static_cast<double>(n)) : sd; }
  /// Degrees of freedom of that standard error: n - 1 for n >= 2 tests; a
  /// single value's sd ("25.3+-0.62") is taken as known (+infinity).
  double dof() const { return n >= 2 ? n - 1.0 : std::numeric_limits<double>::infinity(); }
};

/// Accepts "25.3+-0.62" (n = 1: the sd is taken as the uncertainty of one
/// test), "25.3+-0.62/5" (mean, sd over 5 tests), a comma list of replicate
/// values "24.7,25.9,26.2,24.7,25.2", or "table2:SHAPE" for the paper's Table 2
/// (horse-tooth, prism, spherical). Throws dem::InputError naming the text.
MeasuredAngle parseMeasuredAngle(const std::string& text);

/// A list of values "0.001,0.003,0.005", a range "FROM:TO:COUNT" (COUNT
/// evenly spaced values, ends included) or one number. Throws dem::InputError.
std::vector<double> parseSweep(const std::string& text, const std::string& option = "--mu-r");

/// Least-squares polynomial y = c0 + c1 x + ... + c_d x^d.
struct PolyFit {
  int degree = 1;
  std::vector<double> coef;
  double r2 = 0.0;
  std::vector<double> residuals;  ///< per observation, y - fit
  double residual_sd = 0.0;       ///< sqrt(SSR / dof)
  int dof = 0;                    ///< observations - (degree + 1)
  Eigen::MatrixXd covariance;     ///< of coef: s^2 (X^T X)^-1
  double eval(double x) const;
  double slope(double x) const;
  /// Standard error of the fitted mean at x: sqrt(g^T C g), g = (1, x, x^2, ...).
  double standardError(double x) const;
};

/// Does the fitted angle rise with mu_r? The fit's slope dA/dmu_r at `at`,
/// its standard error sqrt(h^T C h) with h = (0, 1, 2 at, 3 at^2, ...),
/// t = slope / se and the two-sided p of Student's t on the fit's dof. For a
/// straight line this is the textbook test of the slope, se = s / sqrt(Sxx)
/// (independent of `at`). Units: deg per unit mu_r.
struct SlopeTest {
  double at = 0.0, slope = 0.0, se = 0.0;
  std::optional<double> t, p;  ///< empty without scatter (se round-off: <= 1e-12 |slope|) or dof < 1
};
SlopeTest slopeTest(const PolyFit& fit, double at);

/// Throws dem::InputError if there are fewer than degree + 2 observations or
/// fewer than degree + 1 distinct x values.
PolyFit fitPolynomial(const std::vector<double>& x, const std::vector<double>& y, int degree);

/// How the calibration interval is built (docs/calibration.md, "Interval").
enum class IntervalMethod {
  /// Exact inverse interval (Fieller 1954; Draper & Smith, "inverse
  /// prediction"): every mu_r whose fitted angle is within k u(mu_r) of the
  /// measured mean, u(mu)^2 = se(measured)^2 + se_fit(mu)^2. For a line this
  /// is the root set of a quadratic; it is unbounded when the slope is not
  /// resolved at the chosen level.
  Fieller,
  /// Linearised: fit(mu) = mean -/+ k u with u fixed at the solution.
  Wald,
};

struct IntervalOptions {
  IntervalMethod method = IntervalMethod::Fieller;
  double level = 0.95;              ///< two-sided confidence of the interval
  /// An explicit coverage factor k (`--coverage`) instead of the Student-t
  /// quantile t((1 + level) / 2, nu_eff).
  std::optional<double> coverage;
};

struct Inversion {
  double mu_r = 0.0, low = 0.0, high = 0.0;
  double angle_uncertainty = 0.0;  ///< combined standard uncertainty u of the target angle at mu_r [deg]
  double coverage = 2.0;           ///< k used: t((1 + level) / 2, dof) or the explicit override
  double dof = 0.0;                ///< Welch-Satterthwaite dof of u at mu_r (+infinity: none estimated)
  bool coverage_from_t = true;     ///< k is the t quantile (false: the --coverage override)
  IntervalOptions options;
  bool extrapolated = false;       ///< some end of the interval lies outside the sweep range
  /// The unconstrained solution lies below mu_r = 0 (the fit at 0 is above
  /// the measurement) but the measurement is inside the interval at 0: the
  /// point estimate is clipped to 0 and the interval starts there.
  bool at_zero = false;
  /// False if the interval is open on that side within ten sweep widths
  /// (JSON null); the lower end at mu_r = 0 is bounded by mu_r >= 0.
  bool low_bounded = true, high_bounded = true;
};

/// Solves fit(mu) = measured.mean on [lo, hi] (extended by one range width on
/// each side, flagged as extrapolated) and builds the interval of `opt`,
/// k from the t quantile on nu_eff = Welch-Satterthwaite(se_measured on
/// measured.dof(), se_fit(mu) on fit.dof). Throws dem::InputError if the fit
/// does not reach the measured angle or is not monotonic there. A rising fit
/// whose angle at mu_r = 0 is above the measurement is an InputError ("no
/// rolling friction >= 0 reaches it") only when the measurement lies outside
/// the interval there, fit(0) - k u(0) > mean; otherwise the result is
/// mu_r = 0 with at_zero set.
Inversion invertFit(const PolyFit& fit, double lo, double hi, const MeasuredAngle& measured,
                    const IntervalOptions& opt = {});

/// "fieller" | "wald"; InputError otherwise.
IntervalMethod parseIntervalMethod(const std::string& text);
const char* toString(IntervalMethod m);

struct CalibrationConfig {
  ReposeConfig base;  ///< shape, seeds, lift speed, params, ... of every run
  /// Which rolling friction is swept: the intra-shape value of base.shape, or
  /// an inter-shape pair (base.shape is then a 50:50 mix of the two).
  std::optional<std::pair<std::string, std::string>> pair;
  std::vector<double> mu_r;       ///< sweep values
  int replicates = 3;
  std::uint64_t first_seed = 1;   ///< run (value k, replicate r) uses seed first_seed + k * replicates + r
  MeasuredAngle measured;
  int degree = 1;                 ///< 1 linear, 2 quadratic
  IntervalOptions interval;       ///< Fieller at 95 % with the t quantile unless overridden
  /// --from: also fit records that carry no code_version or scenario_digest
  /// (taken as the default scenario); by default they are left out (counted
  /// in a warning) and a named one is refused.
  bool include_unidentified = false;
  /// --from with --angle-band: every record's pile re-measured with this band
  /// (fractions of the pile height) from its stored silhouettes; records
  /// without them are left out (counted in a warning), a named one refused.
  std::optional<std::pair<double, double>> remeasure_band;
  int jobs = 0;                   ///< runs at once (0 = all cores); each run then uses one thread
  std::filesystem::path runs_dir; ///< per-run JSON; finished runs found there are reused (resume)
  /// With runs_dir: each run in progress keeps a checkpoint there
  /// (<run>.ckpt, every this many simulated seconds; 0 = none) and a run
  /// that finds its checkpoint continues from it (bitwise the uninterrupted
  /// run; a checkpoint of another build, of other settings or damaged is
  /// renamed <run>.ckpt.unusable and the run starts again). A checkpoint
  /// found is continued from also with 0. Removed when the run is done.
  double checkpoint_every = 0.5;
  /// [s] wall time of the whole calibration (0 = none; needs runs_dir and
  /// checkpoints): runs still going then stop with their checkpoint, runs
  /// not started are not started, and the result has no fit (`stopped`);
  /// the same command continues. For batch jobs with a time limit.
  double wall_limit = 0.0;
  bool quiet = false;
};

struct CalibrationRun {
  double mu_r = 0.0;
  std::uint64_t seed = 0;
  bool ok = false;                ///< settled and angle measured
  bool settled = false;
  double angle_deg = 0.0, angle_sd_deg = 0.0, pile_height_mm = 0.0;
  double wall_time_s = 0.0;
  bool reused = false;            ///< read back from runs_dir (or --from)
  bool resumed = false;           ///< continued from its checkpoint in runs_dir
  bool stopped = false;           ///< stopped at the wall limit (checkpoint kept) or not started
  std::string source;             ///< record file for runs read with loadCalibrationRuns
  std::string error;
};

struct CalibrationResult {
  std::vector<CalibrationRun> runs;  ///< sweep order: mu_r major, replicate minor
  PolyFit fit;
  std::optional<Inversion> inversion;
  std::string inversion_error;       ///< why there is no inversion
  bool increasing = false;           ///< the per-value mean angles rise strictly with mu_r
  std::optional<SlopeTest> rise;     ///< the fit's slope at the middle of the sweep, tested against zero
  int stopped = 0;                   ///< runs stopped at the wall limit: no fit, run again to continue
};

/// Checks a calibration's settings (InputError on bad ones): values >= 0 and
/// distinct, replicates, fit degree, the pair (two different seed shapes) and
/// that --mu-r-pair does not fix the swept pair. `need_sweep`: also at least
/// degree + 1 values (a run; not for --from, whose values come from the files).
void validateCalibrationConfig(const CalibrationConfig& cfg, bool need_sweep);

/// Random seed of run (value index k, replicate r): first_seed + k * replicates + r,
/// so that no two runs of a sweep share a seed.
std::uint64_t runSeed(const CalibrationConfig& cfg, size_t value_index, int replicate);

/// Which material pair a calibration sweeps, as names in the parameter file.
std::pair<std::string, std::string> calibratedPair(const CalibrationConfig& cfg);

/// The repose configuration of one run of the sweep.
ReposeConfig calibrationRunConfig(const CalibrationConfig& cfg, double mu_r, std::uint64_t seed);

/// Runs (or reuses) every sweep run, fits and inverts. Runs that fail or do
/// not settle are reported and left out of the fit; if too few remain for a
/// fit, the result has no fit and inversion_error says why (nothing thrown). `progress` (optional) is
/// called after each run with (done, total, run).
CalibrationResult runCalibration(const CalibrationConfig& cfg,
                                 const std::function<void(int, int, const CalibrationRun&)>& progress = {});

/// Fit and inversion over finished runs (what runCalibration does after the
/// runs); the sweep values are those of the runs.
CalibrationResult fitCalibration(const CalibrationConfig& cfg, std::vector<CalibrationRun> runs);

/// Run records written by `seeddem repose --json` or a calibration's --runs-dir
/// (files, or folders of *.json), for a calibration from runs made elsewhere:
/// on other machines, in other sessions, by hand. Every record must match the
/// calibration (shape or 50:50 pair mix, seeds, lift speed, stiffness scale;
/// a named file that does not is an InputError naming the file and key, one
/// found in a folder is skipped with a warning); its mu_r is the recorded
/// rolling friction of the calibrated pair (older records without one: the
/// parameter file's value, with a warning). The same (mu_r, seed) twice is an
/// error, the same seed at two values a warning (correlated runs). A
/// calibration's own record (with a run_key) must carry this calibration's
/// key. In a pair calibration the record's intra-shape values must be the
/// fixed ones. Values equal to 1e-9 are one value; a non-empty cfg.mu_r keeps
/// only those values (each must be present). Fewer than degree + 1 values is
/// an InputError. Sorted by (mu_r, seed).
std::vector<CalibrationRun> loadCalibrationRuns(const CalibrationConfig& cfg,
                                                const std::vector<std::filesystem::path>& from);

/// The distinct mu_r values of a set of runs, ascending.
std::vector<double> sweepValues(const std::vector<CalibrationRun>& runs);

std::string calibrationJson(const CalibrationConfig& cfg, const CalibrationResult& r);

/// Writes `in` (a materials + pairs TOML file) to `out` with the rolling
/// friction of pair (a, b) set to mu_r and a header naming the calibration.
void writeCalibratedParams(const std::filesystem::path& in, const std::filesystem::path& out, const std::string& a,
                           const std::string& b, double mu_r, const std::string& note);

/// Angle versus mu_r (replicates, means with sd bars, the fit, the measured
/// band and the calibrated value with its interval) as an SVG figure.
void writeCalibrationSvg(const std::filesystem::path& file, const CalibrationConfig& cfg, const CalibrationResult& r);

}  // namespace seeddem::metering
