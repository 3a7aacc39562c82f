#pragma once
// PNG images (stb_image_write / stb_image): 8-bit RGB, top row first. Writing encodes
// into memory and writes the file atomically (temporary, then rename).

#include <cstdint>
#include <string>
#include <vector>

namespace hairlod::io {

/// PNG bytes of an RGB image (zlib level `compression`, 0..9; low levels are much faster
/// and the frames of a run are written once and read rarely).
std::string encodePng(const std::uint8_t* rgb, int width, int height, int compression = 6);
/// Writes a PNG file atomically; throws std::runtime_error naming the path on failure.
void writePngFile(const std::string& path, const std::uint8_t* rgb, int width, int height,
                  int compression = 6);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};
/// Reads a PNG (any channel count, converted to RGB). Throws InputError naming the file.
RgbImage readPngFile(const std::string& path);

}  // namespace hairlod::io
