// Mesh walls in the solver against the analytic plane wall (dem::PlaneWall):
// a seed-sized sphere resting on 2 and on 2048 triangles carries its weight
// like on a plane; a sphere rolling and sliding across hundreds of facet
// edges follows the plane trajectory (the tangential history is kept across
// facets of one patch); a sphere bouncing in a closed mesh box follows the
// trajectory in a box of six planes.
#include "GeometryTestUtil.hpp"
#include "dem/ClumpTemplate.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Simulation.hpp"
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshWall.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace sg = seeddem::geometry;
namespace dem = seeddem::dem;
using dem::Vec3;

namespace {

/// Corn seed and plexiglass as in the source paper's Table 3 (docs/paper.md).
dem::MaterialTable seedAndPlexiglass(double e_wall) {
  dem::MaterialTable t;
  dem::Material seed{"seed", 1197.0, 1.37e8, 0.4};
  dem::Material pmma{"plexiglass", 2700.0, 2.5e10, 0.4};
  t.addMaterial(seed);
  t.addMaterial(pmma);
  dem::PairParameters ss;
  ss.restitution = 0.37;
  ss.static_friction = 0.2;
  t.setPair(0, 0, ss);
  dem::PairParameters sw;
  sw.restitution = e_wall;
  sw.static_friction = 0.459;
  sw.rolling_friction = 0.0;  // pure Hertz-Mindlin: rolling must follow from friction alone
  t.setPair(0, 1, sw);
  return t;
}

struct RunResult {
  Vec3 x, v, w;       // final body state
  double fn = 0.0;    // total normal force from walls on the body [N]
  int contacts = 0;   // wall contacts at the end
  double min_gap_x = 0.0;
};

/// One sphere of radius r [m] at x0 with v0, w0 among `walls`, run for T [s].
RunResult simulate(std::vector<std::unique_ptr<dem::Wall>> walls, double r, const Vec3& x0, const Vec3& v0, const Vec3& w0,
             double T, double e_wall, const std::function<void(const dem::Simulation&)>& each_step = {}) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;  // one sphere: no use for threads (and OpenMP spinning hurts under ctest -j)
  dem::Simulation sim(seedAndPlexiglass(e_wall), cfg);
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("sphere", {dem::SphereSpec{Vec3::Zero(), r}}));
  dem::BodyInit b;
  b.template_id = t;
  b.material = 0;
  b.position = x0;
  b.velocity = v0;
  b.angular_velocity = w0;
  sim.addBody(b);
  for (auto& w : walls) sim.addWall(std::move(w));
  sim.setTimeStep(0.5 * sim.estimateTimeStep(2.0).recommended, 2.0);
  const long steps = std::lround(T / sim.timeStep());
  for (long k = 0; k < steps; ++k) {
    sim.step();
    if (each_step) each_step(sim);
  }
  RunResult out;
  out.x = sim.bodies().x[0];
  out.v = sim.bodies().v[0];
  out.w = sim.bodies().omega[0];
  std::vector<dem::ContactRecord> c;
  sim.collectContacts(c);
  for (const auto& rec : c)
    if (rec.body_b < 0) {
      out.fn += rec.normal_force.norm();
      ++out.contacts;
    }
  return out;
}

std::vector<std::unique_ptr<dem::Wall>> one(std::unique_ptr<dem::Wall> w) {
  std::vector<std::unique_ptr<dem::Wall>> v;
  v.push_back(std::move(w));
  return v;
}

}  // namespace

TEST(MeshPhysics, SphereRestingOnTwoAnd2048TrianglesCarriesItsWeightLikeOnAPlane) {
  const double r = 0.0044;  // [m] a seed-sized sphere
  const double m = 1197.0 * 4.0 / 3.0 * 3.141592653589793 * r * r * r;
  const double h = 0.05;
  const sg::TriangleMesh two({{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}}, {{0, 1, 2}, {0, 2, 3}});
  const sg::TriangleMesh many = sg::test::jitteredSquare(33, h, 0.25, 17);
  // On the shared diagonal of the two triangles; over some vertex/edges of the fine mesh.
  const Vec3 x_two(0.01, 0.01, r), x_many = many.vertices()[16 * 33 + 16] + Vec3(0.0, 0.0, r);
  const RunResult plane = simulate(one(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1)), r,
                             Vec3(0.01, 0.01, r), Vec3::Zero(), Vec3::Zero(), 0.08, 0.3);
  const RunResult mesh2 = simulate(one(std::make_unique<sg::MeshWall>(two, 1)), r, x_two, Vec3::Zero(), Vec3::Zero(), 0.08, 0.3);
  const RunResult mesh_many =
      simulate(one(std::make_unique<sg::MeshWall>(many, 1)), r, x_many, Vec3::Zero(), Vec3::Zero(), 0.08, 0.3);
  const double weight = m * 9.81;
  EXPECT_NEAR(plane.fn, weight, 1e-3 * weight);  // settled
  for (const RunResult* run : {&mesh2, &mesh_many}) {
    EXPECT_EQ(run->contacts, 1);
    EXPECT_NEAR(run->fn, plane.fn, 1e-3 * plane.fn);
    EXPECT_NEAR(run->x.z(), plane.x.z(), 1e-9 * r);  // same Hertz overlap
  }
}

