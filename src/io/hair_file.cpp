#include "io/hair_file.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/error.h"
#include "io/atomic_file.h"

namespace hairlod::io {

static_assert(std::endian::native == std::endian::little,
              ".hair is little-endian; this reader copies bytes as they are");
static_assert(sizeof(Vec3) == 3 * sizeof(float), "Vec3 must be three packed floats");

namespace {

// header layout (byte offsets)
constexpr std::size_t kHeaderSize = 128;
constexpr std::size_t kOffMagic = 0;
constexpr std::size_t kOffHairCount = 4;
constexpr std::size_t kOffPointCount = 8;
constexpr std::size_t kOffFlags = 12;
constexpr std::size_t kOffDefaultSegments = 16;
constexpr std::size_t kOffDefaultThickness = 20;
constexpr std::size_t kOffDefaultTransparency = 24;
constexpr std::size_t kOffDefaultColor = 28;
constexpr std::size_t kOffInfo = 40;
constexpr std::size_t kInfoSize = 88;
constexpr std::uint64_t kMaxCurvePoints = 65536;  // u16 segments + 1

template <class T>
T load(std::string_view bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof(T));
  return v;
}

template <class T>
void store(std::string& out, std::size_t offset, const T& v) {
  std::memcpy(out.data() + offset, &v, sizeof(T));
}

std::string byteAt(std::uint64_t offset) {
  return "byte " + std::to_string(offset);
}

// one optional per-point array of the body
struct ArraySpan {
  const char* name;
  std::uint64_t begin;  // byte offset in the file
  std::uint64_t bytes;
};

}  // namespace

HairCurves parseHair(std::string_view bytes, const std::string& file) {
  const std::uint64_t size = bytes.size();

  // header
  if (size < kHeaderSize)
    throw InputError(
        file, byteAt(0),
        "a 128-byte .hair header, but the file has only " + std::to_string(size) + " bytes");
  if (bytes.substr(kOffMagic, 4) != "HAIR")
    throw InputError(file, byteAt(kOffMagic), "the magic \"HAIR\" of a .hair file");
  const auto hair_count = load<std::uint32_t>(bytes, kOffHairCount);
  const auto point_count = load<std::uint32_t>(bytes, kOffPointCount);
  const auto flags = load<std::uint32_t>(bytes, kOffFlags);
  const auto default_segments = load<std::uint32_t>(bytes, kOffDefaultSegments);
  const bool has_segments = (flags & kHairSegments) != 0;

  if ((flags & kHairPoints) == 0)
    throw InputError(file, byteAt(kOffFlags),
                     "flags with the points bit (2) set; flags are " + std::to_string(flags));
  if (hair_count == 0)
    throw InputError(file, byteAt(kOffHairCount), "hair_count of at least 1 (the file has points)");
  if (!has_segments && default_segments == 0)
    throw InputError(file, byteAt(kOffDefaultSegments),
                     "default segments of at least 1 for every hair (there is no segments "
                     "array), found 0");

  // body layout, in 64-bit arithmetic, checked against the file size before any allocation
  const std::uint64_t np = point_count;
  const std::uint64_t segments_begin = kHeaderSize;
  const std::uint64_t segments_bytes = has_segments ? std::uint64_t{2} * hair_count : 0;
  if (segments_begin + segments_bytes > size)
    throw InputError(file, byteAt(kOffHairCount),
                     "hair_count " + std::to_string(hair_count) + " needs a segments array of " +
                         std::to_string(segments_bytes) + " bytes from byte " +
                         std::to_string(segments_begin) + ", but the file ends at byte " +
                         std::to_string(size));
  ArraySpan spans[4] = {
      {"points", 0, 12 * np},
      {"thickness", 0, (flags & kHairThickness) ? 4 * np : 0},
      {"transparency", 0, (flags & kHairTransparency) ? 4 * np : 0},
      {"colors", 0, (flags & kHairColors) ? 12 * np : 0},
  };
  std::uint64_t cursor = segments_begin + segments_bytes;
  for (auto& s : spans) {
    s.begin = cursor;
    cursor += s.bytes;
    if (cursor > size)
      throw InputError(file, byteAt(kOffPointCount),
                       "point_count " + std::to_string(point_count) + " needs a " + s.name +
                           " array of " + std::to_string(s.bytes) + " bytes from byte " +
                           std::to_string(s.begin) + ", but the file ends at byte " +
                           std::to_string(size));
  }

  // (only a >24 GiB file gets here: HairCurves counts points in int)
  if (point_count > static_cast<std::uint32_t>(INT_MAX))
    throw InputError(file, byteAt(kOffPointCount),
                     "point_count at most " + std::to_string(INT_MAX) + ", found " +
                         std::to_string(point_count));

  // segments: no empty hair, and the points add up
  std::uint64_t needed_points = 0;
  if (has_segments) {
    for (std::uint32_t h = 0; h < hair_count; ++h) {
      const std::uint64_t at = segments_begin + 2 * std::uint64_t{h};
      const auto s = load<std::uint16_t>(bytes, at);
      if (s == 0)
        throw InputError(file, byteAt(at),
                         "hair " + std::to_string(h) + ": at least 1 segment, found 0");
      needed_points += std::uint64_t{s} + 1;
    }
  } else {
    needed_points = std::uint64_t{hair_count} * (std::uint64_t{default_segments} + 1);
  }
  if (needed_points != np)
    throw InputError(file, byteAt(kOffPointCount),
                     "point_count equal to the " + std::to_string(needed_points) +
                         " points that the segments of the " + std::to_string(hair_count) +
                         " hair(s) need, found " + std::to_string(point_count));

  // curves: offsets, then each array copied as it is (little-endian, packed floats)
  HairCurves c;
  c.point_offset.resize(std::size_t{hair_count} + 1);
  c.point_offset[0] = 0;
  for (std::uint32_t h = 0; h < hair_count; ++h) {
    const std::uint32_t n =
        has_segments ? load<std::uint16_t>(bytes, segments_begin + 2 * std::size_t{h}) + 1u
                     : default_segments + 1;
    c.point_offset[h + 1] = c.point_offset[h] + n;
  }
  auto copy = [&](auto& dst, const ArraySpan& s) {
    if (s.bytes == 0) return;
    dst.resize(point_count);
    std::memcpy(static_cast<void*>(dst.data()), bytes.data() + s.begin, s.bytes);
  };
  copy(c.points, spans[0]);
  copy(c.thickness, spans[1]);
  copy(c.transparency, spans[2]);
  copy(c.colors, spans[3]);

  // positions must be finite
  for (std::uint32_t i = 0; i < point_count; ++i) {
    if (!c.points[i].allFinite())
      throw InputError(file, byteAt(spans[0].begin + 12 * std::uint64_t{i}),
                       "point " + std::to_string(i) + ": finite coordinates");
  }

  // defaults and info
  c.default_thickness = load<float>(bytes, kOffDefaultThickness);
  c.default_transparency = load<float>(bytes, kOffDefaultTransparency);
  for (int k = 0; k < 3; ++k)
    c.default_color[k] = load<float>(bytes, kOffDefaultColor + 4 * static_cast<std::size_t>(k));
  const std::string_view info = bytes.substr(kOffInfo, kInfoSize);
  c.info = std::string(info.substr(0, std::min(info.find('\0'), info.size())));
  return c;
}

