// Parametric generators: closed, outward-oriented parts whose volumes match
// closed forms of the polygonal shapes; the committed files in meshes/ are
// exactly what the generators write; device.toml is consistent with them.
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshImport.hpp"
#include "geometry/MeshTopology.hpp"
#include "geometry/MeshWall.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>

#include <unistd.h>

#if __has_include(<toml++/toml.h>)
#include <toml++/toml.h>
#define SEEDDEM_HAVE_TOML 1
#endif

#ifndef SEEDDEM_SOURCE_DIR
#error "SEEDDEM_SOURCE_DIR must point to the source tree"
#endif

namespace sg = seeddem::geometry;
namespace fs = std::filesystem;
using seeddem::dem::SphereView;
using seeddem::dem::Vec3;
using seeddem::dem::WallContact;
constexpr double kPi = std::numbers::pi;

namespace {

/// Area of a regular n-gon inscribed in a circle of radius r.
double ngonArea(int n, double r) { return 0.5 * n * r * r * std::sin(2.0 * kPi / n); }

void expectClosed(const sg::TriangleMesh& m) {
  const sg::MeshTopology topo(m);
  EXPECT_EQ(topo.openEdgeCount(), 0u);
  EXPECT_EQ(topo.nonManifoldEdgeCount(), 0u);
  EXPECT_EQ(topo.inconsistentEdgeCount(), 0u);
  EXPECT_GT(m.signedVolume(), 0.0);  // outward normals
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("seeddem_geometry_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(MeshGenerators, ReposeCylinderAndFloor) {
  const sg::ReposeMeshParams p;
  const sg::TriangleMesh cyl = sg::makeReposeCylinder(p);
  expectClosed(cyl);
  EXPECT_EQ(cyl.triangleCount(), static_cast<size_t>(8 * p.segments));
  const double ri = p.inner_diameter / 2, ro = ri + p.wall_thickness;
  EXPECT_NEAR(cyl.signedVolume(), (ngonArea(p.segments, ro) - ngonArea(p.segments, ri)) * p.height, 1e-15);
  // Vertices on the true circles (facet error R (1 - cos(pi/n)) = 13 um for R = 25 mm, n = 96).
  for (const Vec3& v : cyl.vertices()) {
    const double r = std::hypot(v.x(), v.y());
    EXPECT_TRUE(std::abs(r - ri) < 1e-15 || std::abs(r - ro) < 1e-15) << r;
  }
  EXPECT_NEAR(ri * (1 - std::cos(kPi / p.segments)), 1.34e-5, 1e-7);
  const sg::Aabb b = cyl.bounds();
  EXPECT_DOUBLE_EQ(b.min.z(), 0.0);
  EXPECT_DOUBLE_EQ(b.max.z(), 0.400);

  const sg::TriangleMesh floor = sg::makeReposeFloor(p);
  expectClosed(floor);
  EXPECT_NEAR(floor.signedVolume(), 0.4 * 0.4 * 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(floor.bounds().max.z(), 0.0);

  // The cylinder holds 1000 horse-tooth seeds: ~0.4 cm^3 each at packing 0.6.
  const double bulk = 1000 * 0.4e-6 / 0.6;
  EXPECT_GT(kPi * ri * ri * p.height, 1.15 * bulk);
}

TEST(MeshGenerators, SeedPlateVolumeHolesAndFaces) {
  const sg::SeedMeterParams p;
  const auto m = sg::makeSeedMeter(p);
  expectClosed(m.plate);
  const int M = p.hole_count * p.rim_segments_per_hole;
  const double face = ngonArea(M, p.plate_diameter / 2);
  const double hole = ngonArea(p.hole_segments, p.hole_diameter / 2);
  EXPECT_NEAR(m.plate.signedVolume(), p.plate_thickness * (face - p.hole_count * hole), 1e-9 * face * p.plate_thickness);
  // Seed-side face: every triangle faces -y (a folded triangle would face +y) and the areas add up.
  double area = 0.0;
  for (size_t t = 0; t < m.plate.triangleCount(); ++t) {
    const bool on_face = m.plate.vertex(t, 0).y() == 0.0 && m.plate.vertex(t, 1).y() == 0.0 && m.plate.vertex(t, 2).y() == 0.0;
    if (!on_face) continue;
    EXPECT_LT(m.plate.normals()[t].y(), -0.999999);
    area += m.plate.area(t);
  }
  EXPECT_NEAR(area, face - p.hole_count * hole, 1e-12);

  // Every hole is open where the parameters say: a 2 mm sphere in the plate's
  // mid-plane at a hole centre touches nothing, one halfway between two holes
  // on the hole circle cuts the plate.
  const sg::MeshWall wall(m.plate, 0);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int k = 0; k < p.hole_count; ++k) {
    const double a = 2 * kPi * (k + 0.5) / p.hole_count;
    x.emplace_back(p.hole_circle_radius * std::cos(a), p.plate_thickness / 2, p.hole_circle_radius * std::sin(a));
    const double b = 2 * kPi * k / p.hole_count;
    x.emplace_back(p.hole_circle_radius * std::cos(b), p.plate_thickness / 2, p.hole_circle_radius * std::sin(b));
    r.push_back(0.002);
    r.push_back(0.002);
  }
  std::vector<WallContact> c;
  wall.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), c);
  std::vector<int> per(x.size(), 0);
  for (const auto& w : c) ++per[static_cast<size_t>(w.sphere)];
  for (size_t i = 0; i < x.size(); ++i) EXPECT_EQ(per[i] > 0, i % 2 == 1) << "sphere " << i;
}

