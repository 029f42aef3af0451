#include "geometry/MeshGenerators.hpp"

#include "geometry/StlWriter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

namespace seeddem::geometry {
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

[[noreturn]] void bad(const std::string& what) { throw dem::InputError("mesh generator: " + what); }

void requirePositive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) bad(std::string(name) + " must be > 0, got " + std::to_string(v));
}

/// Indexed mesh under construction.
class Builder {
 public:
  int32_t add(const Vec3& v) {
    v_.push_back(v);
    return static_cast<int32_t>(v_.size() - 1);
  }
  const Vec3& at(int32_t i) const { return v_[static_cast<size_t>(i)]; }
  void tri(int32_t a, int32_t b, int32_t c) { t_.push_back({a, b, c}); }
  /// Planar quad a-b-c-d (cyclic), wound so that its normal points along `out`.
  void quadOut(int32_t a, int32_t b, int32_t c, int32_t d, const Vec3& out) {
    if ((at(c) - at(a)).cross(at(d) - at(b)).dot(out) >= 0.0) {
      tri(a, b, c);
      tri(a, c, d);
    } else {
      tri(a, c, b);
      tri(a, d, c);
    }
  }
  void triOut(int32_t a, int32_t b, int32_t c, const Vec3& out) {
    if ((at(b) - at(a)).cross(at(c) - at(a)).dot(out) >= 0.0) tri(a, b, c);
    else tri(a, c, b);
  }
  TriangleMesh build() { return TriangleMesh(std::move(v_), std::move(t_)); }

 private:
  std::vector<Vec3> v_;
  std::vector<Triangle> t_;
};

/// Number with a decimal point or exponent, so TOML reads it as a float.
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
std::string vec(const Vec3& v) {
  std::string s = "[";  // appended piecewise: "[" + std::string trips GCC 12's -Wrestrict false positive
  s.append(num(v.x())).append(", ").append(num(v.y())).append(", ").append(num(v.z())).append("]");
  return s;
}

}  // namespace

// ------------------------------------------------------------------ primitives

