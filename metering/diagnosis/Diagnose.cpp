#include "metering/diagnosis/Diagnose.hpp"

#include "dem/ContactModel.hpp"
#include "dem/Types.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/stats/Statistics.hpp"
#include "metering/plot/SvgPlot.hpp"
#include "metering/experiment/SeedMix.hpp"
#include "metering/io/DataPath.hpp"
#include "metering/io/ParseNumber.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace seeddem::metering::diagnosis {

using dem::InputError;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Runs at fitted values per verified candidate: the estimate is run, the
/// model re-linearised there, and run again while it moves (by more than a
/// quarter of its interval's half-width); a point whose runs give no value
/// is replaced by one halfway back.
constexpr int kMaxVerifyRuns = 4;
/// The flanking runs of an explaining candidate (regressed_slope) lie this
/// many screening steps either side of its verified value. On the known
/// response (docs/diagnosis.md, "The method on a known response") 1 step
/// gave intervals too wide (74-65 % narrower than half the range), 2 steps
/// named the effect less often (89 of 100) with more misses (5 of 94); 1.5
/// held coverage and gave 81-89 % narrow intervals, on two independent sets
/// of 100 realizations.
constexpr double kFlankSteps = 1.5;

// ---------------------------------------------------------------- helpers

double twoSidedP(double z, double dof) {
  if (!std::isfinite(z)) return 0.0;
  if (!std::isfinite(dof) || dof > 1e7) return std::erfc(std::fabs(z) / std::sqrt(2.0));
  return studentTTwoSidedP(z, std::max(dof, 1e-3));
}

double tQuantile(double prob, double dof) {
  if (!std::isfinite(dof) || dof > 1e7) return studentTQuantile(prob, kInf);
  return studentTQuantile(prob, std::max(dof, 1.0));
}

/// Does a verified run explain the data? No observable missed, and the
/// overall test passes (chi2_normal on J - k dof, p >= alpha) where J > k.
void judge(CandidateFit& f, int k, double alpha) {
  const int J = static_cast<int>(f.after->rows.size());
  f.fit_p = J > k ? chiSquareUpperTail(f.after->chi2_normal, J - k) : 1.0;
  f.explains = f.after->missed == 0 && f.fit_p >= alpha;
}

struct Stats {
  double mean = kNaN, sd = kNaN;
  int n = 0;
};

Stats stats(const std::vector<double>& v) {
  Stats s;
  double sum = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      sum += x;
      ++s.n;
    }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n >= 2) {
    double ss = 0;
    for (double x : v)
      if (std::isfinite(x)) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / (s.n - 1));
  }
  return s;
}

/// Which seed materials an experiment can contain.
std::set<std::string> seedMaterials(const Experiment& e) {
  std::set<std::string> out;
  auto all = [&] {
    for (auto s : experiment::kMixShapes) out.insert(std::string(dem::toString(s)));
  };
  if (e.settings.contains("mix")) {
    const auto w = experiment::parseMix(e.settings["mix"].value_or(std::string()), "mix");
    for (size_t k = 0; k < 3; ++k)
      if (w[k] > 0) out.insert(std::string(dem::toString(experiment::kMixShapes[k])));
    return out;
  }
  if (e.type == "seedbox") {
    all();
    return out;
  }
  const std::string shape = e.settings["shape"].value_or(std::string("horse-tooth"));
  if (shape == kSphereShape) out.insert("spherical");
  else if (shape == "mix") all();
  else if (auto s = dem::parseSeedShape(shape)) out.insert(std::string(dem::toString(*s)));
  return out;
}

/// Can candidate c change experiment e at all?
bool feels(const Candidate& c, const Experiment& e, const Model& base) {
  if (!c.types.empty() && std::find(c.types.begin(), c.types.end(), e.type) == c.types.end()) return false;
  const Parameter p = parseParameter(c.parameter);
  const auto seeds = seedMaterials(e);
  const bool spheres = e.type == "repose" && e.settings["shape"].value_or(std::string()) == kSphereShape;
  switch (p.target) {
    case Target::PairValue:
    case Target::PairModel:
      for (const auto& [a, b] : addressedPairs(base, p)) {
        const bool ok_a = !isSeedMaterial(a) || seeds.count(a), ok_b = !isSeedMaterial(b) || seeds.count(b);
        if (ok_a && ok_b && (isSeedMaterial(a) || isSeedMaterial(b))) return true;
      }
      return false;
    case Target::MaterialValue:
      return true;
    case Target::ThicknessScale:
      return !spheres && seeds.count(p.a) > 0;
    case Target::AngleBand: {
      for (const auto& o : e.measured)
        if (o.name == "angle_deg") return true;
      return false;
    }
    default:
      return true;
  }
}

// ---------------------------------------------------------------- evaluation of model points

struct Obs {
  size_t e, o;
  const Observable* m;
  std::string experiment;
};

/// One model point, run with the R seeds.
struct Point {
  std::vector<double> at;                       // parameter values (continuous candidates)
  std::vector<std::vector<double>> y;           // [j][r]
  std::vector<std::map<std::string, std::vector<double>>> lab;  // [e][name][r]
  std::vector<std::string> errors;
  std::vector<std::string> why;                 // [j] why a run gave no value (the first)
};

class Evaluator {
 public:
  Evaluator(const MeasuredData& d, const DiagnoseOptions& opt, Runner& runner) : d_(d), opt_(opt), runner_(runner) {
    for (size_t e = 0; e < d.experiments.size(); ++e)
      for (size_t o = 0; o < d.experiments[e].measured.size(); ++o)
        obs_.push_back({e, o, &d.experiments[e].measured[o], d.experiments[e].name});
  }
  const std::vector<Obs>& obs() const { return obs_; }

  Point evaluate(const Model& m, const std::string& label) {
    std::vector<RunRequest> req;
    for (size_t e = 0; e < d_.experiments.size(); ++e)
      for (int r = 0; r < opt_.replicates; ++r)
        req.push_back({e, &m, opt_.first_seed + static_cast<std::uint64_t>(r), label});
    if (!opt_.runs.quiet) std::fprintf(stderr, "diagnose: %s (%zu runs)\n", label.c_str(), req.size());
    const auto out = runner_.run(req);
    Point p;
    const size_t R = static_cast<size_t>(opt_.replicates);
    p.y.assign(obs_.size(), std::vector<double>(R, kNaN));
    p.why.assign(obs_.size(), std::string());
    p.lab.resize(d_.experiments.size());
    for (size_t k = 0; k < out.size(); ++k) {
      const size_t e = req[k].experiment, r = k % R;
      const auto& ex = d_.experiments[e];
      if (!out[k].error.empty()) p.errors.push_back(ex.name + ": " + out[k].error);
      std::string why;
      for (size_t j = 0; j < obs_.size(); ++j)
        if (obs_[j].e == e) {
          if (auto v = observableValue(ex, m, out[k].record, obs_[j].m->name, why)) p.y[j][r] = *v;
          else if (p.why[j].empty()) p.why[j] = why;
        }
      for (const auto& name : labObservables(ex.type)) {
        auto& col = p.lab[e][name];
        col.resize(R, kNaN);
        if (auto v = observableValue(ex, m, out[k].record, name, why)) col[r] = *v;
      }
    }
    return p;
  }

  /// The correlation of the observables of one test (one pile measured for
  /// angle, height and radius: they scatter together), estimated once from
  /// the base point and then fixed for the diagnosis: pooled over the base
  /// runs' deviations from their means and, where an experiment lists the
  /// same number n >= 2 of values for two observables (the i-th values from
  /// the same test), the lab's; each group's deviations scaled by its own sd.
  /// Observables of different experiments are independent (other piles).
  /// With `independent`, the identity (the method before 2026-12-25).
  void setCorrelation(const Point& base, bool independent) {
    const auto J = static_cast<Eigen::Index>(obs_.size());
    corr_ = Eigen::MatrixXd::Identity(J, J);
    if (!independent)
      for (Eigen::Index a = 0; a < J; ++a)
        for (Eigen::Index b = a + 1; b < J; ++b) {
          const Obs& oa = obs_[static_cast<size_t>(a)];
          const Obs& ob = obs_[static_cast<size_t>(b)];
          if (oa.e != ob.e) continue;
          double sab = 0, saa = 0, sbb = 0;
          auto add = [&](const std::vector<double>& x, const std::vector<double>& y) {
            std::vector<double> xs, ys;  // the tests that gave both
            for (size_t i = 0; i < x.size() && i < y.size(); ++i)
              if (std::isfinite(x[i]) && std::isfinite(y[i])) {
                xs.push_back(x[i]);
                ys.push_back(y[i]);
              }
            const Stats sx = stats(xs), sy = stats(ys);
            if (sx.n < 2 || !(sx.sd > 0) || !(sy.sd > 0)) return;
            for (size_t i = 0; i < xs.size(); ++i) {
              const double u = (xs[i] - sx.mean) / sx.sd, v = (ys[i] - sy.mean) / sy.sd;
              sab += u * v;
              saa += u * u;
              sbb += v * v;
            }
          };
          add(base.y[static_cast<size_t>(a)], base.y[static_cast<size_t>(b)]);
          if (!oa.m->sd_given && !ob.m->sd_given && oa.m->values.size() == ob.m->values.size())
            add(oa.m->values, ob.m->values);
          if (saa > 0 && sbb > 0) corr_(a, b) = corr_(b, a) = sab / std::sqrt(saa * sbb);
        }
    // Keep it well conditioned: a correlation estimated from a few tests can
    // be near-singular; shrink towards the identity until the smallest
    // eigenvalue is at least 0.05.
    const double floor = 0.05;
    const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(corr_).eigenvalues().minCoeff();
    if (lmin < floor) {
      const double lambda = (floor - lmin) / (1.0 - lmin);
      corr_ = (1.0 - lambda) * corr_ + lambda * Eigen::MatrixXd::Identity(J, J);
    }
    corr_inv_ = corr_.inverse();
  }
  const Eigen::MatrixXd& correlation() const { return corr_; }
  const Eigen::MatrixXd& correlationInverse() const { return corr_inv_; }

