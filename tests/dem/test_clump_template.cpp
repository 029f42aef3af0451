// Tests of the union-of-spheres mass properties and of clump templates.
// References are closed forms (sphere, lens, spherical caps), a 1-D axial
// slice integral written here, and an independent column integration
// (midpoint grid over x-y, exact union of z-chords) -- none of them shares
// code with dem/ClumpTemplate.cpp.
#include "dem/ClumpTemplate.hpp"
#include "dem/Random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace seeddem::dem {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMm = 1e-3;

double sphereVolume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Lens (intersection) volume of two spheres at distance d (standard closed form):
// V = pi (r1 + r2 - d)^2 (d^2 + 2 d r2 - 3 r2^2 + 2 d r1 + 6 r1 r2 - 3 r1^2) / (12 d).
double lensVolume(double r1, double r2, double d) {
  return kPi * (r1 + r2 - d) * (r1 + r2 - d) *
         (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) / (12 * d);
}

template <class Derived>
double maxAbs(const Eigen::MatrixBase<Derived>& m) {
  return m.cwiseAbs().maxCoeff();
}

// --- Reference 1: two spheres on an axis, 1-D integral over axial slices.
// The union's cross-section at axial position z is the larger of the two
// concentric disks; R1(z)^2 >= R2(z)^2 exactly for z <= z* (the plane of the
// intersection circle), so the integrand is a polynomial on each side and
// 3-point Gauss-Legendre (exact to degree 5) integrates it exactly.
struct AxialProps {
  double volume, z_centroid, i_axis, i_perp;  // about the centroid
};
AxialProps twoSphereAxial(double r1, double r2, double d) {
  const double zs = (d * d + r1 * r1 - r2 * r2) / (2 * d);
  const std::array<double, 3> gx{-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
  const std::array<double, 3> gw{5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  // Moments ∫ R^2, ∫ z R^2, ∫ z^2 R^2, ∫ R^4 over both pieces (times pi later).
  double m0 = 0, m1 = 0, m2 = 0, m4 = 0;
  auto piece = [&](double a, double b, double zc, double r) {
    for (int k = 0; k < 3; ++k) {
      const double z = 0.5 * (a + b) + 0.5 * (b - a) * gx[k];
      const double w = 0.5 * (b - a) * gw[k];
      const double R2 = r * r - (z - zc) * (z - zc);
      m0 += w * R2;
      m1 += w * z * R2;
      m2 += w * z * z * R2;
      m4 += w * R2 * R2;
    }
  };
  piece(-r1, zs, 0.0, r1);
  piece(zs, d + r2, d, r2);
  AxialProps p;
  p.volume = kPi * m0;
  p.z_centroid = m1 / m0;
  p.i_axis = kPi * m4 / 2.0;                               // ∫ pi R^4/2 dz
  p.i_perp = kPi * m4 / 4.0 + kPi * (m2 - m1 * m1 / m0);  // ∫ (pi R^4/4 + pi R^2 (z - zc)^2) dz
  return p;
}

// --- Reference 2: inclusion-exclusion with spherical caps, exact for sets of
// spheres in which no point lies inside three spheres.
struct Body {
  double V = 0;
  Vec3 m1 = Vec3::Zero();
  Mat3 S = Mat3::Zero();  // ∫ x x^T dV about the origin
};
// Cap {x : (x - c).n >= z0} of the sphere (c, r); closed-form antiderivatives
// of pi (r^2 - z^2) z^k and pi (r^2 - z^2)^2 / 2.
Body cap(const Vec3& c, double r, const Vec3& n, double z0) {
  auto F0 = [&](double z) { return r * r * z - z * z * z / 3; };
  auto F1 = [&](double z) { return r * r * z * z / 2 - z * z * z * z / 4; };
  auto F2 = [&](double z) { return r * r * z * z * z / 3 - std::pow(z, 5) / 5; };
  auto F4 = [&](double z) { return std::pow(r, 4) * z - 2 * r * r * z * z * z / 3 + std::pow(z, 5) / 5; };
  Body b;
  b.V = kPi * (F0(r) - F0(z0));
  const double Mz = kPi * (F1(r) - F1(z0));
  const double Szz = kPi * (F2(r) - F2(z0));
  const double Srad = 0.5 * kPi * (F4(r) - F4(z0));  // ∫ (x^2 + y^2) dV
  const Mat3 P = n * n.transpose();
  const Mat3 Sl = Szz * P + 0.5 * Srad * (Mat3::Identity() - P);
  const Vec3 m1 = Mz * n;
  b.m1 = m1 + b.V * c;
  b.S = Sl + c * m1.transpose() + m1 * c.transpose() + b.V * c * c.transpose();
  return b;
}
UnionMassProperties fromBody(const Body& u) {
  UnionMassProperties out;
  out.volume = u.V;
  out.centroid = u.m1 / u.V;
  const Mat3 Sc = u.S - u.V * out.centroid * out.centroid.transpose();
  out.inertia = Sc.trace() * Mat3::Identity() - Sc;
  return out;
}
UnionMassProperties exactNoTripleOverlap(const std::vector<SphereSpec>& s) {
  Body u;
  auto acc = [&](const Body& b, double sign) {
    u.V += sign * b.V;
    u.m1 += sign * b.m1;
    u.S += sign * b.S;
  };
  for (const SphereSpec& x : s) acc(cap(x.center, x.radius, Vec3::UnitZ(), -x.radius), 1.0);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const Vec3 dv = s[j].center - s[i].center;
      const double d = dv.norm(), ri = s[i].radius, rj = s[j].radius;
      if (d >= ri + rj) continue;
      const Vec3 n = dv / d;
      const double a = (d * d + ri * ri - rj * rj) / (2 * d);  // radical plane from centre i
      acc(cap(s[i].center, ri, n, a), -1.0);
      acc(cap(s[j].center, rj, -n, d - a), -1.0);
    }
  return fromBody(u);
}

// --- Reference 3: columns along z on an n x n midpoint grid; in each column
// the union of the spheres' chords is merged and 1, z, z^2 are integrated
// exactly. Error ~ 1e-5 relative at n = 400 for seed-like clusters.
UnionMassProperties columnReference(const std::vector<SphereSpec>& s, int n) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : s) {
    x0 = std::min(x0, p.center.x() - p.radius);
    x1 = std::max(x1, p.center.x() + p.radius);
    y0 = std::min(y0, p.center.y() - p.radius);
    y1 = std::max(y1, p.center.y() + p.radius);
  }
  const double hx = (x1 - x0) / n, hy = (y1 - y0) / n;
  Body u;
  std::vector<std::pair<double, double>> iv;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = x0 + (i + 0.5) * hx, y = y0 + (j + 0.5) * hy;
      iv.clear();
      for (const auto& p : s) {
        const double r2 = p.radius * p.radius - (x - p.center.x()) * (x - p.center.x()) -
                          (y - p.center.y()) * (y - p.center.y());
        if (r2 > 0) iv.push_back({p.center.z() - std::sqrt(r2), p.center.z() + std::sqrt(r2)});
      }
      if (iv.empty()) continue;
      std::sort(iv.begin(), iv.end());
      double m0 = 0, mz = 0, mzz = 0;
      double a = iv[0].first, b = iv[0].second;
      auto flush = [&] {
        m0 += b - a;
        mz += (b * b - a * a) / 2;
        mzz += (b * b * b - a * a * a) / 3;
      };
      for (std::size_t k = 1; k < iv.size(); ++k) {
        if (iv[k].first > b) {
          flush();
          a = iv[k].first;
          b = iv[k].second;
        } else {
          b = std::max(b, iv[k].second);
        }
      }
      flush();
      const double w = hx * hy;
      u.V += w * m0;
      u.m1 += w * Vec3(x * m0, y * m0, mz);
      u.S(0, 0) += w * x * x * m0;
      u.S(1, 1) += w * y * y * m0;
      u.S(2, 2) += w * mzz;
      u.S(0, 1) += w * x * y * m0;
      u.S(0, 2) += w * x * mz;
      u.S(1, 2) += w * y * mz;
    }
  u.S(1, 0) = u.S(0, 1);
  u.S(2, 0) = u.S(0, 2);
  u.S(2, 1) = u.S(1, 2);
  return fromBody(u);
}

