#pragma once
// Discrepancy diagnosis (docs/diagnosis.md): given measured data, which
// observables does the model miss, which candidate cause explains them, at
// which value, and what does the extended model gain, also on observables
// held out of the fit. And its inverse for tests: synthesize measured data
// with an effect hidden in it.
//
// Method, in short (docs/diagnosis.md, "Method"):
//  - every model point is run with the same R random seeds (common random
//    numbers), so that differences between points are paired;
//  - misfit of observable j: z_j = (m_j - mu_j) / sqrt(s_j^2/n_j + sigma_j^2/R),
//    Welch-Satterthwaite dof, two-sided p; "missed" where p < alpha / J
//    (Bonferroni over the J observables);
//  - a continuous candidate is screened with one step h from the base value:
//    sensitivities g_j from the paired differences; the weighted least-squares
//    value is then run, the model re-linearised there (secant to the nearest
//    earlier run point at least half a screening step away; with
//    regressed_slope, the slope regressed with one intercept per seed over
//    the points run so far within two screening steps) and run again
//    while the estimate moves (up to 4 runs; a point that gives no value is
//    replaced by one halfway back); the interval is the set
//    {p : chi2(p) <= chi2_min + q}, q = t((1 + level) / 2, nu)^2 (inflated by the
//    Birge factor chi2_min / (J_informative - k) when above 1), with each
//    g_j's own standard error in the variance (a Fieller-type set);
//  - a discrete candidate (a rolling model, the angle's fit band) is run at
//    each choice;
//  - pairs of the best screened candidates are tried as a two-parameter
//    combination;
//  - score = chi2 of the verified run + k ln J (BIC-like; k parameters);
//    a run "explains" the data when no observable is missed and the overall
//    chi-square test (normal-equivalent z) passes; "consistent" needs the
//    same of the model as given; the cause is the best-scoring candidate
//    that explains the data; others within 2 score units that do not nest it make the
//    verdict "ambiguous" (with the lab observable that best separates them);
//    none: "unexplained".
#include "metering/diagnosis/MeasuredData.hpp"
#include "metering/diagnosis/Model.hpp"
#include "metering/diagnosis/Runs.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace seeddem::metering::diagnosis {

/// The slope of an observable on one parameter from runs at values x[k]
/// that share their seeds (y[k][r]: run point k, seed r; NaN = no value):
/// least squares with one intercept per seed (a seed's own level drops out,
/// as in a paired difference), the slope's standard error from the residuals,
/// dof = values - seeds - 1 (seeds seen at fewer than two points left out).
/// dof = 0: not resolved (fewer than two seeds, or no spread in x).
struct PairedSlope {
  double slope = 0, se = 0;
  int dof = 0;
};
PairedSlope pairedSlope(const std::vector<double>& x, const std::vector<std::vector<double>>& y);
/// The slope at x0 of y = a_seed + b (x - x0) + c (x - x0)^2 fitted the same
/// way (dof = values - seeds - 2): a response that curves between the run
/// points does not bias it as it biases the straight line's (the angle
/// saturates in the rolling friction). Fewer than three distinct x, or too
/// few values: pairedSlope.
PairedSlope pairedSlopeAt(const std::vector<double>& x, const std::vector<std::vector<double>>& y, double x0);

struct Candidate {
  std::string name;
  std::string parameter;  ///< registry name (Model.hpp)
  std::string effect;     ///< the physical effect it stands for
  bool discrete = false;
  double lo = 0.0, hi = 0.0, step = 0.0;  ///< continuous: search range and screening step
  std::vector<std::string> choices;        ///< discrete
  std::vector<std::string> types;          ///< experiment types it can change (empty: all)
};

/// The catalogue for a model (per-pair rolling friction from its materials).
std::vector<Candidate> catalogue(const Model& base);
/// One line per candidate: name, parameter, range, effect.
std::string catalogueText(const std::vector<Candidate>& c);

struct MisfitRow {
  std::string experiment, observable;
  double measured_mean = 0, measured_sd = 0;
  int measured_n = 0;
  double sim_mean = 0, sim_sd = 0;
  int sim_n = 0;
  double z = 0, dof = 0, p = 1;
  bool missed = false;
};

struct Misfit {
  std::vector<MisfitRow> rows;
  double chi2 = 0;
  /// Sum of the rows' normal-equivalent z^2 (each row's t test p turned into
  /// the standard normal z with the same p): chi-square on J dof for a model
  /// that fits, whatever the rows' small dof.
  double chi2_normal = 0;
  int missed = 0;
  double meanZ2() const { return rows.empty() ? 0.0 : chi2 / static_cast<double>(rows.size()); }
};

