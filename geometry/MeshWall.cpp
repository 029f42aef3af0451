#include "geometry/MeshWall.hpp"

#include "geometry/MeshTopology.hpp"
#include "geometry/SphereTriangle.hpp"

// Bullet is compiled here with btScalar = double (BT_USE_DOUBLE_PRECISION, set
// by geometry/CMakeLists.txt, which links the Debian -float64 libraries); see
// the link-time guard in the constructor.
#include <BulletCollision/CollisionShapes/btOptimizedBvh.h>
#include <BulletCollision/CollisionShapes/btTriangleIndexVertexArray.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#ifndef BT_USE_DOUBLE_PRECISION
#error "geometry/MeshWall.cpp needs Bullet with BT_USE_DOUBLE_PRECISION (link the -float64 libraries)"
#endif

namespace seeddem::geometry {

// Broadphase tree: Bullet's static triangle-mesh BVH (btOptimizedBvh, the tree
// behind btBvhTriangleMeshShape), quantized to 16-bit boxes (16 bytes a node).
// Quantization rounds boxes outwards, so Bullet reports a superset of the
// triangles whose exact box overlaps the query; queryCandidates() then keeps
// those whose exact double box overlaps, which is by construction the set of
// the brute-force loop. The tree is built in "BVH units" (the mesh scaled so
// that its largest side is 1000 units) because Bullet's build adds a fixed
// quantization margin of 1 unit and a minimum box size of 0.002 units, sized
// for metre-scale game objects. Traversal: TRAVERSAL_RECURSIVE, because
// Bullet 3.24's stackless walkers update a global iteration counter
// (maxIterations in btQuantizedBvh.cpp), a data race when threads query one
// tree; the recursive walker only reads the tree.
struct MeshWall::Bvh {
  btOptimizedBvh tree;
  double units_per_m = 1.0;
};

struct MeshWall::Scratch {
  struct Hit {
    int32_t patch;
    int32_t tri;
    double d2;  // squared distance [m^2]
    Vec3 q;     // closest point, reference frame [m]
    TriangleFeature feature;
    bool keep;
  };
  std::vector<int32_t> candidates;
  std::vector<Hit> hits;
};

namespace {

btVector3 bt(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

/// Leaf callback: collects the triangle indices Bullet reports.
struct Collector final : btNodeOverlapCallback {
  std::vector<int32_t>* out = nullptr;
  void processNode(int /*subPart*/, int triangle) override { out->push_back(static_cast<int32_t>(triangle)); }
};

/// Exact candidate test of both broadphases: closed intervals on every axis.
bool overlaps(const Aabb& a, const Vec3& lo, const Vec3& hi) {
  return a.min.x() <= hi.x() && a.max.x() >= lo.x() && a.min.y() <= hi.y() && a.max.y() >= lo.y() &&
         a.min.z() <= hi.z() && a.max.z() >= lo.z();
}

bool contains(std::span<const int32_t> sorted, int32_t x) { return std::binary_search(sorted.begin(), sorted.end(), x); }

/// CSR from per-item lists: sorts and de-duplicates each list.
void buildCsr(std::vector<std::vector<int32_t>>& lists, std::vector<int32_t>& offset, std::vector<int32_t>& data) {
  offset.assign(1, 0);
  data.clear();
  for (auto& l : lists) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    data.insert(data.end(), l.begin(), l.end());
    offset.push_back(static_cast<int32_t>(data.size()));
  }
}

}  // namespace

MeshWall::MeshWall(TriangleMesh mesh, int material, dem::Motion motion, MeshWallOptions options)
    : mesh_(std::move(mesh)), material_(material), motion_(motion), options_(std::move(options)) {
  const std::string who = "mesh wall '" + options_.name + "': ";
  if (mesh_.empty()) throw dem::InputError(who + "mesh has no triangles");

  // Link-time guard: this member's mangled name contains btScalar, which is
  // double only in the -float64 Bullet libraries, so linking the float build
  // fails at link time instead of silently mixing two layouts of btVector3.
  {
    void (btQuantizedBvh::*volatile guard)(const btVector3&, const btVector3&, btScalar) =
        &btQuantizedBvh::setQuantizationValues;
    (void)guard;
  }

  const size_t nt = mesh_.triangleCount();
  tri_.resize(nt);
  tri_box_.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const Vec3& n = mesh_.normals()[t];
    if (n.squaredNorm() == 0.0)
      throw dem::InputError(who + "triangle " + std::to_string(t) + " is degenerate (zero area)");
    tri_[t] = {mesh_.vertex(t, 0), mesh_.vertex(t, 1), mesh_.vertex(t, 2), n};
    Aabb box;
    for (int k = 0; k < 3; ++k) box.extend(mesh_.vertex(t, k));
    tri_box_[t] = box;
  }