Mat3 randomRotation(Rng& rng) {
  Quat q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

// ---------------------------------------------------------------------------

TEST(ClumpTemplate, SingleSphereUsesClosedForms) {
  const double r = 4.0 * kMm;
  const Vec3 c(1 * kMm, -2 * kMm, 3 * kMm);
  const ClumpTemplate t = ClumpTemplate::fromSpheres("ball", {{c, r}});
  const double V = sphereVolume(r);
  EXPECT_EQ(t.name, "ball");
  EXPECT_NEAR(t.volume, V, 1e-14 * V);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t.unit_inertia[k], 0.4 * r * r * V, 1e-14 * r * r * V);
  EXPECT_EQ(t.volume_error, 0.0);
  EXPECT_EQ(t.inertia_error, 0.0);
  ASSERT_EQ(t.spheres.size(), 1u);
  EXPECT_EQ(t.spheres[0].center, Vec3::Zero());
  EXPECT_EQ(t.spheres[0].radius, r);
  EXPECT_EQ(t.input_centroid, c);
  EXPECT_DOUBLE_EQ(t.bounding_radius, r);
  EXPECT_NEAR(t.equivalentRadius(), r, 1e-15);
  EXPECT_EQ(t.minSphereRadius(), r);
  EXPECT_EQ(t.maxSphereRadius(), r);
}

