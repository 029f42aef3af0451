#include "metering/calibration/Calibration.hpp"

#include "dem/SeedShapes.hpp"
#include "dem/Types.hpp"
#include "metering/repose/ReposeRecordFile.hpp"
#include "metering/repose/ReposeSummary.hpp"
#include "metering/stats/Statistics.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/plot/SvgPlot.hpp"
#include "metering/Version.hpp"

#include <nlohmann/json.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>
#include <tuple>

namespace seeddem::metering {
namespace {

using dem::InputError;

double parseNumber(const std::string& s, const std::string& whole) {
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  while (used < s.size() && std::isspace(static_cast<unsigned char>(s[used]))) ++used;
  if (used != s.size() || s.empty() || !std::isfinite(v))
    throw InputError("--measured '" + whole + "': '" + s +
                     "' is not a number (expected MEAN+-SD, MEAN+-SD/N, a comma list of angles, or table2:SHAPE)");
  return v;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

/// Mean and sample sd (n - 1; 0 for fewer than two values).
std::pair<double, double> meanSd(const std::vector<double>& v) {
  if (v.empty()) return {0.0, 0.0};
  const double n = static_cast<double>(v.size());
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double s = 0.0;
  for (double x : v) s += (x - mean) * (x - mean);
  return {mean, v.size() > 1 ? std::sqrt(s / (n - 1.0)) : 0.0};
}

/// Angles of the valid runs at one sweep value.
std::vector<double> validAngles(const std::vector<CalibrationRun>& runs, double mu) {
  std::vector<double> a;
  for (const auto& r : runs)
    if (r.ok && r.mu_r == mu) a.push_back(r.angle_deg);
  return a;
}

}  // namespace

// --- measured angle --------------------------------------------------------

MeasuredAngle parseMeasuredAngle(const std::string& text) {
  const std::string t = trim(text);
  MeasuredAngle m;
  if (t.rfind("table2:", 0) == 0) {
    // The paper's Table 2: five cylinder-lifting tests per shape [deg].
    const std::string shape = t.substr(7);
    if (shape == "horse-tooth") m.values = {24.7, 25.9, 26.2, 24.7, 25.2};
    else if (shape == "prism") m.values = {24.1, 23.7, 24.2, 22.9, 22.7};
    else if (shape == "spherical") m.values = {22.0, 22.7, 21.9, 21.7, 22.6};
    else throw InputError("--measured '" + text + "': Table 2 has horse-tooth, prism and spherical");
  } else if (t.find(',') != std::string::npos) {
    std::stringstream ss(t);
    std::string item;
    while (std::getline(ss, item, ',')) m.values.push_back(parseNumber(trim(item), text));
    if (m.values.size() < 2) throw InputError("--measured '" + text + "': a list needs at least two angles");
  } else if (const auto pm = t.find("+-"); pm != std::string::npos) {
    m.mean = parseNumber(trim(t.substr(0, pm)), text);
    std::string rest = t.substr(pm + 2);
    if (const auto slash = rest.find('/'); slash != std::string::npos) {
      const double n = parseNumber(trim(rest.substr(slash + 1)), text);
      if (n < 1 || n > 1e6 || n != std::floor(n))
        throw InputError("--measured '" + text + "': N after '/' must be a whole number 1..1e6");
      m.n = static_cast<int>(n);
      rest = rest.substr(0, slash);
    }
    m.sd = parseNumber(trim(rest), text);
    if (m.sd < 0.0) throw InputError("--measured '" + text + "': the sd must be >= 0");
  } else {
    m.mean = parseNumber(t, text);
  }
  if (!m.values.empty()) {
    m.n = static_cast<int>(m.values.size());
    std::tie(m.mean, m.sd) = meanSd(m.values);
  }
  if (!(m.mean > 0.0 && m.mean < 90.0)) throw InputError("--measured '" + text + "': the angle must lie in (0, 90) deg");
  return m;
}

std::vector<double> parseSweep(const std::string& text, const std::string& option) {
  auto num = [&](const std::string& s) {
    size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(trim(s), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != trim(s).size() || !std::isfinite(v))
      throw InputError(option + " '" + text + "': '" + s + "' is not a number (expected a list A,B,C or a range FROM:TO:COUNT)");
    return v;
  };
  std::vector<double> out;
  const std::string t = trim(text);
  if (t.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream ss(t);
    for (std::string item; std::getline(ss, item, ':');) parts.push_back(item);
    if (parts.size() != 3) throw InputError(option + " '" + text + "': a range is FROM:TO:COUNT");
    const double a = num(parts[0]), b = num(parts[1]), n = num(parts[2]);
    if (n < 2 || n > 1000 || n != std::floor(n))
      throw InputError(option + " '" + text + "': COUNT must be a whole number 2..1000");
    for (int k = 0; k < static_cast<int>(n); ++k) out.push_back(a + (b - a) * k / (n - 1));
    out.back() = b;  // the end exactly, not a rounded sum
  } else {
    if (!t.empty() && t.back() == ',') throw InputError(option + " '" + text + "': trailing comma");
    std::stringstream ss(t);
    for (std::string item; std::getline(ss, item, ',');) out.push_back(num(item));
  }
  for (double v : out)
    if (v < 0.0) throw InputError(option + " '" + text + "': rolling friction must be >= 0");
  return out;
}

// --- polynomial fit ----------------------------------------------------------

double PolyFit::eval(double x) const {
  double v = 0.0;
  for (size_t k = coef.size(); k-- > 0;) v = v * x + coef[k];
  return v;
}

double PolyFit::slope(double x) const {
  double v = 0.0;
  for (size_t k = coef.size(); k-- > 1;) v = v * x + static_cast<double>(k) * coef[k];
  return v;
}

SlopeTest slopeTest(const PolyFit& fit, double at) {
  SlopeTest st;
  st.at = at;
  st.slope = fit.slope(at);
  const auto p = static_cast<Eigen::Index>(fit.coef.size());
  if (fit.covariance.rows() != p || p < 2) return st;
  Eigen::VectorXd h = Eigen::VectorXd::Zero(p);  // d/dmu of (1, mu, mu^2, ...) at `at`
  double xp = 1.0;
  for (Eigen::Index k = 1; k < p; ++k, xp *= at) h[k] = static_cast<double>(k) * xp;
  st.se = std::sqrt(std::max(0.0, h.dot(fit.covariance * h)));
  // An exact fit leaves only round-off in se: no scatter, nothing to test.
  if (st.se > 1e-12 * std::abs(st.slope) && fit.dof >= 1) {
    st.t = st.slope / st.se;
    st.p = changePValue(st.slope, st.se, fit.dof);
  }
  return st;
}

double PolyFit::standardError(double x) const {
  const auto p = static_cast<Eigen::Index>(coef.size());
  if (covariance.rows() != p) return 0.0;
  Eigen::VectorXd g(p);
  double xp = 1.0;
  for (Eigen::Index k = 0; k < p; ++k, xp *= x) g[k] = xp;
  return std::sqrt(std::max(0.0, g.dot(covariance * g)));
}

PolyFit fitPolynomial(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  if (degree < 1 || degree > 3) throw InputError("fit: the degree must be 1, 2 or 3");
  if (x.size() != y.size()) throw InputError("fit: x and y differ in length");
  const auto n = static_cast<Eigen::Index>(x.size()), p = static_cast<Eigen::Index>(degree + 1);
  std::vector<double> distinct(x);
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (static_cast<Eigen::Index>(distinct.size()) < p || n < p + 1)
    throw InputError("fit: a degree-" + std::to_string(degree) + " fit needs at least " + std::to_string(p) +
                     " distinct mu_r values and " + std::to_string(p + 1) + " valid runs (have " +
                     std::to_string(distinct.size()) + " and " + std::to_string(n) + ")");
  // Fit in u = x / xs for conditioning, then scale the coefficients back.
  double xs = 0.0;
  for (double v : x) xs = std::max(xs, std::abs(v));
  if (xs == 0.0) xs = 1.0;
  Eigen::MatrixXd A(n, p);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double up = 1.0;
    for (Eigen::Index k = 0; k < p; ++k, up *= x[static_cast<size_t>(i)] / xs) A(i, k) = up;
    b[i] = y[static_cast<size_t>(i)];
  }
  const Eigen::VectorXd a = A.colPivHouseholderQr().solve(b);
  const Eigen::VectorXd r = b - A * a;
  PolyFit f;
  f.degree = degree;
  f.dof = static_cast<int>(n - p);
  const double ssr = r.squaredNorm();
  const double ybar = b.mean();
  const double sst = (b.array() - ybar).square().sum();
  f.r2 = sst > 0.0 ? 1.0 - ssr / sst : (ssr == 0.0 ? 1.0 : 0.0);
  f.residual_sd = std::sqrt(ssr / f.dof);
  f.residuals.assign(r.data(), r.data() + n);
  const Eigen::MatrixXd cu = f.residual_sd * f.residual_sd * (A.transpose() * A).inverse();
  f.coef.resize(static_cast<size_t>(p));
  f.covariance.resize(p, p);
  for (Eigen::Index k = 0; k < p; ++k) {
    f.coef[static_cast<size_t>(k)] = a[k] / std::pow(xs, static_cast<double>(k));
    for (Eigen::Index l = 0; l < p; ++l) f.covariance(k, l) = cu(k, l) / std::pow(xs, static_cast<double>(k + l));
  }
  return f;
}

// --- inversion ---------------------------------------------------------------

namespace {

/// Root of fit(x) = target between a and b (fit(a) - target and fit(b) - target
/// of opposite sign), by bisection.
double bisect(const PolyFit& f, double target, double a, double b) {
  double fa = f.eval(a) - target;
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (a + b), fm = f.eval(m) - target;
    if ((fm < 0.0) == (fa < 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

/// First x from x0 towards `limit` (on a fine grid, then bisection) where
/// g changes sign from <= 0 to > 0; x0 itself when g(x0) is not < 0 (a
/// degenerate interval); nullopt if g stays <= 0 up to the limit.
/// With `reentry`, a set that comes back (g <= 0 again) before the limit is
/// open on that side (nullopt): Fieller's set of an unresolved slope is two
/// rays, and stopping at the first exit would claim a bound it does not have.
template <class G>
std::optional<double> walkOut(const G& g, double x0, double limit, bool reentry = false, int steps = 4000) {
  double xa = x0, ga = g(xa);
  if (!(ga < 0.0)) return xa;
  const double h = (limit - x0) / steps;
  for (int i = 1; i <= steps; ++i) {
    const double xb = x0 + h * i, gb = g(xb);
    if (gb > 0.0) {
      double a = xa, b = xb;  // g(a) <= 0 < g(b)
      for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (a + b);
        (g(m) > 0.0 ? b : a) = m;
      }
      if (reentry)
        for (int j = i + 1; j <= steps; ++j)
          if (g(x0 + h * j) <= 0.0) return std::nullopt;
      return 0.5 * (a + b);
    }
    xa = xb;
  }
  return std::nullopt;
}

}  // namespace

IntervalMethod parseIntervalMethod(const std::string& text) {
  if (text == "fieller") return IntervalMethod::Fieller;
  if (text == "wald") return IntervalMethod::Wald;
  throw InputError("--interval '" + text + "': expected fieller or wald");
}

const char* toString(IntervalMethod m) { return m == IntervalMethod::Fieller ? "fieller" : "wald"; }

Inversion invertFit(const PolyFit& fit, double lo, double hi, const MeasuredAngle& measured,
                    const IntervalOptions& opt) {
  if (!(hi > lo)) throw InputError("calibration: the sweep needs at least two distinct mu_r values");
  if (opt.coverage && !(*opt.coverage > 0.0)) throw InputError("calibration: the coverage factor must be > 0");
  if (!(opt.level > 0.0 && opt.level < 1.0)) throw InputError("calibration: the interval level must lie in (0, 1)");
  const double w = hi - lo;
  const double dlo = std::max(0.0, lo - w), dhi = hi + w;  // search domain (mu_r >= 0)
  const double se_m = measured.standardError();
  // Combined standard uncertainty of (fit(x) - measured mean), its dof and k.
  const auto u_at = [&](double x) {
    const double se_f = fit.standardError(x);
    return std::sqrt(se_m * se_m + se_f * se_f);
  };
  const auto dof_at = [&](double x) {
    return welchSatterthwaite(se_m, measured.dof(), fit.standardError(x), static_cast<double>(fit.dof));
  };
  const auto k_at = [&](double x) {
    if (opt.coverage) return *opt.coverage;
    return studentTQuantile(0.5 * (1.0 + opt.level), dof_at(x));
  };
  // Roots of fit = mean on a grid over the domain.
  std::vector<double> roots;
  const int N = 4000;
  const double h = (dhi - dlo) / N;
  double xa = dlo, fa = fit.eval(xa) - measured.mean;
  if (fa == 0.0) roots.push_back(xa);
  for (int i = 1; i <= N; ++i) {
    const double xb = dlo + h * i, fb = fit.eval(xb) - measured.mean;
    if (fb == 0.0) roots.push_back(xb);  // a grid point exactly on the target: once
    else if (fa != 0.0 && (fa < 0.0) != (fb < 0.0)) roots.push_back(bisect(fit, measured.mean, xa, xb));
    xa = xb;
    fa = fb;
  }
  Inversion inv;
  inv.options = opt;
  inv.coverage_from_t = !opt.coverage;
  if (roots.empty()) {
    char b[480];
    const double f0 = fit.eval(0.0);
    if (dlo == 0.0 && fit.eval(dhi) > f0 && f0 > measured.mean) {
      // Rising response already above the measurement at zero. Decided by the
      // interval at mu_r = 0, not by the point estimate: only if the
      // measurement lies outside fit(0) -/+ k u(0) does no mu_r >= 0 do.
      const double u0 = u_at(0.0), k0 = k_at(0.0);
      if (f0 - k0 * u0 > measured.mean) {
        std::snprintf(b, sizeof b,
                      "calibration: the fitted angle at mu_r = 0 (%.2f deg, lower end of its interval %.2f deg at "
                      "k = %.3g) is above the measured %.2f deg: no rolling friction >= 0 reaches it; the clump "
                      "shape or another parameter makes the pile too steep",
                      f0, f0 - k0 * u0, k0, measured.mean);
        throw InputError(b);
      }
      inv.at_zero = true;
      inv.mu_r = 0.0;
    } else {
      std::snprintf(b, sizeof b,
                    "calibration: the fitted angle (%.2f deg at mu_r %.4g to %.2f deg at %.4g) does not reach the "
                    "measured %.2f deg within mu_r [%.4g, %.4g]; widen the sweep",
                    fit.eval(lo), lo, fit.eval(hi), hi, measured.mean, dlo, dhi);
      throw InputError(b);
    }
  }
  if (!inv.at_zero) {
    // Prefer a root inside the sweep; more than one there = not monotonic.
    std::vector<double> inside;
    for (double r : roots)
      if (r >= lo && r <= hi) inside.push_back(r);
    if (inside.size() > 1)
      throw InputError("calibration: the fitted angle is not monotonic in mu_r over the sweep (several solutions); "
                       "use a linear fit or a narrower sweep");
    if (!inside.empty()) {
      inv.mu_r = inside.front();
    } else {
      inv.mu_r = roots.front();
      for (double r : roots)
        if (std::min(std::abs(r - lo), std::abs(r - hi)) < std::min(std::abs(inv.mu_r - lo), std::abs(inv.mu_r - hi)))
          inv.mu_r = r;
    }
  }
  const double slope = fit.slope(inv.mu_r);
  if (slope == 0.0) throw InputError("calibration: the fitted angle is flat at the solution; mu_r is not identifiable");
  inv.angle_uncertainty = u_at(inv.mu_r);
  inv.dof = dof_at(inv.mu_r);
  inv.coverage = k_at(inv.mu_r);
  const double k = inv.coverage, u = inv.angle_uncertainty;
  const double far_lo = std::max(0.0, lo - 10.0 * w), far_hi = hi + 10.0 * w;
  std::optional<double> left, right;
  if (opt.method == IntervalMethod::Fieller) {
    // {mu : (fit(mu) - mean)^2 <= k^2 u(mu)^2}, walked out from the solution
    // (k fixed at its value there).
    const auto g = [&](double x) {
      const double d = fit.eval(x) - measured.mean, ux = u_at(x);
      return d * d - k * k * ux * ux;
    };
    left = inv.at_zero ? std::optional<double>(0.0) : walkOut(g, inv.mu_r, far_lo, /*reentry=*/true);
    right = walkOut(g, inv.mu_r, far_hi, /*reentry=*/true);
  } else {
    // fit(mu) = mean -/+ k u(solution): the lower angle target on the side
    // where the fit decreases.
    const double t_left = slope > 0.0 ? measured.mean - k * u : measured.mean + k * u;
    const double t_right = slope > 0.0 ? measured.mean + k * u : measured.mean - k * u;
    const auto outside = [&](double target, double sgn) {
      return [&fit, target, sgn](double x) { return sgn * (fit.eval(x) - target); };
    };
    // Left of the solution the fit (rising) is above t_left until it crosses it.
    left = inv.at_zero ? std::optional<double>(0.0)
                       : walkOut(outside(t_left, slope > 0.0 ? -1.0 : 1.0), inv.mu_r, far_lo);
    right = walkOut(outside(t_right, slope > 0.0 ? 1.0 : -1.0), inv.mu_r, far_hi);
  }
  inv.low = left ? *left : far_lo;
  inv.high = right ? *right : far_hi;
  inv.low_bounded = left.has_value() || far_lo == 0.0;  // mu_r >= 0 bounds it at zero
  inv.high_bounded = right.has_value();
  if (!left && far_lo == 0.0) inv.low = 0.0;
  inv.extrapolated = inv.mu_r < lo || inv.mu_r > hi || inv.low < lo || inv.high > hi || !left || !right;
  return inv;
}

// --- sweep -------------------------------------------------------------------

std::uint64_t runSeed(const CalibrationConfig& cfg, size_t value_index, int replicate) {
  return cfg.first_seed + static_cast<std::uint64_t>(value_index) * static_cast<std::uint64_t>(cfg.replicates) +
         static_cast<std::uint64_t>(replicate);
}

std::pair<std::string, std::string> calibratedPair(const CalibrationConfig& cfg) {
  if (cfg.pair) return *cfg.pair;
  if (cfg.base.shape == kSphereShape)
    throw InputError("calibrate: --shape sphere (monodisperse spheres for comparison with other codes) is not "
                     "calibrated against Table 2; use --shape spherical for the spherical seeds");
  const auto s = dem::parseSeedShape(cfg.base.shape);
  if (!s) throw InputError("calibrate: --shape must be " + dem::seedShapeNames() + " (or give --pair A:B)");
  const std::string n(dem::toString(*s));
  return {n, n};
}

ReposeConfig calibrationRunConfig(const CalibrationConfig& cfg, double mu_r, std::uint64_t seed) {
  ReposeConfig c = cfg.base;
  c.seed = seed;
  c.quiet = true;
  c.output.clear();
  c.angle.png_dir.clear();
  if (cfg.pair) {
    const char* names[3] = {"horse-tooth", "prism", "spherical"};
    c.shape = "mix";
    c.mix_ratio = {0.0, 0.0, 0.0};
    for (int k = 0; k < 3; ++k)
      if (cfg.pair->first == names[k] || cfg.pair->second == names[k]) c.mix_ratio[static_cast<size_t>(k)] = 1.0;
    c.pair_mu_r.emplace_back(cfg.pair->first, cfg.pair->second, mu_r);
  } else {
    c.mu_r = mu_r;
  }
  return c;
}

namespace {

std::string runFileName(const CalibrationConfig& cfg, double mu_r, std::uint64_t seed) {
  const auto [a, b] = calibratedPair(cfg);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s%s%s_mu%.10g_seed%llu.json", a.c_str(), a == b ? "" : "--",
                a == b ? "" : b.c_str(), mu_r, static_cast<unsigned long long>(seed));
  return buf;
}

CalibrationRun fromJson(const nlohmann::json& j, double mu_r, std::uint64_t seed) {
  CalibrationRun r;
  r.mu_r = mu_r;
  r.seed = seed;
  r.settled = j.value("settled", false);
  r.wall_time_s = j.value("wall_time_s", 0.0);
  if (j.contains("angle_deg") && j["angle_deg"].is_number()) {
    r.angle_deg = j["angle_deg"].get<double>();
    r.angle_sd_deg = j.value("angle_sd_deg", 0.0);
    r.pile_height_mm = j.value("pile_height_mm", 0.0);
  } else {
    r.error = j.value("angle_error", std::string("no angle"));
  }
  if (!r.settled && r.error.empty()) r.error = "not at rest within the time limit";
  r.ok = r.settled && r.error.empty();
  return r;
}

}  // namespace

void validateCalibrationConfig(const CalibrationConfig& cfg, bool need_sweep) {
  dem::validateClumpResolution(cfg.base.clump);
  for (double m : cfg.mu_r)
    if (!(m >= 0.0) || !std::isfinite(m)) throw InputError("calibrate: --mu-r values must be >= 0");
  if (need_sweep || !cfg.mu_r.empty()) {
    std::vector<double> u(cfg.mu_r);
    std::sort(u.begin(), u.end());
    if (std::adjacent_find(u.begin(), u.end()) != u.end())
      throw InputError("calibrate: --mu-r lists a value twice (use --replicates for repeated runs)");
    if (need_sweep && static_cast<int>(u.size()) < cfg.degree + 1)
      throw InputError("calibrate: a " + std::string(cfg.degree == 1 ? "linear" : "quadratic") + " fit needs at least " +
                       std::to_string(cfg.degree + 1) + " --mu-r values");
  }
  if (cfg.replicates < 1 || cfg.replicates > 1000) throw InputError("calibrate: --replicates must be 1..1000");
  if (!(cfg.checkpoint_every >= 0.0) || !std::isfinite(cfg.checkpoint_every))
    throw InputError("calibrate: --checkpoint-every must be >= 0 s (0 = no checkpoints)");
  if (!(cfg.wall_limit >= 0.0) || !std::isfinite(cfg.wall_limit))
    throw InputError("calibrate: --wall-limit must be >= 0 s");
  if (cfg.wall_limit > 0.0 && (cfg.runs_dir.empty() || cfg.checkpoint_every == 0.0))
    throw InputError("calibrate: --wall-limit needs --runs-dir and checkpoints (--checkpoint-every > 0): "
                     "that is where a stopped run continues from");
  if (cfg.degree < 1 || cfg.degree > 2) throw InputError("calibrate: --fit must be linear or quadratic");
  if (cfg.pair) {
    for (const auto& s : {cfg.pair->first, cfg.pair->second})
      if (s != "horse-tooth" && s != "prism" && s != "spherical")
        throw InputError("calibrate: --pair shapes must be horse-tooth, prism or spherical (got '" + s + "')");
    if (cfg.pair->first == cfg.pair->second)
      throw InputError("calibrate: --pair needs two different shapes (use --shape for the intra-shape value)");
  } else {
    (void)calibratedPair(cfg);
  }
  {
    const auto [a, b] = calibratedPair(cfg);
    for (const auto& [x, y, mu] : cfg.base.pair_mu_r)
      if ((x == a && y == b) || (x == b && y == a))
        throw InputError("calibrate: --mu-r-pair fixes " + x + ":" + y + ", the value being calibrated");
  }
}

CalibrationResult runCalibration(const CalibrationConfig& cfg,
                                 const std::function<void(int, int, const CalibrationRun&)>& progress) {
  validateCalibrationConfig(cfg, /*need_sweep=*/true);
  if (!cfg.runs_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(cfg.runs_dir, ec);
    if (ec) throw InputError(cfg.runs_dir.string() + ": cannot create the runs folder: " + ec.message());
  }

  struct Job {
    double mu;
    std::uint64_t seed;
  };
  std::vector<Job> jobs;
  // Independent random seeds for every (value, replicate): the fit's
  // least-squares errors assume independent runs (shared seeds across values
  // would correlate them and understate the interval).
  for (size_t k = 0; k < cfg.mu_r.size(); ++k)
    for (int r = 0; r < cfg.replicates; ++r)
      jobs.push_back({cfg.mu_r[k], runSeed(cfg, k, r)});

  CalibrationResult res;
  res.runs.resize(jobs.size());
  const auto t_start = std::chrono::steady_clock::now();
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = std::clamp(cfg.jobs > 0 ? cfg.jobs : hw, 1, static_cast<int>(jobs.size()));
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mu;
  std::exception_ptr input_error;
  auto work = [&] {
    for (size_t i; (i = next.fetch_add(1)) < jobs.size();) {
      const Job& jb = jobs[i];
      ReposeConfig rc = calibrationRunConfig(cfg, jb.mu, jb.seed);
      if (workers > 1) rc.threads = 1;
      CalibrationRun run;
      run.mu_r = jb.mu;
      run.seed = jb.seed;
      try {
        const std::string key = reposeRunKey(rc);
        const auto file = cfg.runs_dir.empty() ? std::filesystem::path() : cfg.runs_dir / runFileName(cfg, jb.mu, jb.seed);
        bool have = false;
        if (!file.empty() && std::filesystem::exists(file)) {
          try {
            // The one reader: a record of a run that did not finish, or of
            // another test, is run again (the new record replaces it).
            const auto j = readReposeRecordFile(file).json;
            if (j.value("run_key", std::string()) == key) {
              run = fromJson(j, jb.mu, jb.seed);
              run.reused = have = true;
            }
          } catch (const std::exception&) {
            // unreadable or partial file: run again
          }
        }
        // The run's checkpoint (runs_dir only): kept while it runs, continued
        // from when found (also with checkpoints off: it is work done),
        // removed once the run record is written.
        std::filesystem::path ckpt;
        if (!file.empty()) {
          ckpt = file;
          ckpt.replace_extension(".ckpt");
        }
        std::error_code rm_ec;
        if (!ckpt.empty()) std::filesystem::remove(ckpt.string() + ".tmp", rm_ec);  // a write cut short: garbage
        if (have && !ckpt.empty()) std::filesystem::remove(ckpt, rm_ec);  // left by a stop after the record
        if (!have && cfg.wall_limit > 0.0) {
          const double left =
              cfg.wall_limit - std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
          if (left <= 0.0) {
            run.stopped = true;
            run.error = "not started: the calibration's wall limit has passed";
          }
          rc.wall_limit = std::max(left, 1e-3);
        }
        if (!have && !run.stopped) {
          if (!ckpt.empty() && cfg.checkpoint_every > 0.0) {
            rc.checkpoint = ckpt.string();
            rc.checkpoint_every = cfg.checkpoint_every;
          }
          std::optional<ReposeResult> rr;
          if (!ckpt.empty() && std::filesystem::exists(ckpt)) {
            rc.resume = ckpt.string();
            try {
              rr = runRepose(rc);
              run.resumed = true;
            } catch (const CheckpointError& e) {
              // Another build, other settings or a damaged file (nothing else:
              // those errors are thrown before the first step, and any other
              // error propagates): set it aside, keeping it, and start again.
              const auto aside = std::filesystem::path(ckpt.string() + ".unusable");
              std::filesystem::rename(ckpt, aside, rm_ec);
              if (rm_ec) std::filesystem::remove(ckpt, rm_ec);
              spdlog::warn("calibrate: cannot continue from {} ({}); set aside as {}, starting the run again",
                           ckpt.string(), e.what(), aside.filename().string());
              rc.resume.clear();
            }
          }
          if (!rr) rr = runRepose(rc);
          if (rr->stopped) {
            run.stopped = true;
            run.error = rr->angle_error;
          } else {
            nlohmann::json j;
            if (!file.empty()) {
              // The experiment layer's writer (temporary file, fsync, rename,
              // complete = true): an interrupted calibration never leaves a
              // half-written run that a resume would trust.
              try {
                j = writeReposeRecord(file, rc, *rr, {{"run_key", key}});
                if (!ckpt.empty()) std::filesystem::remove(ckpt, rm_ec);
              } catch (const InputError& e) {
                spdlog::warn("calibrate: could not keep the run record: {}", e.what());
              }
            }
            if (j.is_null()) {
              j = reposeRecord(rc, *rr);
              j["run_key"] = key;
            }
            const bool resumed = run.resumed;
            run = fromJson(j, jb.mu, jb.seed);
            run.resumed = resumed;
          }
        }
      } catch (const InputError&) {
        std::lock_guard<std::mutex> lock(mu);
        if (!input_error) input_error = std::current_exception();
        next = jobs.size();  // bad configuration: every run would fail the same way
        return;
      } catch (const std::exception& e) {
        run.error = e.what();
        run.ok = false;
      }
      std::lock_guard<std::mutex> lock(mu);
      res.runs[i] = run;
      const int d = ++done;
      try {
        if (progress) progress(d, static_cast<int>(jobs.size()), run);
      } catch (...) {
        // progress reporting must not take the calibration down
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (input_error) std::rethrow_exception(input_error);

  for (const auto& r : res.runs) res.stopped += r.stopped ? 1 : 0;
  if (res.stopped > 0) {
    // Part of the sweep is missing: a fit now would not be the calibration
    // asked for. The checkpoints and finished records wait in runs_dir.
    res.inversion_error = std::to_string(res.stopped) + " of " + std::to_string(res.runs.size()) +
                          " runs stopped at the wall limit (checkpoints in " + cfg.runs_dir.string() +
                          "): run the same command again to continue";
    return res;
  }
  return fitCalibration(cfg, std::move(res.runs));
}

CalibrationResult fitCalibration(const CalibrationConfig& cfg, std::vector<CalibrationRun> runs) {
  CalibrationResult res;
  res.runs = std::move(runs);
  // Fit over every valid replicate value.
  std::vector<double> x, y;
  for (const auto& r : res.runs)
    if (r.ok) {
      x.push_back(r.mu_r);
      y.push_back(r.angle_deg);
    }
  try {
    res.fit = fitPolynomial(x, y, cfg.degree);
  } catch (const InputError& e) {
    res.inversion_error = std::string("no fit: ") + e.what();
    return res;
  }
  // Trend: do the per-value means rise strictly with mu_r?
  std::vector<double> means;
  const std::vector<double> mus = sweepValues(res.runs);
  for (double m : mus)
    if (const auto a = validAngles(res.runs, m); !a.empty()) means.push_back(meanSd(a).first);
  res.increasing = means.size() >= 2;
  for (size_t k = 1; k < means.size(); ++k) res.increasing = res.increasing && means[k] > means[k - 1];
  res.rise = slopeTest(res.fit, 0.5 * (mus.front() + mus.back()));
  try {
    res.inversion = invertFit(res.fit, mus.front(), mus.back(), cfg.measured, cfg.interval);
  } catch (const InputError& e) {
    res.inversion_error = e.what();
  }
  return res;
}

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

/// Same sweep value: equal to a relative 1e-9 (a range FROM:TO:N gives
/// 0.30000000000000004 where a hand-typed record says 0.3).
bool sameValue(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

/// A well-formed record of another test (shape, seeds, lift speed, ...):
/// skipped with a warning when found in a folder, an error when named.
struct OtherTest : InputError {
  using InputError::InputError;
};

}  // namespace

std::vector<CalibrationRun> loadCalibrationRuns(const CalibrationConfig& cfg,
                                                const std::vector<std::filesystem::path>& from) {
  validateCalibrationConfig(cfg, /*need_sweep=*/false);
  const std::vector<RecordFile> files = listRecordFiles(from);
  const auto [pa, pb] = calibratedPair(cfg);
  const auto canonical = [](const std::string& s) {
    const auto k = dem::parseSeedShape(s);
    return k ? std::string(dem::toString(*k)) : s;
  };
  // Rolling friction every run of this calibration uses for the pairs that
  // are not swept (what runRepose makes of the parameter file, --mu-r and
  // --mu-r-pair), and for a single shape the file's value of the swept pair
  // (what a run without --mu-r used). The swept value itself is a placeholder.
  const ReposeConfig probe = calibrationRunConfig(cfg, 0.0, cfg.first_seed);
  const auto fixed = rollingFrictionTable(reposeMaterials(probe));
  const auto file_table = rollingFrictionTable(reposeMaterials(cfg.base));
  auto lookup = [](const std::vector<std::tuple<std::string, std::string, double>>& t, const std::string& x,
                   const std::string& y) -> std::optional<double> {
    for (const auto& [u, w, mu] : t)
      if ((u == x && w == y) || (u == y && w == x)) return mu;
    return std::nullopt;
  };
  if (!lookup(fixed, pa, pb)) throw InputError("calibrate: the parameter file has no pair " + pa + ":" + pb);
  // The mix of a pair calibration's runs, as fractions.
  std::vector<double> want = probe.mix_ratio;
  if (cfg.pair) {
    const double total = std::accumulate(want.begin(), want.end(), 0.0);
    for (double& w : want) w /= total;
  }

  std::vector<CalibrationRun> runs;
  std::string skipped;  // why the first record of another test was skipped
  int n_skipped = 0, n_unidentified = 0, n_unmeasured = 0;
  std::map<std::string, int> code_versions;  // records per code_version (records before it have none)
  const dem::ClumpResolution want_clump = effectiveClump(probe);
  const std::string want_scenario = reposeScenarioDigest(probe);
  const std::string default_scenario = [&] {
    ReposeConfig d;
    d.params = probe.params;
    return reposeScenarioDigest(d);
  }();
  for (const auto& [f, listed] : files) {
    const std::string where = f.string() + ": ";
    // Parsing and validity checks: the one reader (ReposeRecordFile.hpp).
    // Found in a folder, a calibration summary, another experiment's record
    // and the record of a run that did not finish are skipped; anything
    // else it refuses is an error.
    nlohmann::json j;
    try {
      j = readReposeRecordFile(f).json;
    } catch (const ReposeRecordError& e) {
      using K = ReposeRecordError::Kind;
      if (!listed || (e.kind != K::CalibrationSummary && e.kind != K::OtherExperiment && e.kind != K::Incomplete))
        throw;
      spdlog::warn("calibrate: skipped {}", e.what());
      continue;
    }
    try {
      const std::string shape = j["shape"].get<std::string>();
      if (cfg.pair) {
        if (shape != "mix") throw OtherTest(where + "shape '" + shape + "', but a pair calibration needs a 50:50 mix");
        const std::vector<double> got = j["mix_ratio"].get<std::vector<double>>();
        const double sum = got[0] + got[1] + got[2];
        bool ok = sum > 0.0;
        for (size_t k = 0; ok && k < 3; ++k) ok = std::abs(got[k] / sum - want[k]) < 1e-9;
        if (!ok) throw OtherTest(where + "mix_ratio " + j["mix_ratio"].dump() + " is not 50:50 " + pa + ":" + pb);
      } else if (canonical(shape) != canonical(cfg.base.shape)) {
        throw OtherTest(where + "shape '" + shape + "', but the calibration is for '" + cfg.base.shape + "'");
      }
      auto close = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); };
      if (j["seeds"].get<long>() != cfg.base.seeds)
        throw OtherTest(where + "seeds " + j["seeds"].dump() + ", but the calibration uses " +
                         std::to_string(cfg.base.seeds) + " (give --seeds, or leave the file out)");
      if (!close(j["lift_speed_m_s"].get<double>(), cfg.base.lift_speed))
        throw OtherTest(where + "lift_speed_m_s " + j["lift_speed_m_s"].dump() + " differs from the calibration's " +
                         num(cfg.base.lift_speed) + " (--lift-speed)");
      if (!close(j.value("stiffness_scale", 1.0), cfg.base.stiffness_scale))
        throw OtherTest(where + "stiffness_scale " + num(j.value("stiffness_scale", 1.0)) +
                         " differs from the calibration's " + num(cfg.base.stiffness_scale) + " (--stiffness-scale)");
      // Clump resolution; records without the key used the default layout.
      dem::ClumpResolution clump;
      if (j.contains("clump")) {
        const auto& c = j["clump"];
        clump = {c["row_spacing"].get<double>(), c["extra_rows"].get<int>()};
      }
      if (!close(clump.row_spacing, want_clump.row_spacing) || clump.extra_rows != want_clump.extra_rows)
        throw OtherTest(where + "clump resolution (row spacing " + num(clump.row_spacing) + ", extra rows " +
                         std::to_string(clump.extra_rows) + ") differs from the calibration's (" +
                         num(want_clump.row_spacing) + ", " + std::to_string(want_clump.extra_rows) +
                         "; --clump-spacing, --clump-extra-rows)");

      // mu_r of the swept pair: the record's rolling-friction table (what the
      // run used), else its "mu_r" key (single shape), else the parameter file.
      std::optional<double> mu;
      std::vector<std::tuple<std::string, std::string, double>> used;
      if (j.contains("rolling_friction"))
        for (const auto& e : j["rolling_friction"]) {
          const auto p = e["pair"].get<std::vector<std::string>>();
          used.emplace_back(p[0], p[1], e["mu_r"].get<double>());
          if ((p[0] == pa && p[1] == pb) || (p[0] == pb && p[1] == pa)) mu = e["mu_r"].get<double>();
        }
      if (!mu && !cfg.pair && j.contains("mu_r")) mu = j["mu_r"].get<double>();
      if (!mu) {
        if (cfg.pair) throw InputError(where + "no rolling_friction entry for " + pa + ":" + pb);
        mu = *lookup(file_table, pa, pb);
        spdlog::warn("calibrate: {} does not record mu_r({}, {}); taking the parameter file's {} (right for a run "
                     "made without --mu-r with the same parameter file)",
                     f.string(), pa, pb, num(*mu));
      }
      if (cfg.pair) {
        // The intra-shape values of a pair calibration are fixed: a record
        // made with others belongs to another calibration.
        for (const auto& [x, y, v] : used) {
          const bool swept = (x == pa && y == pb) || (x == pb && y == pa);
          const bool relevant = (x == pa || x == pb) && (y == pa || y == pb);
          if (swept || !relevant) continue;
          const double e = lookup(fixed, x, y).value_or(std::nan(""));
          if (!sameValue(v, e))
            throw OtherTest(where + "mu_r(" + x + ", " + y + ") " + num(v) + ", but this calibration fixes it at " +
                             num(e) + " (parameter file, --mu-r-pair)");
        }
      }
      // The rest of the scenario (parameter file, tube, fill, rest criterion,
      // angle settings); records made before the key are taken as the defaults.
      if (j.contains("scenario_digest")) {
        if (j["scenario_digest"].get<std::string>() != want_scenario)
          throw OtherTest(where + "scenario_digest " + j["scenario_digest"].get<std::string>() +
                           " differs from the calibration's " + want_scenario +
                           " (parameter file, tube, fill, rest criterion or angle settings; see its \"scenario\")");
      } else if (!j.contains("run_key") && default_scenario != want_scenario) {
        throw OtherTest(where + "made before records carried a scenario digest, so taken as the default scenario, "
                                "but this calibration changes the fill, tube, rest criterion or angle settings");
      }
      if (!cfg.include_unidentified && (!j.contains("code_version") || !j.contains("scenario_digest"))) {
        ++n_unidentified;
        throw OtherTest(where + "no " +
                        std::string(!j.contains("code_version") ? "code_version" : "scenario_digest") +
                        " (made before records carried it): which build and scenario made it is unknown; "
                        "--include-unidentified fits it as a run of the default scenario");
      }
      const std::uint64_t seed = j["seed"].get<std::uint64_t>();
      if (j.contains("run_key")) {
        // A calibration's own record: its key must be this calibration's.
        if (!j["run_key"].is_string() || j["run_key"].get<std::string>() != reposeRunKey(calibrationRunConfig(cfg, *mu, seed)))
          throw OtherTest(where + "made by a calibration with other settings (its run_key differs: parameter file, "
                                   "tube, fill, time limit, ...); give the same options or leave the file out");
      }
      CalibrationRun r = fromJson(j, *mu, seed);
      if (cfg.remeasure_band && r.ok) {
        std::string why;
        const auto a = remeasureRecord(j, cfg.remeasure_band->first, cfg.remeasure_band->second, why);
        if (!a) {
          ++n_unmeasured;
          throw OtherTest(where + "cannot be re-measured with --angle-band: " + why);
        }
        r.angle_deg = a->angle_deg;
        r.angle_sd_deg = a->angle_sd_deg;
        r.pile_height_mm = a->pile_height * 1e3;
      }
      ++code_versions[j.contains("code_version") && j["code_version"].is_string()
                          ? j["code_version"].get<std::string>()
                          : std::string("not recorded")];
      r.reused = true;
      r.source = f.string();
      runs.push_back(std::move(r));
    } catch (const OtherTest& e) {
      if (!listed) throw;
      spdlog::warn("calibrate: skipped {}", e.what());
      if (skipped.empty()) skipped = e.what();
      ++n_skipped;
    } catch (const nlohmann::json::exception& e) {
      throw InputError(where + "unexpected record content: " + e.what());
    }
  }
  if (code_versions.size() > 1) {
    std::string list;
    for (const auto& [v, n] : code_versions) list += (list.empty() ? "" : ", ") + v + ": " + std::to_string(n);
    spdlog::warn("calibrate: the run records come from {} builds ({}); a change of physics between them would show "
                 "as scatter",
                 code_versions.size(), list);
  }
  if (n_unmeasured > 0)
    spdlog::warn("calibrate: {} record{} of this test left out: not re-measurable with --angle-band (no stored "
                 "silhouettes: made before 2026-12-19; or the band does not fit the pile)",
                 n_unmeasured, n_unmeasured == 1 ? "" : "s");
  if (n_unidentified > 0)
    spdlog::warn("calibrate: {} record{} of this test left out of the fit: no code_version or scenario_digest "
                 "(--include-unidentified fits them as runs of the default scenario)",
                 n_unidentified, n_unidentified == 1 ? "" : "s");
  if (runs.empty())
    throw InputError("calibrate: none of the " + std::to_string(n_skipped) +
                     " run records found belongs to this calibration (first: " + skipped + ")");
  // One sweep value per value: snap near-equal values to the --mu-r value or
  // to the first seen.
  std::vector<double> values(cfg.mu_r.begin(), cfg.mu_r.end());
  for (auto& r : runs) {
    auto it = std::find_if(values.begin(), values.end(), [&](double v) { return sameValue(v, r.mu_r); });
    if (it != values.end()) r.mu_r = *it;
    else if (cfg.mu_r.empty()) values.push_back(r.mu_r);
  }
  if (!cfg.mu_r.empty()) {
    // --mu-r with --from: keep those values only, and every one must be there.
    std::vector<CalibrationRun> kept;
    for (auto& r : runs)
      if (std::find(cfg.mu_r.begin(), cfg.mu_r.end(), r.mu_r) != cfg.mu_r.end()) kept.push_back(std::move(r));
    for (double m : cfg.mu_r)
      if (std::none_of(kept.begin(), kept.end(), [&](const CalibrationRun& r) { return r.mu_r == m; }))
        throw InputError("calibrate: no run record with mu_r " + num(m) + " among the --from files");
    runs = std::move(kept);
  }
  std::stable_sort(runs.begin(), runs.end(), [](const CalibrationRun& a, const CalibrationRun& b) {
    return std::tie(a.mu_r, a.seed) < std::tie(b.mu_r, b.seed);
  });
  for (size_t i = 0; i < runs.size(); ++i)
    for (size_t k = 0; k < i; ++k) {
      if (runs[k].seed != runs[i].seed) continue;
      if (runs[k].mu_r == runs[i].mu_r)
        throw InputError(runs[i].source + ": the same run (mu_r " + num(runs[i].mu_r) + ", seed " +
                         std::to_string(runs[i].seed) + ") as " + runs[k].source + ": one run cannot be two replicates");
      spdlog::warn("calibrate: seed {} is used at mu_r {} ({}) and {} ({}): runs sharing a seed are correlated, and "
                   "the fit's interval assumes independent runs",
                   runs[i].seed, num(runs[k].mu_r), runs[k].source, num(runs[i].mu_r), runs[i].source);
    }
  if (const auto v = sweepValues(runs); static_cast<int>(v.size()) < cfg.degree + 1)
    throw InputError("calibrate: the --from records hold " + std::to_string(v.size()) + " mu_r value" +
                     (v.size() == 1 ? "" : "s") + "; a " + (cfg.degree == 1 ? "linear" : "quadratic") +
                     " fit needs at least " + std::to_string(cfg.degree + 1));
  return runs;
}

std::vector<double> sweepValues(const std::vector<CalibrationRun>& runs) {
  std::vector<double> v;
  for (const auto& r : runs)
    if (std::find(v.begin(), v.end(), r.mu_r) == v.end()) v.push_back(r.mu_r);
  std::sort(v.begin(), v.end());
  return v;
}

std::string calibrationJson(const CalibrationConfig& cfg, const CalibrationResult& r) {
  nlohmann::json j;
  j["code_version"] = codeVersion();
  const auto [a, b] = calibratedPair(cfg);
  const dem::ClumpResolution clump = effectiveClump(calibrationRunConfig(cfg, 0.0, cfg.first_seed));
  j["clump"] = {{"row_spacing", clump.row_spacing}, {"extra_rows", clump.extra_rows}};
  j["pair"] = {a, b};
  j["shape"] = cfg.pair ? "mix 50:50" : cfg.base.shape;
  j["seeds"] = cfg.base.seeds;
  j["lift_speed_m_s"] = cfg.base.lift_speed;
  j["lift_time_step"] = cfg.base.adaptive_lift_step ? "adaptive" : "fill";
  j["stiffness_scale"] = cfg.base.stiffness_scale;
  {
    // Runs read with --from: where they came from, and no seed scheme.
    nlohmann::json from = nlohmann::json::array();
    for (const auto& run : r.runs)
      if (!run.source.empty()) from.push_back(run.source);
    if (from.empty()) {
      j["replicates"] = cfg.replicates;
    } else {
      j["replicates"] = nullptr;  // per value: see sweep[].runs
      j["from"] = from;
    }
  }
  j["measured"] = {{"mean_deg", cfg.measured.mean},
                   {"sd_deg", cfg.measured.sd},
                   {"n", cfg.measured.n},
                   {"values_deg", cfg.measured.values}};
  nlohmann::json sweep = nlohmann::json::array();
  for (double m : sweepValues(r.runs)) {
    nlohmann::json runs = nlohmann::json::array();
    for (const auto& run : r.runs) {
      if (run.mu_r != m) continue;
      nlohmann::json e{{"seed", run.seed}, {"settled", run.settled}, {"wall_time_s", run.wall_time_s},
                       {"reused", run.reused}, {"resumed", run.resumed}, {"stopped", run.stopped}};
      if (!run.source.empty()) e["source"] = run.source;
      if (run.ok) {
        e["angle_deg"] = run.angle_deg;
        e["angle_sd_deg"] = run.angle_sd_deg;
        e["pile_height_mm"] = run.pile_height_mm;
      } else {
        e["angle_deg"] = nullptr;
        e["error"] = run.error;
      }
      runs.push_back(e);
    }
    const std::vector<double> angles = validAngles(r.runs, m);
    nlohmann::json row{{"mu_r", m}, {"runs", runs}, {"valid", angles.size()}};
    if (!angles.empty()) {
      const auto [mean, sd] = meanSd(angles);
      row["angle_mean_deg"] = mean;
      row["angle_sd_deg"] = sd;
      if (!r.fit.coef.empty()) row["fit_deg"] = r.fit.eval(m);
    }
    sweep.push_back(row);
  }
  j["sweep"] = sweep;
  j["stopped_runs"] = r.stopped;
  if (r.fit.coef.empty()) j["fit"] = nullptr;
  else j["fit"] = {{"degree", r.fit.degree},
              {"coefficients", r.fit.coef},
              {"r2", r.fit.r2},
              {"residual_sd_deg", r.fit.residual_sd},
              {"dof", r.fit.dof},
              {"residuals_deg", r.fit.residuals}};
  j["angle_rises_with_mu_r"] = r.increasing;
  j["remeasured_angle_band"] = cfg.remeasure_band
                                   ? nlohmann::json::array({cfg.remeasure_band->first, cfg.remeasure_band->second})
                                   : nlohmann::json(nullptr);
  j["include_unidentified"] = cfg.include_unidentified;
  if (r.rise) {
    auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
    j["rise"] = {{"at_mu_r", r.rise->at},
                 {"slope_deg_per_mu_r", r.rise->slope},
                 {"slope_se_deg_per_mu_r", r.rise->se},
                 {"t", opt(r.rise->t)},
                 {"p_two_sided", opt(r.rise->p)}};
  } else {
    j["rise"] = nullptr;
  }
  if (r.inversion) {
    j["mu_r"] = r.inversion->mu_r;
    j["mu_r_low"] = r.inversion->low_bounded ? nlohmann::json(r.inversion->low) : nlohmann::json(nullptr);
    j["mu_r_high"] = r.inversion->high_bounded ? nlohmann::json(r.inversion->high) : nlohmann::json(nullptr);
    j["angle_uncertainty_deg"] = r.inversion->angle_uncertainty;
    j["coverage_factor"] = r.inversion->coverage;
    j["interval"] = {{"method", toString(r.inversion->options.method)},
                     {"level", r.inversion->coverage_from_t ? nlohmann::json(r.inversion->options.level)
                                                            : nlohmann::json(nullptr)},
                     {"coverage_factor", r.inversion->coverage},
                     {"coverage_from", r.inversion->coverage_from_t ? "student_t" : "--coverage"},
                     {"dof_effective", std::isinf(r.inversion->dof) ? nlohmann::json(nullptr)
                                                                    : nlohmann::json(r.inversion->dof)}};
    j["mu_r_at_zero_bound"] = r.inversion->at_zero;
    j["extrapolated"] = r.inversion->extrapolated;
  } else {
    j["mu_r"] = nullptr;
    j["mu_r_low"] = nullptr;
    j["mu_r_high"] = nullptr;
    j["error"] = r.inversion_error;
  }
  return j.dump(2);
}

void writeCalibratedParams(const std::filesystem::path& in, const std::filesystem::path& out, const std::string& a,
                           const std::string& b, double mu_r, const std::string& note) {
  // Edit the text, not a re-serialised table, so that the user's comments
  // and layout survive; then check the result by reading it back.
  const dem::MaterialTable before = loadMaterials(in);  // file:line:key errors for a bad input
  std::ifstream src(in);
  std::vector<std::string> lines;
  for (std::string l; std::getline(src, l);) lines.push_back(l);
  const std::regex header(R"(^\s*\[)"), pairs_header(R"(^\s*\[\[\s*pairs\s*\]\])");
  const std::regex materials(R"(^\s*materials\s*=\s*\[\s*["']([^"']+)["']\s*,\s*["']([^"']+)["']\s*\])");
  const std::regex rolling(R"(^(\s*rolling_friction\s*=\s*)([^#]*?)(\s*(#.*)?)$)");
  char value[64];
  std::snprintf(value, sizeof value, "%.6g", mu_r);
  int edited = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!std::regex_search(lines[i], pairs_header)) continue;
    size_t end = i + 1;
    while (end < lines.size() && !std::regex_search(lines[end], header)) ++end;
    size_t mat_line = lines.size(), roll_line = lines.size();
    std::smatch m;
    for (size_t k = i + 1; k < end; ++k) {
      if (std::regex_search(lines[k], m, materials) &&
          ((m[1] == a && m[2] == b) || (m[1] == b && m[2] == a)))
        mat_line = k;
      if (std::regex_search(lines[k], rolling)) roll_line = k;
    }
    if (mat_line == lines.size()) continue;
    if (roll_line != lines.size()) {
      std::smatch r;
      std::regex_search(lines[roll_line], r, rolling);
      lines[roll_line] = r[1].str() + value + "   # calibrated (was " + r[2].str() + ")";
    } else {
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(mat_line) + 1,
                   std::string("rolling_friction = ") + value + "   # calibrated");
    }
    ++edited;
  }
  if (edited == 0)
    throw InputError(in.string() + ": no [[pairs]] entry with materials = [\"" + a + "\", \"" + b +
                     "\"] to calibrate");
  const auto tmp = std::filesystem::path(out.string() + ".tmp");
  {
    std::ofstream f(tmp);
    if (!f) throw InputError(out.string() + ": cannot write the parameter file");
    f << "# Written by `seeddem calibrate repose` from " << in.string() << ".\n";
    std::istringstream ns(note);
    for (std::string line; std::getline(ns, line);) f << "# " << line << "\n";
    for (const auto& l : lines) f << l << "\n";
    if (!f) throw InputError(out.string() + ": write failed");
  }
  // What we wrote must read back with the new value and every other pair as
  // before; only then does it replace `out`.
  const dem::MaterialTable after = loadMaterials(tmp);
  bool same = after.size() == before.size();
  std::string why = same ? "" : "another number of materials";
  for (int i = 0; same && i < before.size(); ++i)
    for (int j = i; same && j < before.size(); ++j) {
      const auto& ni = before.material(i).name;
      const auto& nj = before.material(j).name;
      if (!after.find(ni) || !after.find(nj)) {
        same = false;
        why = "material " + (after.find(ni) ? nj : ni) + " missing";
        break;
      }
      const int ai = after.index(ni), aj = after.index(nj);
      if (before.hasPair(i, j) != after.hasPair(ai, aj)) {
        same = false;
        why = "pair " + ni + "-" + nj + " defined in one file only";
      } else if (before.hasPair(i, j)) {
        const bool target = (ni == a && nj == b) || (ni == b && nj == a);
        const double want = target ? std::stod(value) : before.pair(i, j).params.rolling_friction;
        same = std::abs(after.pair(ai, aj).params.rolling_friction - want) <= 1e-15 &&
               after.pair(ai, aj).params.static_friction == before.pair(i, j).params.static_friction &&
               after.pair(ai, aj).params.restitution == before.pair(i, j).params.restitution;
        if (!same)
          why = fmt::format("pair {}-{}: rolling friction {} (wanted {}), static friction {} / {}, restitution {} / {}",
                            ni, nj, after.pair(ai, aj).params.rolling_friction, want,
                            after.pair(ai, aj).params.static_friction, before.pair(i, j).params.static_friction,
                            after.pair(ai, aj).params.restitution, before.pair(i, j).params.restitution);
      }
    }
  if (!same) {
    std::filesystem::remove(tmp);
    throw InputError(out.string() + ": the edited parameter file does not read back as intended (" + why +
                     "; not written)");
  }
  std::filesystem::rename(tmp, out);
}

