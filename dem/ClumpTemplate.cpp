// Mass properties of a union of spheres, and clump templates in their
// principal frame.
//
// Integration method (docs/seeds.md, "Mass properties"):
//   The union is cut by planes x_s = const perpendicular to a slicing axis s.
//   Each plane cuts the spheres in disks; the area and the first and second
//   area moments of the UNION of those disks are computed exactly with
//   Green's theorem over the exposed boundary arcs (each circle minus the
//   arcs inside other disks). What is left is a 1-D integral over x_s of a
//   function that is smooth between "breakpoints": the ends of each sphere
//   and the planes tangent to the intersection circle of each overlapping
//   sphere pair ("pair events": two slice disks start or stop intersecting;
//   the integrand behaves like |x - x0|^{3/2} there). Each breakpoint
//   interval is mapped to t in [0, 1] with x - x0 ~ t² at pair events, which
//   makes the integrand smooth, and integrated with 3-point Gauss–Legendre
//   panels. Error estimate (Richardson): every panel is evaluated whole (h)
//   and as two halves (h/2); |Q(h/2) - Q(h)| estimates the error of Q(h), so
//   it bounds the error of the returned Q(h/2) with a margin. Panels are
//   bisected, largest estimate first (globally adaptive), until the summed
//   estimates meet the tolerance. The only non-smooth points left inside
//   intervals (three slice circles through one point, C^1) are handled by the
//   bisection. The slicing axis is the one with the least estimated work.
#include "dem/ClumpTemplate.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <sstream>

namespace seeddem::dem {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------
// Input checks

void validateSpheres(std::span<const SphereSpec> spheres) {
  if (spheres.empty()) throw InputError("clump: the sphere list is empty");
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const SphereSpec& s = spheres[i];
    if (!std::isfinite(s.radius) || !(s.radius > 0.0)) {
      std::ostringstream os;
      os << "clump: sphere " << i << " has radius " << s.radius
         << " m; a radius must be finite and > 0";
      throw InputError(os.str());
    }
    if (!s.center.allFinite()) {
      std::ostringstream os;
      os << "clump: sphere " << i << " has a non-finite centre (" << s.center.x() << ", "
         << s.center.y() << ", " << s.center.z() << ") m";
      throw InputError(os.str());
    }
  }
}

// ---------------------------------------------------------------------------
// 2-D union of disks: exact area moments by Green's theorem.
//
// For a region D with counter-clockwise boundary and coordinates (u, v):
//   A    = ∮ u dv           ∫u  = ∮ u²/2 dv      ∫v  = -∮ v²/2 du
//   ∫u²  = ∮ u³/3 dv        ∫v² = -∮ v³/3 du     ∫uv = ∮ u² v/2 dv
// On a circle u = a + R cos t, v = b + R sin t the integrands are
// polynomials in cos t and sin t with closed-form antiderivatives.

struct AreaMoments {
  double a = 0, u = 0, v = 0, uu = 0, vv = 0, uv = 0;  // [m^2], [m^3], [m^4]
};

struct Disk {
  double u, v, r;  // centre [m] and radius [m] in the slice plane
};