  const MeshTopology topo(mesh_);
  patches_ = groupSurfacePatches(mesh_, topo, options_.patch_angle_deg);
  tri_edge_.resize(nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) tri_edge_[t][static_cast<size_t>(k)] = topo.triangleEdge(t, k);
  {
    std::vector<std::vector<int32_t>> lists(topo.edgeCount());
    for (size_t e = 0; e < topo.edgeCount(); ++e)
      for (int32_t t : topo.edgeTriangles(e)) lists[e].push_back(patches_.patch_of_triangle[static_cast<size_t>(t)]);
    buildCsr(lists, edge_patch_offset_, edge_patch_);
  }
  {
    std::vector<std::vector<int32_t>> lists(mesh_.vertexCount());
    for (size_t v = 0; v < mesh_.vertexCount(); ++v)
      for (int32_t t : topo.vertexTriangles(v)) lists[v].push_back(patches_.patch_of_triangle[static_cast<size_t>(t)]);
    buildCsr(lists, vertex_patch_offset_, vertex_patch_);
  }

  // Static BVH over the reference-frame triangles; built once, never refitted.
  // Bullet keeps 21 bits for the triangle index in a leaf.
  if (nt >= (size_t{1} << (31 - MAX_NUM_PARTS_IN_BITS)))
    throw dem::InputError(who + "more than 2^21 triangles, the limit of Bullet's quantized BVH");
  const Aabb box = mesh_.bounds();
  bvh_ = std::make_unique<Bvh>();
  bvh_->units_per_m = 1000.0 / std::max(box.extent().maxCoeff(), 1e-300);
  btIndexedMesh part;  // views mesh_'s arrays for the build only
  part.m_numTriangles = static_cast<int>(nt);
  part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(mesh_.triangles().data());
  part.m_triangleIndexStride = static_cast<int>(sizeof(Triangle));
  part.m_indexType = PHY_INTEGER;
  part.m_numVertices = static_cast<int>(mesh_.vertexCount());
  part.m_vertexBase = reinterpret_cast<const unsigned char*>(mesh_.vertices().data());
  part.m_vertexStride = static_cast<int>(sizeof(Vec3));
  part.m_vertexType = PHY_DOUBLE;
  static_assert(sizeof(Triangle) == 3 * sizeof(int) && sizeof(Vec3) == 3 * sizeof(double));
  btTriangleIndexVertexArray view;
  view.addIndexedMesh(part, PHY_INTEGER);
  const double s = bvh_->units_per_m;
  view.setScaling(btVector3(s, s, s));
  bvh_->tree.build(&view, /*useQuantizedAabbCompression=*/true, bt(s * box.min), bt(s * box.max));
  bvh_->tree.setTraversalMode(btQuantizedBvh::TRAVERSAL_RECURSIVE);

  setMotion(motion_);
}

void MeshWall::setMotion(const dem::Motion& m) {
  const std::string who = "mesh wall '" + options_.name + "': ";
  if (!m.velocity.allFinite() || !m.axis_point.allFinite() || !m.axis.allFinite() || !std::isfinite(m.angular_speed) ||
      std::isnan(m.translation_start) || std::isnan(m.translation_stop) || std::isnan(m.rotation_start) ||
      std::isnan(m.rotation_stop))
    throw dem::InputError(who + "motion has non-finite values");
  if (m.angular_speed != 0.0 && !(m.axis.norm() > 0.0))
    throw dem::InputError(who + "rotation axis is zero but the angular speed is not");
  motion_ = m;
  axis_radius_ = 0.0;
  if (m.angular_speed != 0.0) {
    const Vec3 a = m.axis.normalized();
    for (const Vec3& v : mesh_.vertices()) {
      const Vec3 d = v - m.axis_point;
      axis_radius_ = std::max(axis_radius_, (d - d.dot(a) * a).norm());
    }
  }
  setTime(time_);
}

