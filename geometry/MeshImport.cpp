#include "geometry/MeshImport.hpp"

#include "geometry/MeshTopology.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>
#include <unordered_map>

namespace seeddem::geometry {
namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

/// Error raised while importing `file`: every message names the file.
[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw dem::InputError("mesh file '" + file.string() + "': " + what);
}

std::string readPrefix(const fs::path& file, size_t n) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "cannot be opened for reading (permissions?)");
  std::string buf(n, '\0');
  in.read(buf.data(), static_cast<std::streamsize>(n));
  buf.resize(static_cast<size_t>(in.gcount()));
  return buf;
}

bool looksLikeText(const std::string& head) {
  for (unsigned char c : head)
    if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t' && c != '\f' && c != '\v')) return false;
  return true;
}

/// STL pre-check. A binary STL is an 80-byte header, a little-endian uint32
/// triangle count n and n records of 50 bytes, so its size is exactly
/// 84 + 50 n bytes. An ASCII STL starts with "solid" and is text. Anything
/// else is refused here, before assimp allocates for a bogus count.
void precheckStl(const fs::path& file, uint64_t size) {
  const std::string head = readPrefix(file, 4096);
  uint64_t n = 0;
  if (size >= 84) {
    const auto byte = [&](int i) { return static_cast<uint64_t>(static_cast<unsigned char>(head[static_cast<size_t>(80 + i)])); };
    n = byte(0) | byte(1) << 8 | byte(2) << 16 | byte(3) << 24;  // little-endian uint32
    if (84 + 50 * n == size) {
      if (n == 0) fail(file, "binary STL with 0 triangles (empty mesh)");
      return;
    }
  }
  size_t i = 0;
  while (i < head.size() && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  const bool solid = lower(head.substr(i, 5)) == "solid";
  if (solid && looksLikeText(head)) return;  // ASCII STL; syntax errors are reported by assimp
  if (size >= 84)
    fail(file, "not an ASCII STL, and as a binary STL its header declares " + std::to_string(n) +
                   " triangles, which need 84 + 50 x " + std::to_string(n) + " = " + std::to_string(84 + 50 * n) +
                   " bytes, but the file has " + std::to_string(size) + " bytes (truncated or corrupt)");
  fail(file, "too short (" + std::to_string(size) +
                 " bytes) for a binary STL (84-byte header) and not an ASCII STL (no 'solid' text header)");
}

/// PLY pre-check: parse the header and compare each element count with the
/// smallest number of body bytes it needs (binary: the fixed-size properties
/// plus the count of each list; ASCII: one byte per value). assimp 5.2
/// otherwise reserves memory for the declared count (2e9 vertices: > 10 GB).
void precheckPly(const fs::path& file, uint64_t size) {
  const std::string head = readPrefix(file, 1 << 20);
  std::istringstream in(head);
  std::string line;
  if (!std::getline(in, line) || (line != "ply" && line != "ply\r")) fail(file, "not a PLY file (no 'ply' magic line)");
  enum class Fmt { Unknown, Ascii, Binary } format = Fmt::Unknown;
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t min_bytes = 0;  // per record
  };
  std::vector<Element> elements;
  auto typeSize = [&](const std::string& t) -> uint64_t {
    static const std::unordered_map<std::string, uint64_t> sizes = {
        {"char", 1},  {"uchar", 1},  {"int8", 1},   {"uint8", 1},   {"short", 2},  {"ushort", 2},
        {"int16", 2}, {"uint16", 2}, {"int", 4},    {"uint", 4},    {"int32", 4},  {"uint32", 4},
        {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    const auto it = sizes.find(t);
    if (it == sizes.end()) fail(file, "PLY header: unknown property type '" + t + "'");
    return it->second;
  };
  bool ended = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii") format = Fmt::Ascii;
      else if (f == "binary_little_endian" || f == "binary_big_endian") format = Fmt::Binary;
      else fail(file, "PLY header: unknown format '" + f + "'");
    } else if (key == "element") {
      Element e;
      std::string count;
      ls >> e.name >> count;
      if (count.empty() || count.size() > 15 || !std::all_of(count.begin(), count.end(), [](unsigned char ch) { return std::isdigit(ch) != 0; }))
        fail(file, "PLY header: bad count '" + count + "' for element '" + e.name + "'");
      e.count = std::stoull(count);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(file, "PLY header: property before any element");
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type;
        typeSize(item_type);
        elements.back().min_bytes += format == Fmt::Binary ? typeSize(count_type) : 1;
      } else {
        elements.back().min_bytes += format == Fmt::Binary ? typeSize(t) : 1;
      }
    } else if (key != "comment" && key != "obj_info" && !key.empty()) {
      fail(file, "PLY header: unexpected line '" + line + "'");
    }
  }
  if (!ended) fail(file, "PLY header has no 'end_header' line in its first 1 MiB (truncated or not a PLY file)");
  if (format == Fmt::Unknown) fail(file, "PLY header has no 'format' line");
  const uint64_t header_bytes = static_cast<uint64_t>(in.tellg() < 0 ? head.size() : static_cast<size_t>(in.tellg()));
  const uint64_t body = size > header_bytes ? size - header_bytes : 0;
  uint64_t need = 0;
  for (const Element& e : elements) {
    const uint64_t bytes = e.count * std::max<uint64_t>(e.min_bytes, 1);
    need += bytes;
    if (bytes > body || need > body)
      fail(file, "PLY header declares " + std::to_string(e.count) + " '" + e.name +
                     "' elements, which need at least " + std::to_string(need) + " bytes, but only " +
                     std::to_string(body) + " bytes follow the header (truncated or corrupt)");
  }
}

