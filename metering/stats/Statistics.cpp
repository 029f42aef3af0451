#include "metering/stats/Statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace seeddem::metering {
namespace {

/// Continued fraction of the incomplete beta function (modified Lentz
/// evaluation of the standard expansion, e.g. Abramowitz & Stegun 26.5.8),
/// converging fast for x < (a + 1) / (a + b + 2).
double betaContinuedFraction(double a, double b, double x) {
  constexpr double tiny = 1e-300, eps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 500; ++m) {
    const double m2 = 2.0 * m;
    // even term d_{2m}
    double num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < tiny) d = tiny;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    f *= d * c;
    // odd term d_{2m+1}
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < tiny) d = tiny;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double step = d * c;
    f *= step;
    if (std::abs(step - 1.0) < eps) break;
  }
  return f;
}

/// Regularised incomplete beta function I_x(a, b), 0 <= x <= 1.
double regularisedBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) +
                           b * std::log1p(-x);
  const double front = std::exp(log_front);
  if (x < (a + 1.0) / (a + b + 2.0)) return front * betaContinuedFraction(a, b, x) / a;
  return 1.0 - front * betaContinuedFraction(b, a, 1.0 - x) / b;  // symmetry I_x(a,b) = 1 - I_{1-x}(b,a)
}

}  // namespace

double studentTTwoSidedP(double t, double dof) {
  if (!(dof > 0.0) || !std::isfinite(dof))
    throw std::invalid_argument("studentTTwoSidedP: degrees of freedom must be finite and > 0");
  if (std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0.0;
  if (dof > 1e7) return std::erfc(std::abs(t) / std::sqrt(2.0));  // the normal limit (see studentTQuantile)
  return regularisedBeta(0.5 * dof, 0.5, dof / (dof + t * t));
}

double studentTQuantile(double prob, double dof) {
  if (!(prob > 0.0 && prob < 1.0)) throw std::invalid_argument("studentTQuantile: the probability must lie in (0, 1)");
  if (!(dof > 0.0) || std::isnan(dof)) throw std::invalid_argument("studentTQuantile: degrees of freedom must be > 0");
  if (prob == 0.5) return 0.0;
  // Two-sided tail of |t| that leaves `prob` below t (symmetry for prob < 0.5).
  const double tail = 2.0 * std::min(prob, 1.0 - prob);
  // Above 1e7 dof the t and normal quantiles agree to 1e-7 relative, and
  // the incomplete beta loses precision: use the normal.
  const auto two_sided = [dof](double t) {
    return dof > 1e7 ? std::erfc(t / std::sqrt(2.0)) : studentTTwoSidedP(t, dof);
  };
  double lo = 0.0, hi = 1.0;
  while (two_sided(hi) > tail && hi < 1e12) hi *= 2.0;  // bracket: the tail falls with t
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (two_sided(mid) > tail ? lo : hi) = mid;
  }
  const double t = 0.5 * (lo + hi);
  return prob > 0.5 ? t : -t;
}

double chiSquareUpperTail(double x, double dof) {
  if (!(dof > 0.0) || !std::isfinite(dof) || std::isnan(x))
    throw std::invalid_argument("chiSquareUpperTail: dof must be finite and > 0, x a number");
  if (x <= 0.0) return 1.0;
  if (std::isinf(x)) return 0.0;
  const double a = 0.5 * dof, z = 0.5 * x;
  const double log_pre = a * std::log(z) - z - std::lgamma(a);  // z^a e^-z / Gamma(a)
  if (z < a + 1.0) {
    // P(a, z) = z^a e^-z / Gamma(a + 1) * sum_n z^n / ((a + 1) ... (a + n))
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= z / (a + n);
      sum += term;
      if (std::fabs(term) < 1e-16 * std::fabs(sum)) break;
    }
    return std::clamp(1.0 - sum * std::exp(log_pre), 0.0, 1.0);
  }
  // Q(a, z) = z^a e^-z / Gamma(a) * 1 / (z + 1 - a - 1 (1 - a) / (z + 3 - a - ...)), modified Lentz.
  const double tiny = 1e-300;
  double b = z + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int n = 1; n < 10000; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < 1e-16) break;
  }
  return std::clamp(std::exp(log_pre) * h, 0.0, 1.0);
}

double welchSatterthwaite(double u1, double dof1, double u2, double dof2) {
  const double a = u1 * u1, b = u2 * u2;
  // A term without uncertainty (u = 0) or with a known sd (dof = inf) adds nothing.
  const auto term = [](double v, double dof) { return v == 0.0 || std::isinf(dof) ? 0.0 : v * v / dof; };
  const double den = term(a, dof1) + term(b, dof2);
  if (!(den > 0.0)) return std::numeric_limits<double>::infinity();
  return (a + b) * (a + b) / den;
}

std::optional<double> changePValue(double change, double se, double dof) {
  if (!(se > 0.0) || !std::isfinite(change)) return std::nullopt;  // no scatter (or none known): no test
  return studentTTwoSidedP(change / se, dof);
}

MeanTest meanAgainstZero(const std::vector<double>& v, double alpha) {
  MeanTest m;
  m.n = static_cast<int>(v.size());
  if (v.empty()) return m;
  const double n = static_cast<double>(v.size());
  m.mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  if (v.size() < 2) return m;
  double ss = 0.0;
  for (double x : v) ss += (x - m.mean) * (x - m.mean);
  m.sd = std::sqrt(ss / (n - 1.0));
  m.se = *m.sd / std::sqrt(n);
  m.dof = m.n - 1;
  m.p = changePValue(m.mean, *m.se, m.dof);
  if (m.p) {
    m.t = m.mean / *m.se;
    m.resolved = *m.p < alpha;
  }
  return m;
}

}  // namespace seeddem::metering