TEST(MeshPhysics, SphereRollingDownAnInclineAcrossManyFacetEdgesFollowsThePlane) {
  // A sphere rolling down a 20 deg incline: static friction (2/7) m g sin(a)
  // is carried by the tangential spring, so the history must survive every
  // facet edge it crosses (~1.6 mm facets, ~30 edges); a history reset would
  // drop the friction force for a few steps and change the trajectory.
  const double r = 0.003, h = 0.05, a = 20.0 * 3.141592653589793 / 180.0;
  sg::TriangleMesh many = sg::test::jitteredSquare(65, h, 0.25, 23);  // 8192 triangles
  seeddem::dem::RigidPose tilt;
  tilt.R = Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix();  // normal (sin a, 0, cos a): downhill is +x
  many.transform(tilt);
  const Vec3 n = tilt.R * Vec3::UnitZ();
  const Vec3 x0 = tilt.apply(Vec3(-0.04, 0.0, 0.9999 * r));  // uphill end of the square
  std::vector<size_t> plane_contacts, mesh_contacts;  // active contacts per step
  auto record = [](std::vector<size_t>& count) {
    return [&count](const dem::Simulation& sim) { count.push_back(sim.activeContactCount()); };
  };
  const RunResult plane = simulate(one(std::make_unique<dem::PlaneWall>(Vec3::Zero(), n, 1)), r, x0, Vec3::Zero(),
                                   Vec3::Zero(), 0.2, 0.5, record(plane_contacts));
  const RunResult mesh = simulate(one(std::make_unique<sg::MeshWall>(many, 1)), r, x0, Vec3::Zero(), Vec3::Zero(), 0.2,
                                  0.5, record(mesh_contacts));
  // Rolling without slip: a = 5/7 g sin(a); it travelled > 4 cm over the facets.
  EXPECT_GT((plane.x - x0).norm(), 0.04);
  EXPECT_NEAR(plane.v.norm(), 5.0 / 7.0 * 9.81 * std::sin(a) * 0.2, 0.02 * plane.v.norm());
  EXPECT_EQ(plane_contacts, mesh_contacts);  // never a second contact on a facet edge
  EXPECT_LT((mesh.x - plane.x).norm(), 1e-9);
  EXPECT_LT((mesh.v - plane.v).norm(), 1e-9);
  EXPECT_LT((mesh.w - plane.w).norm(), 1e-6);
}

TEST(MeshPhysics, SphereBouncingInAClosedMeshBoxFollowsSixPlanes) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(0.03, 0.04, 0.05);
  sg::TriangleMesh room = sg::makeBox(lo, hi);
  room.flip();  // seen from inside
  std::vector<std::unique_ptr<dem::Wall>> planes;
  for (int a = 0; a < 3; ++a) {
    planes.push_back(std::make_unique<dem::PlaneWall>(lo, Vec3::Unit(a), 1));
    planes.push_back(std::make_unique<dem::PlaneWall>(hi, -Vec3::Unit(a), 1));
  }
  const double r = 0.004;
  const Vec3 x0(0.012, 0.02, 0.04), v0(0.6, -0.35, -0.2), w0(5.0, -3.0, 8.0);
  const RunResult ref = simulate(std::move(planes), r, x0, v0, w0, 0.3, 0.7);
  const RunResult mesh = simulate(one(std::make_unique<sg::MeshWall>(room, 1)), r, x0, v0, w0, 0.3, 0.7);
  EXPECT_LT((mesh.x - ref.x).norm(), 1e-8);
  EXPECT_LT((mesh.v - ref.v).norm(), 1e-7);
  EXPECT_LT((mesh.w - ref.w).norm(), 1e-4);
  EXPECT_GT(ref.x.norm(), 0.0);
}

