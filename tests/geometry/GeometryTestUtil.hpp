#pragma once
// Shared helpers of the geometry tests: analytic references (plane, box)
// written independently of geometry/, and small mesh builders.
#include "dem/Motion.hpp"
#include "dem/Wall.hpp"
#include "geometry/TriangleMesh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <random>
#include <vector>

namespace seeddem::geometry::test {

using dem::Vec3;

/// Analytic contact of a sphere with the infinite plane through `o` with unit
/// normal `n` (the plane wall of the solver, written here independently):
/// contact iff the signed distance d = n.(c - o) is in [0, r).
struct PlaneContact {
  Vec3 point, normal;
  double overlap;
};
inline std::optional<PlaneContact> planeContact(const Vec3& c, double r, const Vec3& o, const Vec3& n) {
  const double d = n.dot(c - o);
  if (d < 0.0 || d >= r) return std::nullopt;
  return PlaneContact{c - d * n, n, r - d};
}

/// Closest point of the solid box [lo, hi] to an outside point (clamping).
inline Vec3 closestOnBox(const Vec3& c, const Vec3& lo, const Vec3& hi) { return c.cwiseMax(lo).cwiseMin(hi); }

/// Flat square [-h, h]^2 in z = 0 from an n x n grid of jittered points, each
/// cell split along a random diagonal: 2 (n-1)^2 triangles, normals +z.
inline TriangleMesh jitteredSquare(int n, double h, double jitter, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double dx = 2.0 * h / (n - 1);
  std::vector<Vec3> v;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      Vec3 p(-h + i * dx, -h + j * dx, 0.0);
      if (i > 0 && i < n - 1) p.x() += jitter * dx * U(rng);
      if (j > 0 && j < n - 1) p.y() += jitter * dx * U(rng);
      v.push_back(p);
    }
  std::vector<Triangle> t;
  auto id = [n](int i, int j) { return static_cast<int32_t>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (U(rng) < 0.0) {
        t.push_back({a, b, c});
        t.push_back({a, c, d});
      } else {
        t.push_back({a, b, d});
        t.push_back({b, c, d});
      }
    }
  return TriangleMesh(std::move(v), std::move(t));
}

inline bool sameContact(const dem::WallContact& a, const dem::WallContact& b) {
  return a.sphere == b.sphere && a.wall == b.wall && a.patch == b.patch && a.point == b.point &&
         a.normal == b.normal && a.overlap == b.overlap && a.wall_velocity == b.wall_velocity &&
         a.wall_angular_velocity == b.wall_angular_velocity;
}

inline void expectOrdered(const std::vector<dem::WallContact>& c) {
  for (size_t i = 1; i < c.size(); ++i) {
    const bool ok = c[i - 1].sphere < c[i].sphere || (c[i - 1].sphere == c[i].sphere && c[i - 1].patch < c[i].patch);
    EXPECT_TRUE(ok) << "contacts not ordered by (sphere, patch) at " << i;
  }
}

}  // namespace seeddem::geometry::test