// Adds the boundary integrals of the counter-clockwise arc of `d` from the
// unit direction (c0, s0) to (c1, s1); dt in (0, 2π] is the arc angle.
void addArc(const Disk& d, double c0, double s0, double c1, double s1, double dt,
            AreaMoments& m) {
  const double a = d.u, b = d.v, R = d.r;
  const double sc0 = s0 * c0, sc1 = s1 * c1;
  // Definite integrals over the arc of cos^k sin^l.
  const double C1 = s1 - s0;
  const double S1 = c0 - c1;
  const double C2 = 0.5 * dt + 0.5 * (sc1 - sc0);
  const double S2 = 0.5 * dt - 0.5 * (sc1 - sc0);
  const double CS = 0.5 * (s1 * s1 - s0 * s0);
  const double C3 = (s1 - s1 * s1 * s1 / 3.0) - (s0 - s0 * s0 * s0 / 3.0);
  const double S3 = (c1 * c1 * c1 / 3.0 - c1) - (c0 * c0 * c0 / 3.0 - c0);
  const double C2S = -(c1 * c1 * c1 - c0 * c0 * c0) / 3.0;
  const double C3S = -(c1 * c1 * c1 * c1 - c0 * c0 * c0 * c0) / 4.0;
  // ∫cos^4 = 3t/8 + sin2t/4 + sin4t/32, ∫sin^4 = 3t/8 - sin2t/4 + sin4t/32,
  // with sin2t = 2sc and sin4t = 4sc(c² - s²).
  const double q1 = 0.5 * sc1, q0 = 0.5 * sc0;
  const double w1 = 0.125 * sc1 * (c1 * c1 - s1 * s1), w0 = 0.125 * sc0 * (c0 * c0 - s0 * s0);
  const double C4 = 0.375 * dt + (q1 - q0) + (w1 - w0);
  const double S4 = 0.375 * dt - (q1 - q0) + (w1 - w0);

  const double R2 = R * R, R3 = R2 * R;
  m.a += a * R * C1 + R2 * C2;
  m.u += 0.5 * R * (a * a * C1 + 2.0 * a * R * C2 + R2 * C3);
  m.v += 0.5 * R * (b * b * S1 + 2.0 * b * R * S2 + R2 * S3);
  m.uu += (R / 3.0) * (a * a * a * C1 + 3.0 * a * a * R * C2 + 3.0 * a * R2 * C3 + R3 * C4);
  m.vv += (R / 3.0) * (b * b * b * S1 + 3.0 * b * b * R * S2 + 3.0 * b * R2 * S3 + R3 * S4);
  m.uv += 0.5 * R *
          (a * a * b * C1 + a * a * R * CS + 2.0 * a * b * R * C2 + 2.0 * a * R2 * C2S +
           b * R2 * C3 + R3 * C3S);
}

void addFullDisk(const Disk& d, AreaMoments& m) {
  const double A = kPi * d.r * d.r;
  m.a += A;
  m.u += A * d.u;
  m.v += A * d.v;
  m.uu += A * (d.u * d.u + 0.25 * d.r * d.r);
  m.vv += A * (d.v * d.v + 0.25 * d.r * d.r);
  m.uv += A * d.u * d.v;
}

// Monotonic "diamond" pseudo-angle in [0, 4) of a direction (c, s); it orders
// directions like atan2 does, without trigonometry.
double pseudoAngle(double c, double s) {
  if (s >= 0.0) return c >= 0.0 ? s / (c + s) : 1.0 - c / (s - c);
  return c < 0.0 ? 2.0 - s / (-c - s) : 3.0 + c / (c - s);
}

// A covered interval of a circle: pseudo-angles [ps, pe] with ps <= pe, and
// the unit directions at both ends.
struct Cover {
  double ps, pe;
  double cs, ss, ce, se;
};

// Sphere data prepared for slicing: centre in slicing coordinates
// (x along the slicing axis, then u, v), radius, and the spheres it overlaps.
struct PreparedSphere {
  double x, u, v, r;
  std::vector<int> partners;
};

// Reusable buffers so that the per-slice work allocates nothing.
struct SliceWork {
  std::vector<int> active_of;  // sphere index -> slot in `disks`, or -1
  std::vector<int> active;     // slot -> sphere index
  std::vector<Disk> disks;     // slot -> disk
  std::vector<Cover> covers;   // of the circle being swept
};