TriangleMesh makeBox(const Vec3& lo, const Vec3& hi) {
  if (!((hi.array() > lo.array()).all())) bad("box needs hi > lo on every axis");
  Builder b;
  int32_t c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = b.add({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  b.quadOut(c[0], c[2], c[6], c[4], -Vec3::UnitX());
  b.quadOut(c[1], c[3], c[7], c[5], Vec3::UnitX());
  b.quadOut(c[0], c[1], c[5], c[4], -Vec3::UnitY());
  b.quadOut(c[2], c[3], c[7], c[6], Vec3::UnitY());
  b.quadOut(c[0], c[1], c[3], c[2], -Vec3::UnitZ());
  b.quadOut(c[4], c[5], c[7], c[6], Vec3::UnitZ());
  return b.build();
}

TriangleMesh makeTube(double r_in, double r_out, double z0, double z1, int segments, int axial_segments) {
  requirePositive(r_in, "tube inner radius");
  if (!(r_out > r_in)) bad("tube outer radius must exceed the inner radius");
  if (!(z1 > z0)) bad("tube needs z1 > z0");
  if (segments < 3) bad("tube needs at least 3 segments");
  if (axial_segments < 1) bad("tube needs at least 1 axial segment");
  const int n = segments, na = axial_segments;
  Builder b;
  std::vector<std::vector<int32_t>> in(static_cast<size_t>(na + 1)), out(static_cast<size_t>(na + 1));
  for (int k = 0; k <= na; ++k) {
    const double z = z0 + (z1 - z0) * k / na;
    for (int j = 0; j < n; ++j) {
      const double th = 2.0 * kPi * j / n;
      const double cs = std::cos(th), sn = std::sin(th);
      in[static_cast<size_t>(k)].push_back(b.add({r_in * cs, r_in * sn, z}));
      out[static_cast<size_t>(k)].push_back(b.add({r_out * cs, r_out * sn, z}));
    }
  }
  auto I = [&](int k, int j) { return in[static_cast<size_t>(k)][static_cast<size_t>(j % n)]; };
  auto O = [&](int k, int j) { return out[static_cast<size_t>(k)][static_cast<size_t>(j % n)]; };
  for (int j = 0; j < n; ++j) {
    const double th = 2.0 * kPi * (j + 0.5) / n;
    const Vec3 radial(std::cos(th), std::sin(th), 0.0);
    for (int k = 0; k < na; ++k) {
      b.quadOut(O(k, j), O(k, j + 1), O(k + 1, j + 1), O(k + 1, j), radial);
      b.quadOut(I(k, j), I(k, j + 1), I(k + 1, j + 1), I(k + 1, j), -radial);
    }
    b.quadOut(I(na, j), O(na, j), O(na, j + 1), I(na, j + 1), Vec3::UnitZ());
    b.quadOut(I(0, j), O(0, j), O(0, j + 1), I(0, j + 1), -Vec3::UnitZ());
  }
  return b.build();
}

// ------------------------------------------------------------------ repose rig

TriangleMesh makeReposeCylinder(const ReposeMeshParams& p) {
  requirePositive(p.inner_diameter, "inner_diameter");
  requirePositive(p.wall_thickness, "wall_thickness");
  requirePositive(p.height, "height");
  const double r = 0.5 * p.inner_diameter;
  return makeTube(r, r + p.wall_thickness, p.cylinder_bottom, p.cylinder_bottom + p.height, p.segments,
                  p.axial_segments);
}

TriangleMesh makeReposeFloor(const ReposeMeshParams& p) {
  requirePositive(p.floor_size, "floor_size");
  requirePositive(p.floor_thickness, "floor_thickness");
  const double h = 0.5 * p.floor_size;
  return makeBox({-h, -h, -p.floor_thickness}, {h, h, 0.0});
}

void writeReposeMeshes(const fs::path& dir, const ReposeMeshParams& p) {
  fs::create_directories(dir);
  char head[256];  // STL headers are cut to 80 characters
  std::snprintf(head, sizeof head, "seeddem repose cylinder ID %.4g mm wall %.4g mm H %.4g mm n %d, mm",
                p.inner_diameter * 1e3, p.wall_thickness * 1e3, p.height * 1e3, p.segments);
  writeBinaryStl(dir / "cylinder.stl", makeReposeCylinder(p), 1000.0, std::string(head).substr(0, 80));
  std::snprintf(head, sizeof head, "seeddem repose floor %.4g x %.4g x %.4g mm, top z = 0, mm", p.floor_size * 1e3,
                p.floor_size * 1e3, p.floor_thickness * 1e3);
  writeBinaryStl(dir / "floor.stl", makeReposeFloor(p), 1000.0, std::string(head).substr(0, 80));
}

// ------------------------------------------------------------------ seed plate

namespace {

/// Seed plate: a disc in the x-z plane (axis +y), seed side y = 0, air side
/// y = thickness, with `hole_count` holes on the hole circle.
///
/// Each face is meshed in three zones. The band r1..r2 = rc -/+ d_h holds the
/// holes: it is cut along the radial lines halfway between holes into one
/// sector per hole, and each sector's boundary (arcs of M = hole_count x
/// rim_segments_per_hole grid angles, radial lines) is stitched to the hole's
/// regular polygon by merging the two loops in order of their angle about the
/// hole centre (the sector is star-shaped about it). Outside, a strip r2..R
/// on the same M angles. Inside r1, rings whose vertex count halves from one
/// ring to the next (down to 6) with a radial step of 0.87 times the new
/// segment length, so the triangles stay near-equilateral and grow towards
/// the centre, closed by a fan: few, well-shaped triangles where
/// seeds press on the face, and no bundle of slivers meeting at the centre
/// (slivers have large boxes and would make many broadphase candidates).
/// Neighbouring loops are stitched by the same angle merge, so the faces are
/// watertight with exact regular holes.
TriangleMesh makePlate(const SeedMeterParams& p) {
  requirePositive(p.plate_diameter, "plate_diameter");
  requirePositive(p.plate_thickness, "plate_thickness");
  requirePositive(p.hole_diameter, "hole_diameter");
  requirePositive(p.hole_circle_radius, "hole_circle_radius");
  requirePositive(p.hole_depth, "hole_depth");
  if (p.hole_count < 1) bad("hole_count must be >= 1");
  if (p.rim_segments_per_hole < 2) bad("rim_segments_per_hole must be >= 2");
  if (p.hole_segments < 8) bad("hole_segments must be >= 8");
  const double R = 0.5 * p.plate_diameter, t = p.plate_thickness;
  const double rc = p.hole_circle_radius, rh = 0.5 * p.hole_diameter;
  const double band = p.hole_diameter;  // half-width of the band around the hole circle
  const double r1 = rc - band, r2 = rc + band;
  const int N = p.hole_count, m = p.rim_segments_per_hole, M = N * m, K = p.hole_segments;
  if (!(r1 > 0.0)) bad("hole_circle_radius must exceed hole_diameter (holes too close to the plate centre)");
  if (!(r2 < R)) bad("hole_circle_radius + hole_diameter must be below plate_diameter/2 (holes too close to the rim)");
  if (!(rc * std::sin(kPi / N) > 1.25 * rh))
    bad("holes overlap or nearly touch: hole_circle_radius * sin(pi / hole_count) must exceed 1.25 x hole radius");
  const bool through = p.hole_depth >= t;
  const double depth = through ? t : p.hole_depth;
  const double seg = 2.0 * kPi * rc / M;
  const int n_rad = std::max(2, static_cast<int>(std::lround(2.0 * band / seg)));

  Builder b;
  std::vector<double> cs(static_cast<size_t>(M)), sn(static_cast<size_t>(M));
  for (int j = 0; j < M; ++j) {
    cs[static_cast<size_t>(j)] = std::cos(2.0 * kPi * j / M);
    sn[static_cast<size_t>(j)] = std::sin(2.0 * kPi * j / M);
  }
  auto P = [&](double r, int j, double y) {
    const auto k = static_cast<size_t>(((j % M) + M) % M);
    return Vec3(r * cs[k], y, r * sn[k]);
  };

  struct Face {
    int32_t centre;
    std::vector<std::vector<int32_t>> inner;  // rings inside r1, outermost first
    std::vector<int32_t> r1, r2, rim;
    std::vector<std::vector<int32_t>> radial;  // [k][i], i = 0..n_rad (0 -> r1, n_rad -> r2)
    std::vector<std::vector<int32_t>> hole;    // [k][q]
  };
  // Inner rings (radius, vertex count), outermost first.
  std::vector<std::pair<double, int>> inner_rings;
  {
    double rho = r1;
    int n = M;
    for (int guard = 0; guard < 64 && n > 6; ++guard) {
      const int n_next = std::max(6, (n + 1) / 2);
      const double step = 0.87 * 2.0 * kPi * rho / n_next;
      if (rho - step < 0.6 * step) break;  // close with the centre fan
      rho -= step;
      n = n_next;
      inner_rings.emplace_back(rho, n);
    }
  }
  auto makeFace = [&](double y) {
    Face f;
    f.centre = b.add({0.0, y, 0.0});
    for (const auto& [rho, n] : inner_rings) {
      f.inner.emplace_back();
      for (int j = 0; j < n; ++j) {
        const double a = 2.0 * kPi * j / n;
        f.inner.back().push_back(b.add({rho * std::cos(a), y, rho * std::sin(a)}));
      }
    }
    for (int j = 0; j < M; ++j) f.r1.push_back(b.add(P(r1, j, y)));
    for (int j = 0; j < M; ++j) f.r2.push_back(b.add(P(r2, j, y)));
    for (int j = 0; j < M; ++j) f.rim.push_back(b.add(P(R, j, y)));
    f.radial.resize(static_cast<size_t>(N));
    for (int k = 0; k < N; ++k) {
      auto& rad = f.radial[static_cast<size_t>(k)];
      rad.push_back(f.r1[static_cast<size_t>(k * m)]);
      for (int i = 1; i < n_rad; ++i) rad.push_back(b.add(P(r1 + (r2 - r1) * i / n_rad, k * m, y)));
      rad.push_back(f.r2[static_cast<size_t>(k * m)]);
    }
    return f;
  };
  auto holeCentre = [&](int k) {
    const double a = 2.0 * kPi * (k + 0.5) / N;
    return Vec3(rc * std::cos(a), 0.0, rc * std::sin(a));
  };
  auto holeRing = [&](int k, double y) {
    std::vector<int32_t> ring;
    const double a0 = 2.0 * kPi * (k + 0.5) / N;  // start radially outwards
    const Vec3 c = holeCentre(k);
    for (int q = 0; q < K; ++q) {
      const double a = a0 + 2.0 * kPi * q / K;
      ring.push_back(b.add({c.x() + rh * std::cos(a), y, c.z() + rh * std::sin(a)}));
    }
    return ring;
  };

  Face front = makeFace(0.0);
  Face back = makeFace(t);
  std::vector<std::vector<int32_t>> bottom(static_cast<size_t>(N));  // recess bottoms
  for (int k = 0; k < N; ++k) {
    front.hole.push_back(holeRing(k, 0.0));
    if (through) back.hole.push_back(holeRing(k, t));
    else bottom[static_cast<size_t>(k)] = holeRing(k, depth);
  }

  // Emits a triangle given in seed-side (front) winding, CCW in (x, z),
  // whose normal is -y; `flip` reverses it for the air-side face.
  auto face_tri = [&](bool flip, int32_t a, int32_t c1, int32_t c2) {
    if (flip) b.tri(a, c2, c1);
    else b.tri(a, c1, c2);
  };

  // Triangulates the region between an outer loop and an inner loop (both CCW
  // in (x, z)) that is star-shaped about (cx, cz): the loops are merged in
  // order of their vertices' angle about that point.
  auto stitch = [&](const std::vector<int32_t>& outer, const std::vector<int32_t>& inner, double cx, double cz,
                    bool flip) {
    auto angle = [&](int32_t v) { return std::atan2(b.at(v).z() - cz, b.at(v).x() - cx); };
    const double a_start = angle(outer[0]);
    auto rel = [&](int32_t v) {
      double a = angle(v) - a_start;
      while (a < 0.0) a += 2.0 * kPi;
      while (a >= 2.0 * kPi) a -= 2.0 * kPi;
      return a;
    };
    const size_t nb = outer.size(), nh = inner.size();
    std::vector<double> ra(nb);
    for (size_t i = 0; i < nb; ++i) ra[i] = i == 0 ? 0.0 : rel(outer[i]);
    size_t qs = 0;
    for (size_t q = 1; q < nh; ++q)
      if (rel(inner[q]) < rel(inner[qs])) qs = q;
    auto H = [&](size_t q) { return inner[(qs + q) % nh]; };
    std::vector<double> rh(nh);
    for (size_t q = 0; q < nh; ++q) rh[q] = rel(H(q));
    for (size_t i = 1; i < nb; ++i)
      if (!(ra[i] > ra[i - 1])) bad("plate mesh: a zone is not star-shaped about its centre (reduce hole_diameter)");
    for (size_t q = 1; q < nh; ++q)
      if (!(rh[q] > rh[q - 1])) bad("plate mesh: a zone is not star-shaped about its centre (reduce hole_diameter)");
    size_t i = 0, q = 0;
    while (i < nb || q < nh) {
      const double next_b = i + 1 < nb ? ra[i + 1] : 2.0 * kPi;
      const double next_h = q + 1 < nh ? rh[q + 1] : rh[0] + 2.0 * kPi;
      if (i < nb && (q == nh || next_b <= next_h)) {
        face_tri(flip, outer[i], outer[(i + 1) % nb], H(q));
        ++i;
      } else {
        face_tri(flip, outer[i % nb], H(q + 1), H(q));
        ++q;
      }
    }
  };

  auto meshFace = [&](const Face& f, bool flip, double y) {
    // Inside r1: rings stitched pairwise, centre fan.
    std::vector<const std::vector<int32_t>*> rings = {&f.r1};
    for (const auto& r : f.inner) rings.push_back(&r);
    for (size_t q = 0; q + 1 < rings.size(); ++q) stitch(*rings[q], *rings[q + 1], 0.0, 0.0, flip);
    const auto& last = *rings.back();
    for (size_t j = 0; j < last.size(); ++j) face_tri(flip, f.centre, last[j], last[(j + 1) % last.size()]);
    for (int j = 0; j < M; ++j) {
      const auto j0 = static_cast<size_t>(j), j1 = static_cast<size_t>((j + 1) % M);
      face_tri(flip, f.r2[j0], f.rim[j0], f.rim[j1]);
      face_tri(flip, f.r2[j0], f.rim[j1], f.r2[j1]);
    }
    // Band sectors.
    for (int k = 0; k < N; ++k) {
      std::vector<int32_t> loop;  // CCW in (x, z)
      const int j0 = k * m, j1 = (k + 1) * m;
      const auto& rad0 = f.radial[static_cast<size_t>(k)];
      const auto& rad1 = f.radial[static_cast<size_t>((k + 1) % N)];
      for (int i = 0; i < n_rad; ++i) loop.push_back(rad0[static_cast<size_t>(i)]);
      for (int j = j0; j < j1; ++j) loop.push_back(f.r2[static_cast<size_t>(j % M)]);
      for (int i = n_rad; i > 0; --i) loop.push_back(rad1[static_cast<size_t>(i)]);
      for (int j = j1; j > j0; --j) loop.push_back(f.r1[static_cast<size_t>(j % M)]);
      const Vec3 c = holeCentre(k);
      if (f.hole.empty()) {
        // No hole on this face (blind recess seen from the air side): fan from the hole centre.
        const int32_t centre = b.add({c.x(), y, c.z()});
        for (size_t i = 0; i < loop.size(); ++i) face_tri(flip, centre, loop[i], loop[(i + 1) % loop.size()]);
        continue;
      }
      stitch(loop, f.hole[static_cast<size_t>(k)], c.x(), c.z(), flip);
    }
  };
  meshFace(front, false, 0.0);
  meshFace(back, true, t);

  // Rim (outward +radial) and hole walls (outward towards the hole axis).
  for (int j = 0; j < M; ++j) {
    const auto j0 = static_cast<size_t>(j), j1 = static_cast<size_t>((j + 1) % M);
    b.tri(front.rim[j0], back.rim[j1], front.rim[j1]);
    b.tri(front.rim[j0], back.rim[j0], back.rim[j1]);
  }
  for (int k = 0; k < N; ++k) {
    const auto& hf = front.hole[static_cast<size_t>(k)];
    const auto& hb = through ? back.hole[static_cast<size_t>(k)] : bottom[static_cast<size_t>(k)];
    for (int q = 0; q < K; ++q) {
      const auto q0 = static_cast<size_t>(q), q1 = static_cast<size_t>((q + 1) % K);
      b.tri(hf[q0], hf[q1], hb[q1]);
      b.tri(hf[q0], hb[q1], hb[q0]);
    }
    if (!through) {
      const Vec3 c = holeCentre(k);
      const int32_t centre = b.add({c.x(), depth, c.z()});
      for (int q = 0; q < K; ++q) b.tri(centre, hb[static_cast<size_t>(q)], hb[static_cast<size_t>((q + 1) % K)]);
    }
  }
  return b.build();
}

double tanDeg(double deg) { return std::tan(deg * kPi / 180.0); }

/// Seed box: two side walls and the inclined floor as one closed solid, a
/// U-shaped profile in the x-z plane swept along y from the plate side
/// (y = -plate_gap) to the cover (y = -chamber_depth). The floor's height
/// varies linearly with y, so every face stays planar.
TriangleMesh makeSeedBox(const SeedMeterParams& p) {
  const double W = p.chamber_width, T = p.box_wall_thickness;
  const double tz = T / std::cos(p.floor_angle_deg * kPi / 180.0);  // vertical floor thickness
  auto floorZ = [&](double y) { return p.chamber_floor_low + (-y) * tanDeg(p.floor_angle_deg); };
  Builder b;
  auto profile = [&](double y) {
    const double f = floorZ(y);
    // CCW in (x, z): outer left top, down, across, up, inner right top, down, across, up.
    const double xs[8] = {-W / 2 - T, -W / 2 - T, W / 2 + T, W / 2 + T, W / 2, W / 2, -W / 2, -W / 2};
    const double zs[8] = {p.chamber_top, f - tz, f - tz, p.chamber_top, p.chamber_top, f, f, p.chamber_top};
    std::array<int32_t, 8> idx{};
    for (int i = 0; i < 8; ++i) idx[static_cast<size_t>(i)] = b.add({xs[i], y, zs[i]});
    return idx;
  };
  const double y0 = -p.plate_gap, y1 = -p.chamber_depth;
  const auto P0 = profile(y0), P1 = profile(y1);
  for (size_t i = 0; i < 8; ++i) {
    const size_t i1 = (i + 1) % 8;
    const Vec3 tangent = b.at(P0[i1]) - b.at(P0[i]);
    const Vec3 out(tangent.z(), 0.0, -tangent.x());  // outward normal of a CCW (x, z) polygon edge
    b.quadOut(P0[i], P0[i1], P1[i1], P1[i], out);
  }
  // End caps: the U split into the left column, the floor and the right column.
  const int caps[6][3] = {{0, 1, 6}, {0, 6, 7}, {1, 2, 5}, {1, 5, 6}, {2, 3, 4}, {2, 4, 5}};
  for (const auto& c : caps) {
    b.triOut(P0[static_cast<size_t>(c[0])], P0[static_cast<size_t>(c[1])], P0[static_cast<size_t>(c[2])],
             Vec3::UnitY());
    b.triOut(P1[static_cast<size_t>(c[0])], P1[static_cast<size_t>(c[1])], P1[static_cast<size_t>(c[2])],
             -Vec3::UnitY());
  }
  return b.build();
}

}  // namespace

SeedMeterMeshes makeSeedMeter(const SeedMeterParams& p) {
  requirePositive(p.chamber_width, "chamber_width");
  requirePositive(p.chamber_depth, "chamber_depth");
  requirePositive(p.box_wall_thickness, "box_wall_thickness");
  requirePositive(p.plate_gap, "plate_gap");
  requirePositive(p.cover_thickness, "cover_thickness");
  requirePositive(p.inlet_height, "inlet_height");
  if (!(p.inlet_clearance >= 0.0)) bad("inlet_clearance must be >= 0");
  if (!(p.inlet_margin >= 0.0) || !(2.0 * p.inlet_margin < p.chamber_width) ||
      !(2.0 * p.inlet_margin < p.chamber_depth - p.plate_gap))
    bad("inlet_margin must be >= 0 and leave an inlet inside the chamber");
  if (!(p.floor_angle_deg >= 0.0 && p.floor_angle_deg < 80.0)) bad("floor_angle_deg must be in [0, 80)");
  if (!(p.plate_gap < p.chamber_depth)) bad("plate_gap must be smaller than chamber_depth");
  const double slope = tanDeg(p.floor_angle_deg);
  const double floor_plate = p.chamber_floor_low + p.plate_gap * slope;  // inner floor at the box's plate edge
  const double floor_cover = p.chamber_floor_low + p.chamber_depth * slope;
  if (!(p.chamber_top > floor_cover)) bad("chamber_top must be above the floor at the cover (chamber_floor_low + chamber_depth tan(floor_angle))");
  const double R = 0.5 * p.plate_diameter;
  for (double z : {floor_plate, p.chamber_top}) {
    const double r = std::hypot(0.5 * p.chamber_width, z);
    if (!(r < R))
      bad("the chamber opening facing the plate reaches radius " + std::to_string(r * 1e3) +
          " mm, outside the plate (radius " + std::to_string(R * 1e3) +
          " mm): seeds would fall past the plate; reduce chamber_width or move chamber_floor_low/chamber_top");
  }

  SeedMeterMeshes out;
  out.plate = makePlate(p);
  out.seed_box = makeSeedBox(p);
  const double W = p.chamber_width, T = p.box_wall_thickness;
  const double tz = T / std::cos(p.floor_angle_deg * kPi / 180.0);
  out.cover = makeBox({-W / 2 - T, -p.chamber_depth - p.cover_thickness, floor_cover - tz},
                      {W / 2 + T, -p.chamber_depth, p.chamber_top});
  out.chamber.min = {-W / 2, -p.chamber_depth, floor_plate};
  out.chamber.max = {W / 2, -p.plate_gap, p.chamber_top};
  // Inner volume below chamber_top: W * integral over s = -y in [gap, D] of (top - floor(s)).
  const double D = p.chamber_depth, g = p.plate_gap;
  out.chamber_volume = W * ((p.chamber_top - p.chamber_floor_low) * (D - g) - slope * (D * D - g * g) / 2.0);
  const double mg = p.inlet_margin;
  out.inlet.min = {-W / 2 + mg, -D + mg, p.chamber_top + p.inlet_clearance};
  out.inlet.max = {W / 2 - mg, -g - mg, p.chamber_top + p.inlet_clearance + p.inlet_height};
  return out;
}

std::string seedMeterDeviceToml(const SeedMeterParams& p, const SeedMeterMeshes& m) {
  std::ostringstream o;
  o << "# seeddem device description: pneumatic corn seed-metering device (parametric model).\n"
       "# Generated by seeddem::geometry::writeSeedMeter (seeddem_generate_meshes, `seeddem mesh`):\n"
       "# change the generator parameters and regenerate rather than editing by hand.\n"
       "# Keys: docs/geometry.md, section \"device.toml\".\n"
       "# Frame: z up (gravity -z); plate axis +y through the origin; the plate's seed-side\n"
       "# face is the plane y = 0, the seed box lies at y < 0.\n"
       "# Mesh files are binary STL in mm (scale = 0.001 m per file unit); every other\n"
       "# length in this file is in m, angles in deg, speeds in rpm, times in s.\n\n";
  o << "[device]\nname = \"seed_meter\"\n";
  o << "description = \"vertical seed plate D " << num(p.plate_diameter * 1e3) << " mm with " << p.hole_count
    << " suction holes of " << num(p.hole_diameter * 1e3) << " mm on a " << num(p.hole_circle_radius * 1e3)
    << " mm radius; seed box with a " << num(p.floor_angle_deg) << " deg floor; transparent cover\"\n\n";

  // Materials: the source paper gives plexiglass only (its Table 3; docs/paper.md).
  std::vector<std::string> mats = {p.plate_material};
  for (const auto& s : {p.box_material, p.cover_material})
    if (std::find(mats.begin(), mats.end(), s) == mats.end()) mats.push_back(s);
  for (const auto& name : mats) {
    o << "[materials." << name << "]\n";
    if (name == "plexiglass")
      o << "density = 2700.0          # kg/m^3 (source study, as printed)\n"
           "poisson_ratio = 0.4\n"
           "shear_modulus = 2.5e10    # Pa (source study, as printed)\n\n";
    else o << "# properties to be given by the scenario\n\n";
  }

  auto part = [&](const char* name, const char* file, const std::string& material, bool rotating) {
    o << "[[parts]]\nname = \"" << name << "\"\nfile = \"" << file << "\"\nscale = 0.001             # m per file unit (mm)\n"
      << "material = \"" << material << "\"\n"
      << "translation = [0.0, 0.0, 0.0]   # m, placement after scaling\n"
      << "rotation_deg = [0.0, 0.0, 0.0]  # about fixed x, then y, then z\n";
    if (rotating)
      o << "[parts.motion]\ntype = \"rotation\"\naxis_point = [0.0, 0.0, 0.0]  # m\naxis = [0.0, 1.0, 0.0]\n"
        << "speed_rpm = " << num(p.plate_speed_rpm) << "         # + = right-hand rule about axis\n"
        << "start = 0.0                   # s\n\n";
    else o << "[parts.motion]\ntype = \"static\"\n\n";
  };
  part("plate", "plate.stl", p.plate_material, true);
  part("seed_box", "seed_box.stl", p.box_material, false);
  part("cover", "cover.stl", p.cover_material, false);

  o << "[inlet]        # seed generation region, above the chamber\n"
    << "min = " << vec(m.inlet.min) << "\nmax = " << vec(m.inlet.max) << "\n\n";
  o << "[chamber]      # inner space of the seed box\n"
    << "min = " << vec(m.chamber.min) << "\nmax = " << vec(m.chamber.max) << "\n"
    << "volume = " << num(m.chamber_volume) << "   # m^3 below the top of the side walls\n"
    << "floor_angle_deg = " << num(p.floor_angle_deg) << "\nfloor_low_z = " << num(p.chamber_floor_low)
    << "   # m, inner floor extended to the plate face (y = 0)\n\n";
  o << "[plate]\naxis_point = [0.0, 0.0, 0.0]\naxis = [0.0, 1.0, 0.0]\nseed_face_y = 0.0\n"
    << "radius = " << num(0.5 * p.plate_diameter) << "\nthickness = " << num(p.plate_thickness)
    << "\nhole_count = " << p.hole_count << "\nhole_diameter = " << num(p.hole_diameter)
    << "\nhole_circle_radius = " << num(p.hole_circle_radius) << "\nhole_depth = "
    << num(std::min(p.hole_depth, p.plate_thickness))
    << "\nfirst_hole_angle_deg = " << num(180.0 / p.hole_count)
    << "   # hole k at (k + 1/2) 360/hole_count deg from +x towards +z\n\n";

  o << "[generator]    # all SeedMeterParams (lengths in m)\n"
    << "plate_diameter = " << num(p.plate_diameter) << "\nplate_thickness = " << num(p.plate_thickness)
    << "\nhole_count = " << p.hole_count << "\nhole_diameter = " << num(p.hole_diameter)
    << "\nhole_circle_radius = " << num(p.hole_circle_radius) << "\nhole_depth = " << num(p.hole_depth)
    << "\nhole_segments = " << p.hole_segments << "\nrim_segments_per_hole = " << p.rim_segments_per_hole
    << "\nplate_speed_rpm = " << num(p.plate_speed_rpm) << "\nchamber_width = " << num(p.chamber_width)
    << "\nchamber_depth = " << num(p.chamber_depth) << "\nchamber_floor_low = " << num(p.chamber_floor_low)
    << "\nchamber_top = " << num(p.chamber_top) << "\nfloor_angle_deg = " << num(p.floor_angle_deg)
    << "\nbox_wall_thickness = " << num(p.box_wall_thickness) << "\nplate_gap = " << num(p.plate_gap)
    << "\ncover_thickness = " << num(p.cover_thickness) << "\ninlet_clearance = " << num(p.inlet_clearance)
    << "\ninlet_height = " << num(p.inlet_height) << "\ninlet_margin = " << num(p.inlet_margin) << "\n";
  return o.str();
}

void writeSeedMeter(const fs::path& dir, const SeedMeterParams& p) {
  const SeedMeterMeshes m = makeSeedMeter(p);
  fs::create_directories(dir);
  char head[256];  // STL headers are cut to 80 characters
  std::snprintf(head, sizeof head, "seeddem seed plate D %.4g mm, %d holes %.4g mm on R %.4g mm, mm",
                p.plate_diameter * 1e3, p.hole_count, p.hole_diameter * 1e3, p.hole_circle_radius * 1e3);
  writeBinaryStl(dir / "plate.stl", m.plate, 1000.0, std::string(head).substr(0, 80));
  std::snprintf(head, sizeof head, "seeddem seed box W %.4g D %.4g mm floor %.4g deg, mm", p.chamber_width * 1e3,
                p.chamber_depth * 1e3, p.floor_angle_deg);
  writeBinaryStl(dir / "seed_box.stl", m.seed_box, 1000.0, std::string(head).substr(0, 80));
  writeBinaryStl(dir / "cover.stl", m.cover, 1000.0, "seeddem seed box transparent cover, mm");
  std::ofstream f(dir / "device.toml", std::ios::trunc);
  if (!f) throw dem::InputError("cannot write '" + (dir / "device.toml").string() + "'");
  f << seedMeterDeviceToml(p, m);
}

}  // namespace seeddem::geometry
