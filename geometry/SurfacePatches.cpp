#include "geometry/SurfacePatches.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace seeddem::geometry {

std::vector<int32_t> SurfacePatches::sizes() const {
  std::vector<int32_t> s(static_cast<size_t>(count), 0);
  for (int32_t p : patch_of_triangle) ++s[static_cast<size_t>(p)];
  return s;
}

SurfacePatches groupSurfacePatches(const TriangleMesh& mesh, const MeshTopology& topology,
                                   double max_angle_deg) {
  if (!(max_angle_deg > 0.0 && max_angle_deg < 180.0))
    throw dem::InputError("patch angle threshold must be in (0, 180) deg, got " + std::to_string(max_angle_deg));
  const double cos_max = std::cos(max_angle_deg * std::numbers::pi / 180.0);
  const auto& normals = mesh.normals();
  const size_t nt = mesh.triangleCount();

  SurfacePatches out;
  out.patch_of_triangle.assign(nt, -1);
  std::vector<int32_t> stack;
  for (size_t seed = 0; seed < nt; ++seed) {
    if (out.patch_of_triangle[seed] >= 0) continue;
    const int32_t id = out.count++;
    out.patch_of_triangle[seed] = id;
    stack.assign(1, static_cast<int32_t>(seed));
    while (!stack.empty()) {
      const auto t = static_cast<size_t>(stack.back());
      stack.pop_back();
      const Vec3& nt_ = normals[t];
      if (nt_.squaredNorm() == 0.0) continue;  // degenerate: no neighbours
      for (int k = 0; k < 3; ++k) {
        const int32_t e = topology.triangleEdge(t, k);
        for (int32_t u : topology.edgeTriangles(static_cast<size_t>(e))) {
          auto& pu = out.patch_of_triangle[static_cast<size_t>(u)];
          if (pu >= 0) continue;
          if (nt_.dot(normals[static_cast<size_t>(u)]) > cos_max) {
            pu = id;
            stack.push_back(u);
          }
        }
      }
    }
  }
  return out;
}

}  // namespace seeddem::geometry