// Area moments of the union of the disks cut from `spheres` by the plane at x.
AreaMoments sliceMoments(const std::vector<PreparedSphere>& spheres, double x, SliceWork& w) {
  AreaMoments m;
  w.active.clear();
  w.disks.clear();
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const PreparedSphere& s = spheres[i];
    const double dx = x - s.x;
    const double R2 = s.r * s.r - dx * dx;
    if (R2 > 0.0) {
      w.active_of[i] = static_cast<int>(w.disks.size());
      w.active.push_back(static_cast<int>(i));
      w.disks.push_back({s.u, s.v, std::sqrt(R2)});
    } else {
      w.active_of[i] = -1;
    }
  }

  for (std::size_t slot = 0; slot < w.disks.size(); ++slot) {
    const int i = w.active[slot];
    const Disk& di = w.disks[slot];
    bool contained = false;
    w.covers.clear();
    for (int j : spheres[static_cast<std::size_t>(i)].partners) {
      const int sj = w.active_of[static_cast<std::size_t>(j)];
      if (sj < 0) continue;
      const Disk& dj = w.disks[static_cast<std::size_t>(sj)];
      const double du = dj.u - di.u, dv = dj.v - di.v;
      const double d = std::sqrt(du * du + dv * dv);
      if (d >= di.r + dj.r) continue;  // disjoint or touching
      if (d == 0.0 && di.r == dj.r) {   // identical disks: the lower index stays
        if (j < i) {
          contained = true;
          break;
        }
        continue;
      }
      if (d + di.r <= dj.r) {  // i inside j
        contained = true;
        break;
      }
      if (d + dj.r <= di.r) continue;  // j inside i: no boundary cut
      // Arc of i inside j: centred on the direction e to j, half-angle alpha
      // with cos(alpha) = (d² + Ri² - Rj²) / (2 d Ri) (law of cosines).
      const double eu = du / d, ev = dv / d;
      const double ca = (d * d + di.r * di.r - dj.r * dj.r) / (2.0 * d * di.r);
      if (ca >= 1.0) continue;  // tangent to rounding, j outside or inside i: no arc
      if (ca <= -1.0) {         // tangent to rounding with i inside j
        contained = true;
        break;
      }
      const double sa = std::sqrt(1.0 - ca * ca);
      const double cs = eu * ca + ev * sa, ss = -eu * sa + ev * ca;  // e turned by -alpha
      const double ce = eu * ca - ev * sa, se = eu * sa + ev * ca;   // e turned by +alpha
      const double ps = pseudoAngle(cs, ss), pe = pseudoAngle(ce, se);
      if (pe >= ps) {
        w.covers.push_back({ps, pe, cs, ss, ce, se});
      } else {  // wraps through direction (1, 0)
        w.covers.push_back({ps, 4.0, cs, ss, 1.0, 0.0});
        w.covers.push_back({0.0, pe, 1.0, 0.0, ce, se});
      }
    }
    if (contained) continue;
    if (w.covers.empty()) {
      addFullDisk(di, m);
      continue;
    }
    std::sort(w.covers.begin(), w.covers.end(),
              [](const Cover& p, const Cover& q) { return p.ps < q.ps; });
    // Sweep counter-clockwise from direction (1, 0); every gap between covered
    // intervals is an exposed arc. A gap that starts at direction (1, 0) is
    // the continuation of the last gap and is joined to it (one arc, one atan2).
    auto exposed = [&](double c0, double s0, double c1, double s1, double pseudo_span) {
      double dt = std::atan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1);
      if (dt < 0.0) dt += 2.0 * kPi;
      if (dt == 0.0 && pseudo_span > 2.0) dt = 2.0 * kPi;
      if (dt > 0.0) addArc(di, c0, s0, c1, s1, dt, m);
    };
    double cur = 0.0, cc = 1.0, cs = 0.0;
    bool first_gap = false;  // a gap [0, first cover) waits for the last gap
    double fc = 1.0, fs = 0.0, fspan = 0.0;
    for (const Cover& c : w.covers) {
      if (c.ps > cur) {
        if (cur == 0.0) {
          first_gap = true;
          fc = c.cs;
          fs = c.ss;
          fspan = c.ps;
        } else {
          exposed(cc, cs, c.cs, c.ss, c.ps - cur);
        }
      }
      if (c.pe > cur) {
        cur = c.pe;
        cc = c.ce;
        cs = c.se;
      }
    }
    if (cur < 4.0) {
      if (first_gap) exposed(cc, cs, fc, fs, 4.0 - cur + fspan);
      else exposed(cc, cs, 1.0, 0.0, 4.0 - cur);
    } else if (first_gap) {
      exposed(1.0, 0.0, fc, fs, fspan);
    }
  }
  return m;
}

// ---------------------------------------------------------------------------
// 1-D integration over the slicing coordinate.

// Integrated quantities, in slicing coordinates (x, u, v), about the
// reference point: V, ∫x, ∫u, ∫v, ∫x², ∫u², ∫v², ∫xu, ∫xv, ∫uv  [m^3, m^4, m^5].
using Moments = std::array<double, 10>;
enum : int { kV = 0, kX, kU, kVv, kXX, kUU, kVV, kXU, kXV, kUV };

Moments& operator+=(Moments& a, const Moments& b) {
  for (std::size_t k = 0; k < a.size(); ++k) a[k] += b[k];
  return a;
}

// 3-point Gauss–Legendre on [-1, 1]: nodes 0, ±sqrt(3/5), weights 8/9, 5/9.
// Exact for polynomials of degree <= 5; one sphere's integrands (area,
// x area, x² area, ∫u² over the disk ~ R⁴) are of degree <= 4 in x, so a lone
// sphere, or a sphere part that is not cut by others, is integrated exactly.
constexpr std::array<double, 3> kGaussX{-0.77459666924148337704, 0.0, 0.77459666924148337704};
constexpr std::array<double, 3> kGaussW{0.55555555555555555556, 0.88888888888888888889,
                                        0.55555555555555555556};

