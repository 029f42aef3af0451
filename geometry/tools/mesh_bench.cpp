// contacts() cost per sphere, Bullet btDbvt vs brute-force broadphase:
//   seeddem_mesh_bench [spheres=10000] [repeats=30]
// Scenes (single thread, spheres of radius 2.0..4.4 mm, the clump sphere
// sizes of the seed models):
//   cylinder : repose cylinder (768 triangles), centres uniform in the tube's
//              inner volume (the filled column: most spheres touch nothing)
//   wall band: same cylinder, centres within 5 mm of the inner wall
//   plate    : seed plate (11960 triangles), centres within 4 mm of the seed face
// Prints the median over `repeats` of ns per sphere and the contacts found.
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshWall.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

using namespace seeddem;
using geometry::Broadphase;

namespace {

struct Scene {
  const char* name;
  geometry::MeshWall wall;
  std::vector<dem::Vec3> x;
  std::vector<double> r;
};

double nsPerSphere(const Scene& s, Broadphase bp, int repeats, size_t& contacts) {
  std::vector<double> t;
  std::vector<dem::WallContact> out;
  out.reserve(s.x.size() * 2);
  const dem::SphereView view{s.x, s.r};
  for (int k = 0; k < repeats; ++k) {
    out.clear();
    const auto t0 = std::chrono::steady_clock::now();
    s.wall.contacts(view, 0, static_cast<int32_t>(s.x.size()), out, bp);
    const auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(s.x.size()));
  }
  contacts = out.size();
  std::nth_element(t.begin(), t.begin() + static_cast<long>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 30;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double pi = std::numbers::pi;
  auto radius = [&] { return 0.002 + 0.0024 * U(rng); };

  std::vector<Scene> scenes;
  const geometry::ReposeMeshParams rp;
  {
    Scene s{"cylinder", geometry::MeshWall(geometry::makeReposeCylinder(rp), 0), {}, {}};
    for (int i = 0; i < n; ++i) {
      const double rr = 0.025 * std::sqrt(U(rng)), a = 2 * pi * U(rng);
      s.x.emplace_back(rr * std::cos(a), rr * std::sin(a), 0.4 * U(rng));
      s.r.push_back(radius());
    }
    scenes.push_back(std::move(s));
  }
  {
    Scene s{"wall band", geometry::MeshWall(geometry::makeReposeCylinder(rp), 0), {}, {}};
    for (int i = 0; i < n; ++i) {
      const double rr = 0.025 - 0.005 * U(rng), a = 2 * pi * U(rng);
      s.x.emplace_back(rr * std::cos(a), rr * std::sin(a), 0.4 * U(rng));
      s.r.push_back(radius());
    }
    scenes.push_back(std::move(s));
  }
  {
    dem::Motion m;
    m.axis = dem::Vec3::UnitY();
    m.angular_speed = 25.0 * 2 * pi / 60.0;
    Scene s{"plate", geometry::MeshWall(geometry::makeSeedMeter().plate, 0, m), {}, {}};
    s.wall.setTime(0.3);
    for (int i = 0; i < n; ++i) {
      const double rr = 0.1 * std::sqrt(U(rng)), a = 2 * pi * U(rng);
      s.x.emplace_back(rr * std::cos(a), -0.004 * U(rng), rr * std::sin(a));
      s.r.push_back(radius());
    }
    scenes.push_back(std::move(s));
  }

  std::printf("%-10s %9s %9s %14s %14s %8s\n", "scene", "triangles", "spheres", "bullet ns/sph", "brute ns/sph",
              "contacts");
  for (const Scene& s : scenes) {
    size_t ca = 0, cb = 0;
    const double a = nsPerSphere(s, Broadphase::Bullet, repeats, ca);
    const double b = nsPerSphere(s, Broadphase::BruteForce, repeats, cb);
    std::printf("%-10s %9zu %9zu %14.1f %14.1f %8zu%s\n", s.name, s.wall.mesh().triangleCount(), s.x.size(), a, b, ca,
                ca == cb ? "" : "  MISMATCH");
  }
  return 0;
}
