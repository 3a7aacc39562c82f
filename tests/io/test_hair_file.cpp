#include "io/hair_file.h"

#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"

namespace fs = std::filesystem;
using hairlod::HairCurves;
using hairlod::InputError;
using hairlod::Vec3;
namespace io = hairlod::io;

namespace {

// Curves with `counts[c]` points each, every value distinct and not round.
HairCurves makeCurves(const std::vector<int>& counts, bool optional_arrays) {
  HairCurves h;
  int k = 0;
  for (const int n : counts) {
    std::vector<Vec3> p;
    for (int i = 0; i < n; ++i, ++k)
      p.emplace_back(0.1f * static_cast<float>(k), -1.0f / static_cast<float>(k + 3),
                     1e-3f * static_cast<float>(k) * static_cast<float>(k));
    h.addCurve(p.data(), n);
  }
  if (optional_arrays) {
    for (int i = 0; i < h.pointCount(); ++i) {
      h.thickness.push_back(0.01f + 1e-4f * static_cast<float>(i));
      h.transparency.push_back(1.0f / static_cast<float>(i + 7));
      h.colors.emplace_back(0.3f, 0.2f + 1e-3f * static_cast<float>(i), 0.1f);
    }
  }
  h.default_thickness = 0.07f;
  h.default_transparency = 0.25f;
  h.default_color = Vec3(0.9f, 0.5f, 0.125f);
  h.info = "hairlod test";
  return h;
}

std::uint32_t bits(float f) {
  return std::bit_cast<std::uint32_t>(f);
}

void expectSameFloats(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(a[i][k]), bits(b[i][k])) << "index " << i;
}

void expectSameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(bits(a[i]), bits(b[i])) << "index " << i;
}

void expectSameCurves(const HairCurves& a, const HairCurves& b) {
  EXPECT_EQ(a.point_offset, b.point_offset);
  expectSameFloats(a.points, b.points);
  expectSameFloats(a.thickness, b.thickness);
  expectSameFloats(a.transparency, b.transparency);
  expectSameFloats(a.colors, b.colors);
  EXPECT_EQ(bits(a.default_thickness), bits(b.default_thickness));
  EXPECT_EQ(bits(a.default_transparency), bits(b.default_transparency));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(a.default_color[k]), bits(b.default_color[k]));
  EXPECT_EQ(a.info, b.info);
}

// serialize → parse → serialize: identical bytes, identical curves
void expectRoundTrip(const HairCurves& h) {
  const std::string bytes = io::serializeHair(h);
  const HairCurves back = io::parseHair(bytes, "round.hair");
  expectSameCurves(h, back);
  EXPECT_EQ(io::serializeHair(back), bytes);
}

std::uint32_t readU32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

template <class T>
void put(std::string& b, std::size_t at, T v) {
  if (b.size() < at + sizeof(T)) b.resize(at + sizeof(T));
  std::memcpy(b.data() + at, &v, sizeof(T));
}

// A 128-byte header with the given counts, flags and default segments.
std::string header(std::uint32_t hairs, std::uint32_t points, std::uint32_t flags,
                   std::uint32_t default_segments) {
  std::string b(128, '\0');
  std::memcpy(b.data(), "HAIR", 4);
  put(b, 4, hairs);
  put(b, 8, points);
  put(b, 12, flags);
  put(b, 16, default_segments);
  return b;
}

// The message of the InputError that parsing `bytes` throws ("" and a failure if none).
std::string parseError(const std::string& bytes) {
  try {
    io::parseHair(bytes, "bad.hair");
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error";
  return "";
}

// Checks the error begins "bad.hair: byte N: ".
void expectErrorAt(const std::string& bytes, std::size_t offset) {
  const std::string msg = parseError(bytes);
  const std::string prefix = "bad.hair: byte " + std::to_string(offset) + ": ";
  EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg;
}

}  // namespace

TEST(HairFile, RoundTripVaryingSegmentsAllArrays) {
  const HairCurves h = makeCurves({2, 5, 3, 17, 4}, true);
  expectRoundTrip(h);
  const std::string bytes = io::serializeHair(h);
  EXPECT_EQ(readU32(bytes, 12), io::kHairSegments | io::kHairPoints | io::kHairThickness |
                                    io::kHairTransparency | io::kHairColors);
  EXPECT_EQ(bytes.size(), 128u + 5 * 2 + 31 * (12 + 4 + 4 + 12));
}

TEST(HairFile, RoundTripEqualSegmentsHasNoSegmentsArray) {
  const HairCurves h = makeCurves({6, 6, 6, 6}, false);
  expectRoundTrip(h);
  const std::string bytes = io::serializeHair(h);
  EXPECT_EQ(readU32(bytes, 12), io::kHairPoints);
  EXPECT_EQ(readU32(bytes, 16), 5u);  // default segments
  EXPECT_EQ(bytes.size(), 128u + 24 * 12);
}

TEST(HairFile, RoundTripSingleCurve) {
  HairCurves h = makeCurves({9}, true);
  h.transparency.clear();
  expectRoundTrip(h);
  EXPECT_EQ(readU32(io::serializeHair(h), 12),
            io::kHairPoints | io::kHairThickness | io::kHairColors);
}

TEST(HairFile, InfoTruncatedTo88Bytes) {
  HairCurves h = makeCurves({3, 3}, false);
  h.info = std::string(100, 'i');
  const HairCurves back = io::parseHair(io::serializeHair(h), "info.hair");
  EXPECT_EQ(back.info, std::string(88, 'i'));
}