TEST(ClumpTemplate, UnionIntegrationOfOneSphereMatchesClosedForm) {
  const double r = 3.3 * kMm;
  const Vec3 c(0.1, -0.05, 0.02);  // far from the origin on purpose [m]
  const std::vector<SphereSpec> s{{c, r}};
  const UnionMassProperties mp = computeUnionMassProperties(s, 1e-4);
  const double V = sphereVolume(r), I = 0.4 * r * r * V;
  EXPECT_NEAR(mp.volume, V, 0.005 * V);
  EXPECT_NEAR((mp.centroid - c).norm(), 0.0, 1e-9 * r);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.inertia(k, k), I, 0.005 * I);
  EXPECT_NEAR(mp.inertia(0, 1), 0.0, 1e-9 * I);
  EXPECT_NEAR(mp.inertia(0, 2), 0.0, 1e-9 * I);
  EXPECT_NEAR(mp.inertia(1, 2), 0.0, 1e-9 * I);
  // Honest error estimates: the true error is within 3x the estimate (or at
  // rounding level).
  EXPECT_LE(std::abs(mp.volume - V), std::max(3.0 * mp.volume_error, 1e-12 * V));
  const Mat3 I_true = I * Mat3::Identity();
  EXPECT_LE(maxAbs(mp.inertia - I_true), std::max(3.0 * mp.inertia_error, 1e-12 * I));
}

