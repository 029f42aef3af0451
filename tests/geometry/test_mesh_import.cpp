// Mesh import: the same box in every format gives the same triangles,
// placement and scale are applied, and malformed files raise dem::InputError
// naming the file (never a crash). Data: tests/data/meshes/make_test_meshes.py.
#include "geometry/MeshImport.hpp"
#include "geometry/MeshTopology.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <numbers>

#ifndef SEEDDEM_TEST_DATA
#error "SEEDDEM_TEST_DATA must point to tests/data"
#endif

namespace sg = seeddem::geometry;
using seeddem::dem::InputError;
using seeddem::dem::Vec3;

namespace {

std::filesystem::path data(const std::string& name) {
  return std::filesystem::path(SEEDDEM_TEST_DATA) / "meshes" / name;
}

using Tri = std::array<std::array<double, 3>, 3>;

/// Triangles as coordinate triples, each rotated to start at its smallest
/// corner (winding kept), sorted: independent of vertex numbering.
std::vector<Tri> canonical(const sg::TriangleMesh& m) {
  std::vector<Tri> out;
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    Tri tri;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) tri[static_cast<size_t>(k)][static_cast<size_t>(i)] = m.vertex(t, k)[i];
    const auto first = std::min_element(tri.begin(), tri.end()) - tri.begin();
    std::rotate(tri.begin(), tri.begin() + first, tri.end());
    out.push_back(tri);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The box of make_test_meshes.py in metres: x 10..30, y -5..15, z 0..12.5 mm.
constexpr double kLo[3] = {0.010, -0.005, 0.0};
constexpr double kHi[3] = {0.030, 0.015, 0.0125};

sg::ImportOptions withScale(double scale) {
  sg::ImportOptions o;
  o.scale = scale;
  return o;
}

}  // namespace

TEST(MeshImport, SameBoxFromEveryFormat) {
  const auto ref = sg::importMesh(data("box_binary.stl"));
  EXPECT_EQ(ref.mesh.triangleCount(), 12u);
  EXPECT_EQ(ref.mesh.vertexCount(), 8u);  // welded
  EXPECT_TRUE(ref.report.warnings.empty());
  EXPECT_EQ(ref.report.open_edges, 0u);
  EXPECT_EQ(ref.report.inconsistent_edges, 0u);
  // Scaled to m: exact because every file coordinate is a float32-exact mm value.
  const sg::Aabb b = ref.mesh.bounds();
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(b.min[i], kLo[i]);
    EXPECT_DOUBLE_EQ(b.max[i], kHi[i]);
  }
  // Closed and outward: the volume is the box volume.
  EXPECT_NEAR(ref.mesh.signedVolume(), 0.020 * 0.020 * 0.0125, 1e-18);

  const auto want = canonical(ref.mesh);
  for (const char* f : {"box_ascii.stl", "box_solid_header.stl", "box.obj", "box.ply", "box_binary.ply"}) {
    SCOPED_TRACE(f);
    const auto m = sg::importMesh(data(f));
    EXPECT_EQ(m.mesh.vertexCount(), 8u);
    EXPECT_EQ(canonical(m.mesh), want);
    EXPECT_TRUE(m.report.warnings.empty());
  }
}

TEST(MeshImport, QuadsAreTriangulated) {
  const auto m = sg::importMesh(data("box_quads.obj"));
  EXPECT_EQ(m.mesh.triangleCount(), 12u);
  EXPECT_EQ(sg::MeshTopology(m.mesh).isClosedAndOriented(), true);
  EXPECT_NEAR(m.mesh.signedVolume(), 0.020 * 0.020 * 0.0125, 1e-18);
  EXPECT_NEAR(m.mesh.totalArea(), 2 * (0.020 * 0.020 + 2 * 0.020 * 0.0125), 1e-15);
}

TEST(MeshImport, ScaleAndPlacement) {
  sg::ImportOptions opt;
  opt.scale = 2e-3;  // pretend the file is in units of 2 mm
  opt.placement = sg::MeshPlacement::fromEulerXyzDeg(Vec3(1.0, -2.0, 0.5), Vec3(10.0, -35.0, 120.0));
  const auto placed = sg::importMesh(data("box_ascii.stl"), opt);
  const auto plain = sg::importMesh(data("box_ascii.stl"), withScale(1.0));

  // Independent rotation: successive rotations about the fixed x, y, z axes.
  auto rot = [](const Vec3& axis, double deg) {
    return Eigen::AngleAxisd(deg * std::numbers::pi / 180.0, axis).toRotationMatrix();
  };
  const seeddem::dem::Mat3 R = rot(Vec3::UnitZ(), 120.0) * rot(Vec3::UnitY(), -35.0) * rot(Vec3::UnitX(), 10.0);
  ASSERT_EQ(placed.mesh.triangleCount(), plain.mesh.triangleCount());
  for (size_t t = 0; t < plain.mesh.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 expect = R * (2e-3 * plain.mesh.vertex(t, k)) + Vec3(1.0, -2.0, 0.5);
      EXPECT_LT((placed.mesh.vertex(t, k) - expect).norm(), 1e-15);
    }
  for (size_t t = 0; t < plain.mesh.triangleCount(); ++t)
    EXPECT_LT((placed.mesh.normals()[t] - R * plain.mesh.normals()[t]).norm(), 1e-12);
  // A rotation keeps the volume; the scale multiplies it by 2^3 (box in 1 mm units = 5000 mm^3).
  EXPECT_NEAR(placed.mesh.signedVolume(), 8.0 * 20.0 * 20.0 * 12.5 * 1e-9, 1e-15);
}