struct Vec3Hash {
  size_t operator()(const Vec3& v) const {
    uint64_t h = 1469598103934665603ull;
    for (int i = 0; i < 3; ++i) {
      const double x = v[i] == 0.0 ? 0.0 : v[i];  // +0 and -0 weld
      h = (h ^ std::bit_cast<uint64_t>(x)) * 1099511628211ull;
    }
    return static_cast<size_t>(h);
  }
};

Eigen::Matrix4d toEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return e;
}

void collectNode(const fs::path& file, const aiScene* scene, const aiNode* node, const Eigen::Matrix4d& parent,
                 std::vector<Vec3>& verts, std::vector<Triangle>& tris, MeshReport& report, int depth) {
  if (depth > 64) fail(file, "scene node hierarchy deeper than 64 levels");
  const Eigen::Matrix4d T = parent * toEigen(node->mTransformation);
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const unsigned mi = node->mMeshes[k];
    if (mi >= scene->mNumMeshes) fail(file, "scene node refers to a missing mesh");
    const aiMesh* m = scene->mMeshes[mi];
    const auto base = static_cast<int64_t>(verts.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const Eigen::Vector4d x(m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z, 1.0);
      verts.emplace_back((T * x).head<3>());
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) {
        ++report.non_triangles;
        continue;
      }
      tris.push_back({static_cast<int32_t>(base + face.mIndices[0]), static_cast<int32_t>(base + face.mIndices[1]),
                      static_cast<int32_t>(base + face.mIndices[2])});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collectNode(file, scene, node->mChildren[c], T, verts, tris, report, depth + 1);
}

/// Raw checks on assimp's output before any post-processing step reads it:
/// face indices in range and vertex coordinates finite.
void checkRawScene(const fs::path& file, const aiScene* scene) {
  size_t faces = 0;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    if (m == nullptr) fail(file, "scene has a null mesh");
    if (m->mNumVertices > 0 && m->mVertices == nullptr) fail(file, "mesh without vertex array");
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& x = m->mVertices[v];
      if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
        fail(file, "vertex " + std::to_string(v) + " has a non-finite coordinate (" + fmt(x.x) + ", " + fmt(x.y) +
                       ", " + fmt(x.z) + ")");
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= m->mNumVertices)
          fail(file, "face " + std::to_string(f) + " refers to vertex " + std::to_string(face.mIndices[k]) +
                         " but the mesh has " + std::to_string(m->mNumVertices) + " vertices");
    }
    faces += m->mNumFaces;
  }
  if (faces == 0) fail(file, "contains no faces (empty mesh)");
}

}  // namespace

MeshPlacement MeshPlacement::fromEulerXyzDeg(const Vec3& translation, const Vec3& rotation_deg) {
  const Vec3 r = rotation_deg * (std::numbers::pi / 180.0);
  MeshPlacement p;
  p.translation = translation;
  p.rotation = (Eigen::AngleAxisd(r.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3::UnitY()) *
                Eigen::AngleAxisd(r.x(), Vec3::UnitX()))
                   .toRotationMatrix();
  return p;
}

