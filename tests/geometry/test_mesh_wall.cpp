// MeshWall contacts against analytic references: one contact per smooth
// patch on tessellated planes (shared edge, shared vertex, 2000 irregular
// triangles), convex box edges and corners (one contact), concave corners
// (one per face), moving walls (pose and velocity), ordering, ranges and
// thread safety.
#include "GeometryTestUtil.hpp"
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshWall.hpp"
#include "geometry/SphereTriangle.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <thread>

namespace sg = seeddem::geometry;
using sg::test::planeContact;
using seeddem::dem::Motion;
using seeddem::dem::SphereView;
using seeddem::dem::Vec3;
using seeddem::dem::WallContact;

namespace {

std::vector<WallContact> contactsOf(const sg::MeshWall& w, const std::vector<Vec3>& x, const std::vector<double>& r,
                                    sg::Broadphase bp = sg::Broadphase::Bullet) {
  std::vector<WallContact> out;
  w.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), out, bp);
  return out;
}

/// Single sphere helper.
std::vector<WallContact> contactsOf(const sg::MeshWall& w, const Vec3& x, double r) {
  return contactsOf(w, std::vector<Vec3>{x}, std::vector<double>{r});
}

/// Expects exactly the analytic plane contact, within `rel` relative.
void expectPlane(const std::vector<WallContact>& got, const Vec3& c, double r, const Vec3& o, const Vec3& n,
                 double rel = 1e-9) {
  const auto want = planeContact(c, r, o, n);
  ASSERT_TRUE(want.has_value());
  ASSERT_EQ(got.size(), 1u) << "centre " << c.transpose();
  EXPECT_NEAR(got[0].overlap, want->overlap, rel * want->overlap);
  EXPECT_LT((got[0].normal - want->normal).norm(), rel);
  EXPECT_LT((got[0].point - want->point).norm(), rel * r);
}

/// Number of triangles within distance r of c (what a per-triangle contact
/// model would report): shows that a test case really straddles facets.
int touchedTriangles(const sg::MeshWall& w, const Vec3& c, double r) {
  std::vector<int32_t> cand;
  w.candidates(c, r, sg::Broadphase::BruteForce, cand);
  int n = 0;
  for (int32_t t : cand) {
    const auto& m = w.mesh();
    Vec3 q = sg::closestPointOnTriangle(c, m.vertex(static_cast<size_t>(t), 0), m.vertex(static_cast<size_t>(t), 1),
                                        m.vertex(static_cast<size_t>(t), 2))
                 .point;
    if ((q - c).norm() < r) ++n;
  }
  return n;
}

}  // namespace

TEST(MeshWall, SphereOnSharedEdgeOfTwoCoplanarTrianglesGetsOnePlaneContact) {
  // Square [-1, 1]^2 cm in z = 0, split along its diagonal.
  const double h = 0.01;
  sg::TriangleMesh sq({{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}}, {{0, 1, 2}, {0, 2, 3}});
  const sg::MeshWall wall(sq, 0);
  const double r = 0.004;
  for (double s : {-0.5, -0.1, 0.0, 0.2, 0.45}) {
    for (double height : {0.0031, 0.001, 0.00399}) {
      const Vec3 c(s * h, s * h, height);  // on the diagonal
      const auto got = contactsOf(wall, c, r);
      EXPECT_EQ(touchedTriangles(wall, c, r), 2);
      expectPlane(got, c, r, Vec3::Zero(), Vec3::UnitZ());
      EXPECT_EQ(got[0].patch, 0);
      EXPECT_EQ(got[0].sphere, 0);
      EXPECT_EQ(got[0].wall_velocity, Vec3::Zero());
    }
  }
  // Same force as on one big triangle containing the point.
  sg::TriangleMesh one({{-h, -h, 0}, {3 * h, -h, 0}, {-h, 3 * h, 0}}, {{0, 1, 2}});
  const sg::MeshWall single(one, 0);
  const Vec3 c(0.001, 0.001, 0.002);
  EXPECT_EQ(contactsOf(single, c, r)[0].overlap, contactsOf(wall, c, r)[0].overlap);
  // From below (the mesh is two-sided): normal -z.
  expectPlane(contactsOf(wall, Vec3(0.002, 0.002, -0.001), r), Vec3(0.002, 0.002, -0.001), r, Vec3::Zero(),
              -Vec3::UnitZ());
}

