#pragma once
// Parametric meshes of the test rigs: the angle-of-repose cylinder and floor,
// and a pneumatic corn seed-metering device (seed plate, seed box, cover).
// Builders return closed, outward-oriented TriangleMeshes in SI units (m);
// writers store them as binary STL in mm plus, for the seed meter, a
// device.toml. Every dimension is a named parameter with a documented default
// (docs/geometry.md, "Generators"). The files in meshes/ are the output of
// the defaults (seeddem_generate_meshes or `seeddem mesh ...`).
//
// Frames: z is up (gravity -z). Repose rig: cylinder axis = z axis, floor top
// face at z = 0. Seed meter: plate axis = +y through the origin, the plate's
// seed-side face in the plane y = 0 and its air side at y = plate_thickness;
// the seed box is on the seed side (y < 0) below and beside the axis.
#include "geometry/TriangleMesh.hpp"

#include <filesystem>
#include <string>

namespace seeddem::geometry {

// ---------------------------------------------------------------- primitives

/// Closed box [lo, hi] (12 triangles, outward normals).
TriangleMesh makeBox(const Vec3& lo, const Vec3& hi);

/// Closed tube about the z axis, radii r_in < r_out [m], from z0 to z1 [m]:
/// inner and outer lateral faces and two annular rims. `segments` facets
/// around (vertices on the true circles), `axial_segments` along z.
TriangleMesh makeTube(double r_in, double r_out, double z0, double z1, int segments, int axial_segments = 1);

// ---------------------------------------------------------------- repose rig

struct ReposeMeshParams {
  /// Inner diameter of the plexiglass cylinder [m] (source study: ID 50 mm).
  double inner_diameter = 0.050;
  /// Wall thickness [m] (not given in the study; 3 mm is a common PMMA tube).
  double wall_thickness = 0.003;
  /// Height [m]. 1000 horse-tooth seeds of ~0.4 cm^3 at a packing fraction of
  /// ~0.6 fill ~0.67 L, i.e. a ~340 mm column in a 50 mm tube; 400 mm leaves room.
  double height = 0.400;
  /// Facets around. Facet error R (1 - cos(pi/n)) = 0.013 mm at R = 25 mm, n = 96;
  /// neighbouring facets differ by 360/n = 3.75 deg, below the 10 deg patch threshold.
  int segments = 96;
  int axial_segments = 1;        ///< facets along the height (1: full-height strips)
  double floor_size = 0.400;     ///< side of the square floor plate [m]
  double floor_thickness = 0.010;///< [m]; the floor's top face is z = 0
  double cylinder_bottom = 0.0;  ///< z of the cylinder's lower rim [m] (0: standing on the floor)
};

TriangleMesh makeReposeCylinder(const ReposeMeshParams& p = {});
TriangleMesh makeReposeFloor(const ReposeMeshParams& p = {});
/// Writes dir/cylinder.stl and dir/floor.stl (binary, mm); creates dir.
void writeReposeMeshes(const std::filesystem::path& dir, const ReposeMeshParams& p = {});

// ---------------------------------------------------------------- seed meter

struct SeedMeterParams {
  // Seed plate (vertical disc, axis +y through the origin).
  double plate_diameter = 0.200;    ///< [m]
  double plate_thickness = 0.003;   ///< [m]
  int hole_count = 26;              ///< suction holes
  double hole_diameter = 0.0055;    ///< [m]
  /// Radius [m] of the circle through the hole centres. The issue's "80 mm
  /// hole circle" is read as a radius: on a 200 mm plate it puts the holes
  /// 20 mm inside the rim with a 19.3 mm pitch (26 holes), longer than a
  /// 13 mm seed; as a diameter the pitch would be 9.7 mm, shorter than a seed.
  double hole_circle_radius = 0.080;
  /// Depth of the holes from the seed-side face [m]; >= plate_thickness means
  /// through-holes (the default), less gives blind cylindrical recesses.
  double hole_depth = 0.003;
  int hole_segments = 48;           ///< facets around each hole (7.5 deg < patch threshold)
  int rim_segments_per_hole = 12;   ///< plate rim facets per hole pitch (12 x 26 = 312 around)
  double plate_speed_rpm = 25.0;    ///< written to device.toml; + = right-hand about +y

  // Seed box (seed chamber) on the seed side, below the plate axis.
  double chamber_width = 0.090;     ///< inner width along x [m]
  /// Inner depth along -y, plate face to cover [m]. 200 mm so that the
  /// paper's drop test (1000 seeds, about 0.85 L in bulk) settles as a free bed
  /// on the floor whose surface L1 / L2 measure (docs/seedbox.md). The 80 mm
  /// box used before 2026-12-19 holds 0.94 L below its rim: 1000 seeds would
  /// fill most of it and reach the cover (estimated from the bulk volume of a
  /// 100-seed run, about 85 mL).
  double chamber_depth = 0.200;
  double chamber_floor_low = -0.085;///< z of the inner floor where it meets the plate (y = 0) [m]
  double chamber_top = 0.070;       ///< z of the open top of the side walls [m]
  /// Floor inclination [deg], rising away from the plate so that seeds slide
  /// towards it (above the ~25 deg angle of repose of corn).
  double floor_angle_deg = 30.0;
  double box_wall_thickness = 0.003;///< side walls and floor [m]
  double plate_gap = 0.001;         ///< clearance between the box's plate-side edges and the plate face [m]
  double cover_thickness = 0.003;   ///< transparent cover closing the chamber at y = -chamber_depth [m]

  // Seed inlet region (a box above the chamber where seeds are generated).
  double inlet_clearance = 0.010;   ///< from the top of the side walls to the inlet's bottom [m]
  double inlet_height = 0.060;      ///< [m]
  double inlet_margin = 0.005;      ///< inset from the chamber's inner walls in x and y [m]

  std::string plate_material = "plexiglass";
  std::string box_material = "plexiglass";
  std::string cover_material = "plexiglass";
};

struct SeedMeterMeshes {
  TriangleMesh plate, seed_box, cover;  ///< [m], device frame
  Aabb chamber;                         ///< inner chamber bounding box [m]
  double chamber_volume = 0.0;          ///< inner volume below chamber_top [m^3]
  Aabb inlet;                           ///< seed inlet region [m]
};

/// Builds the three parts. Throws dem::InputError naming the parameter for
/// inconsistent values (holes overlapping each other or the rim, the
/// chamber opening extending past the plate, ...).
SeedMeterMeshes makeSeedMeter(const SeedMeterParams& p = {});
/// device.toml text for the parts written by writeSeedMeter (keys in docs/geometry.md).
std::string seedMeterDeviceToml(const SeedMeterParams& p, const SeedMeterMeshes& m);
/// Writes dir/plate.stl, dir/seed_box.stl, dir/cover.stl (binary, mm) and
/// dir/device.toml; creates dir.
void writeSeedMeter(const std::filesystem::path& dir, const SeedMeterParams& p = {});

}  // namespace seeddem::geometry