TriangleMesh cleanMesh(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles,
                       MeshReport& report) {
  // Weld bitwise-equal coordinates (CAD exporters write a shared corner with
  // the same digits every time; a tolerance weld could merge distinct features).
  std::unordered_map<Vec3, int32_t, Vec3Hash> index;
  index.reserve(vertices.size());
  std::vector<int32_t> remap(vertices.size());
  std::vector<Vec3> welded;
  for (size_t v = 0; v < vertices.size(); ++v) {
    const auto [it, inserted] = index.try_emplace(vertices[v], static_cast<int32_t>(welded.size()));
    if (inserted) welded.push_back(vertices[v]);
    remap[v] = it->second;
  }

  struct KeyHash {
    size_t operator()(const Triangle& t) const {
      return (static_cast<size_t>(t[0]) * 73856093u) ^ (static_cast<size_t>(t[1]) * 19349663u) ^
             (static_cast<size_t>(t[2]) * 83492791u);
    }
  };
  std::unordered_map<Triangle, int32_t, KeyHash> seen;
  std::vector<Triangle> kept;
  kept.reserve(triangles.size());
  for (const Triangle& t0 : triangles) {
    const Triangle t = {remap[static_cast<size_t>(t0[0])], remap[static_cast<size_t>(t0[1])],
                        remap[static_cast<size_t>(t0[2])]};
    const Vec3& a = welded[static_cast<size_t>(t[0])];
    const Vec3& b = welded[static_cast<size_t>(t[1])];
    const Vec3& c = welded[static_cast<size_t>(t[2])];
    const double l2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const double twice_area = (b - a).cross(c - a).norm();
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(twice_area > kDegenerateAreaRatio * l2)) {
      ++report.degenerate_dropped;
      continue;
    }
    Triangle key = t;
    std::sort(key.begin(), key.end());
    if (!seen.try_emplace(key, 0).second) {
      ++report.duplicate_dropped;
      continue;
    }
    kept.push_back(t);
  }

  // Drop vertices no kept triangle uses, keeping first-use order.
  std::vector<int32_t> used(welded.size(), -1);
  std::vector<Vec3> out_v;
  for (Triangle& t : kept)
    for (int32_t& v : t) {
      auto& u = used[static_cast<size_t>(v)];
      if (u < 0) {
        u = static_cast<int32_t>(out_v.size());
        out_v.push_back(welded[static_cast<size_t>(v)]);
      }
      v = u;
    }
  TriangleMesh mesh(std::move(out_v), std::move(kept));

  const std::string& f = report.file;
  if (report.degenerate_dropped > 0)
    report.warnings.push_back(f + ": dropped " + std::to_string(report.degenerate_dropped) +
                              " degenerate (zero-area) triangles");
  if (report.duplicate_dropped > 0)
    report.warnings.push_back(f + ": dropped " + std::to_string(report.duplicate_dropped) + " duplicate triangles");
  const MeshReport edges = checkMesh(mesh, f);
  report.open_edges = edges.open_edges;
  report.non_manifold_edges = edges.non_manifold_edges;
  report.inconsistent_edges = edges.inconsistent_edges;
  report.warnings.insert(report.warnings.end(), edges.warnings.begin(), edges.warnings.end());
  return mesh;
}

MeshReport checkMesh(const TriangleMesh& mesh, const std::string& label) {
  const MeshTopology topo(mesh);
  MeshReport r;
  r.file = label;
  r.file_triangles = mesh.triangleCount();
  r.open_edges = topo.openEdgeCount();
  r.non_manifold_edges = topo.nonManifoldEdgeCount();
  r.inconsistent_edges = topo.inconsistentEdgeCount();
  if (r.open_edges > 0)
    r.warnings.push_back(label + ": " + std::to_string(r.open_edges) +
                         " open edges (used by one triangle): the surface is not closed");
  if (r.non_manifold_edges > 0)
    r.warnings.push_back(label + ": " + std::to_string(r.non_manifold_edges) +
                         " non-manifold edges (used by more than two triangles)");
  if (r.inconsistent_edges > 0)
    r.warnings.push_back(label + ": " + std::to_string(r.inconsistent_edges) +
                         " edges whose two triangles are wound the same way (inconsistent normals)");
  return r;
}