void writeCalibrationSvg(const std::filesystem::path& file, const CalibrationConfig& cfg, const CalibrationResult& r) {
  const auto [a, b] = calibratedPair(cfg);
  SvgChart c;
  c.title = a == b ? "Angle of repose vs rolling friction: " + a + " (" + std::to_string(cfg.base.seeds) + " seeds)"
                   : "Angle of repose vs rolling friction " + a + "-" + b + " (50:50 mix)";
  c.x_label = "rolling friction mu_r (" + a + (a == b ? "" : "-" + b) + ")";
  c.y_label = "angle of repose [deg]";
  SvgSeries reps;
  reps.style = SvgSeries::Style::Markers;
  reps.label = "replicate runs";
  reps.color = "#999999";
  reps.width = 1.2;
  SvgSeries means;
  means.style = SvgSeries::Style::Markers;
  means.label = "mean +- sd";
  means.color = "#1f77b4";
  means.width = 2.0;
  const std::vector<double> mus = sweepValues(r.runs);
  for (double m : mus) {
    const std::vector<double> v = validAngles(r.runs, m);
    if (v.empty()) continue;
    for (double a : v) {
      reps.x.push_back(m);
      reps.y.push_back(a);
    }
    const auto [mean, sd] = meanSd(v);
    means.x.push_back(m);
    means.y.push_back(mean);
    means.y_err.push_back(sd);
  }
  SvgSeries fit;
  fit.label = r.fit.degree == 1 ? "linear fit" : "quadratic fit";
  char r2[64];
  std::snprintf(r2, sizeof r2, " (R^2 = %.3f)", r.fit.r2);
  fit.label += r2;
  fit.color = "#d62728";
  const double lo = mus.front(), hi = mus.back(), w = hi - lo;
  double x0 = lo - 0.05 * w, x1 = hi + 0.05 * w;
  if (r.inversion) x0 = std::min(x0, r.inversion->low), x1 = std::max(x1, r.inversion->high);
  x0 = std::max(0.0, x0);
  for (int i = 0; i <= 100; ++i) {
    const double x = x0 + (x1 - x0) * i / 100.0;
    fit.x.push_back(x);
    fit.y.push_back(r.fit.eval(x));
  }
  c.series = {reps, means, fit};
  SvgBand meas;
  meas.from = cfg.measured.mean - cfg.measured.sd;
  meas.to = cfg.measured.mean + cfg.measured.sd;
  meas.line = cfg.measured.mean;
  meas.has_line = true;
  meas.color = "#2ca02c";
  char ml[96];
  std::snprintf(ml, sizeof ml, "measured %.2f +- %.2f deg (n = %d)", cfg.measured.mean, cfg.measured.sd, cfg.measured.n);
  meas.label = ml;
  c.bands.push_back(meas);
  if (r.inversion) {
    SvgBand cal;
    cal.horizontal = false;
    cal.from = r.inversion->low;
    cal.to = r.inversion->high;
    cal.line = r.inversion->mu_r;
    cal.has_line = true;
    cal.color = "#ff7f0e";
    char cl[128];
    std::snprintf(cl, sizeof cl, "calibrated mu_r %.4g [%.4g, %.4g]", r.inversion->mu_r, r.inversion->low,
                  r.inversion->high);
    cal.label = cl;
    c.bands.push_back(cal);
  }
  c.x_min = x0;
  c.x_max = x1;
  writeSvg(file, c);
}

}  // namespace seeddem::metering
