// Smooth-patch grouping: box (6 planes), generated cylinder (4 surfaces), the
// threshold against the facet angle 360/n, the seed plate and seed box, and
// topology counts.
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshTopology.hpp"
#include "geometry/SurfacePatches.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace sg = seeddem::geometry;
using seeddem::dem::Vec3;

namespace {
sg::SurfacePatches patchesOf(const sg::TriangleMesh& m, double deg = sg::kDefaultPatchAngleDeg) {
  return sg::groupSurfacePatches(m, sg::MeshTopology(m), deg);
}
}  // namespace

TEST(SurfacePatches, BoxHasSixPlanarPatches) {
  const sg::TriangleMesh box = sg::makeBox({0, 0, 0}, {0.01, 0.02, 0.03});
  const auto p = patchesOf(box);
  ASSERT_EQ(p.count, 6);
  for (int32_t s : p.sizes()) EXPECT_EQ(s, 2);
  // Each patch is planar: its triangles share one normal.
  for (size_t t = 0; t < box.triangleCount(); ++t)
    for (size_t u = 0; u < box.triangleCount(); ++u)
      if (p.patch_of_triangle[t] == p.patch_of_triangle[u]) {
        EXPECT_EQ(box.normals()[t], box.normals()[u]);
      }
  // Even with a threshold just above 90 deg the faces would merge: the rule is an angle test.
  EXPECT_EQ(patchesOf(box, 91.0).count, 1);
  EXPECT_EQ(patchesOf(box, 89.0).count, 6);
}

TEST(SurfacePatches, GeneratedCylinderHasInnerOuterAndTwoRims) {
  const sg::ReposeMeshParams params;  // 96 segments: 3.75 deg between facets
  const sg::TriangleMesh cyl = sg::makeReposeCylinder(params);
  const auto p = patchesOf(cyl);
  ASSERT_EQ(p.count, 4);
  for (int32_t s : p.sizes()) EXPECT_EQ(s, 2 * params.segments);
  // Classify each patch by its normals: inner (towards the axis), outer, top, bottom.
  int inner = 0, outer = 0, top = 0, bottom = 0;
  for (int32_t id = 0; id < p.count; ++id) {
    const auto t = static_cast<size_t>(std::find(p.patch_of_triangle.begin(), p.patch_of_triangle.end(), id) -
                                       p.patch_of_triangle.begin());
    const Vec3 c = (cyl.vertex(t, 0) + cyl.vertex(t, 1) + cyl.vertex(t, 2)) / 3.0;
    const Vec3& n = cyl.normals()[t];
    if (n.z() > 0.99) ++top;
    else if (n.z() < -0.99) ++bottom;
    else if (n.dot(Vec3(c.x(), c.y(), 0)) < 0) ++inner;
    else ++outer;
  }
  EXPECT_EQ(inner + outer + top + bottom, 4);
  EXPECT_EQ(inner, 1);
  EXPECT_EQ(outer, 1);
  EXPECT_EQ(top, 1);
  EXPECT_EQ(bottom, 1);
}

TEST(SurfacePatches, ThresholdAgainstFacetAngle) {
  // 24 segments: 15 deg between neighbouring facets.
  const sg::TriangleMesh coarse = sg::makeTube(0.02, 0.025, 0.0, 0.1, 24);
  EXPECT_EQ(patchesOf(coarse, 10.0).count, 2 + 2 * 24);  // rims + one patch per lateral facet
  EXPECT_EQ(patchesOf(coarse, 16.0).count, 4);
  // The two triangles of one facet are coplanar and always grouped.
  EXPECT_EQ(patchesOf(coarse, 0.001).count, 2 + 2 * 24);
  EXPECT_THROW(patchesOf(coarse, 0.0), seeddem::dem::InputError);
  EXPECT_THROW(patchesOf(coarse, 180.0), seeddem::dem::InputError);
}

TEST(SurfacePatches, SeedMeterParts) {
  const sg::SeedMeterParams params;
  const auto m = sg::makeSeedMeter(params);
  // Plate: seed face, air face, rim and one wall per hole.
  EXPECT_EQ(patchesOf(m.plate).count, 3 + params.hole_count);
  // Seed box: 8 swept faces (outer/inner walls, top rims, floor top and bottom) + 2 end caps.
  EXPECT_EQ(patchesOf(m.seed_box).count, 10);
  EXPECT_EQ(patchesOf(m.cover).count, 6);
}

TEST(MeshTopology, CountsOpenNonManifoldAndInconsistentEdges) {
  const sg::TriangleMesh box = sg::makeBox({0, 0, 0}, {1, 1, 1});
  const sg::MeshTopology closed(box);
  EXPECT_TRUE(closed.isClosedAndOriented());
  EXPECT_EQ(closed.edgeCount(), 18u);  // 12 box edges + 6 face diagonals

  // Drop one triangle: 3 open edges.
  std::vector<sg::Triangle> t(box.triangles().begin(), box.triangles().end() - 1);
  const sg::MeshTopology open(sg::TriangleMesh(box.vertices(), t));
  EXPECT_EQ(open.openEdgeCount(), 3u);

  // Flip one triangle: its 3 edges become inconsistent.
  t = box.triangles();
  std::swap(t[0][1], t[0][2]);
  const sg::MeshTopology flipped(sg::TriangleMesh(box.vertices(), t));
  EXPECT_EQ(flipped.inconsistentEdgeCount(), 3u);
  EXPECT_EQ(flipped.openEdgeCount(), 0u);

  // A third triangle on an edge: non-manifold.
  // A fin on box edge (0, 2) (corners 0 and 2 share an edge of the -x and -z faces):
  // one non-manifold edge and the fin's two free edges.
  t = box.triangles();
  std::vector<Vec3> v = box.vertices();
  v.emplace_back(0.5, 0.5, 2.0);
  t.push_back({0, 2, 8});
  const sg::MeshTopology fin(sg::TriangleMesh(v, t));
  EXPECT_EQ(fin.nonManifoldEdgeCount(), 1u);
  EXPECT_EQ(fin.openEdgeCount(), 2u);
}
