#pragma once
// Minimal PNG output for analysis pictures (repose-angle silhouettes): 8-bit
// RGB images written with libpng's simplified API (libpng >= 1.6), plus a
// header reader used by tests and tools to check what was written.
#include <cstdint>
#include <span>
#include <string>

namespace seeddem::metering {

/// What the IHDR chunk of a PNG file says (PNG spec, section 11.2.2).
struct PngHeader {
  int width = 0, height = 0;  ///< [pixel]
  int bit_depth = 0;          ///< bits per channel
  int color_type = 0;         ///< 2 = RGB, 6 = RGBA, 0 = grey, ...
};

/// Writes an 8-bit RGB image: `rgb` holds width*height*3 bytes, rows from
/// the top of the picture down, each row left to right, R,G,B per pixel.
/// Throws std::invalid_argument for a size mismatch or non-positive size,
/// std::runtime_error naming the path when libpng cannot write the file.
void writePngRgb(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb);

/// Reads and checks the 8-byte signature and the IHDR chunk of `path`
/// without decoding the image. Throws std::runtime_error naming the path if
/// the file cannot be read or is not a PNG.
PngHeader readPngHeader(const std::string& path);

}  // namespace seeddem::metering