TEST(ClumpTemplate, TwoSpheresMatchLensFormulaAndAxialSlices) {
  const Vec3 n = Vec3(1.0, 2.0, 3.0).normalized();  // generic axis direction
  const Vec3 c1(2 * kMm, -1 * kMm, 0.5 * kMm);
  struct Case {
    double r1, r2, d;  // [m]
  };
  const std::vector<Case> cases{
      {2.6 * kMm, 2.6 * kMm, 1.0 * kMm}, {2.6 * kMm, 2.6 * kMm, 2.6 * kMm},
      {2.6 * kMm, 2.6 * kMm, 5.0 * kMm}, {2.6 * kMm, 1.0 * kMm, 2.0 * kMm},
      {2.6 * kMm, 1.5 * kMm, 3.5 * kMm}, {1.2 * kMm, 4.0 * kMm, 3.3 * kMm},
  };
  for (const Case& cs : cases) {
    SCOPED_TRACE(testing::Message() << "r1 " << cs.r1 << " r2 " << cs.r2 << " d " << cs.d);
    const std::vector<SphereSpec> s{{c1, cs.r1}, {c1 + cs.d * n, cs.r2}};
    const UnionMassProperties mp = computeUnionMassProperties(s, 1e-4);

    const double V = sphereVolume(cs.r1) + sphereVolume(cs.r2) - lensVolume(cs.r1, cs.r2, cs.d);
    EXPECT_NEAR(mp.volume, V, 0.005 * V);
    EXPECT_NEAR(mp.volume, V, 1e-4 * V);  // the requested accuracy
    EXPECT_LE(std::abs(mp.volume - V), std::max(3.0 * mp.volume_error, 1e-6 * V));

    const AxialProps ax = twoSphereAxial(cs.r1, cs.r2, cs.d);
    EXPECT_NEAR(ax.volume, V, 1e-12 * V);  // the two references agree
    const Vec3 centroid = c1 + ax.z_centroid * n;
    EXPECT_NEAR((mp.centroid - centroid).norm(), 0.0, 1e-4 * cs.r1);
    // I = I_perp (Id - n n^T) + I_axis n n^T
    const Mat3 I_ref = ax.i_perp * (Mat3::Identity() - n * n.transpose()) + ax.i_axis * n * n.transpose();
    const double scale = maxAbs(I_ref);
    EXPECT_NEAR(n.dot(mp.inertia * n), ax.i_axis, 0.005 * ax.i_axis);
    const Vec3 p = n.unitOrthogonal();
    EXPECT_NEAR(p.dot(mp.inertia * p), ax.i_perp, 0.005 * ax.i_perp);
    EXPECT_LE(maxAbs(mp.inertia - I_ref), 1e-4 * scale);
    EXPECT_LE(maxAbs(mp.inertia - I_ref), std::max(3.0 * mp.inertia_error, 1e-6 * scale));
  }
}

TEST(ClumpTemplate, ChainsMatchSphericalCapInclusionExclusion) {
  // Random chains of 2-5 spheres in which only neighbours overlap, so the
  // cap formulas are exact; this exercises slices with several disks.
  Rng rng(2024);
  int tested = 0;
  for (int trial = 0; trial < 400 && tested < 150; ++trial) {
    const int n = 2 + static_cast<int>(rng.uniformInt(4));
    std::vector<SphereSpec> s{{Vec3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)) * kMm,
                               rng.uniform(1.0, 4.0) * kMm}};
    bool ok = true;
    for (int k = 1; k < n; ++k) {
      const double r = rng.uniform(1.0, 4.0) * kMm;
      const Vec3 dir = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
      const double lo = 1.05 * std::abs(s.back().radius - r), hi = 0.98 * (s.back().radius + r);
      const Vec3 c = s.back().center + rng.uniform(lo, hi) * dir;
      for (std::size_t m = 0; m + 1 < s.size(); ++m)
        if ((s[m].center - c).norm() < s[m].radius + r) ok = false;
      s.push_back({c, r});
    }
    if (!ok) continue;
    ++tested;
    const UnionMassProperties ref = exactNoTripleOverlap(s);
    const UnionMassProperties mp = computeUnionMassProperties(s, 1e-4);
    const double V = ref.volume, I = maxAbs(ref.inertia);
    // Requested accuracy is met, and the estimates are honest (within 3x, or
    // below 1 % of the requested tolerance).
    EXPECT_LE(std::abs(mp.volume - V), 1e-4 * V) << "trial " << trial;
    EXPECT_LE(maxAbs(mp.inertia - ref.inertia), 1e-4 * I) << "trial " << trial;
    EXPECT_LE(std::abs(mp.volume - V), std::max(3.0 * mp.volume_error, 1e-6 * V)) << "trial " << trial;
    EXPECT_LE(maxAbs(mp.inertia - ref.inertia), std::max(3.0 * mp.inertia_error, 1e-6 * I))
        << "trial " << trial;
    EXPECT_LE((mp.centroid - ref.centroid).norm(), 1e-4 * std::cbrt(V)) << "trial " << trial;
  }
  EXPECT_GE(tested, 100);
}