// One breakpoint interval [a, b] and the map x(t), t in [0, 1], that
// removes the endpoint singularities. At a pair event the slice integrand
// behaves like |x - x0|^{3/2} on the side where the two disks intersect; with
// x - a ~ t² near a singular end the integrand f(x(t)) x'(t) ~ t^4 is smooth,
// so Gauss–Legendre converges fast and the h vs h/2 estimate is in its
// asymptotic range. Sphere ends are not singular from inside an interval
// (a disk appears isolated or inside another disk, with polynomial moments),
// so intervals between sphere ends keep the linear map and one sphere is
// integrated exactly.
//   neither end singular: x = a + L t
//   a singular:           x = a + L t²
//   b singular:           x = b - L (1 - t)²
//   both:                 x = a + L (3t² - 2t³)
struct Interval {
  double a, b;
  bool sing_a, sing_b;

  double x(double t) const {
    const double L = b - a;
    if (sing_a && sing_b) return a + L * t * t * (3.0 - 2.0 * t);
    if (sing_a) return a + L * t * t;
    if (sing_b) return b - L * (1.0 - t) * (1.0 - t);
    return a + L * t;
  }
  double dxdt(double t) const {
    const double L = b - a;
    if (sing_a && sing_b) return 6.0 * L * t * (1.0 - t);
    if (sing_a) return 2.0 * L * t;
    if (sing_b) return 2.0 * L * (1.0 - t);
    return L;
  }
};

struct Integrator {
  const std::vector<PreparedSphere>& spheres;
  SliceWork work;
  Moments tol{};        // absolute tolerance per component for the whole integral
  int max_depth = 30;   // a panel is never shorter than 2^-30 of its interval in t
  long evaluations = 0;
  long max_evaluations = 400000;  // hard cap (a few tenths of a second); the estimates say what was reached
  Moments result{};
  Moments error{};      // sum over panels of |fine - coarse| per component

  // Gauss–Legendre on the t-panel [t0, t1] of interval `iv`.
  Moments panel(const Interval& iv, double t0, double t1) {
    const double half = 0.5 * (t1 - t0), mid = 0.5 * (t0 + t1);
    Moments q{};
    for (std::size_t k = 0; k < kGaussX.size(); ++k) {
      const double t = mid + half * kGaussX[k];
      const double x = iv.x(t);
      const double w = half * kGaussW[k] * iv.dxdt(t);
      const AreaMoments s = sliceMoments(spheres, x, work);
      q[kV] += w * s.a;
      q[kX] += w * x * s.a;
      q[kU] += w * s.u;
      q[kVv] += w * s.v;
      q[kXX] += w * x * x * s.a;
      q[kUU] += w * s.uu;
      q[kVV] += w * s.vv;
      q[kXU] += w * x * s.u;
      q[kXV] += w * x * s.v;
      q[kUV] += w * s.uv;
    }
    evaluations += static_cast<long>(kGaussX.size());
    return q;
  }

  struct Panel {
    std::size_t iv;
    double t0, t1;
    int depth;
    Moments left, right;  // the two halves (h/2); their sum is the panel's value
    Moments diff;         // |left + right - one-panel value (h)|: the error estimate
    bool live;
  };

  Panel makePanel(const std::vector<Interval>& ivs, std::size_t iv, double t0, double t1, int depth,
                  const Moments& coarse) {
    Panel p{iv, t0, t1, depth, {}, {}, {}, true};
    const double tm = 0.5 * (t0 + t1);
    p.left = panel(ivs[iv], t0, tm);
    p.right = panel(ivs[iv], tm, t1);
    for (std::size_t k = 0; k < coarse.size(); ++k) p.diff[k] = std::abs(p.left[k] + p.right[k] - coarse[k]);
    return p;
  }

  double badness(const Moments& d) const {  // max_k d_k / tol_k
    double w = 0.0;
    for (std::size_t k = 0; k < d.size(); ++k) w = std::max(w, d[k] / tol[k]);
    return w;
  }