double MeshWall::displacementBound(double t0, double t1) const {
  auto active = [&](double start, double stop) { return std::max(0.0, std::min(t1, stop) - std::max(t0, start)); };
  double bound = 0.0;
  if (motion_.velocity.squaredNorm() > 0.0)
    bound += motion_.velocity.norm() * active(motion_.translation_start, motion_.translation_stop);
  if (motion_.angular_speed != 0.0)
    bound += std::abs(motion_.angular_speed) * axis_radius_ * active(motion_.rotation_start, motion_.rotation_stop);
  return bound;
}

MeshWall::~MeshWall() = default;
MeshWall::MeshWall(MeshWall&&) noexcept = default;
MeshWall& MeshWall::operator=(MeshWall&&) noexcept = default;

void MeshWall::setTime(double t) {
  time_ = t;
  pose_ = motion_.poseAt(t);
}

void MeshWall::queryCandidates(const Vec3& c, double r, Broadphase broadphase, Scratch& s) const {
  s.candidates.clear();
  const Vec3 lo = c - Vec3::Constant(r);
  const Vec3 hi = c + Vec3::Constant(r);
  if (broadphase == Broadphase::Bullet) {
    Collector collect;
    collect.out = &s.candidates;
    const double u = bvh_->units_per_m;
    bvh_->tree.reportAabbOverlappingNodex(&collect, bt(u * lo), bt(u * hi));
    // Quantized boxes are conservative: keep the exact overlaps.
    std::erase_if(s.candidates, [&](int32_t t) { return !overlaps(tri_box_[static_cast<size_t>(t)], lo, hi); });
  } else {
    for (size_t t = 0; t < tri_box_.size(); ++t)
      if (overlaps(tri_box_[t], lo, hi)) s.candidates.push_back(static_cast<int32_t>(t));
  }
}

void MeshWall::candidates(const Vec3& center, double radius, Broadphase broadphase, std::vector<int32_t>& out) const {
  Scratch s;
  queryCandidates(pose_.applyInverse(center), radius, broadphase, s);
  std::sort(s.candidates.begin(), s.candidates.end());
  out = std::move(s.candidates);
}

void MeshWall::prepareCandidates(const dem::SphereView& spheres, std::span<const int32_t> list, double margin) {
  if (spheres.radius.size() != spheres.position.size())
    throw std::out_of_range("MeshWall::prepareCandidates: positions and radii differ in size");
  CandidateCache& k = cache_;
  k.margin = std::max(0.0, margin);
  k.slot.assign(spheres.position.size(), -1);
  k.center.clear();
  k.radius.clear();
  k.offset.assign(1, 0);
  k.tris.clear();
  if (!options_.cache_candidates) {
    k.slot.clear();
    return;
  }
  Scratch s;
  for (int32_t i : list) {
    if (i < 0 || static_cast<size_t>(i) >= spheres.position.size()) continue;
    const Vec3 c = pose_.applyInverse(spheres.position[static_cast<size_t>(i)]);
    const double r = spheres.radius[static_cast<size_t>(i)];
    // Grown by a relative 1e-12 so that rounding in r + margin and in the
    // reuse test |c - c0|^2 <= margin^2 cannot drop a boundary triangle.
    queryCandidates(c, (r + k.margin) * (1.0 + 1e-12), options_.broadphase, s);
    k.slot[static_cast<size_t>(i)] = static_cast<int32_t>(k.center.size());
    k.center.push_back(c);
    k.radius.push_back(r);
    k.tris.insert(k.tris.end(), s.candidates.begin(), s.candidates.end());
    k.offset.push_back(static_cast<int32_t>(k.tris.size()));
  }
}