HairCurves readHairFile(const std::string& path) {
  return parseHair(readFile(path), path);
}

std::string serializeHair(const HairCurves& curves) {
  const int ncurve = curves.curveCount();
  const std::size_t npoint = curves.points.size();

  // what a .hair file can hold
  if (ncurve == 0)
    throw std::invalid_argument("serializeHair: a .hair file needs at least 1 curve");
  if (curves.point_offset.front() != 0 || curves.point_offset.back() != npoint)
    throw std::invalid_argument("serializeHair: point_offset does not span the points");
  for (const auto* a : {&curves.thickness, &curves.transparency})
    if (!a->empty() && a->size() != npoint)
      throw std::invalid_argument("serializeHair: per-point array size differs from point count");
  if (!curves.colors.empty() && curves.colors.size() != npoint)
    throw std::invalid_argument("serializeHair: colors size differs from point count");
  if (npoint > UINT32_MAX) throw std::invalid_argument("serializeHair: too many points");
  bool equal = true;
  for (int c = 0; c < ncurve; ++c) {
    if (curves.point_offset[c + 1] < curves.point_offset[c])
      throw std::invalid_argument("serializeHair: point_offset decreases at curve " +
                                  std::to_string(c));
    const std::uint64_t n = curves.curvePointCount(c);
    if (n < 2 || n > kMaxCurvePoints)
      throw std::invalid_argument("serializeHair: curve " + std::to_string(c) + " has " +
                                  std::to_string(n) +
                                  " points; a .hair file stores 2 to 65536 per curve");
    equal = equal && n == static_cast<std::uint64_t>(curves.curvePointCount(0));
  }

  // header
  std::uint32_t flags = kHairPoints;
  if (!equal) flags |= kHairSegments;
  if (!curves.thickness.empty()) flags |= kHairThickness;
  if (!curves.transparency.empty()) flags |= kHairTransparency;
  if (!curves.colors.empty()) flags |= kHairColors;
  const std::size_t body = (equal ? 0 : 2 * static_cast<std::size_t>(ncurve)) +
                           npoint * (sizeof(Vec3) + sizeof(float) * !curves.thickness.empty() +
                                     sizeof(float) * !curves.transparency.empty() +
                                     sizeof(Vec3) * !curves.colors.empty());
  std::string out(kHeaderSize + body, '\0');
  std::memcpy(out.data() + kOffMagic, "HAIR", 4);
  store(out, kOffHairCount, static_cast<std::uint32_t>(ncurve));
  store(out, kOffPointCount, static_cast<std::uint32_t>(npoint));
  store(out, kOffFlags, flags);
  // with a segments array the default is unused; the first curve's count is a harmless value
  store(out, kOffDefaultSegments, static_cast<std::uint32_t>(curves.curvePointCount(0) - 1));
  store(out, kOffDefaultThickness, curves.default_thickness);
  store(out, kOffDefaultTransparency, curves.default_transparency);
  for (int k = 0; k < 3; ++k)
    store(out, kOffDefaultColor + 4 * static_cast<std::size_t>(k), curves.default_color[k]);
  const std::string_view info = curves.info;
  const std::size_t info_len = std::min({info.find('\0'), info.size(), kInfoSize});
  std::memcpy(out.data() + kOffInfo, info.data(), info_len);

  // arrays, in the order of the format
  std::size_t at = kHeaderSize;
  if (!equal) {
    for (int c = 0; c < ncurve; ++c, at += 2)
      store(out, at, static_cast<std::uint16_t>(curves.curvePointCount(c) - 1));
  }
  auto put = [&](const auto& src) {
    const std::size_t n = src.size() * sizeof(src[0]);
    if (n != 0) std::memcpy(out.data() + at, static_cast<const void*>(src.data()), n);
    at += n;
  };
  put(curves.points);
  put(curves.thickness);
  put(curves.transparency);
  put(curves.colors);
  return out;
}

void writeHairFile(const std::string& path, const HairCurves& curves) {
  writeFileAtomic(path, serializeHair(curves));
}

}  // namespace hairlod::io