  Misfit misfit(const Point& p) const {
    Misfit mf;
    const double J = static_cast<double>(obs_.size());
    Eigen::VectorXd z = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(obs_.size())), ze_all = z;
    std::vector<bool> finite(obs_.size(), true);
    for (size_t j = 0; j < obs_.size(); ++j) {
      const Observable& m = *obs_[j].m;
      const Stats s = stats(p.y[j]);
      MisfitRow row;
      row.experiment = obs_[j].experiment;
      row.observable = m.name;
      row.measured_mean = m.mean;
      row.measured_sd = m.sd;
      row.measured_n = m.n;
      row.sim_mean = s.mean;
      row.sim_sd = s.sd;
      row.sim_n = s.n;
      if (s.n < 2 || !std::isfinite(s.sd)) {
        row.z = kInf;
        row.p = 0.0;
        row.missed = true;
      } else {
        const double um = m.varianceOfMean(), us = s.sd * s.sd / s.n;
        row.z = (m.mean - s.mean) / std::sqrt(um + us);
        row.dof = welchSatterthwaite(std::sqrt(um), m.dof(), std::sqrt(us), s.n - 1.0);
        row.p = twoSidedP(row.z, row.dof);
        row.missed = row.p < opt_.alpha / J;
      }
      // Normal-equivalent z of the row's t test, for the overall chi-square test.
      // (Below p = 1e-15 the quantile is not resolved in double: |z| itself, at least 8.)
      const double q = std::clamp(row.p, 0.0, 1.0);
      const double ze = q >= 1.0   ? 0.0
                        : q < 1e-15 ? std::max(8.0, std::isfinite(row.z) ? std::fabs(row.z) : 1e3)
                                    : studentTQuantile(1.0 - 0.5 * q, kInf);
      finite[j] = std::isfinite(row.z);
      z[static_cast<Eigen::Index>(j)] = finite[j] ? row.z : 0.0;
      ze_all[static_cast<Eigen::Index>(j)] = std::copysign(ze, finite[j] ? row.z : 1.0);
      mf.missed += row.missed ? 1 : 0;
      mf.rows.push_back(row);
    }
    // chi2 = z' C^-1 z over the rows with a value (C the observables'
    // correlation), 1e6 for each row without; chi2_normal the same of the
    // normal-equivalent z (chi-square on J dof for a model that fits).
    std::vector<Eigen::Index> idx;
    for (size_t j = 0; j < obs_.size(); ++j)
      if (finite[j]) {
        idx.push_back(static_cast<Eigen::Index>(j));
      } else {
        const double e = ze_all[static_cast<Eigen::Index>(j)];
        mf.chi2 += 1e6;
        mf.chi2_normal += e * e;
      }
    if (!idx.empty()) {
      const auto n = static_cast<Eigen::Index>(idx.size());
      Eigen::MatrixXd C(n, n);
      Eigen::VectorXd a(n), b(n);
      for (Eigen::Index u = 0; u < n; ++u) {
        a[u] = z[idx[static_cast<size_t>(u)]];
        b[u] = ze_all[idx[static_cast<size_t>(u)]];
        for (Eigen::Index v = 0; v < n; ++v)
          C(u, v) = corr_.size() ? corr_(idx[static_cast<size_t>(u)], idx[static_cast<size_t>(v)]) : (u == v ? 1.0 : 0.0);
      }
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(C);
      mf.chi2 += a.dot(ldlt.solve(a));
      mf.chi2_normal += b.dot(ldlt.solve(b));
    }
    return mf;
  }

 private:
  const MeasuredData& d_;
  const DiagnoseOptions& opt_;
  Runner& runner_;
  std::vector<Obs> obs_;
  Eigen::MatrixXd corr_, corr_inv_;  // of the observables (setCorrelation); empty: independent
};

// ---------------------------------------------------------------- local linear models

/// mu_j(p) = mu_j(anchor) + G_j (p - anchor), around a run point.
struct LocalModel {
  Eigen::VectorXd anchor;
  Eigen::VectorXd r, V, dof;  // residual m - mu, its variance, Welch dof, per observable
  Eigen::MatrixXd G, Gse;     // sensitivities and their standard errors [J x k]
  Eigen::MatrixXd Ci;         // inverse correlation of the observables (empty: independent)

  /// e' D^-1 C^-1 D^-1 e, e = r - G dp, D = diag(sqrt(V + (dp Gse)^2)).
  double chi2(const Eigen::VectorXd& p) const {
    const Eigen::VectorXd dp = p - anchor;
    Eigen::VectorXd u(r.size());
    for (Eigen::Index j = 0; j < r.size(); ++j) {
      const double e = r[j] - G.row(j).dot(dp);
      double v = V[j];
      for (Eigen::Index q = 0; q < dp.size(); ++q) v += std::pow(dp[q] * Gse(j, q), 2);
      u[j] = e / std::sqrt(v);
    }
    return Ci.size() ? u.dot(Ci * u) : u.squaredNorm();
  }
  /// The weight matrix D^-1 C^-1 D^-1 at the anchor (D = diag(sqrt V)).
  Eigen::MatrixXd weight() const {
    const Eigen::VectorXd s = V.cwiseSqrt().cwiseInverse();
    if (!Ci.size()) return Eigen::MatrixXd(s.cwiseProduct(s).asDiagonal());
    return s.asDiagonal() * Ci * s.asDiagonal();
  }
  /// Generalised least squares (weight()), then clamped to the ranges.
  Eigen::VectorXd solve(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) const {
    const Eigen::MatrixXd W = weight();
    const Eigen::MatrixXd A = G.transpose() * W * G;
    const Eigen::VectorXd b = G.transpose() * W * r;
    Eigen::VectorXd dp = A.completeOrthogonalDecomposition().solve(b);
    Eigen::VectorXd p = anchor + dp;
    for (Eigen::Index q = 0; q < p.size(); ++q) p[q] = std::clamp(p[q], lo[q], hi[q]);
    return p;
  }
  /// Observables that constrain the parameters (a sensitivity and a finite variance).
  int informative() const {
    int n = 0;
    for (Eigen::Index j = 0; j < r.size(); ++j) n += (G.row(j).norm() > 0 && V[j] < 1e299) ? 1 : 0;
    return n;
  }
  /// Smallest Welch dof of the observables that carry information.
  double minDof() const {
    double d = kInf;
    for (Eigen::Index j = 0; j < r.size(); ++j)
      if (G.row(j).norm() > 0) d = std::min(d, dof[j]);
    return d;
  }
};

/// Residuals and variances at a run point.
void fillResiduals(LocalModel& lm, const Evaluator& ev, const Point& at) {
  const auto& obs = ev.obs();
  const auto J = static_cast<Eigen::Index>(obs.size());
  lm.r.resize(J);
  lm.V.resize(J);
  lm.dof.resize(J);
  for (Eigen::Index j = 0; j < J; ++j) {
    const Observable& m = *obs[static_cast<size_t>(j)].m;
    const Stats s = stats(at.y[static_cast<size_t>(j)]);
    const double us = s.n >= 2 ? s.sd * s.sd / s.n : kInf;
    lm.r[j] = std::isfinite(s.mean) ? m.mean - s.mean : 0.0;
    lm.V[j] = m.varianceOfMean() + us;
    if (!std::isfinite(lm.V[j])) lm.V[j] = 1e300;  // no information from this observable
    lm.dof[j] = s.n >= 2 ? welchSatterthwaite(std::sqrt(m.varianceOfMean()), m.dof(), std::sqrt(us), s.n - 1.0) : 1.0;
  }
  lm.Ci = ev.correlationInverse();
}

/// Sensitivity column q of lm from two run points (paired per seed).
void fillSensitivity(LocalModel& lm, Eigen::Index q, const Point& a, double pa, const Point& b, double pb) {
  const auto J = static_cast<Eigen::Index>(a.y.size());
  if (lm.G.rows() != J) {
    lm.G = Eigen::MatrixXd::Zero(J, lm.anchor.size());
    lm.Gse = Eigen::MatrixXd::Zero(J, lm.anchor.size());
  }
  const double h = pb - pa;
  for (Eigen::Index j = 0; j < J; ++j) {
    std::vector<double> d;
    const auto& ya = a.y[static_cast<size_t>(j)];
    const auto& yb = b.y[static_cast<size_t>(j)];
    for (size_t r = 0; r < ya.size(); ++r)
      if (std::isfinite(ya[r]) && std::isfinite(yb[r])) d.push_back(yb[r] - ya[r]);
    const Stats s = stats(d);
    if (s.n >= 2 && h != 0) {
      lm.G(j, q) = s.mean / h;
      lm.Gse(j, q) = s.sd / std::sqrt(static_cast<double>(s.n)) / std::fabs(h);
    } else {
      lm.G(j, q) = 0;
      lm.Gse(j, q) = 0;
    }
  }
}