void MeshWall::sphereContacts(int32_t sphere, const Vec3& center, double r, Broadphase broadphase, Scratch& s,
                              std::vector<dem::WallContact>& out, bool use_cache) const {
  // The sphere's box in the reference frame is exact: a rigid motion maps a
  // sphere to a sphere, so only its centre needs transforming.
  const Vec3 c = pose_.applyInverse(center);
  const int32_t e = use_cache && static_cast<size_t>(sphere) < cache_.slot.size()
                        ? cache_.slot[static_cast<size_t>(sphere)]
                        : -1;
  if (e >= 0 && cache_.radius[static_cast<size_t>(e)] == r &&
      (c - cache_.center[static_cast<size_t>(e)]).squaredNorm() <= cache_.margin * cache_.margin) {
    // Kept candidates, filtered by the same exact box test as a fresh query
    // (same set, same order: results identical to the uncached path).
    s.candidates.clear();
    const Vec3 lo = c - Vec3::Constant(r), hi = c + Vec3::Constant(r);
    for (int32_t q = cache_.offset[static_cast<size_t>(e)]; q < cache_.offset[static_cast<size_t>(e) + 1]; ++q) {
      const int32_t t = cache_.tris[static_cast<size_t>(q)];
      if (overlaps(tri_box_[static_cast<size_t>(t)], lo, hi)) s.candidates.push_back(t);
    }
  } else {
    queryCandidates(c, r, broadphase, s);
  }
  if (s.candidates.empty()) return;

  // Closest touching triangle per patch.
  s.hits.clear();
  const double r2 = r * r;
  for (int32_t t : s.candidates) {
    const TriangleData& T = tri_[static_cast<size_t>(t)];
    const double plane = T.n.dot(c - T.a);  // signed distance to the triangle's plane [m]
    if (plane * plane >= r2) continue;      // cannot touch
    const ClosestPoint cp = closestPointOnTriangle(c, T.a, T.b, T.c, T.n);
    const double d2 = (c - cp.point).squaredNorm();
    if (!(d2 < r2)) continue;
    const int32_t patch = patches_.patch_of_triangle[static_cast<size_t>(t)];
    auto it = std::find_if(s.hits.begin(), s.hits.end(), [&](const Scratch::Hit& h) { return h.patch == patch; });
    if (it == s.hits.end()) s.hits.push_back({patch, t, d2, cp.point, cp.feature, true});
    else if (d2 < it->d2 || (d2 == it->d2 && t < it->tri)) *it = {patch, t, d2, cp.point, cp.feature, true};
  }
  if (s.hits.empty()) return;
  std::sort(s.hits.begin(), s.hits.end(), [](const Scratch::Hit& x, const Scratch::Hit& y) { return x.patch < y.patch; });

  const double tol = 1e-9 * r;  // [m] distance/point tolerance for ties; far above rounding (~1e-17 m)
  if (s.hits.size() > 1) {
    // The closest patch (a face contact preferred among near-ties, then the
    // lowest id) holds the closest point of the whole mesh: always kept.
    double dmin2 = s.hits[0].d2;
    for (const auto& h : s.hits) dmin2 = std::min(dmin2, h.d2);
    const double dmin = std::sqrt(dmin2);
    size_t keep = s.hits.size();
    for (size_t i = 0; i < s.hits.size(); ++i) {
      if (std::sqrt(s.hits[i].d2) > dmin + tol) continue;
      if (keep == s.hits.size() ||
          (s.hits[i].feature == TriangleFeature::Face && s.hits[keep].feature != TriangleFeature::Face))
        keep = i;
    }
    // Patches meeting at the feature that holds a hit's closest point.
    auto featurePatches = [&](const Scratch::Hit& h) -> std::span<const int32_t> {
      if (h.feature == TriangleFeature::Face) return {};
      const auto& tri = mesh_.triangles()[static_cast<size_t>(h.tri)];
      const int k = featureIndex(h.feature);
      if (isEdge(h.feature)) {
        const auto e = static_cast<size_t>(tri_edge_[static_cast<size_t>(h.tri)][static_cast<size_t>(k)]);
        return {edge_patch_.data() + edge_patch_offset_[e],
                static_cast<size_t>(edge_patch_offset_[e + 1] - edge_patch_offset_[e])};
      }
      const auto v = static_cast<size_t>(tri[static_cast<size_t>(k)]);
      return {vertex_patch_.data() + vertex_patch_offset_[v],
              static_cast<size_t>(vertex_patch_offset_[v + 1] - vertex_patch_offset_[v])};
    };
    for (size_t ix = 0; ix < s.hits.size(); ++ix) {
      auto& X = s.hits[ix];
      if (ix == keep) continue;
      const auto fx = featurePatches(X);
      if (fx.size() < 2) continue;  // face, or a feature inside its own patch
      const double dx = std::sqrt(X.d2);
      for (const auto& Y : s.hits) {
        if (Y.patch == X.patch || !contains(fx, Y.patch)) continue;
        const double dy = std::sqrt(Y.d2);
        const bool tie = std::abs(dy - dx) <= tol;
        // Y owns X's closest point and is at least as close: X is the artefact,
        // unless both sit on the shared feature at the same distance and X has the lower id.
        if (dy < dx - tol || (tie && !(contains(featurePatches(Y), X.patch) && X.patch < Y.patch))) {
          X.keep = false;
          break;
        }
      }
    }
    // Same point reached through different patches (unwelded seams, coincident
    // surfaces): the protected hit, else the lowest patch id, stays.
    for (size_t i = 0; i < s.hits.size(); ++i) {
      if (!s.hits[i].keep || i == keep) continue;
      for (size_t j = 0; j < s.hits.size(); ++j)
        if (j != i && s.hits[j].keep && (j == keep || j < i) &&
            (s.hits[j].q - s.hits[i].q).squaredNorm() <= tol * tol) {
          s.hits[i].keep = false;
          break;
        }
    }
  }

  const bool rotating =
      motion_.angular_speed != 0.0 && dem::Motion::isActive(time_, motion_.rotation_start, motion_.rotation_stop);
  const Vec3 omega = rotating ? Vec3(motion_.angular_speed * motion_.axis.normalized()) : Vec3::Zero();

  for (const auto& h : s.hits) {
    if (!h.keep) continue;
    const double d = std::sqrt(h.d2);
    // Centre on the surface (d ~ 0): the direction is undefined, use the facet normal.
    const Vec3 n_ref = d > 1e-12 * r ? Vec3((c - h.q) / d) : tri_[static_cast<size_t>(h.tri)].n;
    dem::WallContact wc;
    wc.sphere = sphere;
    wc.patch = h.patch;
    wc.point = pose_.apply(h.q);
    wc.normal = pose_.R * n_ref;
    wc.overlap = r - d;
    wc.wall_velocity = motion_.velocityAt(wc.point, time_);
    wc.wall_angular_velocity = omega;
    out.push_back(wc);
  }
}