TEST(ClumpTemplate, ClusterWithTripleOverlapsMatchesColumnIntegration) {
  // A seed-like, heavily overlapping cluster in a generic orientation.
  Rng rng(7);
  const Mat3 R = randomRotation(rng);
  std::vector<SphereSpec> s;
  for (int i = 0; i < 9; ++i) {
    const Vec3 c((i % 3 - 1) * 2.0 * kMm, (i / 3 - 1) * 2.5 * kMm, rng.uniform(-0.5, 0.5) * kMm);
    s.push_back({R * c, rng.uniform(1.8, 2.8) * kMm});
  }
  const UnionMassProperties mp = computeUnionMassProperties(s, 1e-4);
  const UnionMassProperties ref = columnReference(s, 400);
  const double I = maxAbs(ref.inertia);
  EXPECT_NEAR(mp.volume, ref.volume, 1e-4 * ref.volume);
  EXPECT_LE(maxAbs(mp.inertia - ref.inertia), 3e-4 * I);
  EXPECT_LE((mp.centroid - ref.centroid).norm(), 1e-4 * std::cbrt(ref.volume));
  EXPECT_LE(mp.volume_error, 1e-4 * mp.volume);
  EXPECT_LE(mp.inertia_error, 1e-4 * maxAbs(mp.inertia));
  // Tighter tolerance gives a smaller estimate, and the answers agree.
  const UnionMassProperties fine = computeUnionMassProperties(s, 1e-8);
  EXPECT_LT(fine.volume_error, mp.volume_error);
  EXPECT_LE(std::abs(fine.volume - mp.volume), std::max(3.0 * mp.volume_error, 1e-12 * mp.volume));
  EXPECT_LE(maxAbs(fine.inertia - mp.inertia), std::max(3.0 * mp.inertia_error, 1e-12 * I));
}

TEST(ClumpTemplate, ContainedDuplicateAndDisjointSpheres) {
  const double r = 3 * kMm;
  const Vec3 c(1 * kMm, 2 * kMm, 3 * kMm);
  const double V = sphereVolume(r), I = 0.4 * r * r * V;
  // A sphere inside another, and an exact duplicate: the union is one sphere.
  for (const auto& s : {std::vector<SphereSpec>{{c, r}, {c + Vec3(0.5, 0.5, 0) * kMm, 1 * kMm}},
                        std::vector<SphereSpec>{{c, r}, {c, r}},
                        std::vector<SphereSpec>{{c, r}, {c, r}, {c + Vec3(0, 0, 2) * kMm, 1 * kMm}}}) {
    const UnionMassProperties mp = computeUnionMassProperties(s);
    EXPECT_NEAR(mp.volume, V, 1e-12 * V);
    EXPECT_NEAR(maxAbs(mp.inertia - I * Mat3::Identity()), 0.0, 1e-12 * I);
    EXPECT_NEAR((mp.centroid - c).norm(), 0.0, 1e-12);
  }
  // Disjoint and externally tangent spheres: volumes add.
  for (double gap : {1.0 * kMm, 0.0}) {
    const double d = 1.5 * r + gap;  // gap 0: externally tangent
    const std::vector<SphereSpec> s{{c, r}, {c + Vec3(d, 0, 0), 0.5 * r}};
    const UnionMassProperties mp = computeUnionMassProperties(s);
    const double V2 = sphereVolume(0.5 * r), Vt = V + V2;
    EXPECT_NEAR(mp.volume, Vt, 1e-12 * Vt);
    const double xc = V2 * d / Vt;  // centroid from the centre of sphere 1
    EXPECT_NEAR(mp.centroid.x(), c.x() + xc, 1e-12);
    // I_yy about the centroid: both spheres' own 2/5 m r^2 + parallel axis.
    const double Iyy = I + 0.4 * 0.25 * r * r * V2 + V * xc * xc + V2 * (d - xc) * (d - xc);
    EXPECT_NEAR(mp.inertia(1, 1), Iyy, 1e-10 * Iyy);
  }
}

