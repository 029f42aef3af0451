// Sphere-triangle closest point against two independent references:
//  (a) the variational characterisation of the projection onto a convex set:
//      q is the closest point of triangle T to p iff q in T and
//      (p - q).(x - q) <= 0 for every corner x of T;
//  (b) brute-force sampling of the triangle on a fine barycentric grid.
// Points are drawn so that every Voronoi region (face, 3 edges, 3 vertices)
// is hit many times, and the reported feature is checked against the point.
#include "geometry/SphereTriangle.hpp"

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <random>

namespace sg = seeddem::geometry;
using seeddem::dem::Vec3;

namespace {

struct Bary {
  double u, v, w;  // p = u a + v b + w c
};

/// Barycentric coordinates of q (in the plane of a, b, c), by least squares.
Bary barycentric(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = b - a;
  A.col(1) = c - a;
  const Eigen::Vector2d x = A.colPivHouseholderQr().solve(q - a);
  return {1.0 - x[0] - x[1], x[0], x[1]};
}

double bruteForceDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int n) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double v = static_cast<double>(i) / n, w = static_cast<double>(j) / n;
      best = std::min(best, (p - (a + v * (b - a) + w * (c - a))).norm());
    }
  return best;
}

}  // namespace

TEST(SphereTriangle, ClosestPointMatchesVariationalConditionAndSampling) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::map<sg::TriangleFeature, int> hits;
  for (int trial = 0; trial < 4000; ++trial) {
    // Random triangle of size ~1 cm somewhere in a 0.2 m box, including slivers.
    const Vec3 o(0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng));
    const Vec3 a = o + 0.01 * Vec3(U(rng), U(rng), U(rng));
    const Vec3 b = o + 0.01 * Vec3(U(rng), U(rng), U(rng));
    Vec3 c = o + 0.01 * Vec3(U(rng), U(rng), U(rng));
    if (trial % 10 == 0) c = a + 0.5 * (b - a) + 1e-4 * Vec3(U(rng), U(rng), U(rng));  // sliver
    const double s = (b - a).cross(c - a).norm();
    if (s < 1e-9) continue;
    // Query point: a random point of the triangle's plane region pushed out of
    // the plane, with barycentrics in [-1.5, 2.5] so that all regions occur.
    const double v = 2.0 * U(rng) + 0.5, w = 2.0 * U(rng) + 0.5;
    const Vec3 n = (b - a).cross(c - a).normalized();
    const Vec3 p = a + v * (b - a) + w * (c - a) + 0.005 * U(rng) * n;

    const sg::ClosestPoint cp = sg::closestPointOnTriangle(p, a, b, c);
    ++hits[cp.feature];
    const Vec3& q = cp.point;
    const double scale = 0.01;  // [m] triangle size, for tolerances
    // q lies in the triangle.
    const Bary bq = barycentric(q, a, b, c);
    EXPECT_LT(std::abs(n.dot(q - a)), 1e-14) << trial;
    const double eps_b = 1e-9 * scale * scale / s;  // barycentric tolerance
    EXPECT_GE(bq.u, -eps_b) << trial;
    EXPECT_GE(bq.v, -eps_b) << trial;
    EXPECT_GE(bq.w, -eps_b) << trial;
    // Variational inequality: no corner is in the half-space beyond q.
    for (const Vec3* x : std::array<const Vec3*, 3>{&a, &b, &c}) EXPECT_LE((p - q).dot(*x - q), 1e-15) << trial;
    // Sampling can only find points at least as far (to rounding).
    const double d = (p - q).norm();
    if (trial % 20 == 0) {
      const int grid = 300;
      const double dbf = bruteForceDistance(p, a, b, c, grid);
      EXPECT_LE(d, dbf + 1e-15) << trial;
      const double h = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()}) / grid;  // grid spacing
      EXPECT_LE(dbf, d + h) << trial;
    }
    // The feature agrees with the point.
    const std::array<const Vec3*, 3> corner = {&a, &b, &c};
    switch (cp.feature) {
      case sg::TriangleFeature::Face:
        EXPECT_GT(std::min({bq.u, bq.v, bq.w}), -eps_b) << trial;
        break;
      case sg::TriangleFeature::Vertex0:
      case sg::TriangleFeature::Vertex1:
      case sg::TriangleFeature::Vertex2:
        EXPECT_EQ(q, *corner[static_cast<size_t>(sg::featureIndex(cp.feature))]) << trial;
        break;
      default: {
        const int k = sg::featureIndex(cp.feature);
        const Vec3& e0 = *corner[static_cast<size_t>(k)];
        const Vec3& e1 = *corner[static_cast<size_t>((k + 1) % 3)];
        EXPECT_LT((q - e0).cross(e1 - e0).norm(), 1e-12 * (e1 - e0).norm()) << trial;  // on the edge line
        break;
      }
    }
  }
  for (auto f : {sg::TriangleFeature::Face, sg::TriangleFeature::Edge0, sg::TriangleFeature::Edge1,
                 sg::TriangleFeature::Edge2, sg::TriangleFeature::Vertex0, sg::TriangleFeature::Vertex1,
                 sg::TriangleFeature::Vertex2})
    EXPECT_GT(hits[f], 50) << "region " << static_cast<int>(f) << " rarely tested";
}

TEST(SphereTriangle, RegionsOfAReferenceTriangle) {
  // Right triangle in z = 0: a = 0, b = (1,0,0), c = (0,1,0) [m].
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto check = [&](const Vec3& p, const Vec3& q, sg::TriangleFeature f) {
    const auto cp = sg::closestPointOnTriangle(p, a, b, c);
    EXPECT_EQ(cp.feature, f) << p.transpose();
    EXPECT_LT((cp.point - q).norm(), 1e-15) << p.transpose();
  };
  check({0.2, 0.3, 0.7}, {0.2, 0.3, 0}, sg::TriangleFeature::Face);
  check({0.2, 0.3, -0.7}, {0.2, 0.3, 0}, sg::TriangleFeature::Face);
  check({0.5, -0.4, 0.1}, {0.5, 0, 0}, sg::TriangleFeature::Edge0);
  check({0.8, 0.8, 0.0}, {0.5, 0.5, 0}, sg::TriangleFeature::Edge1);
  check({-0.3, 0.6, 0.2}, {0, 0.6, 0}, sg::TriangleFeature::Edge2);
  check({-0.1, -0.2, 0.3}, a, sg::TriangleFeature::Vertex0);
  check({1.5, -0.1, 0.0}, b, sg::TriangleFeature::Vertex1);
  check({-0.1, 1.2, 0.5}, c, sg::TriangleFeature::Vertex2);
}