  // Globally adaptive bisection: every interval starts as one panel (h vs
  // h/2); while the summed estimate of some component exceeds its tolerance,
  // the panel with the largest estimate (relative to the tolerances) is
  // bisected.
  void run(const std::vector<Interval>& ivs, const std::vector<Moments>& coarse) {
    std::vector<Panel> panels;
    panels.reserve(2 * ivs.size());
    std::priority_queue<std::pair<double, std::size_t>> heap;
    Moments total_err{};
    auto add = [&](Panel p) {
      for (std::size_t k = 0; k < total_err.size(); ++k) total_err[k] += p.diff[k];
      heap.emplace(badness(p.diff), panels.size());
      panels.push_back(std::move(p));
    };
    for (std::size_t i = 0; i < ivs.size(); ++i) add(makePanel(ivs, i, 0.0, 1.0, 0, coarse[i]));
    auto converged = [&] {
      for (std::size_t k = 0; k < total_err.size(); ++k)
        if (total_err[k] > tol[k]) return false;
      return true;
    };
    while (!heap.empty() && !converged() && evaluations < max_evaluations) {
      const std::size_t top = heap.top().second;
      heap.pop();
      if (panels[top].depth >= max_depth) continue;  // stays live, as it is
      const Panel p = panels[top];
      panels[top].live = false;
      for (std::size_t k = 0; k < total_err.size(); ++k) total_err[k] -= p.diff[k];
      const double tm = 0.5 * (p.t0 + p.t1);
      add(makePanel(ivs, p.iv, p.t0, tm, p.depth + 1, p.left));
      add(makePanel(ivs, p.iv, tm, p.t1, p.depth + 1, p.right));
    }
    // Sums over the final panels (not the running totals, which drift).
    result = {};
    error = {};
    for (const Panel& p : panels) {
      if (!p.live) continue;
      result += p.left;
      result += p.right;
      error += p.diff;
    }
  }
};

// Breakpoints of the slice integrand along axis `k` of the (reference-
// relative) sphere centres `q`: sphere ends and the extents of the pairwise
// intersection circles (planes tangent to them: "pair events", where two
// slice disks start or stop intersecting). Returned as intervals covering
// the union's extent; breakpoints closer than 1e-10 of the length are one,
// singular if any of them is a pair event.
std::vector<Interval> breakpointIntervals(const std::vector<Vec3>& q, const std::vector<double>& r,
                                          const std::vector<std::pair<int, int>>& pairs, int k) {
  struct Point {
    double x;
    bool pair_event;
  };
  std::vector<Point> bp;
  bp.reserve(2 * q.size() + 2 * pairs.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < q.size(); ++i) {
    bp.push_back({q[i][k] - r[i], false});
    bp.push_back({q[i][k] + r[i], false});
    lo = std::min(lo, q[i][k] - r[i]);
    hi = std::max(hi, q[i][k] + r[i]);
  }
  for (const auto& [i, j] : pairs) {
    const Vec3 dvec = q[static_cast<std::size_t>(j)] - q[static_cast<std::size_t>(i)];
    const double d = dvec.norm();
    const double ri = r[static_cast<std::size_t>(i)], rj = r[static_cast<std::size_t>(j)];
    const double a = (d * d + ri * ri - rj * rj) / (2.0 * d);  // plane distance from centre i
    const double rho2 = ri * ri - a * a;                       // intersection circle radius²
    if (!(rho2 > 0.0)) continue;
    const Vec3 n = dvec / d;
    const double p = q[static_cast<std::size_t>(i)][k] + a * n[k];
    const double ext = std::sqrt(rho2) * std::sqrt(std::max(0.0, 1.0 - n[k] * n[k]));
    bp.push_back({std::clamp(p - ext, lo, hi), true});
    bp.push_back({std::clamp(p + ext, lo, hi), true});
  }
  std::sort(bp.begin(), bp.end(), [](const Point& a, const Point& b) { return a.x < b.x; });
  const double merge = 1e-10 * (hi - lo);
  std::vector<Point> pts;
  for (const Point& p : bp) {
    if (!pts.empty() && p.x - pts.back().x <= merge) {
      pts.back().pair_event = pts.back().pair_event || p.pair_event;
    } else {
      pts.push_back(p);
    }
  }
  pts.front().x = lo;
  pts.back().x = hi;
  std::vector<Interval> out;
  out.reserve(pts.size());
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    out.push_back({pts[i].x, pts[i + 1].x, pts[i].pair_event, pts[i + 1].pair_event});
  }
  return out;
}