TEST(ClumpTemplate, InvalidInputThrows) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<SphereSpec>> bad{
      {},
      {{Vec3::Zero(), 0.0}},
      {{Vec3::Zero(), 1e-3}, {Vec3::Zero(), -1e-3}},
      {{Vec3::Zero(), nan}},
      {{Vec3::Zero(), inf}},
      {{Vec3(nan, 0, 0), 1e-3}},
      {{Vec3::Zero(), 1e-3}, {Vec3(0, inf, 0), 1e-3}},
  };
  for (const auto& s : bad) {
    EXPECT_THROW(computeUnionMassProperties(s), InputError);
    EXPECT_THROW(ClumpTemplate::fromSpheres("bad", s), InputError);
  }
  EXPECT_THROW(computeUnionMassProperties(std::vector<SphereSpec>{{Vec3::Zero(), 1e-3}}, 0.0), InputError);
  try {
    ClumpTemplate::fromSpheres("bad", {{Vec3::Zero(), 1e-3}, {Vec3::Zero(), -2.0}});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sphere 1"), std::string::npos) << e.what();
  }
}

// An asymmetric clump (three distinct principal moments).
std::vector<SphereSpec> asymmetricClump() {
  return {{Vec3(0, 0, 0), 2.6 * kMm},          {Vec3(3.0, 0.4, 0) * kMm, 2.0 * kMm},
          {Vec3(5.5, 1.5, 0.3) * kMm, 1.4 * kMm}, {Vec3(-1.0, 2.2, 0.6) * kMm, 1.6 * kMm},
          {Vec3(1.0, -1.0, -1.0) * kMm, 1.2 * kMm}};
}

TEST(ClumpTemplate, PrincipalFrameIsDiagonalProperAndReconstructsInput) {
  const std::vector<SphereSpec> in = asymmetricClump();
  const ClumpTemplate t = ClumpTemplate::fromSpheres("asym", in);
  const Mat3 R = t.input_rotation.toRotationMatrix();
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(maxAbs(R.transpose() * R - Mat3::Identity()), 0.0, 1e-12);
  EXPECT_LE(t.unit_inertia[0], t.unit_inertia[1]);
  EXPECT_LE(t.unit_inertia[1], t.unit_inertia[2]);
  ASSERT_EQ(t.spheres.size(), in.size());
  double br = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_NEAR((t.input_centroid + t.input_rotation * t.spheres[i].center - in[i].center).norm(), 0.0, 1e-12);
    EXPECT_EQ(t.spheres[i].radius, in[i].radius);
    br = std::max(br, t.spheres[i].center.norm() + in[i].radius);
  }
  EXPECT_DOUBLE_EQ(t.bounding_radius, br);
  EXPECT_DOUBLE_EQ(t.minSphereRadius(), 1.2 * kMm);
  EXPECT_DOUBLE_EQ(t.maxSphereRadius(), 2.6 * kMm);
  EXPECT_NEAR(t.equivalentRadius(), std::cbrt(3 * t.volume / (4 * kPi)), 1e-15);
  // In the body frame the centroid is at the origin and the inertia diagonal.
  const UnionMassProperties body = computeUnionMassProperties(t.spheres, 1e-8);
  const double I = t.unit_inertia.maxCoeff();
  EXPECT_LE(body.centroid.norm(), 1e-6 * t.bounding_radius);
  EXPECT_LE(maxAbs(body.inertia - Mat3(t.unit_inertia.asDiagonal())), 2e-4 * I);
  EXPECT_NEAR(body.volume, t.volume, 1e-4 * t.volume);
}

TEST(ClumpTemplate, RotatedInputGivesSameBodyUpToAxisSigns) {
  const std::vector<SphereSpec> in = asymmetricClump();
  const ClumpTemplate a = ClumpTemplate::fromSpheres("a", in);
  Rng rng(99);
  for (int trial = 0; trial < 5; ++trial) {
    const Mat3 Q = randomRotation(rng);
    const Vec3 shift = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.01;
    std::vector<SphereSpec> rotated = in;
    for (SphereSpec& s : rotated) s.center = Q * s.center + shift;
    const ClumpTemplate b = ClumpTemplate::fromSpheres("b", rotated);
    const double I = a.unit_inertia.maxCoeff();
    EXPECT_LE((a.unit_inertia - b.unit_inertia).cwiseAbs().maxCoeff(), 1e-4 * I);
    EXPECT_NEAR(a.volume, b.volume, 1e-4 * a.volume);
    EXPECT_NEAR((b.input_centroid - (Q * a.input_centroid + shift)).norm(), 0.0, 1e-4 * a.bounding_radius);
    // body_b = D body_a with D = R_b^T Q R_a a diagonal sign matrix, det +1.
    const Mat3 D = b.input_rotation.toRotationMatrix().transpose() * Q * a.input_rotation.toRotationMatrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(std::abs(D(i, j)), i == j ? 1.0 : 0.0, 1e-4);
    EXPECT_NEAR(D.determinant(), 1.0, 1e-9);
    const Mat3 Ds = D.diagonal().array().sign().matrix().asDiagonal();
    for (std::size_t i = 0; i < in.size(); ++i)
      EXPECT_NEAR((b.spheres[i].center - Ds * a.spheres[i].center).norm(), 0.0, 1e-4 * a.bounding_radius);
  }
}

