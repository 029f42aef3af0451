// Linear cohesion on a mesh wall: a seed-sized sphere at rest on a
// two-triangle mesh settles at the overlap solving
// 4/3 E* sqrt(R*) d^1.5 - k pi R* d = m g, as on a plane
// (tests/dem/test_cohesion.cpp; docs/theory.md "Linear cohesion").
#include "../dem/CohesionTestUtil.hpp"
#include "geometry/MeshWall.hpp"
#include "geometry/TriangleMesh.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

using namespace seeddem;
using namespace seeddem::test::cohesion;
using seeddem::test::Vec3;

TEST(CohesionMesh, SphereRestingOnAMeshWallReachesTheCohesiveEquilibriumOverlap) {
  const double R = 0.0044, k = 1.0e6;  // cohesion ~ a third of the Hertz force at rest
  const double m = 1197.0 * 4.0 / 3.0 * kPi * R * R * R, weight = m * 9.81;
  const double E_star = seedOnPlexiglass(k).pair(0, 1).E_star;
  const double d_coh = cohesiveRestOverlap(E_star, R, k, weight);
  const double h = 0.02;
  const geometry::TriangleMesh two({{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}}, {{0, 1, 2}, {0, 2, 3}});
  const Rest mesh = settleOn(std::make_unique<geometry::MeshWall>(two, 1), k, R, Vec3(0.001, 0.002, R), 0.05);
  ASSERT_EQ(mesh.contacts, 1);
  // Stated tolerance as on the plane: 1e-6 relative.
  EXPECT_NEAR(mesh.overlap, d_coh, 1e-6 * d_coh);
  EXPECT_NEAR(mesh.fn, weight, 1e-6 * weight);
  EXPECT_LT(mesh.speed, 1e-6);
  std::printf("[cohesion] rest overlap: mesh %.9e, bisection %.9e m\n", mesh.overlap, d_coh);
}