TEST(MeshWall, SphereOverVertexSharedBySixTrianglesGetsOnePlaneContact) {
  // Regular hexagon fan around the origin in the plane z = 0.002 tilted by a rotation.
  std::vector<Vec3> v = {Vec3::Zero()};
  std::vector<sg::Triangle> t;
  for (int k = 0; k < 6; ++k) v.emplace_back(0.01 * std::cos(k * std::numbers::pi / 3), 0.01 * std::sin(k * std::numbers::pi / 3), 0.0);
  for (int k = 0; k < 6; ++k) t.push_back({0, 1 + k, 1 + (k + 1) % 6});
  sg::TriangleMesh fan(v, t);
  seeddem::dem::RigidPose pose;
  pose.R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  pose.p = Vec3(0.01, -0.02, 0.002);
  fan.transform(pose);
  const sg::MeshWall wall(fan, 0);
  const Vec3 n = pose.R * Vec3::UnitZ();
  const double r = 0.003;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    // Above the vertex (i == 0) or near it.
    const Vec3 local = i == 0 ? Vec3(0, 0, 0.0015) : Vec3(0.0015 * U(rng), 0.0015 * U(rng), 0.0015 + 0.0014 * U(rng));
    const Vec3 c = pose.apply(local);
    if (i == 0) {
      EXPECT_EQ(touchedTriangles(wall, c, r), 6);
    }
    expectPlane(contactsOf(wall, c, r), c, r, pose.p, n);
  }
}

TEST(MeshWall, IrregularFlatSquareOf2000TrianglesActsAsOnePlane) {
  sg::TriangleMesh sq = sg::test::jitteredSquare(33, 0.05, 0.25, 42);  // 2048 triangles, 10 cm square
  ASSERT_EQ(sq.triangleCount(), 2048u);
  // A valid triangulation of the square: every facet faces +z and the areas add up.
  for (const Vec3& n : sq.normals()) ASSERT_GT(n.z(), 0.99);
  EXPECT_NEAR(sq.totalArea(), 0.1 * 0.1, 1e-15);
  seeddem::dem::RigidPose pose;
  pose.R = Eigen::AngleAxisd(-1.1, Vec3(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
  pose.p = Vec3(0.2, 0.1, -0.3);
  sq.transform(pose);
  const sg::MeshWall wall(sq, 3);
  EXPECT_EQ(wall.patches().count, 1);
  EXPECT_EQ(wall.material(), 3);
  const Vec3 n = pose.R * Vec3::UnitZ();

  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 3000; ++i) {
    const double ri = 0.001 + 0.004 * U(rng);
    const double lim = 0.05 - ri;
    const Vec3 local(lim * (2 * U(rng) - 1), lim * (2 * U(rng) - 1), ri * (0.02 + 0.97 * U(rng)));
    x.push_back(pose.apply(local));
    r.push_back(ri);
  }
  const auto got = contactsOf(wall, x, r);
  ASSERT_EQ(got.size(), x.size());
  int multi = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    ASSERT_EQ(got[i].sphere, static_cast<int32_t>(i));
    EXPECT_EQ(got[i].patch, 0);
    expectPlane({got[i]}, x[i], r[i], pose.p, n);
    if (i % 10 == 0 && touchedTriangles(wall, x[i], r[i]) > 1) ++multi;
  }
  EXPECT_GT(multi, 200);  // most of the 300 checked spheres straddle several facets
}

TEST(MeshWall, SlidingAcrossManyFacetsKeepsOnePatchAndAConstantOverlap) {
  const sg::MeshWall wall(sg::test::jitteredSquare(33, 0.05, 0.25, 5), 0);
  ASSERT_EQ(wall.patches().count, 1);
  const double r = 0.0044, height = 0.0043;
  for (int k = 0; k <= 2000; ++k) {
    const double s = -0.045 + 0.09 * k / 2000.0;
    const Vec3 c(s, 0.3 * s + 0.001, height);
    const auto got = contactsOf(wall, c, r);
    ASSERT_EQ(got.size(), 1u) << k;
    EXPECT_EQ(got[0].patch, 0);
    EXPECT_NEAR(got[0].overlap, r - height, 1e-9 * (r - height));
  }
}

