// Bullet (btDbvt) broadphase against the brute-force reference: identical
// candidate sets and identical contacts on random triangle soups (including
// axis-aligned flat triangles and exactly touching boxes on a dyadic grid)
// and on the generated meshes, static and moving, at several times.
#include "GeometryTestUtil.hpp"
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshWall.hpp"

#include <gtest/gtest.h>

namespace sg = seeddem::geometry;
using seeddem::dem::Motion;
using seeddem::dem::SphereView;
using seeddem::dem::Vec3;
using seeddem::dem::WallContact;

namespace {

/// Random soup in a 0.1 m cube: small and large triangles, some flat in an
/// axis plane (zero box thickness). With `grid`, coordinates are multiples
/// of 2^-10 m so that sphere and triangle boxes often touch exactly.
sg::TriangleMesh randomSoup(int n, uint64_t seed, bool grid) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto snap = [&](double x) { return grid ? std::round(x * 1024.0) / 1024.0 : x; };
  std::vector<Vec3> v;
  std::vector<sg::Triangle> t;
  while (static_cast<int>(t.size()) < n) {
    const Vec3 o(0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng));
    const double size = U(rng) < 0.1 ? 0.05 : 0.01;
    Vec3 p[3];
    for (auto& q : p) q = o + size * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    if (U(rng) < 0.2) {  // flat in an axis plane
      const int axis = static_cast<int>(3 * U(rng)) % 3;
      for (auto& q : p) q[axis] = o[axis];
    }
    for (auto& q : p) q = Vec3(snap(q.x()), snap(q.y()), snap(q.z()));
    if ((p[1] - p[0]).cross(p[2] - p[0]).norm() < 1e-8) continue;
    const auto base = static_cast<int32_t>(v.size());
    for (auto& q : p) v.push_back(q);
    t.push_back({base, base + 1, base + 2});
  }
  return sg::TriangleMesh(std::move(v), std::move(t));
}

std::vector<Motion> motions() {
  std::vector<Motion> out(4);
  out[1].velocity = Vec3(0.03, -0.01, 0.02);
  out[2].axis_point = Vec3(0.05, 0.05, 0.0);
  out[2].axis = Vec3(1.0, 0.5, 2.0);
  out[2].angular_speed = 1.3;
  out[3] = out[2];
  out[3].velocity = Vec3(-0.02, 0.0, 0.05);
  out[3].rotation_start = 0.1;
  return out;
}

void compareBroadphases(sg::MeshWall& wall, const Vec3& lo, const Vec3& hi, int spheres, uint64_t seed, bool grid) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (double t : {0.0, 0.13, 1.7}) {
    wall.setTime(t);
    std::vector<Vec3> x;
    std::vector<double> r;
    for (int i = 0; i < spheres; ++i) {
      Vec3 c = lo + (hi - lo).cwiseProduct(Vec3(U(rng), U(rng), U(rng)));
      double ri = 0.0005 + 0.006 * U(rng);
      if (grid) {
        c = Vec3(std::round(c.x() * 1024) / 1024, std::round(c.y() * 1024) / 1024, std::round(c.z() * 1024) / 1024);
        ri = std::max(1.0, std::round(ri * 1024)) / 1024;
      }
      x.push_back(wall.pose().apply(c));  // the scene moves with the wall
      r.push_back(ri);
    }
    std::vector<int32_t> a, b;
    size_t total = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      wall.candidates(x[i], r[i], sg::Broadphase::Bullet, a);
      wall.candidates(x[i], r[i], sg::Broadphase::BruteForce, b);
      ASSERT_EQ(a, b) << "sphere " << i << " at t = " << t;
      total += a.size();
    }
    EXPECT_GT(total, x.size() / 4) << "too few candidates for a meaningful test";
    std::vector<WallContact> ca, cb;
    wall.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), ca, sg::Broadphase::Bullet);
    wall.contacts(SphereView{x, r}, 0, static_cast<int32_t>(x.size()), cb, sg::Broadphase::BruteForce);
    ASSERT_EQ(ca.size(), cb.size());
    for (size_t i = 0; i < ca.size(); ++i) ASSERT_TRUE(sg::test::sameContact(ca[i], cb[i])) << i;
  }
}

}  // namespace

TEST(Broadphase, BulletEqualsBruteForceOnRandomSoups) {
  for (bool grid : {false, true}) {
    const sg::TriangleMesh soup = randomSoup(3000, grid ? 2 : 1, grid);
    uint64_t seed = 10;
    for (const Motion& m : motions()) {
      SCOPED_TRACE(testing::Message() << "grid " << grid << " motion speed " << m.angular_speed);
      sg::MeshWall wall(soup, 0, m);
      compareBroadphases(wall, Vec3::Constant(-0.01), Vec3::Constant(0.11), 3000, ++seed, grid);
    }
  }
}

TEST(Broadphase, BulletEqualsBruteForceOnGeneratedMeshes) {
  const auto meter = sg::makeSeedMeter();
  const sg::TriangleMesh cylinder = sg::makeReposeCylinder();
  struct Case {
    const sg::TriangleMesh* mesh;
    Vec3 lo, hi;
  };
  const Case cases[] = {{&cylinder, {-0.03, -0.03, -0.01}, {0.03, 0.03, 0.41}},
                        {&meter.plate, {-0.105, -0.005, -0.105}, {0.105, 0.008, 0.105}},
                        {&meter.seed_box, {-0.05, -0.21, -0.09}, {0.05, 0.0, 0.08}}};
  uint64_t seed = 100;
  for (const Case& c : cases)
    for (const Motion& m : motions()) {
      sg::MeshWall wall(*c.mesh, 0, m);
      compareBroadphases(wall, c.lo, c.hi, 2000, ++seed, false);
    }
}
