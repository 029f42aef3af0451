#include "geometry/TriangleMesh.hpp"

#include <cmath>
#include <string>
#include <utility>

namespace seeddem::geometry {

TriangleMesh::TriangleMesh(std::vector<Vec3> vertices, std::vector<Triangle> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {
  const auto n = static_cast<int64_t>(vertices_.size());
  for (size_t i = 0; i < vertices_.size(); ++i) {
    if (!vertices_[i].allFinite())
      throw dem::InputError("TriangleMesh: vertex " + std::to_string(i) + " is not finite");
  }
  for (size_t t = 0; t < triangles_.size(); ++t) {
    for (int32_t v : triangles_[t]) {
      if (v < 0 || v >= n)
        throw dem::InputError("TriangleMesh: triangle " + std::to_string(t) + " refers to vertex " +
                              std::to_string(v) + " of " + std::to_string(n));
    }
  }
  computeNormals();
}

void TriangleMesh::computeNormals() {
  normals_.resize(triangles_.size());
  for (size_t t = 0; t < triangles_.size(); ++t) {
    const Vec3 c = (vertex(t, 1) - vertex(t, 0)).cross(vertex(t, 2) - vertex(t, 0));
    const double len = c.norm();
    normals_[t] = len > 0.0 ? Vec3(c / len) : Vec3::Zero();
  }
}

double TriangleMesh::area(size_t t) const {
  return 0.5 * (vertex(t, 1) - vertex(t, 0)).cross(vertex(t, 2) - vertex(t, 0)).norm();
}

double TriangleMesh::totalArea() const {
  double a = 0.0;
  for (size_t t = 0; t < triangles_.size(); ++t) a += area(t);
  return a;
}

double TriangleMesh::signedVolume() const {
  // Each triangle with the origin spans a tetrahedron of signed volume a.(b x c)/6;
  // the sum is the enclosed volume for a closed, consistently oriented surface.
  // Shift to the first vertex to reduce cancellation for meshes far from the origin.
  if (triangles_.empty()) return 0.0;
  const Vec3 o = vertices_[static_cast<size_t>(triangles_[0][0])];
  double v6 = 0.0;
  for (size_t t = 0; t < triangles_.size(); ++t)
    v6 += (vertex(t, 0) - o).dot((vertex(t, 1) - o).cross(vertex(t, 2) - o));
  return v6 / 6.0;
}

Aabb TriangleMesh::bounds() const {
  Aabb box;
  for (const Vec3& v : vertices_) box.extend(v);
  return box;
}

void TriangleMesh::transform(const dem::RigidPose& pose) {
  for (Vec3& v : vertices_) v = pose.apply(v);
  for (Vec3& n : normals_) n = pose.R * n;
}

void TriangleMesh::scale(double s) {
  if (!(s > 0.0) || !std::isfinite(s)) throw dem::InputError("TriangleMesh: scale must be > 0");
  for (Vec3& v : vertices_) v *= s;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const auto offset = static_cast<int32_t>(vertices_.size());
  vertices_.insert(vertices_.end(), other.vertices_.begin(), other.vertices_.end());
  for (const Triangle& t : other.triangles_) triangles_.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  normals_.insert(normals_.end(), other.normals_.begin(), other.normals_.end());
}

void TriangleMesh::flip() {
  for (Triangle& t : triangles_) std::swap(t[1], t[2]);
  for (Vec3& n : normals_) n = -n;
}

}  // namespace seeddem::geometry