TEST(MeshWall, ConvexBoxEdgesAndCornersGiveOneContact) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(0.02, 0.03, 0.01);
  const sg::MeshWall wall(sg::makeBox(lo, hi), 0);
  EXPECT_EQ(wall.patches().count, 6);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double r = 0.004;
  int tested = 0, edge_or_corner = 0;
  while (tested < 3000) {
    const Vec3 c = lo - Vec3::Constant(r) + (hi - lo + Vec3::Constant(2 * r)).cwiseProduct(Vec3(U(rng), U(rng), U(rng)));
    if ((c.array() > lo.array()).all() && (c.array() < hi.array()).all()) continue;  // inside the solid
    const Vec3 q = sg::test::closestOnBox(c, lo, hi);
    const double d = (c - q).norm();
    if (d >= r || d < 1e-6) continue;
    ++tested;
    const int outside_axes = static_cast<int>(((c.array() < lo.array()) || (c.array() > hi.array())).count());
    if (outside_axes > 1) ++edge_or_corner;
    const auto got = contactsOf(wall, c, r);
    ASSERT_EQ(got.size(), 1u) << "centre " << c.transpose() << " outside on " << outside_axes << " axes";
    EXPECT_NEAR(got[0].overlap, r - d, 1e-9 * r);
    EXPECT_LT((got[0].point - q).norm(), 1e-9 * r);
    EXPECT_LT((got[0].normal - (c - q) / d).norm(), 1e-9);
  }
  EXPECT_GT(edge_or_corner, 300);
}

TEST(MeshWall, ConcaveCornerGivesOneContactPerFace) {
  // Inside of a box: the flipped box seen from within (floor, walls, ceiling).
  const Vec3 lo(0.0, 0.0, 0.0), hi(0.02, 0.03, 0.025);
  sg::TriangleMesh room = sg::makeBox(lo, hi);
  room.flip();
  const sg::MeshWall wall(room, 0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double r = 0.005;
  const Vec3 normals[6] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  const Vec3 points[6] = {lo, hi, lo, hi, lo, hi};
  int corners = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 c = lo + (hi - lo).cwiseProduct(Vec3(U(rng), U(rng), U(rng)));
    std::vector<sg::test::PlaneContact> want;
    for (int f = 0; f < 6; ++f)
      if (auto pc = planeContact(c, r, points[f], normals[f])) want.push_back(*pc);
    const auto got = contactsOf(wall, c, r);
    ASSERT_EQ(got.size(), want.size()) << c.transpose();
    if (want.size() >= 3) ++corners;
    // Match by normal (patch ids are an implementation detail).
    for (const auto& w : want) {
      const auto it = std::find_if(got.begin(), got.end(), [&](const WallContact& g) { return (g.normal - w.normal).norm() < 1e-9; });
      ASSERT_NE(it, got.end());
      EXPECT_NEAR(it->overlap, w.overlap, 1e-9 * r);
      EXPECT_LT((it->point - w.point).norm(), 1e-9 * r);
    }
  }
  EXPECT_GT(corners, 10);
}