Mat3 inertiaFromMoments(const Moments& M, int axis, Vec3& centroid_rel) {
  // Slicing coordinates (x, u, v) are the global axes (axis, axis+1, axis+2) mod 3.
  const int ix = axis, iu = (axis + 1) % 3, iv = (axis + 2) % 3;
  const double V = M[kV];
  Vec3 m1;
  m1[ix] = M[kX];
  m1[iu] = M[kU];
  m1[iv] = M[kVv];
  Mat3 S;  // ∫ r rᵀ dV about the reference point
  S(ix, ix) = M[kXX];
  S(iu, iu) = M[kUU];
  S(iv, iv) = M[kVV];
  S(ix, iu) = S(iu, ix) = M[kXU];
  S(ix, iv) = S(iv, ix) = M[kXV];
  S(iu, iv) = S(iv, iu) = M[kUV];
  centroid_rel = m1 / V;
  const Mat3 Sc = S - V * centroid_rel * centroid_rel.transpose();
  return Sc.trace() * Mat3::Identity() - Sc;  // I = ∫(|r|² Id - r rᵀ) dV
}

// Bound on max |δI_ij| from per-component absolute errors E (slicing order)
// and the centroid offset c from the reference point (see the derivation in
// docs/seeds.md): δS_c,ab <= E_ab + |c_b| E_a + |c_a| E_b + |c_a c_b| E_V.
double inertiaErrorBound(const Moments& E, int axis, const Vec3& c) {
  const int ix = axis, iu = (axis + 1) % 3, iv = (axis + 2) % 3;
  Vec3 e1;
  e1[ix] = E[kX];
  e1[iu] = E[kU];
  e1[iv] = E[kVv];
  Mat3 e2;
  e2(ix, ix) = E[kXX];
  e2(iu, iu) = E[kUU];
  e2(iv, iv) = E[kVV];
  e2(ix, iu) = e2(iu, ix) = E[kXU];
  e2(ix, iv) = e2(iv, ix) = E[kXV];
  e2(iu, iv) = e2(iv, iu) = E[kUV];
  Mat3 dS;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      dS(a, b) = e2(a, b) + std::abs(c[b]) * e1[a] + std::abs(c[a]) * e1[b] +
                 std::abs(c[a] * c[b]) * E[kV];
  double worst = 0.0;
  for (int a = 0; a < 3; ++a) {
    worst = std::max(worst, dS((a + 1) % 3, (a + 1) % 3) + dS((a + 2) % 3, (a + 2) % 3));
    for (int b = a + 1; b < 3; ++b) worst = std::max(worst, dS(a, b));
  }
  return worst;
}

}  // namespace