struct CandidateFit {
  std::vector<std::string> names, parameters;  ///< one (single) or two (combination)
  bool discrete = false;
  std::vector<double> values, low, high;       ///< continuous; low/high NaN where open
  std::vector<bool> low_bounded, high_bounded;
  std::vector<double> verified_at;             ///< the parameter point of the verifying run
  std::string choice;                          ///< discrete
  double chi2_linear = 0;                      ///< screening prediction
  std::optional<Misfit> after;                 ///< run at the fitted value
  double score = 0;
  /// No observable missed after, and the overall test of the verified run
  /// passes: chi2_normal on J - k dof has p >= alpha (where J > k).
  bool explains = false;
  double fit_p = 1;                            ///< that overall p (1 where J <= k)
  std::string note;
  std::string label() const;                   ///< "a" or "a+b"
};

struct Recommendation {
  std::string experiment, observable, between;
  double separation = 0;  ///< |difference of the two candidates' means| / its standard error
};

struct Gain {
  double misfit_before = 0, misfit_after = 0;        ///< mean z^2 over the observables
  double held_out_before = 0, held_out_after = 0;    ///< mean z^2 of left-out predictions
  int held_out_count = 0;                            ///< observables that could be left out
  bool verified_by_rerun = false;
};

struct DiagnoseOptions {
  std::vector<std::string> candidates;  ///< names (empty: every candidate the experiments can feel)
  int replicates = 3;
  std::uint64_t first_seed = 1;         ///< base and every candidate run use seeds first_seed .. + R - 1
  double alpha = 0.05;
  double level = 0.95;                  ///< two-sided confidence of the reported intervals
  /// Verification slopes regressed over all nearby points (pairedSlope)
  /// instead of the paired secant to one (`--regressed-slope`).
  bool regressed_slope = false;
  /// Treat the observables of one experiment as independent (the method
  /// before 2026-12-25; `--independent-observables`). Default: their
  /// correlation, estimated from the base runs and the lab's tests, enters
  /// every chi-square (Evaluator::setCorrelation in Diagnose.cpp).
  bool independent_observables = false;
  bool combinations = true;             ///< also try pairs of the best screened candidates
  double tie = 2.0;                     ///< score difference below which two candidates tie
  RunOptions runs;
};

struct Diagnosis {
  std::string verdict;  ///< consistent | explained | ambiguous | unexplained
  Misfit before;
  std::vector<CandidateFit> candidates;  ///< best score first
  std::optional<size_t> cause;           ///< index into candidates
  std::optional<size_t> best;            ///< the best candidate that explains the data (also when tied)
  double before_fit_p = 1;               ///< overall test of the model as given (chi2_normal on J dof)
  /// The observables' correlation every chi-square uses (row-major J x J;
  /// the identity with independent_observables).
  std::vector<std::vector<double>> correlation;
  std::vector<size_t> tied;              ///< candidates tied with the best (ambiguous)
  std::optional<Recommendation> recommendation;
  Gain gain;
  std::vector<std::string> skipped;      ///< candidates not tried, with the reason
  Model extended;                        ///< the model with the cause applied
  int runs_made = 0, runs_reused = 0;
  int runs_reused_other_build = 0;       ///< reused records made by another build
  double wall_time_s = 0;
};

Diagnosis diagnose(const MeasuredData& data, const DiagnoseOptions& opt);
nlohmann::json diagnosisJson(const MeasuredData& data, const DiagnoseOptions& opt, const Diagnosis& d);
std::string diagnosisText(const Diagnosis& d);
/// The figure: z per observable before and after (`file`) and the candidate
/// scores (`<stem>_scores.svg`). Returns the files written.
std::vector<std::filesystem::path> writeDiagnosisSvg(const std::filesystem::path& file, const Diagnosis& d);

struct SynthesizeOptions {
  std::vector<std::pair<std::string, std::string>> effects;  ///< candidate or parameter name, value
  int replicates = 3;
  std::uint64_t seed = 1;  ///< the synthetic lab's seeds: 1e9 + 1000 seed + r (never a diagnosis seed)
  RunOptions runs;
};
/// Runs the template's experiments under the model with the effects
/// applied and returns the measured-data file text (replicate values of
/// every observable the template lists; nothing that names the effect).
std::string synthesize(const MeasuredData& tmpl, const SynthesizeOptions& opt);
/// Applies one effect (candidate name or parameter name; number or choice).
void applyEffect(Model& m, const std::string& name, const std::string& value);

}  // namespace seeddem::metering::diagnosis