TEST(MeshWall, MovingWallEqualsStaticWallAtThePose) {
  // A box and a generated cylinder, translating and rotating, at several times:
  // contacts equal those of the static mesh moved to pose(t) (to rounding),
  // and the wall velocity is v + omega x (x - c(t)).
  Motion m;
  m.velocity = Vec3(0.01, -0.02, 0.003);
  m.axis_point = Vec3(0.005, 0.01, 0.0);
  m.axis = Vec3(0.2, 1.0, -0.3);
  m.angular_speed = 3.0;
  m.rotation_start = 0.1;
  m.translation_stop = 0.5;
  for (const sg::TriangleMesh& mesh : {sg::makeBox({-0.01, -0.01, -0.01}, {0.01, 0.02, 0.015}),
                                       sg::makeTube(0.01, 0.012, -0.02, 0.03, 48)}) {
    sg::MeshWall moving(mesh, 0, m);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> U(-0.04, 0.04);
    for (double t : {0.0, 0.05, 0.3, 0.7}) {
      moving.setTime(t);
      sg::TriangleMesh placed = mesh;
      placed.transform(m.poseAt(t));
      const sg::MeshWall fixed(placed, 0);
      std::vector<Vec3> x;
      std::vector<double> r;
      for (int i = 0; i < 4000; ++i) {
        x.push_back(m.poseAt(t).apply(Vec3(U(rng), U(rng), U(rng))));
        r.push_back(0.004);
      }
      const auto a = contactsOf(moving, x, r), b = contactsOf(fixed, x, r);
      ASSERT_EQ(a.size(), b.size()) << t;
      EXPECT_GT(a.size(), 100u);
      const Vec3 w = m.angular_speed * m.axis.normalized();
      for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].sphere, b[i].sphere);
        EXPECT_EQ(a[i].patch, b[i].patch);
        EXPECT_NEAR(a[i].overlap, b[i].overlap, 1e-12);
        EXPECT_LT((a[i].point - b[i].point).norm(), 1e-12);
        EXPECT_LT((a[i].normal - b[i].normal).norm(), 1e-9);
        Vec3 v = Vec3::Zero();
        if (t < m.translation_stop) v += m.velocity;
        if (t >= m.rotation_start) v += w.cross(a[i].point - (m.axis_point + m.displacement(t)));
        EXPECT_LT((a[i].wall_velocity - v).norm(), 1e-12);
      }
    }
  }
}

TEST(MeshWall, RotatingSeedPlateWallVelocityIsOmegaCrossR) {
  const auto parts = sg::makeSeedMeter();
  Motion m;
  m.axis = Vec3::UnitY();
  m.angular_speed = 25.0 * 2.0 * std::numbers::pi / 60.0;  // 25 rpm [rad/s]
  sg::MeshWall plate(parts.plate, 0, m);
  const double t = 0.32;  // 0.84 rad: 3.47 hole pitches, so no hole sits where hole 0 was
  plate.setTime(t);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double r = 0.003;
  for (int i = 0; i < 500; ++i) {
    // Seed side (y < 0), at radii 20..70 mm where the face has no holes.
    const double rad = 0.02 + 0.05 * U(rng), phi = 2.0 * std::numbers::pi * U(rng), gap = r * (0.05 + 0.9 * U(rng));
    const Vec3 c(rad * std::cos(phi), -gap, rad * std::sin(phi));
    const auto got = contactsOf(plate, c, r);
    expectPlane(got, c, r, Vec3::Zero(), -Vec3::UnitY());
    const Vec3 omega_x_r = (m.angular_speed * Vec3::UnitY()).cross(got[0].point);
    EXPECT_LT((got[0].wall_velocity - omega_x_r).norm(), 1e-12);
    EXPECT_NEAR(got[0].wall_velocity.norm(), m.angular_speed * rad, 1e-12);
  }
  // A hole centre moves with the plate: a 2 mm sphere in the plate plane at
  // the rotated centre of hole 0 touches nothing (hole radius 2.75 mm), at
  // the unrotated one it cuts the plate.
  const double a0 = std::numbers::pi / 26.0;  // hole 0 at half a pitch from +x
  const Vec3 h0(0.08 * std::cos(a0), 0.0015, 0.08 * std::sin(a0));
  EXPECT_TRUE(contactsOf(plate, plate.pose().apply(h0), 0.002).empty());
  EXPECT_FALSE(contactsOf(plate, h0, 0.002).empty());
}

