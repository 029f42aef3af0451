#pragma once
// Sphere-triangle narrowphase kernel: the exact closest point of a triangle
// to a point, with the Voronoi feature (face, edge or vertex) it lies on.
// Algorithm: region tests on the barycentric coordinates, as in C. Ericson,
// "Real-Time Collision Detection" (2005), sec. 5.1.5. Pure function, no
// state: safe to call from any thread.
#include "dem/Types.hpp"

#include <cstdint>

namespace seeddem::geometry {

using dem::Vec3;

/// Feature of triangle (a, b, c) that holds the closest point. Edge k joins
/// corners k and k+1 (mod 3): Edge0 = ab, Edge1 = bc, Edge2 = ca.
enum class TriangleFeature : int8_t { Face, Edge0, Edge1, Edge2, Vertex0, Vertex1, Vertex2 };

inline bool isEdge(TriangleFeature f) {
  return f == TriangleFeature::Edge0 || f == TriangleFeature::Edge1 || f == TriangleFeature::Edge2;
}
inline bool isVertex(TriangleFeature f) {
  return f == TriangleFeature::Vertex0 || f == TriangleFeature::Vertex1 || f == TriangleFeature::Vertex2;
}
/// Edge index 0..2 of an edge feature, vertex index 0..2 of a vertex feature.
inline int featureIndex(TriangleFeature f) {
  const int i = static_cast<int>(f);
  return i >= 4 ? i - 4 : i - 1;
}

struct ClosestPoint {
  Vec3 point = Vec3::Zero();  ///< closest point on the triangle [m]
  TriangleFeature feature = TriangleFeature::Face;
};

/// Closest point of the (non-degenerate) triangle (a, b, c) to p.
ClosestPoint closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);
/// Same, with the triangle's precomputed unit normal n (any sign), which
/// saves a square root per call.
ClosestPoint closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                    const Vec3& n);

}  // namespace seeddem::geometry
