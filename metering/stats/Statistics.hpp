#pragma once
// Small-sample statistics for the run summaries: Student's t distribution
// and the one-sample t test of a mean against zero.
//
// Why: replicate piles come in threes and fours. A change judged "resolved"
// when it exceeds two standard errors (the normal rule) is resolved at
// p ~ 0.05 only for many replicates; with 3 degrees of freedom the 5 % point
// of |t| is 3.18, not 2. docs/validation.md ("Lift-only perturbation").

#include <optional>
#include <vector>

namespace seeddem::metering {

/// Two-sided tail probability P(|T| >= |t|) of Student's t with `dof` > 0
/// degrees of freedom, finite (std::invalid_argument otherwise; the regularised incomplete beta function
/// I_{dof/(dof+t^2)}(dof/2, 1/2), evaluated by its continued fraction).
double studentTTwoSidedP(double t, double dof);

/// Quantile of Student's t: the t with P(T <= t) = `prob`, 0 < prob < 1, on
/// `dof` > 0 degrees of freedom; dof = +infinity gives the standard normal
/// quantile. Found by bisection on studentTTwoSidedP (a monotone function of
/// |t|) to 1e-12 relative; std::invalid_argument for prob or dof out of range.
/// Example: studentTQuantile(0.975, 2) = 4.3027 (two-sided 95 %, 2 dof).
double studentTQuantile(double prob, double dof);

/// Welch-Satterthwaite effective degrees of freedom of the combined standard
/// uncertainty u^2 = u1^2 + u2^2 of two independent estimates with dof1, dof2
/// degrees of freedom (either may be +infinity, a known sd):
/// nu = u^4 / (u1^4 / dof1 + u2^4 / dof2). +infinity when both terms vanish.
double welchSatterthwaite(double u1, double dof1, double u2, double dof2);

/// Upper tail P(X >= x) of the chi-square distribution with `dof` > 0
/// degrees of freedom: the regularised upper incomplete gamma function
/// Q(dof / 2, x / 2), by its power series for x < dof / 2 + 1 and its
/// continued fraction (modified Lentz) above; 1 for x <= 0.
/// std::invalid_argument for dof <= 0 or a non-finite argument.
/// Examples: dof 2: exp(-x / 2); dof 1: erfc(sqrt(x / 2)).
double chiSquareUpperTail(double x, double dof);

/// One-sample test of a mean against zero: the sample's mean, sd (n - 1),
/// standard error and, with two or more values that are not all equal, t,
/// its degrees of freedom, the two-sided p and whether p < alpha (identical
/// values have no scatter to test against: t, p and resolved stay empty).
struct MeanTest {
  int n = 0;
  double mean = 0.0;
  std::optional<double> sd, se, t, p;
  int dof = 0;
  std::optional<bool> resolved;  ///< p < alpha: the mean is resolved from zero
};
MeanTest meanAgainstZero(const std::vector<double>& values, double alpha = 0.05);

/// A difference `change` with standard error `se` on `dof` degrees of
/// freedom: two-sided p of t = change / se; empty when se is not > 0 (no
/// scatter: nothing to test against) or the change is not finite.
std::optional<double> changePValue(double change, double se, double dof);

}  // namespace seeddem::metering
