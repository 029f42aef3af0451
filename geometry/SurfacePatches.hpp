#pragma once
// Smooth surface patches: the triangles of a mesh grouped so that a patch is
// one geometric surface (a plane, a cylinder's lateral face, ...). MeshWall
// reports at most one contact per sphere and patch, and the solver keeps the
// tangential history per (sphere, wall, patch), so a contact that slides from
// one facet to the next of the same surface keeps its history.
//
// Rule (docs/geometry.md): two triangles that share an edge are in the same
// patch when the angle between their unit normals is below `max_angle`
// (n1.n2 > cos max_angle); patches are the connected components of that
// relation (flood fill). Normals are compared with their winding, so a
// mesh with inconsistent winding is split at the inconsistent edges (safe:
// more patches only means more, never fewer, contacts). Degenerate
// (zero-normal) triangles join no neighbour.
//
// Choosing the angle: a cylinder tessellated into n segments has facet-to-
// facet angles of 360/n deg (3.75 deg for n = 96), so any threshold above
// that makes the whole lateral face one patch; real edges of a part (90 deg
// box edges, a chamfer of 30 deg) stay patch boundaries. 10 deg, the
// default, separates everything a CAD model calls an edge above 10 deg.
#include "geometry/MeshTopology.hpp"
#include "geometry/TriangleMesh.hpp"

#include <cstdint>
#include <vector>

namespace seeddem::geometry {

/// Default patch angle threshold [deg].
inline constexpr double kDefaultPatchAngleDeg = 10.0;

struct SurfacePatches {
  std::vector<int32_t> patch_of_triangle;  ///< patch id of each triangle, 0..count-1
  int32_t count = 0;
  /// Patch ids are numbered in order of their lowest triangle index, so the
  /// numbering is a deterministic function of the mesh.
  std::vector<int32_t> sizes() const;      ///< triangles per patch
};

/// Groups the triangles of `mesh` into smooth patches; `max_angle_deg` in
/// (0, 180). Throws dem::InputError for an angle outside that range.
SurfacePatches groupSurfacePatches(const TriangleMesh& mesh, const MeshTopology& topology,
                                   double max_angle_deg = kDefaultPatchAngleDeg);

}  // namespace seeddem::geometry