TEST(ClumpTemplate, EigenvectorChoiceIsDeterministic) {
  // Same input twice: bitwise identical templates.
  const ClumpTemplate a1 = ClumpTemplate::fromSpheres("a", asymmetricClump());
  const ClumpTemplate a2 = ClumpTemplate::fromSpheres("a", asymmetricClump());
  EXPECT_EQ(a1.input_rotation.coeffs(), a2.input_rotation.coeffs());
  EXPECT_EQ(a1.unit_inertia, a2.unit_inertia);
  for (std::size_t i = 0; i < a1.spheres.size(); ++i) EXPECT_EQ(a1.spheres[i].center, a2.spheres[i].center);

  // Axisymmetric dumbbell along input z: body x (smallest moment) = +z; the
  // two equal moments take the input axes: body y = input x, body z = input y.
  for (double tilt : {0.0, 1e-13}) {
    const std::vector<SphereSpec> s{{Vec3(tilt, 0, -1.5 * kMm), 2 * kMm}, {Vec3(0, tilt, 1.5 * kMm), 2 * kMm}};
    const ClumpTemplate t = ClumpTemplate::fromSpheres("dumbbell", s);
    const Mat3 R = t.input_rotation.toRotationMatrix();
    EXPECT_NEAR(maxAbs(R.col(0) - Vec3::UnitZ()), 0.0, 1e-9);
    EXPECT_NEAR(maxAbs(R.col(1) - Vec3::UnitX()), 0.0, 1e-9);
    EXPECT_NEAR(maxAbs(R.col(2) - Vec3::UnitY()), 0.0, 1e-9);
    EXPECT_NEAR(t.unit_inertia[1], t.unit_inertia[2], 1e-4 * t.unit_inertia[2]);
    EXPECT_LT(t.unit_inertia[0], t.unit_inertia[1]);
  }
  // Oblate, 4-fold symmetric about input y: body z (largest moment) = +y.
  {
    const double a = 2 * kMm, r = 2 * kMm;
    const std::vector<SphereSpec> s{{Vec3(a, 0, 0), r}, {Vec3(-a, 0, 0), r}, {Vec3(0, 0, a), r}, {Vec3(0, 0, -a), r}};
    const ClumpTemplate t = ClumpTemplate::fromSpheres("ring", s);
    const Mat3 R = t.input_rotation.toRotationMatrix();
    EXPECT_NEAR(maxAbs(R.col(2) - Vec3::UnitY()), 0.0, 1e-9);
    EXPECT_NEAR(maxAbs(R.col(0) - Vec3::UnitX()), 0.0, 1e-9);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  }
  // Fully symmetric (octahedron of spheres): body axes = input axes.
  {
    std::vector<SphereSpec> s;
    for (int k = 0; k < 3; ++k)
      for (double sg : {-1.0, 1.0}) s.push_back({sg * 2.0 * kMm * Vec3::Unit(k), 1.5 * kMm});
    const ClumpTemplate t = ClumpTemplate::fromSpheres("octa", s);
    EXPECT_NEAR(maxAbs(t.input_rotation.toRotationMatrix() - Mat3::Identity()), 0.0, 1e-12);
    EXPECT_NEAR(t.unit_inertia[0], t.unit_inertia[2], 1e-4 * t.unit_inertia[2]);
  }
}

}  // namespace
}  // namespace seeddem::dem
