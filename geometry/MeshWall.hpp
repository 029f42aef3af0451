#pragma once
// A triangle mesh as a dem::Wall: a rigid part (seed plate, seed box,
// cylinder) with an optional prescribed motion.
//
// Per sphere (docs/geometry.md, "Contacts"):
//   1. broadphase: the sphere's centre is taken into the mesh reference frame
//      with the inverse of the motion's pose (the BVH is built once and never
//      rebuilt); candidates are the triangles whose axis-aligned box overlaps
//      the sphere's box (closed intervals). Two interchangeable finders give
//      the same set: Bullet's quantized static-mesh BVH (btOptimizedBvh) with an
//      exact box filter, and a brute-force loop (the reference).
//   2. narrowphase: exact closest point on each candidate triangle
//      (closestPointOnTriangle); a triangle touches if distance < radius.
//   3. one contact per smooth patch: of the touching triangles of one patch
//      the closest one is kept (ties: lowest triangle index). On a tessellated
//      flat or smooth surface this is the face contact, whatever the
//      triangulation, so the force does not depend on where the facets' edges
//      are, and the patch id (WallContact::patch) lets the solver keep the
//      tangential history while the contact slides across facets.
//   4. patch boundaries: a patch contact whose closest point lies on an edge
//      or vertex shared with another touching patch is a truncation artefact
//      of the patch (the other patch is at least as close there) and is
//      dropped; of two patches meeting on that edge/vertex with the same
//      distance the lower patch id is kept. Contacts at the same point (to
//      1e-9 r) from different patches are merged (lowest patch id). So a
//      sphere on a convex box edge or corner gets one contact, a sphere in a
//      concave corner one per face.
//      The closest touching patch (faces preferred on ties) is never dropped,
//      so a touching sphere always gets at least one contact.
// Contacts are ordered by sphere, then patch id. overlap = r - distance,
// normal = (centre - closest point)/distance (from the wall towards the
// sphere), wall_velocity = motion.velocityAt(point, t), wall_angular_velocity
// = omega axis while the rotation is active. The mesh is two-sided: a sphere
// whose centre crossed a thin part's mid-surface is pushed out of the other side.
#include "dem/Motion.hpp"
#include "dem/Wall.hpp"
#include "geometry/SurfacePatches.hpp"
#include "geometry/TriangleMesh.hpp"

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace seeddem::geometry {

enum class Broadphase {
  Bullet,      ///< Bullet btOptimizedBvh over the triangles + exact box filter (default)
  BruteForce,  ///< test every triangle's box (reference implementation)
};

struct MeshWallOptions {
  std::string name = "mesh";                      ///< for describe() and logs
  double patch_angle_deg = kDefaultPatchAngleDeg; ///< smooth-patch threshold, see SurfacePatches.hpp
  Broadphase broadphase = Broadphase::Bullet;
  /// Keep per-sphere candidate triangles between neighbour-list rebuilds
  /// (prepareCandidates). Off = query the tree every step (reference path).
  bool cache_candidates = true;
};

class MeshWall final : public dem::Wall {
 public:
  /// `mesh` is in the reference frame [m]: the part's world position at time t
  /// is motion.poseAt(t) applied to it. Throws dem::InputError for an empty
  /// mesh, a degenerate triangle, or an invalid motion (non-finite values,
  /// zero rotation axis with a non-zero speed).
  MeshWall(TriangleMesh mesh, int material, dem::Motion motion = {}, MeshWallOptions options = {});
  ~MeshWall() override;
  MeshWall(MeshWall&&) noexcept;
  MeshWall& operator=(MeshWall&&) noexcept;

  int material() const override { return material_; }
  void setTime(double t) override;
  void contacts(const dem::SphereView& spheres, int32_t begin, int32_t end,
                std::vector<dem::WallContact>& out) const override;
  /// Same as contacts() for an ascending list of sphere indices, with one set
  /// of buffers for the whole list.
  void contactsFor(const dem::SphereView& spheres, std::span<const int32_t> list,
                   std::vector<dem::WallContact>& out) const override;
  std::string describe() const override;
  /// Candidate triangles of each listed sphere within radius + margin, kept
  /// until the next call; contactsFor() then tests only those while the
  /// sphere's centre, seen from the wall's frame, has moved less than
  /// `margin` since (else it queries the tree again). Exact: any triangle
  /// that can touch the sphere is in the kept set.
  void prepareCandidates(const dem::SphereView& spheres, std::span<const int32_t> list, double margin) override;
  /// New prescribed motion from now on (e.g. the repose tube starts lifting),
  /// validated as in the constructor; the wall is re-posed at the current
  /// time, the tree is not rebuilt.
  void setMotion(const dem::Motion& motion) override;
  /// Path-length bound [m] on any wall point between t0 and t1:
  /// |v| T_trans + |omega| T_rot rho_max, with T_* the active times of the
  /// translation and the rotation within [t0, t1] and rho_max the largest
  /// distance of a vertex from the rotation axis. 0 for a static wall.
  double displacementBound(double t0, double t1) const override;

  /// contacts() with an explicit broadphase (tests and benchmarks).
  void contacts(const dem::SphereView& spheres, int32_t begin, int32_t end, std::vector<dem::WallContact>& out,
                Broadphase broadphase) const;
  /// Candidate triangles of a sphere (world centre [m], radius [m]) at the
  /// current time, sorted by index.
  void candidates(const Vec3& center, double radius, Broadphase broadphase, std::vector<int32_t>& out) const;

  const TriangleMesh& mesh() const { return mesh_; }  ///< reference frame
  const SurfacePatches& patches() const { return patches_; }
  const dem::Motion& motion() const { return motion_; }
  const dem::RigidPose& pose() const { return pose_; }  ///< at time()
  double time() const { return time_; }
  const MeshWallOptions& options() const { return options_; }

 private:
  struct Bvh;  // Bullet types stay out of this header (BT_USE_DOUBLE_PRECISION is private)
  struct TriangleData {
    Vec3 a, b, c, n;  ///< corners and unit normal, reference frame [m]
  };

  TriangleMesh mesh_;
  int material_ = -1;
  dem::Motion motion_;
  MeshWallOptions options_;
  SurfacePatches patches_;
  std::vector<TriangleData> tri_;
  std::vector<Aabb> tri_box_;
  // Patches meeting at each feature, for the patch-boundary rule (CSR, sorted):
  std::vector<std::array<int32_t, 3>> tri_edge_;  // edge index of side k of each triangle
  std::vector<int32_t> edge_patch_offset_, edge_patch_;
  std::vector<int32_t> vertex_patch_offset_, vertex_patch_;
  std::unique_ptr<Bvh> bvh_;
  double time_ = 0.0;
  dem::RigidPose pose_;
  double axis_radius_ = 0.0;  // [m] largest vertex distance from the rotation axis (reference frame)

  // Candidate cache written by prepareCandidates() (serial), read by contactsFor().
  struct CandidateCache {
    double margin = 0.0;             // [m]
    std::vector<int32_t> slot;       // per sphere index: entry, or -1
    std::vector<Vec3> center;        // reference-frame centre at preparation [m]
    std::vector<double> radius;      // [m]
    std::vector<int32_t> offset;     // CSR into tris (entries + 1)
    std::vector<int32_t> tris;
  } cache_;

  struct Scratch;  // per-call buffers (local to one contacts() call: thread-safe)
  void queryCandidates(const Vec3& center_ref, double radius, Broadphase broadphase, Scratch& scratch) const;
  void sphereContacts(int32_t sphere, const Vec3& center, double radius, Broadphase broadphase, Scratch& scratch,
                      std::vector<dem::WallContact>& out, bool use_cache = false) const;
};

}  // namespace seeddem::geometry