/// Sensitivity column q of lm from the points `pts` (value, run point), all
/// run with the same seeds (pairedSlope, per observable). With two points
/// this is the paired secant of fillSensitivity.
void fillSensitivityRegression(LocalModel& lm, Eigen::Index q, const std::vector<std::pair<double, const Point*>>& pts,
                               bool curved = false) {
  const auto J = static_cast<Eigen::Index>(pts.front().second->y.size());
  if (lm.G.rows() != J) {
    lm.G = Eigen::MatrixXd::Zero(J, lm.anchor.size());
    lm.Gse = Eigen::MatrixXd::Zero(J, lm.anchor.size());
  }
  std::vector<double> x;
  for (const auto& pt : pts) x.push_back(pt.first);
  for (Eigen::Index j = 0; j < J; ++j) {
    std::vector<std::vector<double>> y;
    for (const auto& pt : pts) y.push_back(pt.second->y[static_cast<size_t>(j)]);
    const PairedSlope ps = curved ? pairedSlopeAt(x, y, x.front()) : pairedSlope(x, y);
    lm.G(j, q) = ps.dof >= 1 ? ps.slope : 0.0;
    lm.Gse(j, q) = ps.dof >= 1 ? ps.se : 0.0;
  }
}

struct Interval {
  double low = kNaN, high = kNaN;
  bool low_bounded = true, high_bounded = true;
};

/// {p in [lo, hi] : chi2(p) <= chi2_min + q} around the estimate (one parameter).
Interval profileInterval(const LocalModel& lm, double est, double lo, double hi, double level) {
  const int N = 4001;
  std::vector<double> c(N);
  double cmin = lm.chi2(Eigen::VectorXd::Constant(1, est));
  for (int i = 0; i < N; ++i) {
    c[static_cast<size_t>(i)] = lm.chi2(Eigen::VectorXd::Constant(1, lo + (hi - lo) * i / (N - 1)));
    cmin = std::min(cmin, c[static_cast<size_t>(i)]);
  }
  const double t = tQuantile(0.5 * (1.0 + level), lm.minDof());
  const double Ji = static_cast<double>(lm.informative());  // rows that constrain p
  const double birge = Ji > 1 ? std::max(1.0, cmin / (Ji - 1)) : 1.0;
  const double thr = cmin + t * t * birge;
  int i0 = static_cast<int>(std::lround((est - lo) / (hi - lo) * (N - 1)));
  i0 = std::clamp(i0, 0, N - 1);
  Interval iv;
  if (c[static_cast<size_t>(i0)] > thr) {  // the estimate (clamped to the range) does not fit: no interval
    iv.low = iv.high = kNaN;
    iv.low_bounded = iv.high_bounded = false;
    return iv;
  }
  int a = i0, b = i0;
  while (a > 0 && c[static_cast<size_t>(a - 1)] <= thr) --a;
  while (b < N - 1 && c[static_cast<size_t>(b + 1)] <= thr) ++b;
  iv.low = lo + (hi - lo) * a / (N - 1);
  iv.high = lo + (hi - lo) * b / (N - 1);
  iv.low_bounded = a > 0;
  iv.high_bounded = b < N - 1;
  return iv;
}

std::string fmtValue(double v) { return fmt::format("{:.4g}", v); }

Model withValues(const Model& base, const std::vector<Parameter>& ps, const Eigen::VectorXd& v) {
  Model m = base;
  for (size_t q = 0; q < ps.size(); ++q) apply(m, ps[q], v[static_cast<Eigen::Index>(q)]);
  return m;
}

std::string pointLabel(const std::vector<std::string>& names, const Eigen::VectorXd& v) {
  std::string s;
  for (size_t q = 0; q < names.size(); ++q)
    s += (q ? ", " : "") + names[q] + "=" + fmtValue(v[static_cast<Eigen::Index>(q)]);
  return s;
}

}  // namespace

// ---------------------------------------------------------------- paired slope

PairedSlope pairedSlope(const std::vector<double>& x, const std::vector<std::vector<double>>& y) {
  PairedSlope out;
  if (x.size() != y.size() || x.empty()) return out;
  const size_t R = y.front().size();
  double sxx = 0, sxy = 0, syy = 0;
  int values = 0, seeds = 0;
  for (size_t r = 0; r < R; ++r) {
    double sx = 0, sy = 0;
    int n = 0;
    for (size_t k = 0; k < x.size(); ++k)
      if (r < y[k].size() && std::isfinite(y[k][r])) sx += x[k], sy += y[k][r], ++n;
    if (n < 2) continue;  // a seed seen once says nothing about the slope
    const double mx = sx / n, my = sy / n;
    for (size_t k = 0; k < x.size(); ++k)
      if (r < y[k].size() && std::isfinite(y[k][r])) {
        sxx += (x[k] - mx) * (x[k] - mx);
        sxy += (x[k] - mx) * (y[k][r] - my);
        syy += (y[k][r] - my) * (y[k][r] - my);
      }
    values += n;
    ++seeds;
  }
  out.dof = values - seeds - 1;
  if (seeds < 2 || out.dof < 1 || !(sxx > 0)) {
    out.dof = 0;
    return out;
  }
  out.slope = sxy / sxx;
  const double ss = std::max(0.0, syy - out.slope * sxy);  // residual sum of squares
  out.se = std::sqrt(ss / out.dof / sxx);
  return out;
}

PairedSlope pairedSlopeAt(const std::vector<double>& x, const std::vector<std::vector<double>>& y, double x0) {
  std::set<double> distinct(x.begin(), x.end());
  if (x.size() != y.size() || distinct.size() < 3) return pairedSlope(x, y);
  // Within each seed, the deviations from the seed's means of u = x - x0,
  // w = u^2 and y (the seed's intercept drops out); then the 2 x 2 normal
  // equations for (b, c) of y = a_seed + b u + c u^2. The slope at x0 is b.
  const size_t R = y.front().size();
  double suu = 0, suw = 0, sww = 0, suy = 0, swy = 0, syy = 0;
  int values = 0, seeds = 0;
  for (size_t r = 0; r < R; ++r) {
    double mu = 0, mw = 0, my = 0;
    int n = 0;
    for (size_t k = 0; k < x.size(); ++k)
      if (r < y[k].size() && std::isfinite(y[k][r])) {
        const double u = x[k] - x0;
        mu += u, mw += u * u, my += y[k][r], ++n;
      }
    if (n < 2) continue;
    mu /= n, mw /= n, my /= n;
    for (size_t k = 0; k < x.size(); ++k)
      if (r < y[k].size() && std::isfinite(y[k][r])) {
        const double u = x[k] - x0, du = u - mu, dw = u * u - mw, dy = y[k][r] - my;
        suu += du * du, suw += du * dw, sww += dw * dw, suy += du * dy, swy += dw * dy, syy += dy * dy;
      }
    values += n;
    ++seeds;
  }
  PairedSlope out;
  out.dof = values - seeds - 2;
  const double det = suu * sww - suw * suw;
  if (seeds < 2 || out.dof < 1 || !(det > 1e-12 * suu * sww)) return pairedSlope(x, y);
  out.slope = (sww * suy - suw * swy) / det;
  const double c = (suu * swy - suw * suy) / det;
  const double ss = std::max(0.0, syy - out.slope * suy - c * swy);  // residual sum of squares
  out.se = std::sqrt(ss / out.dof * sww / det);
  return out;
}

// ---------------------------------------------------------------- catalogue

