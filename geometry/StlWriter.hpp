#pragma once
// Binary STL output (the format of the committed meshes in meshes/): 80-byte
// header, little-endian uint32 triangle count, then per triangle the facet
// normal, three corners (float32 each) and a zero uint16 attribute.
#include "geometry/TriangleMesh.hpp"

#include <filesystem>
#include <string>

namespace seeddem::geometry {

/// Writes `mesh` (m) as binary STL in file units of 1/units_per_m m (default
/// 1000: the file is in mm). `header` (at most 80 characters, must not start
/// with "solid" so that readers do not take the file for ASCII) is padded with
/// spaces. The output is a deterministic function of the arguments. Throws
/// dem::InputError if the file cannot be written.
void writeBinaryStl(const std::filesystem::path& file, const TriangleMesh& mesh, double units_per_m = 1000.0,
                    const std::string& header = "seeddem binary STL, units mm");

}  // namespace seeddem::geometry