void MeshWall::contacts(const dem::SphereView& spheres, int32_t begin, int32_t end,
                        std::vector<dem::WallContact>& out) const {
  contacts(spheres, begin, end, out, options_.broadphase);
}

void MeshWall::contacts(const dem::SphereView& spheres, int32_t begin, int32_t end, std::vector<dem::WallContact>& out,
                        Broadphase broadphase) const {
  if (begin < 0 || end < begin || static_cast<size_t>(end) > spheres.position.size() ||
      spheres.radius.size() != spheres.position.size())
    throw std::out_of_range("MeshWall::contacts: sphere range [" + std::to_string(begin) + ", " +
                            std::to_string(end) + ") outside the sphere view");
  Scratch s;
  for (int32_t i = begin; i < end; ++i)
    sphereContacts(i, spheres.position[static_cast<size_t>(i)], spheres.radius[static_cast<size_t>(i)], broadphase, s,
                   out);
}

void MeshWall::contactsFor(const dem::SphereView& spheres, std::span<const int32_t> list,
                           std::vector<dem::WallContact>& out) const {
  if (spheres.radius.size() != spheres.position.size())
    throw std::out_of_range("MeshWall::contactsFor: positions and radii differ in size");
  Scratch s;
  for (int32_t i : list) {
    if (i < 0 || static_cast<size_t>(i) >= spheres.position.size())
      throw std::out_of_range("MeshWall::contactsFor: sphere " + std::to_string(i) + " outside the sphere view");
    sphereContacts(i, spheres.position[static_cast<size_t>(i)], spheres.radius[static_cast<size_t>(i)],
                   options_.broadphase, s, out, true);
  }
}

std::string MeshWall::describe() const {
  std::ostringstream o;
  const Aabb b = mesh_.bounds();
  o << "mesh wall '" << options_.name << "': " << mesh_.triangleCount() << " triangles, " << patches_.count
    << " patches (" << options_.patch_angle_deg << " deg), reference box [" << b.min.transpose() << "] - ["
    << b.max.transpose() << "] m, "
    << (options_.broadphase == Broadphase::Bullet ? "Bullet BVH" : "brute-force") << " broadphase, ";
  if (motion_.isStatic()) o << "static";
  else {
    if (motion_.velocity.squaredNorm() > 0.0) o << "translating at [" << motion_.velocity.transpose() << "] m/s ";
    if (motion_.angular_speed != 0.0)
      o << "rotating at " << motion_.angular_speed << " rad/s about [" << motion_.axis.transpose() << "] through ["
        << motion_.axis_point.transpose() << "] m";
  }
  return o.str();
}

}  // namespace seeddem::geometry