std::vector<Candidate> catalogue(const Model& base) {
  std::vector<Candidate> c;
  const std::vector<std::string> repose{"repose"};
  c.push_back({"seed_seed_friction", "pair(seed,seed).static_friction",
               "sliding friction between seeds (coating, surface roughness)", false, 0.05, 1.0, 0.1, {}, {}});
  c.push_back({"seed_wall_friction", "pair(seed,wall).static_friction",
               "sliding friction of seeds on the walls (wall material, finish)", false, 0.05, 1.0, 0.1, {}, {}});
  // Rolling friction per seed pair present in the model: its value sets the step.
  std::vector<std::string> seeds;
  if (const auto* t = base.params["materials"].as_table())
    for (const auto& [k, v] : *t)
      if (isSeedMaterial(std::string(k.str()))) seeds.emplace_back(k.str());
  for (size_t i = 0; i < seeds.size(); ++i)
    for (size_t j = i; j < seeds.size(); ++j) {
      const std::string par = "pair(" + seeds[i] + "," + seeds[j] + ").rolling_friction";
      double v = 0;
      try {
        v = value(base, parseParameter(par));
      } catch (const InputError&) {
        continue;  // pair not defined
      }
      const std::string name = i == j ? "seed_seed_rolling(" + seeds[i] + ")"
                                      : "seed_seed_rolling(" + seeds[i] + "," + seeds[j] + ")";
      c.push_back({name, par, "rolling resistance between seeds (shape deviations the clump lacks)", false, 0.0,
                   std::max(0.2, 4.0 * v), std::max(0.01, 0.5 * v), {}, {}});
    }
  {
    double v = 0.05;
    try {
      v = value(base, parseParameter("pair(seed,wall).rolling_friction"));
    } catch (const InputError&) {
    }
    c.push_back({"seed_wall_rolling", "pair(seed,wall).rolling_friction", "rolling resistance of seeds on the walls",
                 false, 0.0, std::max(0.2, 4.0 * v), std::max(0.01, 0.5 * v), {}, {}});
  }
  c.push_back({"seed_seed_restitution", "pair(seed,seed).restitution",
               "energy lost in seed-seed impacts (coating damping)", false, 0.1, 0.9, 0.15, {}, {}});
  c.push_back({"seed_seed_cohesion", "pair(seed,seed).cohesion_energy_density",
               "adhesion between coated seeds (linear cohesion, an extension of the paper's model) [J/m^3]", false, 0.0,
               1e5, 2e4, {}, {}});
  c.push_back({"size_scale", "seeds.size_scale", "every seed larger or smaller than measured (e.g. a coating)",
               false, 0.8, 1.25, 0.1, {}, {}});
  for (const char* s : {"horse-tooth", "prism"})
    if (std::find(seeds.begin(), seeds.end(), s) != seeds.end())
      c.push_back({std::string("thickness_scale(") + s + ")", std::string("seeds.thickness_scale(") + s + ")",
                   "the clump's thickness unlike the measured seeds' (Table 1 versus the fitted sizes)", false, 0.8,
                   1.3, 0.1, {}, {}});
  c.push_back({"lift_speed", "procedure.lift_speed",
               "the tube lifted at another speed than modelled (procedure) [m/s]", false, 0.001, 0.05, 0.005, {},
               repose});
  {
    Candidate rm{"rolling_model", "pair(seed,seed).rolling_model",
                 "another rolling-resistance law (Ai et al. 2011 types)", true, 0, 0, 0, {}, {}};
    for (const auto& info : dem::kRollingModels) rm.choices.emplace_back(info.name);
    c.push_back(rm);
  }
  c.push_back({"angle_band", "comparison.angle_band",
               "the measured angle fitted over another part of the silhouette (comparison) [% of the pile height]",
               true, 0, 0, 0, {"0:100", "5:95", "10:90", "10:50", "30:70", "20:80"}, repose});
  return c;
}

std::string catalogueText(const std::vector<Candidate>& cs) {
  std::ostringstream os;
  for (const auto& c : cs) {
    os << fmt::format("{:<34} {:<42} ", c.name, c.parameter);
    if (c.discrete) {
      std::string ch;
      for (const auto& x : c.choices) ch += (ch.empty() ? "" : "|") + x;
      os << fmt::format("{:<22}", ch);
    } else {
      os << fmt::format("{:<22}", fmt::format("[{:g}, {:g}] step {:g}", c.lo, c.hi, c.step));
    }
    os << " " << c.effect << "\n";
  }
  return os.str();
}

std::string CandidateFit::label() const {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : "+") + n;
  return s;
}

void applyEffect(Model& m, const std::string& name, const std::string& val) {
  std::string par = name;
  for (const auto& c : catalogue(m))
    if (c.name == name) par = c.parameter;
  const Parameter p = parseParameter(par);
  if (p.discrete()) {
    apply(m, p, val);
    return;
  }
  const auto v = io::parseFiniteNumber(val);
  if (!v) throw InputError("effect " + name + "=" + val + ": expected a number");
  apply(m, p, *v);
}

// ---------------------------------------------------------------- diagnose