UnionMassProperties computeUnionMassProperties(std::span<const SphereSpec> spheres,
                                               double rel_tol) {
  validateSpheres(spheres);
  if (!std::isfinite(rel_tol) || !(rel_tol > 0.0)) {
    throw InputError("clump: rel_tol must be finite and > 0");
  }
  // Work relative to the volume-weighted mean of the centres (close to the
  // centroid) so that the parallel-axis shift loses little precision.
  Vec3 ref = Vec3::Zero();
  double vol_sum = 0.0;
  for (const SphereSpec& s : spheres) {
    const double v = s.radius * s.radius * s.radius;
    ref += v * s.center;
    vol_sum += v;
  }
  ref /= vol_sum;

  // Drop spheres that lie inside another one (for exact duplicates the
  // lower index is kept): they add nothing to the union.
  std::vector<Vec3> q;
  std::vector<double> r;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    bool inside = false;
    for (std::size_t j = 0; j < spheres.size() && !inside; ++j) {
      if (i == j) continue;
      const double d = (spheres[i].center - spheres[j].center).norm();
      const double ri = spheres[i].radius, rj = spheres[j].radius;
      if (d + ri < rj || (d + ri == rj && (ri != rj || j < i))) inside = true;
    }
    if (!inside) {
      q.push_back(spheres[i].center - ref);
      r.push_back(spheres[i].radius);
    }
  }
  const std::size_t n = q.size();

  std::vector<std::pair<int, int>> pairs;  // overlapping (i < j)
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if ((q[i] - q[j]).norm() < r[i] + r[j]) pairs.emplace_back(int(i), int(j));

  // Slicing axis: the one with the smallest estimated work, i.e. the sum
  // over breakpoint intervals of the slice cost (1 + active disks + their
  // overlapping partners) at the interval midpoint; ties go to z, x, y.
  std::vector<int> partner_count(n, 0);
  for (const auto& [i, j] : pairs) {
    ++partner_count[static_cast<std::size_t>(i)];
    ++partner_count[static_cast<std::size_t>(j)];
  }
  auto work = [&](const std::vector<Interval>& ivs, int k) {
    double cost = 0.0;
    for (const Interval& iv : ivs) {
      const double x = 0.5 * (iv.a + iv.b);
      cost += 1.0;
      for (std::size_t i = 0; i < n; ++i)
        if (std::abs(x - q[i][k]) < r[i]) cost += 1.0 + partner_count[i];
    }
    return cost;
  };
  int axis = 2;
  std::vector<Interval> intervals = breakpointIntervals(q, r, pairs, 2);
  double best_work = work(intervals, 2);
  for (int k : {0, 1}) {
    std::vector<Interval> ivs = breakpointIntervals(q, r, pairs, k);
    const double w = work(ivs, k);
    if (w < best_work) {
      best_work = w;
      intervals = std::move(ivs);
      axis = k;
    }
  }
  const int iu = (axis + 1) % 3, iv = (axis + 2) % 3;
  std::vector<PreparedSphere> prepared(n);
  for (std::size_t i = 0; i < n; ++i) prepared[i] = {q[i][axis], q[i][iu], q[i][iv], r[i], {}};
  for (const auto& [i, j] : pairs) {
    prepared[static_cast<std::size_t>(i)].partners.push_back(j);
    prepared[static_cast<std::size_t>(j)].partners.push_back(i);
  }

  Integrator integ{prepared, {}, {}};
  integ.work.active_of.assign(n, -1);
  integ.work.active.reserve(n);
  integ.work.disks.reserve(n);
  integ.work.covers.reserve(4 * n);

  // Pass 1: one panel per breakpoint interval (the "h" level). It is already
  // accurate to ~1e-4 and sets the scales of the tolerances.
  std::vector<Moments> coarse(intervals.size());
  Moments total{};
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    coarse[i] = integ.panel(intervals[i], 0.0, 1.0);
    total += coarse[i];
  }
  Vec3 c0;
  const Mat3 I0 = inertiaFromMoments(total, axis, c0);
  const double V0 = total[kV];
  const double I0max = I0.cwiseAbs().maxCoeff();
  const double r_eq = std::cbrt(3.0 * V0 / (4.0 * kPi));
  // Tolerance split (sum of panel estimates stays below rel_tol x scale):
  //  volume 0.5 rel_tol V; first moments 0.5 rel_tol V r_eq (centroid to
  //  ~rel_tol r_eq); second moments 0.25 rel_tol max|I| (a diagonal entry of
  //  I sums two of them).
  integ.tol[kV] = 0.5 * rel_tol * V0;
  for (int k : {kX, kU, kVv}) integ.tol[static_cast<std::size_t>(k)] = 0.5 * rel_tol * V0 * r_eq;
  for (int k : {kXX, kUU, kVV, kXU, kXV, kUV}) integ.tol[static_cast<std::size_t>(k)] = 0.25 * rel_tol * I0max;

  const double tiny = std::numeric_limits<double>::min();
  for (double& t : integ.tol) t = std::max(t, tiny);

  // Pass 2: h versus h/2 on every interval, bisecting where needed.
  integ.run(intervals, coarse);

  UnionMassProperties out;
  Vec3 c_rel;
  out.inertia = inertiaFromMoments(integ.result, axis, c_rel);
  out.volume = integ.result[kV];
  out.centroid = ref + c_rel;
  out.volume_error = integ.error[kV];
  out.inertia_error = inertiaErrorBound(integ.error, axis, c_rel);
  return out;
}

// ---------------------------------------------------------------------------
// Principal frame

namespace {

// Sign convention for an eigenvector: the first component with |v_k| >= 0.5
// is made positive (every unit vector has one, since max |v_k| >= 1/sqrt 3).
// The threshold 0.5 keeps the rule away from the 45° ties of symmetric bodies.
Vec3 fixSign(Vec3 v) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(v[k]) >= 0.5) return v[k] < 0.0 ? Vec3(-v) : v;
  }
  return v;
}

// Canonical unit vector in the plane orthogonal to `normal`: the projection of
// the input axis with the largest projection (ties within 1e-9 go to the lower
// axis index).
Vec3 canonicalInPlane(const Vec3& normal) {
  int best = 0;
  double best_len = -1.0;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k);
    const double len = (e - normal * normal.dot(e)).norm();
    if (len > best_len + 1e-9) {
      best_len = len;
      best = k;
    }
  }
  const Vec3 e = Vec3::Unit(best);
  return (e - normal * normal.dot(e)).normalized();
}

}  // namespace