TEST(MeshGenerators, BlindHolesAreClosedRecesses) {
  sg::SeedMeterParams p;
  p.hole_depth = 0.0015;
  const auto m = sg::makeSeedMeter(p);
  expectClosed(m.plate);
  const int M = p.hole_count * p.rim_segments_per_hole;
  const double face = ngonArea(M, p.plate_diameter / 2);
  const double hole = ngonArea(p.hole_segments, p.hole_diameter / 2);
  EXPECT_NEAR(m.plate.signedVolume(), p.plate_thickness * face - p.hole_count * p.hole_depth * hole, 1e-9 * face * p.plate_thickness);
  EXPECT_EQ(sg::groupSurfacePatches(m.plate, sg::MeshTopology(m.plate)).count, 3 + 2 * p.hole_count);
}

TEST(MeshGenerators, SeedBoxCoverAndChamber) {
  const sg::SeedMeterParams p;
  const auto m = sg::makeSeedMeter(p);
  expectClosed(m.seed_box);
  expectClosed(m.cover);
  const double W = p.chamber_width, T = p.box_wall_thickness, D = p.chamber_depth, g = p.plate_gap;
  const double slope = std::tan(p.floor_angle_deg * kPi / 180.0);
  // Chamber volume: W x integral over s = -y in [g, D] of (top - (low + s tan a)).
  const double chamber = W * ((p.chamber_top - p.chamber_floor_low) * (D - g) - slope * (D * D - g * g) / 2.0);
  EXPECT_NEAR(m.chamber_volume, chamber, 1e-15);
  // The U-profile's area is 2T (top - floor) + (W + 2T) T / cos(a), integrated over the same length.
  const double tz = T / std::cos(p.floor_angle_deg * kPi / 180.0);
  EXPECT_NEAR(m.seed_box.signedVolume(), 2 * T * chamber / W + (W + 2 * T) * tz * (D - g), 1e-13);
  const double floor_cover = p.chamber_floor_low + D * slope;
  EXPECT_NEAR(m.cover.signedVolume(), (W + 2 * T) * p.cover_thickness * (p.chamber_top - floor_cover + tz), 1e-15);

  // Room for 1000 mixed seeds (bulk ~0.67 L) with margin.
  EXPECT_GT(m.chamber_volume, 1.3 * 1000 * 0.4e-6 / 0.6);
  // The inlet is above the chamber and inside its walls.
  EXPECT_GT(m.inlet.min.z(), p.chamber_top);
  EXPECT_GE(m.inlet.min.x(), m.chamber.min.x());
  EXPECT_LE(m.inlet.max.x(), m.chamber.max.x());
  EXPECT_GE(m.inlet.min.y(), m.chamber.min.y());
  EXPECT_LE(m.inlet.max.y(), m.chamber.max.y());
  // The chamber opening faces the plate inside the plate's disc.
  for (double z : {m.chamber.min.z(), m.chamber.max.z()})
    EXPECT_LT(std::hypot(W / 2, z), p.plate_diameter / 2);
}