Diagnosis diagnose(const MeasuredData& data, const DiagnoseOptions& opt) {
  if (opt.replicates < 2) throw InputError("diagnose: --replicates must be >= 2 (the scatter of the runs is needed)");
  if (!(opt.alpha > 0.0 && opt.alpha < 1.0))
    throw InputError(fmt::format("diagnose: --alpha {} is not a level in (0, 1)", opt.alpha));
  if (!(opt.level > 0.0 && opt.level < 1.0))
    throw InputError(fmt::format("diagnose: --level {} is not a confidence in (0, 1) (e.g. 0.95)", opt.level));
  const auto t0 = std::chrono::steady_clock::now();
  Diagnosis d;
  Model base = loadModel(data.params);
  // The lift speed the repose experiments use: the base of the lift_speed
  // candidate (runs and keys unchanged: the override equals each setting).
  std::optional<double> lift;
  bool lift_differs = false;
  for (const auto& e : data.experiments)
    if (e.type == "repose") {
      const double v = e.settings["lift_speed"].value_or(ReposeConfig{}.lift_speed);
      if (lift && *lift != v) lift_differs = true;
      lift = v;
    }
  if (lift && !lift_differs) base.lift_speed = lift;
  d.extended = base;
  Runner runner(data, opt.runs);
  Evaluator ev(data, opt, runner);
  const double J = static_cast<double>(ev.obs().size());

  // Candidates asked for (or all), those no experiment can feel left out.
  const auto all = catalogue(base);
  std::vector<Candidate> cands;
  if (opt.candidates.empty()) {
    cands = all;
  } else {
    for (const auto& n : opt.candidates) {
      auto it = std::find_if(all.begin(), all.end(), [&](const Candidate& c) { return c.name == n; });
      if (it == all.end()) {
        std::string list;
        for (const auto& c : all) list += (list.empty() ? "" : ", ") + c.name;
        throw InputError("diagnose: unknown candidate '" + n + "' (known: " + list + ")");
      }
      cands.push_back(*it);
    }
  }
  std::vector<Candidate> live;
  for (const auto& c : cands) {
    bool any = false;
    try {
      for (const auto& e : data.experiments) any = any || feels(c, e, base);
    } catch (const InputError& e) {
      d.skipped.push_back(c.name + ": " + e.what());
      continue;
    }
    if (c.parameter == "procedure.lift_speed" && lift_differs) {
      d.skipped.push_back(c.name + ": the repose experiments lift at different speeds (one value cannot shift them all)");
      continue;
    }
    if (!any) {
      d.skipped.push_back(c.name + ": no experiment of the file depends on it");
      continue;
    }
    try {  // the model must hold one value (or one choice) for it
      if (c.discrete) (void)choice(base, parseParameter(c.parameter));
      else (void)value(base, parseParameter(c.parameter));
    } catch (const InputError& e) {
      d.skipped.push_back(c.name + ": " + e.what());
      continue;
    }
    live.push_back(c);
  }

  // The model as given.
  const Point p0 = ev.evaluate(base, "base");
  ev.setCorrelation(p0, opt.independent_observables);
  for (Eigen::Index a = 0; a < ev.correlation().rows(); ++a) {
    d.correlation.emplace_back();
    for (Eigen::Index b = 0; b < ev.correlation().cols(); ++b) d.correlation.back().push_back(ev.correlation()(a, b));
  }
  d.before = ev.misfit(p0);
  for (size_t j = 0; j < ev.obs().size(); ++j)
    if (stats(p0.y[j]).n < 2)
      throw InputError(fmt::format("{}:{}: experiments[{}].measured.{}: fewer than two runs of '{}' gave this observable "
                                   "with the model as given ({})",
                                   data.file.string(), ev.obs()[j].m->line, ev.obs()[j].e, ev.obs()[j].m->name,
                                   ev.obs()[j].experiment,
                                   p0.errors.empty() ? p0.why[j] : p0.errors.front()));
  auto finish = [&] {
    d.runs_made = runner.made();
    d.runs_reused = runner.reused();
    d.runs_reused_other_build = runner.reusedFromOtherBuilds();
    d.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    d.gain.misfit_before = d.before.meanZ2();
    if (!d.cause) {
      d.gain.misfit_after = d.gain.misfit_before;
      d.gain.held_out_before = d.gain.held_out_after = d.gain.misfit_before;
    }
  };
  d.before_fit_p = chiSquareUpperTail(d.before.chi2_normal, J);
  if (d.before.missed == 0 && d.before_fit_p >= opt.alpha) {
    d.verdict = "consistent";
    finish();
    return d;
  }

  // Screening: one step per continuous candidate; discrete ones at every choice.
  struct Screened {
    const Candidate* c;
    Parameter p;
    double p0, p1;
    Point pt1;
    LocalModel lm;  // anchored at the base
    double est = 0, chi2_lin = 0;
  };
  std::vector<Screened> screened;
  std::map<std::string, std::vector<std::pair<std::string, Point>>> discrete_points;
  for (const auto& c : live) {
    const Parameter p = parseParameter(c.parameter);
    if (c.discrete) {
      // The choice the runs already make: for the angle band, that of every
      // repose experiment (an experiment may set its own); a choice equal to
      // it for all of them changes nothing.
      std::set<std::string> now{choice(base, p)};
      if (p.target == Target::AngleBand) {
        now.clear();
        for (const auto& e : data.experiments)
          if (e.type == "repose")
            now.insert(e.settings.contains("angle_band")
                           ? fmt::format("{:g}:{:g}", 100.0 * parseAngleBand(e.settings["angle_band"].value_or(std::string())).first,
                                         100.0 * parseAngleBand(e.settings["angle_band"].value_or(std::string())).second)
                           : choice(base, p));
      }
      for (const auto& ch : c.choices) {
        if (now.size() == 1 && *now.begin() == ch) continue;
        Model m = base;
        apply(m, p, ch);
        Point pt = ev.evaluate(m, c.name + "=" + ch);
        CandidateFit f;
        f.names = {c.name};
        f.parameters = {c.parameter};
        f.discrete = true;
        f.choice = ch;
        f.after = ev.misfit(pt);
        f.chi2_linear = f.after->chi2;
        f.score = f.after->chi2 + std::log(J);
        judge(f, 1, opt.alpha);
        d.candidates.push_back(f);
        discrete_points[c.name].emplace_back(ch, std::move(pt));
      }
      continue;
    }
    Screened s{&c, p, value(base, p), 0, {}, {}, 0, 0};
    s.p1 = s.p0 + c.step <= c.hi ? s.p0 + c.step : s.p0 - c.step;
    s.pt1 = ev.evaluate(withValues(base, {p}, Eigen::VectorXd::Constant(1, s.p1)),
                        c.name + "=" + fmtValue(s.p1) + " (screening step)");
    s.lm.anchor = Eigen::VectorXd::Constant(1, s.p0);
    fillResiduals(s.lm, ev, p0);
    fillSensitivity(s.lm, 0, p0, s.p0, s.pt1, s.p1);
    s.est = s.lm.solve(Eigen::VectorXd::Constant(1, c.lo), Eigen::VectorXd::Constant(1, c.hi))[0];
    s.chi2_lin = s.lm.chi2(Eigen::VectorXd::Constant(1, s.est));
    screened.push_back(std::move(s));
  }
  std::sort(screened.begin(), screened.end(), [](const Screened& a, const Screened& b) { return a.chi2_lin < b.chi2_lin; });

  // Verification of the best screened singles: run at the estimate, re-linearise, run again if it moved.
  const size_t verify = std::min<size_t>(3, screened.size());
  std::vector<LocalModel> final_models(screened.size());
  for (size_t i = 0; i < screened.size(); ++i) {
    const Screened& s = screened[i];
    CandidateFit f;
    f.names = {s.c->name};
    f.parameters = {s.c->parameter};
    f.chi2_linear = s.chi2_lin;
    f.values = {s.est};
    f.low = f.high = {kNaN};  // until a run gives an interval
    f.low_bounded = f.high_bounded = {false};
    if (i >= verify || !(s.chi2_lin < d.before.chi2)) {
      f.score = s.chi2_lin + std::log(J);  // linear prediction only
      f.note = i >= verify ? "screened only (not among the best three)" : "no gain predicted";
      const Interval iv = profileInterval(s.lm, s.est, s.c->lo, s.c->hi, opt.level);
      f.low = {iv.low};
      f.high = {iv.high};
      f.low_bounded = {iv.low_bounded};
      f.high_bounded = {iv.high_bounded};
      final_models[i] = s.lm;
      d.candidates.push_back(f);
      continue;
    }
    const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, s.c->lo), hi = Eigen::VectorXd::Constant(1, s.c->hi);
    // Points run so far: base, the step, then the estimates.
    std::vector<std::pair<double, const Point*>> pts{{s.p0, &p0}};
    {
      bool ok = true;  // a screening step whose runs gave no value anchors nothing
      for (const auto& y : s.pt1.y) ok = ok && stats(y).n >= 2;
      if (ok) pts.emplace_back(s.p1, &s.pt1);
    }
    std::vector<Point> runs;
    runs.reserve(kMaxVerifyRuns + 3);  // pts holds pointers into it (the estimates, two flanks, a last estimate)
    double at = s.est;
    LocalModel lm;
    for (int iter = 0; iter < kMaxVerifyRuns; ++iter) {
      runs.push_back(ev.evaluate(withValues(base, {s.p}, Eigen::VectorXd::Constant(1, at)),
                                 s.c->name + "=" + fmtValue(at)));
      const Point& cur = runs.back();
      // A point whose runs give no value (a pile too flat to measure) cannot
      // anchor a model: step back halfway towards the nearest point that did
      // (a damped Newton step) and try again.
      bool valid = true;
      for (const auto& y : cur.y) valid = valid && stats(y).n >= 2;
      if (!valid) {
        f.verified_at = {at};
        f.after = ev.misfit(cur);
        const std::pair<double, const Point*>* good = nullptr;
        for (const auto& q : pts)
          if (!good || std::fabs(q.first - at) < std::fabs(good->first - at)) good = &q;
        f.note = "the runs at " + fmtValue(at) + " gave no value; stepped back";
        at = 0.5 * (at + good->first);
        continue;
      }
      // Secant through the new point and the nearest earlier one at least
      // half a screening step away: a secant over a shorter baseline is
      // mostly the runs' scatter (and leaves the interval open), a much
      // longer one misses the curvature. None that far: the farthest.
      const double min_base = 0.5 * std::fabs(s.p1 - s.p0);
      const std::pair<double, const Point*>* far = nullptr;
      for (const auto& q : pts) {
        const double dq = std::fabs(q.first - at);
        if (dq < min_base) continue;
        if (!far || dq < std::fabs(far->first - at)) far = &q;
      }
      if (!far)
        for (const auto& q : pts)
          if (q.first != at && (!far || std::fabs(q.first - at) > std::fabs(far->first - at))) far = &q;
      lm = LocalModel{};
      lm.anchor = Eigen::VectorXd::Constant(1, at);
      fillResiduals(lm, ev, cur);
      // The slope: the paired secant to `far`, or (regressed_slope) a
      // regression over the points run so far within two screening steps of
      // this one (at least out to the secant's partner), so that one noisy
      // secant does not leave the interval open over the whole range
      // (docs/diagnosis.md, "Robustness over realizations").
      if (!opt.regressed_slope) {
        fillSensitivity(lm, 0, *far->second, far->first, cur, at);
      } else {
        const double window = std::max(2.0 * std::fabs(s.p1 - s.p0), std::fabs(far->first - at));
        std::vector<std::pair<double, const Point*>> near{{at, &cur}};
        for (const auto& q : pts)
          if (q.first != at && std::fabs(q.first - at) <= window) near.push_back(q);
        fillSensitivityRegression(lm, 0, near);
      }
      if (lm.G.col(0).norm() == 0) {  // no resolved slope there: keep the screening slope
        lm.G = s.lm.G;
        lm.Gse = s.lm.Gse;
      }
      pts.emplace_back(at, &cur);
      f.verified_at = {at};
      f.after = ev.misfit(cur);
      const double next = lm.solve(lo, hi)[0];
      const Interval iv = profileInterval(lm, next, s.c->lo, s.c->hi, opt.level);
      f.values = {next};
      f.low = {iv.low};
      f.high = {iv.high};
      f.low_bounded = {iv.low_bounded};
      f.high_bounded = {iv.high_bounded};
      // Done when the estimate has settled and the run explains the data; a
      // settled candidate that does not explain it gets one more run at the
      // new estimate (its first secant may have been poor), no more.
      judge(f, 1, opt.alpha);
      const double half = 0.5 * (iv.high - iv.low);
      const bool settled = !(std::fabs(next - at) > 0.25 * half);
      if ((settled && (f.explains || iter >= 1)) || iter == kMaxVerifyRuns - 1 ||
          std::fabs(next - at) < 1e-9 * (s.c->hi - s.c->lo))
        break;
      at = next;
    }
    // The interval's slope from runs on both sides of the verified point
    // (regressed_slope, a candidate that explains the data): the response
    // curves (the angle saturates in the rolling friction), so a slope
    // regressed back to the base is steeper or flatter than the local one and
    // biases both the estimate and the interval's width. Two more points, at
    // the verified value +- a screening step, and the slope at the verified
    // value from a quadratic over the points within that step
    // (pairedSlopeAt): a central difference, curvature bias O(h^2). Where
    // that moves the estimate, it is run once more.
    if (opt.regressed_slope && f.explains && f.verified_at.size() == 1 && lm.G.rows() == static_cast<Eigen::Index>(J)) {
      const double av = f.verified_at[0];
      const double h = kFlankSteps * std::fabs(s.p1 - s.p0);
      const Point* centre = nullptr;
      for (const auto& q : pts)
        if (q.first == av) centre = q.second;
      // A flank beyond the range goes to the range's end, or, closer than
      // h / 2 to the verified value there, to 2 h on the other side.
      std::vector<double> flanks;
      for (const double sgn : {-1.0, 1.0}) {
        double x = std::clamp(av + sgn * h, s.c->lo, s.c->hi);
        if (std::fabs(x - av) < 0.5 * h) x = av - sgn * 2.0 * h;
        if (x >= s.c->lo && x <= s.c->hi) flanks.push_back(x);
      }
      for (const double x : centre ? flanks : std::vector<double>{}) {
        runs.push_back(ev.evaluate(withValues(base, {s.p}, Eigen::VectorXd::Constant(1, x)),
                                   s.c->name + "=" + fmtValue(x) + " (slope)"));
        bool valid = true;
        for (const auto& y : runs.back().y) valid = valid && stats(y).n >= 2;
        if (valid) pts.emplace_back(x, &runs.back());
      }
      std::vector<std::pair<double, const Point*>> near{{av, centre}};
      double reach = h;  // out to the farther flank
      for (const double x : flanks) reach = std::max(reach, std::fabs(x - av));
      for (const auto& q : pts)
        if (q.first != av && std::fabs(q.first - av) <= 1.000001 * reach) near.push_back(q);
      if (centre && near.size() >= 3) {
        LocalModel lf;
        lf.anchor = Eigen::VectorXd::Constant(1, av);
        fillResiduals(lf, ev, *centre);
        fillSensitivityRegression(lf, 0, near, true);
        if (lf.G.col(0).norm() > 0) {
          lm = lf;
          double next = lm.solve(lo, hi)[0];
          Interval iv = profileInterval(lm, next, s.c->lo, s.c->hi, opt.level);
          // The new slope moved the estimate by more than a quarter of the
          // interval's half-width: run it there once more (re-anchored, the
          // same slope), so that the reported value is where a run was.
          if (std::fabs(next - av) > 0.25 * 0.5 * (iv.high - iv.low)) {
            runs.push_back(ev.evaluate(withValues(base, {s.p}, Eigen::VectorXd::Constant(1, next)),
                                       s.c->name + "=" + fmtValue(next)));
            bool valid = true;
            for (const auto& y : runs.back().y) valid = valid && stats(y).n >= 2;
            if (valid) {
              lm.anchor = Eigen::VectorXd::Constant(1, next);
              fillResiduals(lm, ev, runs.back());
              f.verified_at = {next};
              f.after = ev.misfit(runs.back());
              judge(f, 1, opt.alpha);
              next = lm.solve(lo, hi)[0];
              iv = profileInterval(lm, next, s.c->lo, s.c->hi, opt.level);
            }
          }
          f.values = {next};
          f.low = {iv.low};
          f.high = {iv.high};
          f.low_bounded = {iv.low_bounded};
          f.high_bounded = {iv.high_bounded};
        }
      }
    }
    final_models[i] = lm;
    f.score = f.after->chi2 + std::log(J);
    judge(f, 1, opt.alpha);
    d.candidates.push_back(f);
  }

  // Two-parameter combinations of the three best screened singles, solved
  // jointly with the screening slopes. Every pair whose prediction beats the
  // best single by more than the tie margin is run, best predicted first,
  // not only the best-predicted one: a linear prediction from single steps
  // cannot rank pairs whose members' responses curve (docs/diagnosis.md,
  // "The method on a known response"). (The singles' verified slopes in
  // place of the screening ones named the pair less often there: 79 against
  // 86 of 100.)
  std::vector<std::pair<std::vector<std::string>, LocalModel>> pair_models;  // names, final local model
  if (opt.combinations && J >= 3 && screened.size() >= 2) {
    double best_single = kInf;
    for (const auto& f : d.candidates)
      if (f.after) best_single = std::min(best_single, f.score);
    for (const auto& s : screened) best_single = std::min(best_single, s.chi2_lin + std::log(J));
    struct Pair {
      size_t a, b;
      LocalModel lm;
      Eigen::VectorXd est;
      double chi2;
    };
    std::vector<Pair> pairs;
    const size_t top = std::min<size_t>(3, screened.size());
    for (size_t a = 0; a < top; ++a)
      for (size_t b = a + 1; b < top; ++b) {
        LocalModel lm;
        lm.anchor.resize(2);
        lm.anchor << screened[a].p0, screened[b].p0;
        fillResiduals(lm, ev, p0);
        lm.G.resize(static_cast<Eigen::Index>(J), 2);
        lm.Gse.resize(static_cast<Eigen::Index>(J), 2);
        lm.G.col(0) = screened[a].lm.G.col(0);
        lm.G.col(1) = screened[b].lm.G.col(0);
        lm.Gse.col(0) = screened[a].lm.Gse.col(0);
        lm.Gse.col(1) = screened[b].lm.Gse.col(0);
        Eigen::VectorXd lo(2), hi(2);
        lo << screened[a].c->lo, screened[b].c->lo;
        hi << screened[a].c->hi, screened[b].c->hi;
        const Eigen::VectorXd est = lm.solve(lo, hi);
        const double c2 = lm.chi2(est);
        if (c2 + 2 * std::log(J) < best_single - opt.tie) pairs.push_back(Pair{a, b, lm, est, c2});
      }
    std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.chi2 < y.chi2; });
    for (const Pair& P : pairs) {
      const auto& A = screened[P.a];
      const auto& B = screened[P.b];
      const std::vector<Parameter> ps{A.p, B.p};
      const std::vector<std::string> names{A.c->name, B.c->name};
      Eigen::VectorXd lo(2), hi(2);
      lo << A.c->lo, B.c->lo;
      hi << A.c->hi, B.c->hi;
      Eigen::VectorXd at = P.est;
      CandidateFit f;
      f.names = names;
      f.parameters = {A.c->parameter, B.c->parameter};
      f.chi2_linear = P.chi2;
      Point cur;
      LocalModel lm = P.lm;
      for (int iter = 0; iter < kMaxVerifyRuns; ++iter) {
        cur = ev.evaluate(withValues(base, ps, at), pointLabel(names, at));
        bool valid = true;
        for (const auto& y : cur.y) valid = valid && stats(y).n >= 2;
        if (!valid) {  // no value there: the combination is not verified
          f.verified_at = {at[0], at[1]};
          f.after = ev.misfit(cur);
          f.note = "the runs at the fitted values gave no value";
          f.values = {at[0], at[1]};
          f.low = f.high = {kNaN, kNaN};
          f.low_bounded = f.high_bounded = {false, false};
          break;
        }
        // Re-anchor at the run point, keeping the slopes (a Newton step, no Broyden update).
        lm.anchor = at;
        fillResiduals(lm, ev, cur);
        f.verified_at = {at[0], at[1]};
        f.after = ev.misfit(cur);
        const Eigen::VectorXd next = lm.solve(lo, hi);
        const Eigen::MatrixXd C = (lm.G.transpose() * lm.weight() * lm.G).completeOrthogonalDecomposition().pseudoInverse();
        const double c2 = lm.chi2(next);
        const double birge = lm.informative() > 2 ? std::max(1.0, c2 / (lm.informative() - 2)) : 1.0;
        const double t = tQuantile(0.5 * (1.0 + opt.level), lm.minDof());
        f.values = {next[0], next[1]};
        f.low.clear();
        f.high.clear();
        f.low_bounded.clear();
        f.high_bounded.clear();
        bool moved = false;
        for (int q = 0; q < 2; ++q) {
          const double half = t * std::sqrt(std::max(0.0, C(q, q)) * birge);
          f.low.push_back(std::max(lo[q], next[q] - half));
          f.high.push_back(std::min(hi[q], next[q] + half));
          f.low_bounded.push_back(next[q] - half > lo[q]);
          f.high_bounded.push_back(next[q] + half < hi[q]);
          moved = moved || std::fabs(next[q] - at[q]) > 0.25 * half;
        }
        judge(f, 2, opt.alpha);
        if ((!moved && (f.explains || iter >= 1)) || iter == kMaxVerifyRuns - 1 || (next - at).norm() == 0.0) break;
        at = next;
      }
      f.score = f.after->chi2 + 2 * std::log(J);
      judge(f, 2, opt.alpha);
      d.candidates.push_back(f);
      pair_models.emplace_back(names, lm);
    }
  }

  // Ranking: verified candidates by score, then the screened-only ones.
  std::stable_sort(d.candidates.begin(), d.candidates.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.after.has_value() != b.after.has_value()) return a.after.has_value();
    return a.score < b.score;
  });
  std::optional<size_t> best;
  for (size_t i = 0; i < d.candidates.size(); ++i)
    if (d.candidates[i].after && d.candidates[i].explains) {
      best = i;
      break;
    }
  d.best = best;
  if (!best) {
    d.verdict = "unexplained";
    finish();
    return d;
  }
  // Ties: other explaining candidates within `tie` that do not nest the best one.
  const auto& B = d.candidates[*best];
  // a and b nest when one's parameters are a subset of the other's (a single
  // inside a pair that holds it); two pairs that share one member do not:
  // they are rival explanations.
  auto subset = [](const CandidateFit& x, const CandidateFit& y) {
    for (const auto& n : x.names)
      if (std::find(y.names.begin(), y.names.end(), n) == y.names.end()) return false;
    return true;
  };
  auto nests = [&](const CandidateFit& a, const CandidateFit& b) { return subset(a, b) || subset(b, a); };
  for (size_t i = 0; i < d.candidates.size(); ++i) {
    const auto& c = d.candidates[i];
    if (i == *best || !c.after || !c.explains || nests(c, B)) continue;
    if (c.score - B.score < opt.tie) d.tied.push_back(i);
  }
  if (!d.tied.empty()) {
    d.verdict = "ambiguous";
    // The lab observable that best separates the best candidate from its first tie.
    // Both were run with the same seeds: compare their verified points.
    auto pointOf = [&](const CandidateFit& c) -> Point {
      if (c.discrete) {
        for (auto& [ch, pt] : discrete_points[c.names[0]])
          if (ch == c.choice) return pt;
      }
      Model m = base;
      for (size_t q = 0; q < c.parameters.size(); ++q) apply(m, parseParameter(c.parameters[q]), c.verified_at[q]);
      return ev.evaluate(m, c.label() + " (read back)");  // reused from the runs made
    };
    const Point pa = pointOf(B), pb = pointOf(d.candidates[d.tied.front()]);
    Recommendation rec;
    rec.between = B.label() + " / " + d.candidates[d.tied.front()].label();
    rec.separation = -1;
    for (size_t e = 0; e < data.experiments.size(); ++e)
      for (const auto& name : labObservables(data.experiments[e].type)) {
        bool measured = false;
        for (const auto& o : data.experiments[e].measured) measured = measured || o.name == name;
        if (measured) continue;
        const Stats a = stats(pa.lab[e].at(name)), b = stats(pb.lab[e].at(name));
        if (a.n < 2 || b.n < 2) continue;
        const double se = std::sqrt(a.sd * a.sd / a.n + b.sd * b.sd / b.n);
        const double sep = se > 0 ? std::fabs(a.mean - b.mean) / se : 0.0;
        if (sep > rec.separation) {
          rec.separation = sep;
          rec.experiment = data.experiments[e].name;
          rec.observable = name;
        }
      }
    if (rec.separation >= 0) d.recommendation = rec;
    finish();
    return d;
  }

  // The cause, the extended model and the gain.
  d.verdict = "explained";
  d.cause = best;
  const CandidateFit& C = d.candidates[*best];
  Model ext = base;
  if (C.discrete) {
    apply(ext, parseParameter(C.parameters[0]), C.choice);
  } else {
    for (size_t q = 0; q < C.parameters.size(); ++q) apply(ext, parseParameter(C.parameters[q]), C.values[q]);
  }
  d.extended = ext;
  // Verified where the reported value lies: within a quarter of the
  // interval's half-width of the point run (a discrete choice: always).
  d.gain.verified_by_rerun = true;
  if (!C.discrete)
    for (size_t q = 0; q < C.values.size(); ++q) {
      const double half = 0.5 * (C.high[q] - C.low[q]);
      if (!(std::fabs(C.values[q] - C.verified_at[q]) <= 0.25 * half)) d.gain.verified_by_rerun = false;
    }
  d.gain.misfit_after = C.after->meanZ2();
  // Held out: each observable predicted from a fit to the others.
  double hb = 0, ha = 0;
  int hn = 0;
  const auto Jn = ev.obs().size();
  if (C.discrete) {
    const auto& pts = discrete_points[C.names[0]];
    std::vector<Misfit> mfs;
    for (const auto& [ch, pt] : pts) mfs.push_back(ev.misfit(pt));
    for (size_t j = 0; j < Jn && Jn >= 2; ++j) {
      // The choice (base included) that fits the others best.
      double best_c2 = 0;
      for (size_t i = 0; i < Jn; ++i)
        if (i != j) best_c2 += d.before.rows[i].z * d.before.rows[i].z;
      double zj = d.before.rows[j].z;
      for (const auto& mf : mfs) {
        double c2 = 0;
        for (size_t i = 0; i < Jn; ++i)
          if (i != j) c2 += mf.rows[i].z * mf.rows[i].z;
        if (c2 < best_c2) {
          best_c2 = c2;
          zj = mf.rows[j].z;
        }
      }
      hb += d.before.rows[j].z * d.before.rows[j].z;
      ha += zj * zj;
      ++hn;
    }
  } else {
    const LocalModel* lmp = nullptr;
    if (C.names.size() == 1) {
      for (size_t i = 0; i < screened.size(); ++i)
        if (screened[i].c->name == C.names[0]) lmp = &final_models[i];
    } else {
      for (const auto& [names, lm] : pair_models)
        if (names == C.names) lmp = &lm;
    }
    const auto k = static_cast<Eigen::Index>(C.names.size());
    for (size_t j = 0; lmp && j < Jn; ++j) {
      const LocalModel& lm = *lmp;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(k, k);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(k);
      int informative = 0;
      for (size_t i = 0; i < Jn; ++i) {
        if (i == j) continue;
        const auto ii = static_cast<Eigen::Index>(i);
        const Eigen::VectorXd g = lm.G.row(ii).transpose();
        if (g.norm() > 0) ++informative;
        A += g * g.transpose() / lm.V[ii];
        b += g * lm.r[ii] / lm.V[ii];
      }
      if (informative < k) continue;  // the others do not determine the parameters
      const Eigen::MatrixXd Ai = A.completeOrthogonalDecomposition().pseudoInverse();
      const Eigen::VectorXd dp = Ai * b;
      const auto jj = static_cast<Eigen::Index>(j);
      const Eigen::VectorXd g = lm.G.row(jj).transpose();
      const double e = lm.r[jj] - g.dot(dp);
      const double v = lm.V[jj] + g.dot(Ai * g);
      hb += d.before.rows[j].z * d.before.rows[j].z;
      ha += e * e / v;
      ++hn;
    }
  }
  d.gain.held_out_count = hn;
  d.gain.held_out_before = hn ? hb / hn : kNaN;
  d.gain.held_out_after = hn ? ha / hn : kNaN;
  finish();
  return d;
}