// A sphere set down at rest on a horizontal mesh moving at u: friction drags
// it until it rolls without slip on the moving surface. Angular momentum about
// the contact line is conserved (friction acts through it), so the closed
// form is v = (2/7) u for a solid sphere, and the contact point then moves
// with the wall.
TEST(MeshPhysics, SphereOnAMovingMeshEndsRollingWithTheSurface) {
  const double r = 0.004, u = 0.1;
  dem::Motion m;
  m.velocity = Vec3(u, 0, 0);
  auto belt = std::make_unique<sg::MeshWall>(sg::makeBox(Vec3(-0.3, -0.05, -0.01), Vec3(0.3, 0.05, 0.0)), 1, m);
  // Static overlap of the sphere's weight on the plexiglass (Hertz).
  const auto mt = seedAndPlexiglass(0.5);
  const double mass = 1197.0 * 4.0 / 3.0 * M_PI * r * r * r;
  const double d0 = std::pow(mass * 9.81 / (4.0 / 3.0 * mt.pair(0, 1).E_star * std::sqrt(r)), 2.0 / 3.0);
  const auto res = simulate(one(std::move(belt)), r, Vec3(0, 0, r - d0), Vec3::Zero(), Vec3::Zero(), 0.05, 0.5);
  EXPECT_NEAR(res.v.x(), 2.0 / 7.0 * u, 0.01 * 2.0 / 7.0 * u);
  // Contact point (bottom of the sphere) velocity v + w x (-r z) equals the wall's.
  const Vec3 vc = res.v + res.w.cross(Vec3(0, 0, -r));
  EXPECT_NEAR(vc.x(), u, 0.01 * u);
  EXPECT_EQ(res.contacts, 1);
}

// A flat three-sphere clump (it cannot roll) on a turning horizontal plate:
// once slip stops it is carried round with the plate's surface speed w x r.
TEST(MeshPhysics, ClumpOnATurningPlateGainsThePlateSurfaceSpeed) {
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(seedAndPlexiglass(0.5), cfg);
  const double r = 0.002, rho0 = 0.03, omega = 2.0;
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres(
      "flat", {{Vec3(0.003, 0, 0), r}, {Vec3(-0.0015, 0.0026, 0), r}, {Vec3(-0.0015, -0.0026, 0), r}}));
  dem::BodyInit b;
  b.template_id = t;
  b.material = 0;
  b.position = Vec3(rho0, 0, r - 1e-6);
  sim.addBody(b);
  dem::Motion m;
  m.axis = Vec3::UnitZ();
  m.angular_speed = omega;
  sim.addWall(std::make_unique<sg::MeshWall>(sg::makeBox(Vec3(-0.1, -0.1, -0.01), Vec3(0.1, 0.1, 0.0)), 1, m));
  sim.setTimeStep(sim.estimateTimeStep(1.0).recommended, 1.0);
  while (sim.time() < 0.15) sim.step();
  const Vec3 x = sim.bodies().x[0], v = sim.bodies().v[0];
  const Vec3 surface = Vec3(0, 0, omega).cross(Vec3(x.x(), x.y(), 0));
  EXPECT_NEAR((v - surface).norm(), 0.0, 0.01 * surface.norm()) << "v " << v.transpose() << " surface " << surface.transpose();
  EXPECT_NEAR(sim.bodies().omega[0].z(), omega, 0.01 * omega);
}

// The candidate-triangle cache (MeshWall::prepareCandidates) is an exact
// optimisation: 150 seed-sized spheres poured into the repose tube, which
// then lifts, end bitwise identical with and without it.
TEST(MeshPhysics, CandidateCacheGivesBitwiseIdenticalRuns) {
  auto run = [](bool cache) {
    dem::SimulationConfig cfg;
    cfg.threads = 1;
    dem::Simulation sim(seedAndPlexiglass(0.709), cfg);
    const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("s", {dem::SphereSpec{Vec3::Zero(), 0.004}}));
    sim.addWall(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1));
    sg::MeshWallOptions o;
    o.cache_candidates = cache;
    const int tube = sim.addWall(std::make_unique<sg::MeshWall>(sg::makeTube(0.025, 0.028, 0.0, 0.3, 48), 1, dem::Motion{}, o));
    for (int k = 0; k < 150; ++k) {
      dem::BodyInit b;
      b.template_id = t;
      b.material = 0;
      // A loose column, five per layer, thrown outwards against the tube wall.
      const double a = 2.0 * M_PI * (k % 5) / 5.0 + 0.3 * (k / 5), rr = 0.018;
      b.position = Vec3(rr * std::cos(a), rr * std::sin(a), 0.006 + 0.0085 * (k / 5));
      b.velocity = Vec3(0.2 * std::cos(a), 0.2 * std::sin(a), -0.3);
      sim.addBody(b);
    }
    sim.setTimeStep(2e-6, 3.0);
    sim.run(15000);
    dem::Motion lift;
    lift.velocity = Vec3(0, 0, 0.05);
    lift.translation_start = sim.time();
    sim.setWallMotion(tube, lift);
    sim.run(15000);
    return std::pair{sim.stateHash(), sim.neighborRebuilds()};
  };
  const auto with = run(true), without = run(false);
  EXPECT_GT(with.second, 5) << "the test should cross several neighbour-list rebuilds";
  EXPECT_EQ(with.first, without.first);
}