TEST(MeshWall, RangesOrderingAndThreadSafety) {
  const auto parts = sg::makeSeedMeter();
  Motion m;
  m.axis = Vec3::UnitY();
  m.angular_speed = 2.0;
  sg::MeshWall plate(parts.plate, 0, m);
  plate.setTime(0.2);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 20000; ++i) {
    x.emplace_back(0.1 * U(rng), 0.006 * U(rng), 0.1 * U(rng));
    r.push_back(0.002 + 0.002 * U(rng));
  }
  const SphereView view{x, r};
  std::vector<WallContact> serial;
  plate.contacts(view, 0, static_cast<int32_t>(x.size()), serial);
  EXPECT_GT(serial.size(), 5000u);
  sg::test::expectOrdered(serial);

  // A range only reports its own spheres.
  std::vector<WallContact> part;
  plate.contacts(view, 100, 200, part);
  for (const auto& c : part) EXPECT_TRUE(c.sphere >= 100 && c.sphere < 200);
  EXPECT_EQ(part.size(), static_cast<size_t>(std::count_if(serial.begin(), serial.end(), [](const WallContact& c) {
              return c.sphere >= 100 && c.sphere < 200;
            })));
  EXPECT_THROW(plate.contacts(view, 0, static_cast<int32_t>(x.size()) + 1, part), std::out_of_range);

  // Four threads on disjoint ranges, concurrently, give the serial result.
  const int nth = 4;
  std::vector<std::vector<WallContact>> per(nth);
  std::vector<std::thread> th;
  const auto n = static_cast<int32_t>(x.size());
  for (int k = 0; k < nth; ++k)
    th.emplace_back([&, k] { plate.contacts(view, n * k / nth, n * (k + 1) / nth, per[static_cast<size_t>(k)]); });
  for (auto& t : th) t.join();
  std::vector<WallContact> joined;
  for (const auto& p : per) joined.insert(joined.end(), p.begin(), p.end());
  ASSERT_EQ(joined.size(), serial.size());
  for (size_t i = 0; i < serial.size(); ++i) EXPECT_TRUE(sg::test::sameContact(joined[i], serial[i])) << i;
}

TEST(MeshWall, RejectsBadInput) {
  EXPECT_THROW(sg::MeshWall(sg::TriangleMesh(), 0), seeddem::dem::InputError);
  sg::TriangleMesh flat({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});  // zero area
  EXPECT_THROW(sg::MeshWall(flat, 0), seeddem::dem::InputError);
  Motion bad;
  bad.angular_speed = 1.0;
  bad.axis = Vec3::Zero();
  EXPECT_THROW(sg::MeshWall(sg::makeBox(Vec3::Zero(), Vec3::Ones()), 0, bad), seeddem::dem::InputError);
  const sg::MeshWall ok(sg::makeBox(Vec3::Zero(), Vec3::Ones()), 0);
  EXPECT_NE(ok.describe().find("12 triangles, 6 patches"), std::string::npos) << ok.describe();
}

TEST(MeshWall, DisplacementBoundCoversEveryVertexPathAndIsTightForRotation) {
  const sg::TriangleMesh plate = sg::makeSeedMeter().plate;
  Motion m;
  m.axis = Vec3::UnitY();
  m.angular_speed = -2.6;  // [rad/s]
  m.rotation_start = 0.2;
  m.velocity = Vec3(0.0, 0.0, 0.003);
  m.translation_stop = 0.5;
  sg::MeshWall wall(plate, 0, m);
  for (auto [t0, t1] : {std::pair{0.0, 0.1}, {0.1, 0.3}, {0.4, 0.9}, {1.0, 1.0}}) {
    const double bound = wall.displacementBound(t0, t1);
    double longest = 0.0;
    const int steps = 2000;
    for (size_t v = 0; v < plate.vertexCount(); v += 7) {
      double path = 0.0;
      Vec3 prev = m.poseAt(t0).apply(plate.vertices()[v]);
      for (int k = 1; k <= steps; ++k) {
        const Vec3 x = m.poseAt(t0 + (t1 - t0) * k / steps).apply(plate.vertices()[v]);
        path += (x - prev).norm();
        prev = x;
      }
      longest = std::max(longest, path);
    }
    EXPECT_GE(bound, longest * (1 - 1e-12)) << t0 << " " << t1;
    EXPECT_LE(bound, longest + 0.003 * (t1 - t0) + 1e-9) << t0 << " " << t1;  // rim vertices: |omega| R T
  }
  const sg::MeshWall fixed(plate, 0);
  EXPECT_EQ(fixed.displacementBound(0.0, 10.0), 0.0);
}