// ---------------------------------------------------------------- reports

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json misfitJson(const Misfit& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : m.rows)
    rows.push_back({{"experiment", r.experiment},
                    {"observable", r.observable},
                    {"measured_mean", num(r.measured_mean)},
                    {"measured_sd", num(r.measured_sd)},
                    {"measured_n", r.measured_n},
                    {"simulated_mean", num(r.sim_mean)},
                    {"simulated_sd", num(r.sim_sd)},
                    {"simulated_n", r.sim_n},
                    {"z", num(r.z)},
                    {"dof", num(r.dof)},
                    {"p", num(r.p)},
                    {"missed", r.missed}});
  return rows;
}

nlohmann::json fitJson(const CandidateFit& f) {
  nlohmann::json j;
  j["name"] = f.label();
  j["parameter"] = f.parameters.size() == 1 ? nlohmann::json(f.parameters[0]) : nlohmann::json(f.parameters);
  if (f.discrete) {
    j["value"] = f.choice;
    j["interval"] = nullptr;
  } else {
    auto v = nlohmann::json::array(), iv = nlohmann::json::array();
    for (size_t q = 0; q < f.values.size(); ++q) {
      v.push_back(num(f.values[q]));
      iv.push_back({f.low_bounded[q] ? num(f.low[q]) : nlohmann::json(nullptr),
                    f.high_bounded[q] ? num(f.high[q]) : nlohmann::json(nullptr)});
    }
    j["value"] = f.values.size() == 1 ? v[0] : v;
    j["interval"] = f.values.size() == 1 ? iv[0] : iv;
    auto range = nlohmann::json::array();
    for (size_t q = 0; q < f.values.size(); ++q) range.push_back({num(f.low[q]), num(f.high[q])});
    j["interval_in_range"] = f.values.size() == 1 ? range[0] : range;
    j["verified_at"] = f.verified_at;
  }
  j["chi2_linear"] = num(f.chi2_linear);
  j["score"] = num(f.score);
  j["verified"] = f.after.has_value();
  j["explains"] = f.explains;
  if (f.after) {
    j["chi2_after"] = num(f.after->chi2);
    j["missed_after"] = f.after->missed;
    j["fit_p"] = num(f.fit_p);
  }
  if (!f.note.empty()) j["note"] = f.note;
  return j;
}

}  // namespace