TEST(MeshGenerators, InconsistentParametersAreRefused) {
  auto fails = [](auto edit) {
    sg::SeedMeterParams p;
    edit(p);
    EXPECT_THROW((void)sg::makeSeedMeter(p), seeddem::dem::InputError);
  };
  fails([](auto& p) { p.hole_circle_radius = 0.098; });  // holes cut the rim
  fails([](auto& p) { p.hole_count = 80; });              // 6.3 mm pitch: holes (5.5 mm) nearly touch
  fails([](auto& p) { p.chamber_width = 0.15; });         // opening beyond the plate
  fails([](auto& p) { p.chamber_top = -0.05; });          // top below the floor
  fails([](auto& p) { p.hole_diameter = -1.0; });
  fails([](auto& p) { p.floor_angle_deg = 85.0; });
  sg::ReposeMeshParams r;
  r.segments = 2;
  EXPECT_THROW((void)sg::makeReposeCylinder(r), seeddem::dem::InputError);
}

TEST(MeshGenerators, CommittedMeshesAreTheGeneratorOutput) {
  const fs::path repo = fs::path(SEEDDEM_SOURCE_DIR) / "meshes";
  const fs::path tmp = tempDir("regen");
  sg::writeReposeMeshes(tmp / "repose");
  sg::writeSeedMeter(tmp / "seed_meter");
  for (const char* f : {"repose/cylinder.stl", "repose/floor.stl", "seed_meter/plate.stl", "seed_meter/seed_box.stl",
                        "seed_meter/cover.stl", "seed_meter/device.toml"}) {
    SCOPED_TRACE(f);
    ASSERT_TRUE(fs::exists(repo / f)) << "regenerate with seeddem_generate_meshes";
    EXPECT_TRUE(slurp(repo / f) == slurp(tmp / f)) << "meshes/" << f << " is stale: run seeddem_generate_meshes";
  }
  // Round trip through the importer: same closed meshes, in m.
  const auto plate = sg::importMesh(tmp / "seed_meter/plate.stl");
  EXPECT_TRUE(plate.report.warnings.empty());
  EXPECT_EQ(plate.mesh.triangleCount(), sg::makeSeedMeter().plate.triangleCount());
  EXPECT_NEAR(plate.mesh.signedVolume(), sg::makeSeedMeter().plate.signedVolume(), 1e-6 * plate.mesh.signedVolume());
  fs::remove_all(tmp);
}

#ifdef SEEDDEM_HAVE_TOML
TEST(MeshGenerators, DeviceTomlDescribesLoadableClosedParts) {
  const fs::path dir = fs::path(SEEDDEM_SOURCE_DIR) / "meshes" / "seed_meter";
  const toml::table doc = toml::parse_file((dir / "device.toml").string());
  const toml::array* parts = doc["parts"].as_array();
  ASSERT_NE(parts, nullptr);
  ASSERT_EQ(parts->size(), 3u);
  int rotating = 0;
  for (const auto& node : *parts) {
    const toml::table& part = *node.as_table();
    const std::string name = part["name"].value_or(std::string());
    SCOPED_TRACE(name);
    const std::string material = part["material"].value_or(std::string());
    EXPECT_TRUE(doc["materials"][material].is_table()) << "material " << material << " not defined";
    sg::ImportOptions opt;
    opt.scale = part["scale"].value_or(0.0);
    const auto m = sg::importMesh(dir / part["file"].value_or(std::string()), opt);
    EXPECT_EQ(m.report.open_edges, 0u);
    EXPECT_EQ(m.report.inconsistent_edges, 0u);
    EXPECT_TRUE(m.report.warnings.empty());
    const std::string type = part["motion"]["type"].value_or(std::string());
    if (type == "rotation") {
      ++rotating;
      EXPECT_EQ(name, "plate");
      EXPECT_EQ(part["motion"]["speed_rpm"].value_or(0.0), 25.0);
      EXPECT_EQ(part["motion"]["axis"][1].value_or(0.0), 1.0);
    } else {
      EXPECT_EQ(type, "static");
    }
  }
  EXPECT_EQ(rotating, 1);
  const auto* inlet_min = doc["inlet"]["min"].as_array();
  const auto* inlet_max = doc["inlet"]["max"].as_array();
  ASSERT_TRUE(inlet_min && inlet_max);
  for (size_t i = 0; i < 3; ++i) EXPECT_LT(inlet_min->at(i).value_or(0.0), inlet_max->at(i).value_or(0.0));
  EXPECT_GT(doc["inlet"]["min"][2].value_or(0.0), doc["chamber"]["max"][2].value_or(1.0));
}
#endif
