// Uses the installed seeddem::dem and seeddem::geometry: a seed-sized sphere
// dropped on an analytic plane (dem) and on the installed floor mesh
// meshes/repose/floor.stl (geometry: assimp import, Bullet broadphase) must
// come to rest carrying its weight, at the same height on both.
// Exit status 0 when it does; prints what it found either way.
#include "dem/ClumpTemplate.hpp"
#include "dem/MaterialTable.hpp"
#include "dem/PlaneWall.hpp"
#include "dem/Simulation.hpp"
#include "geometry/MeshImport.hpp"
#include "geometry/MeshWall.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

namespace dem = seeddem::dem;
namespace sg = seeddem::geometry;
using dem::Vec3;

namespace {

struct Result {
  double z = 0.0, speed = 0.0, wall_force = 0.0;
  long steps = 0;
};

Result settle(std::unique_ptr<dem::Wall> wall, double r) {
  dem::MaterialTable mt;
  mt.addMaterial(dem::Material{"seed", 1197.0, 1.37e8, 0.4});
  mt.addMaterial(dem::Material{"plexiglass", 2700.0, 2.5e10, 0.4});
  dem::PairParameters p;
  p.restitution = 0.3;
  p.static_friction = 0.5;
  mt.setPair(0, 0, p);
  mt.setPair(0, 1, p);
  dem::SimulationConfig cfg;
  cfg.threads = 1;
  dem::Simulation sim(mt, cfg);
  const int t = sim.addTemplate(dem::ClumpTemplate::fromSpheres("sphere", {dem::SphereSpec{Vec3::Zero(), r}}));
  dem::BodyInit b;
  b.template_id = t;
  b.material = 0;
  b.position = Vec3(0.001, 0.002, 3.0 * r);  // dropped from one diameter above the floor
  sim.addBody(b);
  sim.addWall(std::move(wall));
  sim.setTimeStep(0.5 * sim.estimateTimeStep(1.0).recommended, 1.0);
  const long steps = std::lround(0.15 / sim.timeStep());
  sim.run(steps);
  Result out;
  out.z = sim.bodies().x[0].z();
  out.speed = sim.bodies().v[0].norm();
  out.steps = sim.stepCount();
  std::vector<dem::ContactRecord> c;
  sim.collectContacts(c);
  for (const auto& rec : c)
    if (rec.body_b < 0) out.wall_force += rec.normal_force.norm();
  return out;
}

}  // namespace

int main() {
  const double r = 0.004;
  const double weight = 1197.0 * 4.0 / 3.0 * M_PI * r * r * r * 9.81;
  const Result plane = settle(std::make_unique<dem::PlaneWall>(Vec3::Zero(), Vec3::UnitZ(), 1), r);

  const std::filesystem::path stl = std::filesystem::path(SEEDDEM_PACKAGE_DATA_DIR) / "meshes/repose/floor.stl";
  sg::ImportOptions io;
  io.scale = 0.001;  // the shipped meshes are in mm
  const sg::ImportedMesh floor = sg::importMesh(stl, io);
  const Result mesh = settle(std::make_unique<sg::MeshWall>(floor.mesh, 1), r);

  std::printf("plane: z = %.9g m, |v| = %.3g m/s, wall force %.6g N (weight %.6g N), %ld steps\n", plane.z, plane.speed,
              plane.wall_force, weight, plane.steps);
  std::printf("mesh %s (%zu triangles): z = %.9g m, |v| = %.3g m/s, wall force %.6g N\n", stl.c_str(),
              floor.mesh.triangleCount(), mesh.z, mesh.speed, mesh.wall_force);
  bool ok = true;
  for (const Result* res : {&plane, &mesh}) {
    ok = ok && std::abs(res->wall_force - weight) < 1e-2 * weight;  // resting: the wall carries the weight
    ok = ok && res->z > 0.99 * r && res->z < r;                     // on the floor, with a small Hertz overlap
    ok = ok && res->speed < 1e-3;
  }
  ok = ok && std::abs(mesh.z - plane.z) < 1e-6 * r;
  std::printf("%s\n", ok ? "consumer: OK" : "consumer: FAILED");
  return ok ? 0 : 1;
}