nlohmann::json diagnosisJson(const MeasuredData& data, const DiagnoseOptions& opt, const Diagnosis& d) {
  nlohmann::json j;
  j["measured_file"] = data.file.string();
  j["params"] = data.params.string();
  j["verdict"] = d.verdict;
  j["replicates"] = opt.replicates;
  j["first_seed"] = opt.first_seed;
  j["alpha"] = opt.alpha;
  j["level"] = opt.level;
  j["regressed_slope"] = opt.regressed_slope;
  j["independent_observables"] = opt.independent_observables;
  j["misfit"] = misfitJson(d.before);
  j["chi2_before"] = num(d.before.chi2);
  j["candidates"] = nlohmann::json::array();
  for (const auto& c : d.candidates) j["candidates"].push_back(fitJson(c));
  j["cause"] = d.cause ? fitJson(d.candidates[*d.cause]) : nlohmann::json(nullptr);
  if (d.cause) j["misfit_after"] = misfitJson(*d.candidates[*d.cause].after);
  j["best"] = d.best ? nlohmann::json(d.candidates[*d.best].label()) : nlohmann::json(nullptr);
  j["fit_p_before"] = num(d.before_fit_p);
  j["observable_correlation"] = d.correlation;  // rows and columns in the order of "before"
  j["tied"] = nlohmann::json::array();
  for (size_t i : d.tied) j["tied"].push_back(d.candidates[i].label());
  if (d.recommendation)
    j["recommendation"] = {{"experiment", d.recommendation->experiment},
                           {"observable", d.recommendation->observable},
                           {"between", d.recommendation->between},
                           {"separation", d.recommendation->separation}};
  else
    j["recommendation"] = nullptr;
  j["gain"] = {{"misfit_before", num(d.gain.misfit_before)},
               {"misfit_after", num(d.gain.misfit_after)},
               {"held_out_before", num(d.gain.held_out_before)},
               {"held_out_after", num(d.gain.held_out_after)},
               {"held_out_count", d.gain.held_out_count},
               {"verified_by_rerun", d.gain.verified_by_rerun}};
  j["skipped"] = d.skipped;
  j["runs"] = {{"made", d.runs_made}, {"reused", d.runs_reused}, {"reused_other_build", d.runs_reused_other_build}};
  j["wall_time_s"] = d.wall_time_s;
  return j;
}

