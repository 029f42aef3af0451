#include "metering/scenario/WallFactory.hpp"

#include "geometry/MeshImport.hpp"
#include "geometry/MeshWall.hpp"

#include <spdlog/spdlog.h>

namespace seeddem::metering {

std::unique_ptr<dem::Wall> makeMeshWall(const WallSpec& w) {
  geometry::ImportOptions io;
  io.scale = w.scale;
  io.placement = geometry::MeshPlacement::fromEulerXyzDeg(w.translation, w.rotation_deg);
  geometry::ImportedMesh im = [&] {
    try {
      return geometry::importMesh(w.file, io);
    } catch (const dem::InputError& e) {
      throw dem::InputError(w.where + ": " + e.what());
    }
  }();
  for (const auto& warning : im.report.warnings) spdlog::warn("{}", warning);
  geometry::MeshWallOptions mo;
  mo.name = w.file.filename().string();
  return std::make_unique<geometry::MeshWall>(std::move(im.mesh), w.material, w.motion, mo);
}

}  // namespace seeddem::metering