ClumpTemplate ClumpTemplate::fromSpheres(std::string name, std::vector<SphereSpec> spheres,
                                         double rel_tol) {
  validateSpheres(spheres);
  ClumpTemplate t;
  t.name = std::move(name);
  if (spheres.size() == 1) {
    // Closed forms: V = 4/3 π r³, I = 2/5 r² V (per unit density) about any axis.
    const double rad = spheres[0].radius;
    t.volume = 4.0 / 3.0 * kPi * rad * rad * rad;
    t.unit_inertia = Vec3::Constant(0.4 * rad * rad * t.volume);
    t.input_centroid = spheres[0].center;
    t.input_rotation = Quat::Identity();
    t.spheres = {SphereSpec{Vec3::Zero(), rad}};
    t.bounding_radius = rad;
    t.volume_error = 0.0;
    t.inertia_error = 0.0;
    return t;
  }

  const UnionMassProperties mp = computeUnionMassProperties(spheres, rel_tol);
  const Mat3 I = 0.5 * (mp.inertia + mp.inertia.transpose());
  Eigen::SelfAdjointEigenSolver<Mat3> es(I);
  if (es.info() != Eigen::Success) throw InputError("clump '" + t.name + "': inertia diagonalisation failed");
  const Vec3 lam = es.eigenvalues();  // ascending
  const Mat3 V = es.eigenvectors();

  // Principal axes in ascending order of moment: body x has the smallest
  // moment (the long axis of an elongated seed), body z the largest.
  // Moments closer than the integration error (4 x inertia_error, at least
  // 1e-10 of the largest) count as equal; inside such a degenerate subspace
  // the axes are chosen from the input axes (canonicalInPlane), so symmetric
  // clumps get deterministic, input-aligned body axes.
  const double deg = std::max(1e-10 * std::abs(lam[2]), 4.0 * mp.inertia_error);
  const bool eq01 = lam[1] - lam[0] <= deg;
  const bool eq12 = lam[2] - lam[1] <= deg;
  Mat3 R;  // columns: body axes in the input frame
  if (eq01 && eq12) {
    R = Mat3::Identity();
  } else if (eq01) {
    const Vec3 b2 = fixSign(V.col(2));
    const Vec3 b0 = canonicalInPlane(b2);
    R.col(0) = b0;
    R.col(1) = b2.cross(b0);
    R.col(2) = b2;
  } else if (eq12) {
    const Vec3 b0 = fixSign(V.col(0));
    const Vec3 b1 = canonicalInPlane(b0);
    R.col(0) = b0;
    R.col(1) = b1;
    R.col(2) = b0.cross(b1);
  } else {
    const Vec3 b0 = fixSign(V.col(0));
    const Vec3 b1 = fixSign(V.col(1));
    R.col(0) = b0;
    R.col(1) = b1;
    R.col(2) = b0.cross(b1);  // proper rotation by construction (det +1)
  }
  // Moments in the chosen frame (equal to the eigenvalues unless degenerate).
  t.unit_inertia = (R.transpose() * I * R).diagonal();
  t.volume = mp.volume;
  t.volume_error = mp.volume_error;
  t.inertia_error = mp.inertia_error;
  t.input_centroid = mp.centroid;
  t.input_rotation = Quat(R).normalized();
  // Body-frame spheres are computed with R itself (not the quaternion) so
  // that x_input = c + R x_body holds to rounding. Spheres inside others are
  // kept as given: the caller decides what the clump is made of.
  t.spheres.reserve(spheres.size());
  t.bounding_radius = 0.0;
  for (const SphereSpec& s : spheres) {
    const Vec3 cb = R.transpose() * (s.center - mp.centroid);
    t.spheres.push_back({cb, s.radius});
    t.bounding_radius = std::max(t.bounding_radius, cb.norm() + s.radius);
  }
  return t;
}

double ClumpTemplate::equivalentRadius() const { return std::cbrt(3.0 * volume / (4.0 * kPi)); }

double ClumpTemplate::minSphereRadius() const {
  if (spheres.empty()) return 0.0;
  double m = spheres.front().radius;
  for (const SphereSpec& s : spheres) m = std::min(m, s.radius);
  return m;
}

double ClumpTemplate::maxSphereRadius() const {
  double m = 0.0;
  for (const SphereSpec& s : spheres) m = std::max(m, s.radius);
  return m;
}

}  // namespace seeddem::dem
