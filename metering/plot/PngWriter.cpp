#include "metering/plot/PngWriter.hpp"

#include <png.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace seeddem::metering {

void writePngRgb(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("writePngRgb: image size must be positive");
  if (rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3)
    throw std::invalid_argument("writePngRgb: buffer size is not width*height*3");
  // The simplified API reports errors through image.message instead of
  // longjmp, so no setjmp frame is needed here.
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_file(&image, path.c_str(), /*convert_to_8bit=*/0, rgb.data(),
                                         /*row_stride=*/width * 3, /*colormap=*/nullptr);
  if (!ok) {
    const std::string msg = image.message;
    png_image_free(&image);
    throw std::runtime_error("cannot write PNG '" + path + "': " + msg);
  }
}

PngHeader readPngHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open PNG '" + path + "'");
  // Signature (8 bytes), then the first chunk: length (4), type "IHDR" (4),
  // width (4), height (4), bit depth (1), colour type (1); big-endian.
  std::array<unsigned char, 26> b{};
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (in.gcount() != static_cast<std::streamsize>(b.size()))
    throw std::runtime_error("'" + path + "' is too short to be a PNG");
  if (png_sig_cmp(b.data(), 0, 8) != 0) throw std::runtime_error("'" + path + "' has no PNG signature");
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R')
    throw std::runtime_error("'" + path + "': first PNG chunk is not IHDR");
  auto be32 = [&](int at) {
    return static_cast<int>((std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
                            (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]});
  };
  PngHeader h;
  h.width = be32(16);
  h.height = be32(20);
  h.bit_depth = b[24];
  h.color_type = b[25];
  return h;
}

}  // namespace seeddem::metering
