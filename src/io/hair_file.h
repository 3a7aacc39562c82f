#pragma once
// Reading and writing Cem Yuksel's .hair format (http://www.cemyuksel.com/research/hairmodels/):
// a 128-byte little-endian header, then the arrays the flags name, in this order:
// segments (u16 per strand), points (3×f32 per point), thickness (f32 per point),
// transparency (f32 per point), colours (3×f32 per point).

#include <cstdint>
#include <string>
#include <string_view>

#include "core/hair_curves.h"

namespace hairlod::io {

/// Header flags of the .hair format.
enum HairFlags : std::uint32_t {
  kHairSegments = 1,
  kHairPoints = 2,
  kHairThickness = 4,
  kHairTransparency = 8,
  kHairColors = 16,
};

/// Parses .hair bytes. `file` names the source in error messages.
/// Throws InputError naming the file and byte offset on any malformed input.
HairCurves parseHair(std::string_view bytes, const std::string& file);
/// Reads a .hair file (see parseHair).
HairCurves readHairFile(const std::string& path);
/// Serialises to .hair bytes. Writes the segments array unless every curve has the same
/// number of segments, the thickness/transparency/colour arrays when non-empty, and at most
/// 88 bytes of info. Throws std::invalid_argument for what the format cannot hold: no
/// curves, a curve of fewer than 2 or more than 65536 points, or inconsistent arrays.
std::string serializeHair(const HairCurves& curves);
/// Writes a .hair file atomically (temporary file, then rename).
void writeHairFile(const std::string& path, const HairCurves& curves);

}  // namespace hairlod::io