std::string diagnosisText(const Diagnosis& d) {
  std::ostringstream os;
  os << "observable                              measured (n)            simulated (R)           z      p\n";
  for (const auto& r : d.before.rows)
    os << fmt::format("{:<38}  {:8.3f} +- {:<6.3f} ({})   {:8.3f} +- {:<6.3f} ({})   {:6.2f} {:7.1e}{}\n",
                      r.experiment + ": " + r.observable, r.measured_mean, r.measured_sd, r.measured_n, r.sim_mean,
                      r.sim_sd, r.sim_n, r.z, r.p, r.missed ? "  MISSED" : "");
  // The correlations the chi-squares use (observables of one experiment).
  std::string corr;
  for (size_t a = 0; a < d.correlation.size(); ++a)
    for (size_t b = a + 1; b < d.correlation[a].size(); ++b)
      if (d.correlation[a][b] != 0.0 && a < d.before.rows.size() && b < d.before.rows.size())
        corr += fmt::format("{}r({}, {}) = {:.2f}", corr.empty() ? "" : ", ", d.before.rows[a].observable,
                            d.before.rows[b].observable, d.correlation[a][b]);
  if (!corr.empty()) os << "correlation within a test (base runs and lab): " << corr << "\n";
  if (!d.candidates.empty()) {
    os << "\ncandidate                               value        interval                  score   explains\n";
    for (const auto& c : d.candidates) {
      std::string v, iv;
      if (c.discrete) {
        v = c.choice;
      } else {
        for (size_t q = 0; q < c.values.size(); ++q) {
          if (q) {
            v.append(", ");
            iv.append(", ");
          }
          v.append(fmtValue(c.values[q]));
          if (std::isnan(c.low[q]))
            iv.append("none fits");
          else
            iv.append(fmt::format("[{}{}, {}{}]", c.low_bounded[q] ? "" : "<=", fmtValue(c.low[q]),
                                  c.high_bounded[q] ? "" : ">=", fmtValue(c.high[q])));
        }
      }
      os << fmt::format("{:<38}  {:<12} {:<25} {:7.2f}  {}{}\n", c.label(), v, iv, c.score,
                        c.after ? (c.explains ? "yes" : "no") : "-", c.note.empty() ? "" : "  (" + c.note + ")");
    }
  }
  for (const auto& s : d.skipped) os << "skipped: " << s << "\n";
  os << "\nverdict: " << d.verdict;
  if (d.cause) {
    const auto& c = d.candidates[*d.cause];
    os << ": " << c.label();
    if (c.discrete) os << " = " << c.choice;
    else
      for (size_t q = 0; q < c.values.size(); ++q) os << (q ? ", " : " = ") << fmtValue(c.values[q]);
    os << fmt::format("\ngain: mean z^2 {:.2f} -> {:.2f} (run at the fitted value); held out ({} observables) "
                      "{:.2f} -> {:.2f}",
                      d.gain.misfit_before, d.gain.misfit_after, d.gain.held_out_count, d.gain.held_out_before,
                      d.gain.held_out_after);
  }
  if (!d.tied.empty()) {
    os << ": ";
    os << d.candidates[*d.best].label();
    for (size_t i : d.tied) os << " or " << d.candidates[i].label();
    os << " explain the data equally";
    if (d.recommendation)
      os << fmt::format("; measure {} in '{}' to separate them (predicted difference {:.1f} standard errors)",
                        d.recommendation->observable, d.recommendation->experiment, d.recommendation->separation);
  }
  os << fmt::format("\nruns: {} made, {} reused; {:.0f} s\n", d.runs_made, d.runs_reused, d.wall_time_s);
  if (d.runs_reused_other_build > 0)
    os << fmt::format("warning: {} reused records were made by another build of seeddem (same run key); use a new "
                      "--runs-dir if the physics changed\n",
                      d.runs_reused_other_build);
  return os.str();
}

// ---------------------------------------------------------------- synthesize

std::string synthesize(const MeasuredData& tmpl, const SynthesizeOptions& opt) {
  if (opt.replicates < 2)
    throw InputError("synthesize: --replicates must be >= 2 (a measured file gives the scatter of its values)");
  Model m = loadModel(tmpl.params);
  for (const auto& [name, v] : opt.effects) applyEffect(m, name, v);
  Runner runner(tmpl, opt.runs);
  // The synthetic lab repeats a test that gave no value (a pile too flat to
  // measure), as a lab would: up to 3 R attempts per experiment, seeds in order.
  const int R = opt.replicates, attempts = 3 * opt.replicates;
  std::vector<std::vector<std::vector<double>>> values(tmpl.experiments.size());
  for (size_t e = 0; e < tmpl.experiments.size(); ++e) {
    const auto& ex = tmpl.experiments[e];
    values[e].resize(ex.measured.size());
    int got = 0, next = 0;
    std::string last_why;
    while (got < R && next < attempts) {
      std::vector<RunRequest> req;
      for (int k = 0; k < R - got && next < attempts; ++k, ++next)
        req.push_back({e, &m, 1000000000ull + 1000ull * opt.seed + static_cast<std::uint64_t>(next), "synthetic lab"});
      const auto out = runner.run(req);
      for (size_t k = 0; k < out.size(); ++k) {
        std::vector<double> v;
        for (const auto& o : ex.measured) {
          std::string why;
          if (auto x = observableValue(ex, m, out[k].record, o.name, why)) v.push_back(*x);
          else last_why = fmt::format("seed {}: no {}: {}", req[k].seed, o.name, why);
        }
        if (v.size() != ex.measured.size()) continue;  // repeated with the next seed
        for (size_t o = 0; o < v.size(); ++o) values[e][o].push_back(v[o]);
        ++got;
      }
    }
    if (got < R)
      throw InputError(fmt::format("synthesize: {}: only {} of {} tests gave every observable in {} attempts ({})",
                                   ex.name, got, R, attempts, last_why));
  }
  // The parameter file as the template names it (relative to the data directory where it lies there).
  std::string params = std::filesystem::absolute(tmpl.params).lexically_normal().string();
  if (const auto data = findDataDir()) {
    const std::string src = data->lexically_normal().string() + "/";
    if (params.rfind(src, 0) == 0) params = params.substr(src.size());
  }
  return measuredText(tmpl, values, params);
}

}  // namespace seeddem::metering::diagnosis

// ---------------------------------------------------------------- figure

namespace seeddem::metering::diagnosis {

std::vector<std::filesystem::path> writeDiagnosisSvg(const std::filesystem::path& file, const Diagnosis& d) {
  std::vector<std::filesystem::path> out;
  // Standardized misfit per observable, before and after (the cause's verified run).
  SvgChart z;
  z.title = "misfit per observable: z = (measured - simulated) / combined se; verdict " + d.verdict;
  z.x_label = "observable (1 = " + (d.before.rows.empty() ? std::string("-") : d.before.rows[0].observable) +
              "; order of the report)";
  z.y_label = "z";
  SvgSeries before{SvgSeries::Style::Markers, "model as given", "#d62728", {}, {}, {}, 4.0, false};
  for (size_t j = 0; j < d.before.rows.size(); ++j) {
    before.x.push_back(static_cast<double>(j + 1));
    before.y.push_back(std::clamp(d.before.rows[j].z, -50.0, 50.0));
  }
  z.series.push_back(before);
  if (d.cause) {
    SvgSeries after{SvgSeries::Style::Markers, "extended: " + d.candidates[*d.cause].label(), "#2ca02c", {}, {}, {},
                    4.0, false};
    const auto& rows = d.candidates[*d.cause].after->rows;
    for (size_t j = 0; j < rows.size(); ++j) {
      after.x.push_back(static_cast<double>(j + 1) + 0.1);
      after.y.push_back(std::clamp(rows[j].z, -50.0, 50.0));
    }
    z.series.push_back(after);
  }
  z.bands.push_back({true, -2.0, 2.0, 0.0, true, "#dddddd", "|z| < 2"});
  z.x_min = 0.5;
  z.x_max = static_cast<double>(d.before.rows.size()) + 0.5;
  writeSvg(file, z);
  out.push_back(file);
  // Candidate scores (chi2 + k ln J), best first; the base's chi2 as a line.
  if (!d.candidates.empty()) {
    SvgChart s;
    s.title = "candidate scores (chi2 of the verified run + k ln J; lower is better)";
    s.x_label = "candidate rank (names in the report)";
    s.y_label = "score";
    SvgSeries verified{SvgSeries::Style::Markers, "verified by a run", "#1f77b4", {}, {}, {}, 4.0, false};
    SvgSeries screened{SvgSeries::Style::Markers, "screening prediction only", "#999999", {}, {}, {}, 3.0, false};
    for (size_t i = 0; i < d.candidates.size(); ++i) {
      auto& ser = d.candidates[i].after ? verified : screened;
      ser.x.push_back(static_cast<double>(i + 1));
      ser.y.push_back(std::min(d.candidates[i].score, 1e3));
    }
    s.series = {verified, screened};
    s.bands.push_back({true, d.before.chi2, d.before.chi2, d.before.chi2, true, "#d62728", "model as given (chi2)"});
    auto f2 = file;
    f2.replace_filename(file.stem().string() + "_scores" + file.extension().string());
    writeSvg(f2, s);
    out.push_back(f2);
  }
  return out;
}

}  // namespace seeddem::metering::diagnosis