TEST(HairFile, SerializeRejectsCurvesTheFormatCannotHold) {
  EXPECT_THROW(io::serializeHair(makeCurves({3, 1, 3}, false)), std::invalid_argument);
  EXPECT_THROW(io::serializeHair(makeCurves({3, 65537}, false)), std::invalid_argument);
  EXPECT_THROW(io::serializeHair(HairCurves{}), std::invalid_argument);
  EXPECT_NO_THROW(io::serializeHair(makeCurves({2, 65536}, false)));
  try {
    io::serializeHair(makeCurves({3, 3, 1}, false));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("curve 2"), std::string::npos) << e.what();
  }
}

TEST(HairFile, TrailingBytesAreAllowed) {
  const HairCurves h = makeCurves({2, 4}, true);
  const HairCurves back = io::parseHair(io::serializeHair(h) + "trailing junk", "t.hair");
  expectSameCurves(h, back);
}

TEST(HairFile, ReadsOtherWritersDefaults) {
  // no segments array: every hair has "default segments" segments
  std::string b = header(2, 6, io::kHairPoints, 2);
  for (int i = 0; i < 18; ++i) put(b, 128 + 4 * static_cast<std::size_t>(i), float(i));
  const HairCurves h = io::parseHair(b, "d.hair");
  EXPECT_EQ(h.point_offset, (std::vector<std::uint32_t>{0, 3, 6}));
  EXPECT_EQ(h.points[4], Vec3(12, 13, 14));
  EXPECT_TRUE(h.thickness.empty());
  EXPECT_TRUE(h.colors.empty());
}

TEST(HairFile, WriteThenReadFromDisk) {
  const fs::path dir = fs::path(HAIRLOD_TEST_TMP) / "hair_file";
  fs::create_directories(dir);
  const std::string path = (dir / "curves.hair").string();
  const HairCurves h = makeCurves({4, 2, 8}, true);
  io::writeHairFile(path, h);
  expectSameCurves(h, io::readHairFile(path));
  EXPECT_THROW(io::readHairFile((dir / "missing.hair").string()), InputError);
}

TEST(HairFileErrors, ShortHeader) {
  expectErrorAt(io::serializeHair(makeCurves({3}, false)).substr(0, 100), 0);
  expectErrorAt("", 0);
}

TEST(HairFileErrors, BadMagic) {
  std::string b = io::serializeHair(makeCurves({3}, false));
  b[3] = 'X';
  expectErrorAt(b, 0);
}

TEST(HairFileErrors, MissingPointsFlag) {
  std::string b = io::serializeHair(makeCurves({3, 4}, false));
  put(b, 12, std::uint32_t{io::kHairSegments});
  expectErrorAt(b, 12);
}

TEST(HairFileErrors, ZeroHairCount) {
  expectErrorAt(header(0, 0, io::kHairPoints, 1) + std::string(64, '\0'), 4);
}

TEST(HairFileErrors, ZeroSegmentsInArrayNamesHair) {
  std::string b = io::serializeHair(makeCurves({3, 4, 5}, false));
  put(b, 128 + 2 * 2, std::uint16_t{0});  // hair 2
  expectErrorAt(b, 132);
  EXPECT_NE(parseError(b).find("hair 2"), std::string::npos);
}

TEST(HairFileErrors, ZeroDefaultSegments) {
  std::string b = io::serializeHair(makeCurves({3, 3}, false));
  put(b, 16, std::uint32_t{0});
  expectErrorAt(b, 16);
}

TEST(HairFileErrors, PointCountMismatch) {
  std::string b = io::serializeHair(makeCurves({3, 4}, false));
  put(b, 8, std::uint32_t{6});  // the segments need 7
  expectErrorAt(b, 8);
}

TEST(HairFileErrors, CountsLargerThanFileDoNotAllocate) {
  const auto start = std::chrono::steady_clock::now();
  std::string b = header(1, 0xFFFFFFFFu, io::kHairPoints, 1);
  b.resize(200);
  expectErrorAt(b, 8);
  EXPECT_NE(parseError(b).find("file ends at byte 200"), std::string::npos) << parseError(b);
  // hair_count too large for the segments array
  std::string s = header(0xFFFFFFFFu, 2, io::kHairPoints | io::kHairSegments, 1);
  s.resize(200);
  expectErrorAt(s, 4);
  // default segments so large the hairs cannot fit
  std::string d = header(0xFFFFFFFFu, 0xFFFFFFFFu, io::kHairPoints, 0xFFFFFFFFu);
  d.resize(200);
  expectErrorAt(d, 8);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(100));
}

TEST(HairFileErrors, TruncatedPointsArray) {
  const std::string b = io::serializeHair(makeCurves({3, 4}, false));
  const std::string msg = parseError(b.substr(0, b.size() - 1));
  EXPECT_EQ(msg.rfind("bad.hair: byte 8: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("points array"), std::string::npos) << msg;
}

TEST(HairFileErrors, TruncatedOptionalArray) {
  const std::string b = io::serializeHair(makeCurves({3, 4}, true));
  const std::string msg = parseError(b.substr(0, b.size() - 12));
  EXPECT_EQ(msg.rfind("bad.hair: byte 8: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("colors array"), std::string::npos) << msg;
}

TEST(HairFileErrors, NanCoordinateNamesPoint) {
  std::string b = io::serializeHair(makeCurves({3, 4}, false));
  // point 5, y; the body starts after the 2 u16 segment counts
  const std::size_t at = 128 + 4 + 5 * 12;
  put(b, at + 4, std::numeric_limits<float>::quiet_NaN());
  expectErrorAt(b, at);
  EXPECT_NE(parseError(b).find("point 5"), std::string::npos);
  put(b, at + 4, std::numeric_limits<float>::infinity());
  expectErrorAt(b, at);
}
