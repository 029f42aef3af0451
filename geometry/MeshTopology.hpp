#pragma once
// Edge and vertex adjacency of a TriangleMesh, and the checks built on it:
// open edges (one triangle), non-manifold edges (more than two) and edges
// whose two triangles are wound the same way (inconsistent orientation).
#include "geometry/TriangleMesh.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace seeddem::geometry {

class MeshTopology {
 public:
  /// Undirected edge between vertices a < b.
  struct Edge {
    int32_t a = -1, b = -1;
  };

  explicit MeshTopology(const TriangleMesh& mesh);

  size_t edgeCount() const { return edges_.size(); }
  const Edge& edge(size_t e) const { return edges_[e]; }
  /// Triangles that use edge e, in increasing index order.
  std::span<const int32_t> edgeTriangles(size_t e) const {
    return {edge_tris_.data() + edge_offset_[e], edge_offset_[e + 1] - edge_offset_[e]};
  }
  /// Edge index of side k of triangle t; side k joins corners k and (k+1) mod 3.
  int32_t triangleEdge(size_t t, int k) const { return tri_edges_[t][static_cast<size_t>(k)]; }
  /// Triangles that use vertex v, in increasing index order.
  std::span<const int32_t> vertexTriangles(size_t v) const {
    return {vertex_tris_.data() + vertex_offset_[v], vertex_offset_[v + 1] - vertex_offset_[v]};
  }

  size_t openEdgeCount() const { return open_edges_; }          ///< edges with one triangle
  size_t nonManifoldEdgeCount() const { return non_manifold_; }  ///< edges with > 2 triangles
  /// Two-triangle edges that both triangles traverse in the same direction.
  size_t inconsistentEdgeCount() const { return inconsistent_; }
  /// Watertight and consistently oriented: every edge has exactly two
  /// triangles that traverse it in opposite directions.
  bool isClosedAndOriented() const { return open_edges_ == 0 && non_manifold_ == 0 && inconsistent_ == 0; }

 private:
  std::vector<Edge> edges_;
  std::vector<size_t> edge_offset_;
  std::vector<int32_t> edge_tris_;
  std::vector<std::array<int32_t, 3>> tri_edges_;
  std::vector<size_t> vertex_offset_;
  std::vector<int32_t> vertex_tris_;
  size_t open_edges_ = 0, non_manifold_ = 0, inconsistent_ = 0;
};

}  // namespace seeddem::geometry
