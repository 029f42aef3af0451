#pragma once
// A seed-metering device description (device.toml, docs/geometry.md): its
// parts (mesh file, scale, placement, material, motion), the seed inlet
// region and the seed chamber. Loading checks what a CAD export gets wrong:
// a missing mesh, a unit mismatch (a part 1000x too big or small against the
// chamber), an inlet that does not lie over the chamber; every message names
// the file, the line where known and the key.
#include "dem/Motion.hpp"
#include "dem/Types.hpp"
#include "geometry/TriangleMesh.hpp"
#include "metering/scenario/Scenario.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace seeddem::metering::seedbox {

struct DevicePart {
  std::string name;
  std::filesystem::path file;  ///< resolved against the device file's folder
  double scale = 1e-3;         ///< [m per file unit]
  dem::Vec3 translation = dem::Vec3::Zero();   ///< [m]
  dem::Vec3 rotation_deg = dem::Vec3::Zero();  ///< about fixed x, then y, then z [deg]
  std::string material;        ///< a material name of the parameter file
  bool rotating = false;       ///< motion.type = "rotation"
  dem::Vec3 axis_point = dem::Vec3::Zero(), axis = dem::Vec3::UnitY();
  double speed_rpm = 0.0;      ///< the file's speed (the drop test keeps the plate still unless asked)
  double start = 0.0;          ///< [s]
  geometry::Aabb bounds;       ///< of the placed mesh [m]
  std::string where;           ///< "file:line" for messages
};

struct Device {
  std::filesystem::path source;
  std::string name;
  std::vector<DevicePart> parts;
  geometry::Aabb inlet;        ///< seed generation region [m]
  geometry::Aabb chamber;      ///< inner space of the seed box [m]
  double floor_angle_deg = 0.0;
  double floor_low_z = 0.0;    ///< [m] z where the inner floor meets the plate face
  double plate_face_y = 0.0;   ///< [m] the plate's seed-side face (y = const); the box lies at y < it
  /// Chamber depth from the plate face to the cover [m].
  double depth() const { return plate_face_y - chamber.min.y(); }
};

/// Loads and checks a device file. Throws dem::InputError.
Device loadDevice(const std::filesystem::path& file);

/// The parts as mesh walls with materials from `materials` (each part's
/// material must be defined there: InputError naming the part otherwise).
/// A rotating part turns at `plate_rpm` when given, else stays still.
std::vector<WallSpec> deviceWalls(const Device& d, const dem::MaterialTable& materials,
                                  std::optional<double> plate_rpm);

}  // namespace seeddem::metering::seedbox
