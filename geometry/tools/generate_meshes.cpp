// Regenerates the committed meshes from the generator defaults:
//   seeddem_generate_meshes [<meshes-dir>]
// writes <dir>/repose/{cylinder,floor}.stl and
// <dir>/seed_meter/{plate,seed_box,cover}.stl + device.toml, then checks that
// every part is closed and consistently oriented.
#include "geometry/MeshGenerators.hpp"
#include "geometry/MeshImport.hpp"

#include <cstdio>
#include <exception>

#ifndef SEEDDEM_MESHES_DIR
#define SEEDDEM_MESHES_DIR "meshes"
#endif

int main(int argc, char** argv) {
  using namespace seeddem::geometry;
  const std::filesystem::path dir = argc > 1 ? argv[1] : SEEDDEM_MESHES_DIR;
  try {
    writeReposeMeshes(dir / "repose");
    writeSeedMeter(dir / "seed_meter");
    int bad = 0;
    for (const char* f : {"repose/cylinder.stl", "repose/floor.stl", "seed_meter/plate.stl",
                          "seed_meter/seed_box.stl", "seed_meter/cover.stl"}) {
      const ImportedMesh m = importMesh(dir / f);
      const MeshReport& r = m.report;
      std::printf("%-28s %7zu triangles, open %zu, non-manifold %zu, inconsistent %zu, volume %.6g mm^3\n", f,
                  m.mesh.triangleCount(), r.open_edges, r.non_manifold_edges, r.inconsistent_edges,
                  m.mesh.signedVolume() * 1e9);
      if (r.open_edges + r.non_manifold_edges + r.inconsistent_edges > 0 || !r.warnings.empty()) ++bad;
    }
    return bad == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "seeddem_generate_meshes: %s\n", e.what());
    return 2;
  }
}