TEST(MeshWall, SetMotionReposesAndContactsForMatchesContacts) {
  const sg::TriangleMesh box = sg::makeBox({-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01});
  sg::MeshWall wall(box, 0);
  wall.setTime(0.4);
  Motion lift;  // starts lifting at t = 0.4: no jump at the current time
  lift.velocity = Vec3(0, 0, 0.01);
  lift.translation_start = 0.4;
  wall.setMotion(lift);
  EXPECT_EQ(wall.pose().p, Vec3::Zero());
  wall.setTime(1.4);
  EXPECT_LT((wall.pose().p - Vec3(0, 0, 0.01)).norm(), 1e-15);
  Motion spin;
  spin.angular_speed = 1.0;
  spin.axis = Vec3::Zero();
  EXPECT_THROW(wall.setMotion(spin), seeddem::dem::InputError);

  spin.axis = Vec3::UnitZ();
  spin.rotation_start = 1.4;
  wall.setMotion(spin);
  wall.setTime(2.0);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-0.02, 0.02);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 3000; ++i) {
    x.emplace_back(U(rng), U(rng), U(rng));
    r.push_back(0.003);
  }
  std::vector<WallContact> all, listed;
  wall.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), all);
  std::vector<int32_t> list(x.size());
  for (size_t i = 0; i < x.size(); ++i) list[i] = static_cast<int32_t>(i);
  wall.contactsFor(SphereView{x, r}, list, listed);
  ASSERT_EQ(all.size(), listed.size());
  EXPECT_GT(all.size(), 500u);
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_TRUE(sg::test::sameContact(all[i], listed[i]));
    EXPECT_EQ(all[i].wall_angular_velocity, Vec3(0, 0, 1.0));
  }
}

// The candidate cache used directly, outside the solver's guarantees:
// prepared for 4 000 spheres near the tube wall, then each sphere moved by up
// to 4 x the margin (most beyond it: those must fall back to the tree) and
// the tube itself moved and re-posed by a new motion. contactsFor() must
// equal a fresh brute-force query of every sphere.
TEST(MeshWall, CandidateCacheIsExactForAnyMovementAndMotionChange) {
  // Fine triangles (2 mm rings) so that a move past the margin reaches
  // triangles the prepared set does not hold.
  sg::MeshWall wall(sg::makeTube(0.025, 0.028, 0.0, 0.2, 96, 100), 0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 4000; ++i) {
    const double a = 2.0 * std::numbers::pi * U(rng), rho = 0.018 + 0.008 * U(rng);
    x.emplace_back(rho * std::cos(a), rho * std::sin(a), 0.2 * U(rng));
    r.push_back(0.002 + 0.003 * U(rng));
  }
  std::vector<int32_t> list(x.size());
  for (size_t i = 0; i < x.size(); ++i) list[i] = static_cast<int32_t>(i);
  const double margin = 0.0004;
  wall.setTime(0.0);
  wall.prepareCandidates(SphereView{x, r}, list, margin);
  for (auto& p : x) {
    Vec3 d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    p += d.normalized() * (4.0 * margin * U(rng));
  }
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {  // the tube starts lifting: spheres move relative to it
      Motion lift;
      lift.velocity = Vec3(0, 0, 0.01);
      lift.translation_start = 0.0;
      wall.setMotion(lift);
      wall.setTime(0.08);  // 0.8 mm
    }
    std::vector<WallContact> cached, fresh;
    wall.contactsFor(SphereView{x, r}, list, cached);
    wall.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), fresh, sg::Broadphase::BruteForce);
    ASSERT_EQ(cached.size(), fresh.size()) << "pass " << pass;
    EXPECT_GT(fresh.size(), 500u);
    for (size_t i = 0; i < fresh.size(); ++i) EXPECT_TRUE(sg::test::sameContact(cached[i], fresh[i])) << i;
  }
}
