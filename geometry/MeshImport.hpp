#pragma once
// Mesh file import (STL ASCII/binary, OBJ, PLY through assimp) with unit
// scaling, placement and validation. Everything that comes out is SI (m).
//
// Pipeline (docs/geometry.md, "Import"):
//   1. file checks: exists, regular file, readable, not empty, <= max_file_bytes
//   2. format pre-checks done here before assimp sees the file: binary STL
//      triangle count against the file size (84 + 50 n bytes), PLY header
//      element counts against the bytes that follow the header
//   3. assimp reads the file without post-processing; face indices and vertex
//      coordinates are checked (out-of-range index, NaN/inf -> refused)
//   4. assimp post-processing: Triangulate, JoinIdenticalVertices, SortByPType
//   5. all meshes of the scene merged (node transforms applied), exactly
//      coincident vertices welded, scale then placement applied
//   6. degenerate (zero-area) and duplicate triangles dropped with a warning,
//      open / non-manifold / inconsistently wound edges counted and reported
//   7. bounding box checked against [min_extent, max_extent] (a wrong scale)
// Every failure throws dem::InputError whose message names the file.
#include "geometry/TriangleMesh.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace seeddem::geometry {

/// Rigid placement applied after scaling: x = R (scale * x_file) + translation.
struct MeshPlacement {
  Vec3 translation = Vec3::Zero();  ///< [m]
  Mat3 rotation = Mat3::Identity();
  /// R = Rz(rz) Ry(ry) Rx(rx) for rotation_deg = (rx, ry, rz) [deg]: rotate
  /// about the fixed x axis first, then about y, then about z.
  static MeshPlacement fromEulerXyzDeg(const Vec3& translation, const Vec3& rotation_deg);
  dem::RigidPose pose() const { return {rotation, translation}; }
};

struct ImportOptions {
  double scale = 1e-3;       ///< metres per file unit; 1e-3 = file in mm (the default)
  MeshPlacement placement;   ///< applied after scaling
  double max_extent = 100.0; ///< [m] largest bounding-box side accepted
  double min_extent = 1e-5;  ///< [m] the largest bounding-box side must be at least this
  uint64_t max_file_bytes = uint64_t{1} << 30;  ///< refuse larger files (1 GiB)
};

/// What import and cleaning found. Counts refer to the file's triangles.
struct MeshReport {
  std::string file;                 ///< as given, for messages
  size_t file_triangles = 0;        ///< triangles read (after triangulation)
  size_t non_triangles = 0;         ///< point and line primitives ignored
  size_t degenerate_dropped = 0;    ///< zero-area triangles removed
  size_t duplicate_dropped = 0;     ///< triangles with the same three vertices as an earlier one
  size_t open_edges = 0;            ///< edges used by one triangle (reported, not refused)
  size_t non_manifold_edges = 0;    ///< edges used by more than two triangles
  size_t inconsistent_edges = 0;    ///< two-triangle edges wound the same way by both
  std::vector<std::string> warnings;  ///< one line each, naming the file
};

struct ImportedMesh {
  TriangleMesh mesh;
  MeshReport report;
};

/// Imports `file` (.stl, .obj, .ply; case-insensitive). Throws dem::InputError
/// (message starts with "mesh file '<file>': ") for a missing, unreadable,
/// empty, truncated or corrupt file, non-finite coordinates, out-of-range
/// indices, no triangles left, or a bounding box outside
/// [min_extent, max_extent] after scaling.
ImportedMesh importMesh(const std::filesystem::path& file, const ImportOptions& options = {});

/// A triangle whose doubled area |ab x ac| is at most this fraction of its
/// longest edge squared is degenerate (height below 1e-10 of its length).
inline constexpr double kDegenerateAreaRatio = 1e-10;

/// Cleaning step of the importer, public for generators and tests: welds
/// bitwise-equal vertices, drops degenerate and duplicate triangles (counts
/// and warnings into `report`) and fills the edge counts of `report`;
/// `report.file` names the source in the warnings.
TriangleMesh cleanMesh(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles,
                       MeshReport& report);

/// Edge checks of an existing mesh (open, non-manifold, inconsistent edges).
MeshReport checkMesh(const TriangleMesh& mesh, const std::string& label);

}  // namespace seeddem::geometry