TEST(MeshImport, DegenerateAndDuplicateTrianglesAreDroppedWithWarnings) {
  const auto m = sg::importMesh(data("box_degenerate_duplicate.stl"));
  EXPECT_EQ(m.report.file_triangles, 15u);
  EXPECT_EQ(m.report.degenerate_dropped, 1u);
  EXPECT_EQ(m.report.duplicate_dropped, 2u);  // same and reversed winding
  EXPECT_EQ(m.mesh.triangleCount(), 12u);
  EXPECT_EQ(m.mesh.vertexCount(), 8u);        // vertices of the dropped triangle removed
  EXPECT_EQ(m.report.open_edges, 0u);
  ASSERT_EQ(m.report.warnings.size(), 2u);
  EXPECT_NE(m.report.warnings[0].find("box_degenerate_duplicate.stl"), std::string::npos);
  EXPECT_NE(m.report.warnings[0].find("1 degenerate"), std::string::npos);
  EXPECT_NE(m.report.warnings[1].find("2 duplicate"), std::string::npos);
}

TEST(MeshImport, OpenEdgesAreReportedNotRefused) {
  const auto m = sg::importMesh(data("box_open_top.stl"));
  EXPECT_EQ(m.mesh.triangleCount(), 10u);
  EXPECT_EQ(m.report.open_edges, 4u);  // the rim of the missing top face
  ASSERT_EQ(m.report.warnings.size(), 1u);
  EXPECT_NE(m.report.warnings[0].find("4 open edges"), std::string::npos);
}

struct BadFile {
  const char* name;
  const char* expect;  // part of the message
  friend void PrintTo(const BadFile& b, std::ostream* os) { *os << b.name; }
};

class MalformedMesh : public ::testing::TestWithParam<BadFile> {};

TEST_P(MalformedMesh, ThrowsInputErrorNamingTheFile) {
  const BadFile& b = GetParam();
  try {
    (void)sg::importMesh(data(b.name));
    FAIL() << b.name << " was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(b.name), std::string::npos) << msg;
    EXPECT_NE(msg.find(b.expect), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, MalformedMesh,
    ::testing::Values(BadFile{"does_not_exist.stl", "not found"}, BadFile{"empty.stl", "empty"},
                      BadFile{"truncated_binary.stl", "declares 12 triangles"},
                      BadFile{"huge_count.stl", "declares 4000000000 triangles"},
                      BadFile{"short_binary.stl", "too short"}, BadFile{"nan_vertex.stl", "non-finite"},
                      BadFile{"ascii_truncated.stl", "could not be read"}, BadFile{"ascii_nan.stl", "non-finite"},
                      BadFile{"garbage.stl", "not an ASCII STL"}, BadFile{"solid_garbage.stl", "declares"},
                      BadFile{"empty_solid.stl", "no faces"}, BadFile{"nan_vertex.obj", "non-finite"},
                      BadFile{"bad_index.obj", "could not be read"}, BadFile{"lines_only.obj", "no triangles"},
                      BadFile{"huge_count.ply", "2000000000 'vertex'"},
                      BadFile{"huge_count_binary.ply", "2000000000 'vertex'"},
                      BadFile{"bad_index.ply", "refers to vertex 7000"},
                      BadFile{"negative_index.ply", "refers to vertex"},
                      BadFile{"no_end_header.ply", "end_header"}, BadFile{"truncated_binary.ply", "bytes follow"},
                      BadFile{"huge_extent.stl", "Check the scale"}, BadFile{"tiny_extent.stl", "Check the scale"},
                      BadFile{"box.xyz", "unsupported extension"}),
    [](const ::testing::TestParamInfo<BadFile>& info) {
      std::string n = info.param.name;
      std::replace_if(n.begin(), n.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
      return n;
    });

TEST(MeshImport, DirectoryAndBadOptionsAreRefused) {
  EXPECT_THROW((void)sg::importMesh(std::filesystem::path(SEEDDEM_TEST_DATA) / "meshes"), InputError);
  EXPECT_THROW((void)sg::importMesh(data("box_binary.stl"), withScale(0.0)), InputError);
  sg::ImportOptions shear;
  shear.placement.rotation(0, 1) = 0.5;
  EXPECT_THROW((void)sg::importMesh(data("box_binary.stl"), shear), InputError);
  sg::ImportOptions small;
  small.max_file_bytes = 100;
  EXPECT_THROW((void)sg::importMesh(data("box_binary.stl"), small), InputError);
}

TEST(MeshImport, ExtentLimitsFollowTheScale) {
  // The 200 m box is fine when the file is declared to be in units of 0.1 mm (20 m).
  const auto m = sg::importMesh(data("huge_extent.stl"), withScale(1e-4));
  EXPECT_NEAR(m.mesh.bounds().extent().maxCoeff(), 20.0, 1e-9);
}
