#include "geometry/MeshTopology.hpp"

#include <algorithm>
#include <tuple>

namespace seeddem::geometry {

MeshTopology::MeshTopology(const TriangleMesh& mesh) {
  const auto& tris = mesh.triangles();
  const size_t nt = tris.size();

  // One record per triangle side, sorted so that the sides of one edge are adjacent.
  struct Side {
    int32_t a, b;    // a < b
    int32_t tri;
    int8_t k;        // side index in the triangle
    int8_t forward;  // 1 if the triangle traverses a -> b
  };
  std::vector<Side> sides;
  sides.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const int32_t u = tris[t][static_cast<size_t>(k)];
      const int32_t v = tris[t][static_cast<size_t>((k + 1) % 3)];
      sides.push_back({std::min(u, v), std::max(u, v), static_cast<int32_t>(t), static_cast<int8_t>(k),
                       static_cast<int8_t>(u < v ? 1 : 0)});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& x, const Side& y) {
    return std::tie(x.a, x.b, x.tri, x.k) < std::tie(y.a, y.b, y.tri, y.k);
  });

  tri_edges_.assign(nt, {-1, -1, -1});
  edge_offset_.push_back(0);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].a == sides[i].a && sides[j].b == sides[i].b) ++j;
    const auto e = static_cast<int32_t>(edges_.size());
    edges_.push_back({sides[i].a, sides[i].b});
    int forward = 0;
    for (size_t s = i; s < j; ++s) {
      // A triangle with a repeated vertex could use one edge twice; list it once.
      if (edge_tris_.size() == edge_offset_.back() || edge_tris_.back() != sides[s].tri)
        edge_tris_.push_back(sides[s].tri);
      tri_edges_[static_cast<size_t>(sides[s].tri)][static_cast<size_t>(sides[s].k)] = e;
      forward += sides[s].forward;
    }
    const size_t count = j - i;
    if (count == 1) ++open_edges_;
    else if (count > 2) ++non_manifold_;
    else if (forward != 1) ++inconsistent_;
    edge_offset_.push_back(edge_tris_.size());
    i = j;
  }

  // Vertex -> triangles (CSR), triangles in increasing order by construction.
  const size_t nv = mesh.vertexCount();
  vertex_offset_.assign(nv + 1, 0);
  for (const Triangle& t : tris)
    for (int32_t v : t) ++vertex_offset_[static_cast<size_t>(v) + 1];
  for (size_t v = 0; v < nv; ++v) vertex_offset_[v + 1] += vertex_offset_[v];
  vertex_tris_.resize(vertex_offset_[nv]);
  std::vector<size_t> fill(vertex_offset_.begin(), vertex_offset_.end() - 1);
  for (size_t t = 0; t < nt; ++t)
    for (int32_t v : tris[t]) vertex_tris_[fill[static_cast<size_t>(v)]++] = static_cast<int32_t>(t);
}

}  // namespace seeddem::geometry