ImportedMesh importMesh(const fs::path& file, const ImportOptions& options) {
  if (!(options.scale > 0.0) || !std::isfinite(options.scale))
    fail(file, "scale must be a positive number of metres per file unit, got " + fmt(options.scale));
  if (!options.placement.translation.allFinite() || !options.placement.rotation.allFinite() ||
      !(options.placement.rotation.transpose() * options.placement.rotation).isIdentity(1e-9) ||
      options.placement.rotation.determinant() < 0.0)
    fail(file, "placement rotation must be a proper rotation matrix and the translation finite");

  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (ec || !fs::exists(status)) fail(file, "file not found");
  if (fs::is_directory(status)) fail(file, "is a directory, not a mesh file");
  if (!fs::is_regular_file(status)) fail(file, "is not a regular file");
  const uint64_t size = fs::file_size(file, ec);
  if (ec) fail(file, "cannot determine the file size: " + ec.message());
  if (size == 0) fail(file, "file is empty");
  if (size > options.max_file_bytes)
    fail(file, "file has " + std::to_string(size) + " bytes, more than the limit of " +
                   std::to_string(options.max_file_bytes));

  const std::string ext = lower(file.extension().string());
  if (ext == ".stl") precheckStl(file, size);
  else if (ext == ".ply") precheckPly(file, size);
  else if (ext == ".obj") (void)readPrefix(file, 1);  // readable?
  else fail(file, "unsupported extension '" + file.extension().string() + "' (supported: .stl, .obj, .ply)");

  Assimp::Importer importer;
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(file.string(), 0);
    if (scene == nullptr) fail(file, std::string("could not be read: ") + importer.GetErrorString());
    checkRawScene(file, scene);
    scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                         aiProcess_SortByPType);
    if (scene == nullptr) fail(file, std::string("post-processing failed: ") + importer.GetErrorString());
  } catch (const dem::InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail(file, std::string("could not be read: ") + e.what());
  }

  MeshReport report;
  report.file = file.string();
  std::vector<Vec3> verts;
  std::vector<Triangle> tris;
  if (scene->mRootNode == nullptr) fail(file, "scene has no root node");
  collectNode(file, scene, scene->mRootNode, Eigen::Matrix4d::Identity(), verts, tris, report, 0);
  if (verts.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    fail(file, "more than 2^31 vertices");
  report.file_triangles = tris.size();
  if (report.non_triangles > 0)
    report.warnings.push_back(report.file + ": ignored " + std::to_string(report.non_triangles) +
                              " point/line primitives");
  if (tris.empty()) fail(file, "contains no triangles (empty mesh)");

  // Bounding box in file units, for the scale hint.
  Aabb file_box;
  for (const Vec3& v : verts) file_box.extend(v);
  const dem::RigidPose pose = options.placement.pose();
  for (Vec3& v : verts) {
    v = pose.apply(options.scale * v);
    if (!v.allFinite()) fail(file, "a vertex is not finite after scaling and placement");
  }

  ImportedMesh out;
  out.mesh = cleanMesh(verts, tris, report);
  if (out.mesh.empty())
    fail(file, "no triangles left after removing " + std::to_string(report.degenerate_dropped) +
                   " degenerate and " + std::to_string(report.duplicate_dropped) + " duplicate ones");

  const double extent = out.mesh.bounds().extent().maxCoeff();
  const Vec3 fe = file_box.extent();
  const std::string box = fmt(fe.x()) + " x " + fmt(fe.y()) + " x " + fmt(fe.z()) + " file units";
  const std::string hint = " (scale " + fmt(options.scale) + " m per file unit; bounding box " + box +
                           "). Check the scale: a file in mm needs scale = 0.001, in m scale = 1, in inches 0.0254";
  if (extent > options.max_extent)
    fail(file, "largest bounding-box side is " + fmt(extent) + " m, above the limit of " + fmt(options.max_extent) +
                   " m" + hint);
  if (extent < options.min_extent)
    fail(file, "largest bounding-box side is " + fmt(extent) + " m, below the limit of " + fmt(options.min_extent) +
                   " m" + hint);
  out.report = std::move(report);
  return out;
}

}  // namespace seeddem::geometry
