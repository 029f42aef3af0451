#pragma once
// An indexed triangle mesh in SI units (m): shared vertices, triangles as
// vertex-index triples, and one unit normal per triangle from the winding
// (right-hand rule: n = (b - a) x (c - a) / |...|).
#include "dem/Motion.hpp"
#include "dem/Types.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace seeddem::geometry {

using dem::Mat3;
using dem::Vec3;

using Triangle = std::array<int32_t, 3>;

/// Axis-aligned box [m]. An empty box has min > max.
struct Aabb {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  Vec3 extent() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
};

class TriangleMesh {
 public:
  TriangleMesh() = default;
  /// Takes vertices [m] and triangles. Throws dem::InputError if an index is
  /// out of range or a vertex is not finite. Degenerate triangles are kept
  /// (their normal is zero); the importer removes them before this point.
  TriangleMesh(std::vector<Vec3> vertices, std::vector<Triangle> triangles);

  const std::vector<Vec3>& vertices() const { return vertices_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  /// Unit normal of each triangle from its winding; zero for a zero-area triangle.
  const std::vector<Vec3>& normals() const { return normals_; }

  size_t vertexCount() const { return vertices_.size(); }
  size_t triangleCount() const { return triangles_.size(); }
  bool empty() const { return triangles_.empty(); }

  const Vec3& vertex(size_t tri, int corner) const {
    return vertices_[static_cast<size_t>(triangles_[tri][static_cast<size_t>(corner)])];
  }
  double area(size_t tri) const;      ///< [m^2]
  double totalArea() const;           ///< [m^2]
  /// Enclosed volume [m^3] by the divergence theorem, sum of a.(b x c)/6.
  /// Positive for a closed mesh whose normals point outwards.
  double signedVolume() const;
  Aabb bounds() const;                ///< of all vertices

  /// Applies x -> R x + p to every vertex (R a rotation) and rotates the normals.
  void transform(const dem::RigidPose& pose);
  /// Multiplies every vertex by `s` (> 0).
  void scale(double s);
  /// Appends another mesh (vertices are not merged with existing ones).
  void append(const TriangleMesh& other);
  /// Reverses the winding of every triangle (flips all normals).
  void flip();

 private:
  std::vector<Vec3> vertices_;
  std::vector<Triangle> triangles_;
  std::vector<Vec3> normals_;
  void computeNormals();
};

}  // namespace seeddem::geometry
