#include "geometry/StlWriter.hpp"

#include <cstring>
#include <fstream>

namespace seeddem::geometry {
namespace {

void putU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
void putF32(std::string& out, double v) {
  const float f = static_cast<float>(v);
  uint32_t bits = 0;
  std::memcpy(&bits, &f, 4);
  putU32(out, bits);
}

}  // namespace

void writeBinaryStl(const std::filesystem::path& file, const TriangleMesh& mesh, double units_per_m,
                    const std::string& header) {
  if (header.size() > 80 || header.rfind("solid", 0) == 0)
    throw dem::InputError("STL header must be at most 80 characters and not start with 'solid'");
  std::string out = header;
  out.resize(80, ' ');
  putU32(out, static_cast<uint32_t>(mesh.triangleCount()));
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3& n = mesh.normals()[t];
    for (int i = 0; i < 3; ++i) putF32(out, n[i]);
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) putF32(out, mesh.vertex(t, k)[i] * units_per_m);
    out.push_back('\0');
    out.push_back('\0');
  }
  std::ofstream f(file, std::ios::binary | std::ios::trunc);
  if (!f) throw dem::InputError("cannot write '" + file.string() + "'");
  f.write(out.data(), static_cast<std::streamsize>(out.size()));
  if (!f) throw dem::InputError("error writing '" + file.string() + "'");
}

}  // namespace seeddem::geometry
