// The CPU strand rasteriser against what GL's multisampled lines do: which samples a
// segment covers, the depth test, coverage masks, and thread-count independence. Pure CPU:
// no GL context needed.

#include "render/strand_raster.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>
#include <vector>

namespace hairlod::render {
namespace {

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> rgba;
  std::vector<float> depth;
  Canvas(int w_, int h_, float z = 1.0f)
      : w(w_),
        h(h_),
        rgba(static_cast<std::size_t>(w_) * h_ * 4, 0),
        depth(static_cast<std::size_t>(w_) * h_, z) {
    for (std::size_t p = 0; p < depth.size(); ++p) rgba[4 * p + 3] = 255;
  }
  int red(int x, int y) const { return rgba[4 * (static_cast<std::size_t>(y) * w + x)]; }
};

RasterPoint point(float x, float y, float z) {
  return {x, y, z, 1.0f};
}

// a colour for each of n points: pure red
std::vector<std::uint32_t> red(std::size_t n) {
  return std::vector<std::uint32_t>(n, packColor(1.0f, 0.0f, 0.0f));
}

TEST(StrandRasterizer, CoversTheSamplesInsideItsRectangle) {
  // a one-pixel line along row 8 from x = 2 to 12: its rectangle spans y ∈ [7.5, 8.5], so
  // of each pixel of rows 7 and 8 in columns 2..11 it covers the two samples (of GL's four)
  // on its side of the pixel's middle, and nothing else
  Canvas c(16, 16);
  const std::vector<RasterPoint> pts = {point(2.0f, 8.0f, 0.5f), point(12.0f, 8.0f, 0.5f)};
  const std::vector<RasterCurve> curves = {{0, 2, 1.0f, false, 0}};
  StrandRasterizer r;
  r.draw(pts.data(), red(pts.size()).data(), curves, c.w, c.h, 4, 1.0f, c.rgba.data(),
         c.depth.data());
  EXPECT_EQ(r.segments(), 1);
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const bool half = (y == 7 || y == 8) && x >= 2 && x < 12;
      EXPECT_EQ(c.red(x, y), half ? 128 : 0) << x << "," << y;
    }
  // one sample a pixel (at its centre): the line's pixels are row 8's (y = 8.5 is on the
  // rectangle's edge, inside) and row 7's centre at 7.5 is on the other edge: both in
  Canvas one(16, 16);
  r.draw(pts.data(), red(pts.size()).data(), curves, one.w, one.h, 1, 1.0f, one.rgba.data(),
         one.depth.data());
  int lit = 0;
  for (int y = 0; y < one.h; ++y)
    for (int x = 0; x < one.w; ++x) lit += one.red(x, y) == 255;
  EXPECT_EQ(lit, 20);
}

TEST(StrandRasterizer, HiddenWhereTheImageIsNearer) {
  // the left half of the image lies at depth 0.3: a strand at 0.5 shows on the right only,
  // one at 0.2 everywhere it passes
  Canvas c(16, 16);
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < 8; ++x) c.depth[static_cast<std::size_t>(y) * c.w + x] = 0.3f;
  const std::vector<RasterPoint> pts = {point(0.0f, 4.5f, 0.5f), point(16.0f, 4.5f, 0.5f),
                                        point(0.0f, 11.5f, 0.2f), point(16.0f, 11.5f, 0.2f)};
  const std::vector<RasterCurve> curves = {{0, 2, 1.0f, false, 0}, {2, 2, 1.0f, false, 1}};
  StrandRasterizer r;
  r.draw(pts.data(), red(pts.size()).data(), curves, c.w, c.h, 4, 1.0f, c.rgba.data(),
         c.depth.data());
  for (int x = 0; x < c.w; ++x) {
    EXPECT_EQ(c.red(x, 4), x < 8 ? 0 : 255) << x;
    EXPECT_EQ(c.red(x, 11), 255) << x;
  }
}

TEST(StrandRasterizer, MaskedCurvesCoverTheirShareAndFadesComplementEachOther) {
  // ribbons 40 px wide over the whole image: alpha 0.5 covers about half the samples; an
  // old level fading out (alpha 0.5) and the new one fading in (alpha 0.5) on top of each
  // other cover complementary samples, so together they cover every sample
  const auto cover = [](std::vector<RasterCurve> curves, std::vector<RasterPoint> pts) {
    Canvas c(32, 32);
    StrandRasterizer r;
    r.draw(pts.data(), red(pts.size()).data(), curves, c.w, c.h, 4, 40.0f, c.rgba.data(),
           c.depth.data());
    double sum = 0.0;
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) sum += c.red(x, y) / 255.0;
    return sum / (c.w * c.h);
  };
  const double half = cover({{0, 2, 0.5f, false, 3}}, {point(-1, 16, 0.5f), point(33, 16, 0.5f)});
  EXPECT_NEAR(half, 0.5, 0.08);
  const double both =
      cover({{0, 2, 0.5f, true, 3}, {2, 2, 0.5f, false, 4}},
            {point(-1, 16, 0.4f), point(33, 16, 0.4f), point(-1, 16, 0.5f), point(33, 16, 0.5f)});
  EXPECT_GT(both, 0.99);
}

TEST(StrandRasterizer, EndsFarOffTheImageAreClipped) {
  // a segment from far outside to inside (an end near the camera plane lands far away):
  // it is drawn where it crosses the image, nothing else, and no coordinate overflows
  Canvas c(16, 16);
  const std::vector<RasterPoint> pts = {point(-3e9f, 8.0f + 3e8f, 0.5f), point(12.0f, 8.0f, 0.5f),
                                        point(1e30f, -1e30f, 0.5f), point(4.0f, 4.0f, 0.5f)};
  const std::vector<RasterCurve> curves = {{0, 2, 1.0f, false, 0}, {2, 2, 1.0f, false, 1}};
  StrandRasterizer r;
  r.draw(pts.data(), red(pts.size()).data(), curves, c.w, c.h, 4, 1.0f, c.rgba.data(),
         c.depth.data());
  int lit = 0;
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) lit += c.red(x, y) > 0;
  EXPECT_GT(lit, 5);
  EXPECT_LT(lit, 80);
}

TEST(StrandRasterizer, CoversWhatEverySampleTestedOnItsOwnWouldCover) {
  // random segments (any direction, 1–4 px wide, ends on and off the image), each drawn
  // alone, against every sample of every pixel tested in double by GL's rule (inside the
  // rectangle: 0 < t < 1 along, |across| ≤ half width). Pixels with a sample within 1e-3 px
  // of the rectangle's boundary are left out: there float and double may round apart.
  struct Pattern {
    int n;
    double x[4], y[4];
  };
  const Pattern patterns[3] = {{1, {0.5}, {0.5}},
                               {2, {0.75, 0.25}, {0.75, 0.25}},
                               {4, {0.375, 0.875, 0.125, 0.625}, {0.125, 0.375, 0.625, 0.875}}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> at(-6.0f, 46.0f), width(1.0f, 4.0f);
  StrandRasterizer r;
  int compared = 0, covered = 0;
  for (int k = 0; k < 3000; ++k) {
    const Pattern& sp = patterns[k % 3];
    RasterPoint p0 = point(at(rng), at(rng), 0.5f), p1 = point(at(rng), at(rng), 0.5f);
    if (k % 4 == 0) p1 = point(p0.x + at(rng) * 0.1f, p0.y + at(rng) * 0.1f, 0.5f);  // short
    if (k % 7 == 0) p1.y = p0.y;                                                     // along a row
    if (k % 11 == 0) p1.x = p0.x;  // along a column
    const float lw = k % 5 == 0 ? 1.0f : width(rng);
    Canvas c(40, 40);
    const std::vector<RasterPoint> pts = {p0, p1};
    r.draw(pts.data(), red(pts.size()).data(), {{0, 2, 1.0f, false, 0}}, c.w, c.h, sp.n, lw,
           c.rgba.data(), c.depth.data());
    const double dx = static_cast<double>(p1.x) - p0.x, dy = static_cast<double>(p1.y) - p0.y;
    const double len = std::sqrt(dx * dx + dy * dy), hw = 0.5 * lw;
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        int want = 0;
        bool near_edge = false;
        for (int s = 0; s < sp.n && len > 1e-3; ++s) {
          const double rx = x + sp.x[s] - p0.x, ry = y + sp.y[s] - p0.y;
          const double along = (rx * dx + ry * dy) / len, across = (ry * dx - rx * dy) / len;
          near_edge |= std::abs(along) < 1e-3 || std::abs(along - len) < 1e-3 ||
                       std::abs(std::abs(across) - hw) < 1e-3;
          want += along > 0.0 && along < len && std::abs(across) <= hw;
        }
        if (near_edge) continue;
        // the resolved red is the covered share of the samples, rounded
        const int got = (c.red(x, y) * sp.n + 127) / 255;
        ASSERT_EQ(got, want) << "case " << k << " pixel " << x << "," << y;
        ++compared;
        covered += want > 0;
      }
  }
  EXPECT_GT(compared, 3000 * 1500);
  EXPECT_GT(covered, 20000);
}

TEST(StrandRasterizer, DoesNotDependOnTheThreadCount) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> at(-4.0f, 100.0f), z(0.0f, 1.0f), col(0.0f, 1.0f);
  std::vector<RasterPoint> pts;
  std::vector<std::uint32_t> colors;
  std::vector<RasterCurve> curves;
  for (int k = 0; k < 300; ++k) {
    const int first = static_cast<int>(pts.size());
    for (int i = 0; i < 5; ++i) {
      pts.push_back(point(at(rng), at(rng), z(rng)));
      colors.push_back(packColor(col(rng), col(rng), col(rng)));
    }
    curves.push_back(
        {first, 5, k % 3 == 0 ? 0.6f : 1.0f, k % 6 == 0, static_cast<std::uint32_t>(k & 63)});
  }
  std::vector<std::uint8_t> images[2];
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    Canvas c(96, 96);
    StrandRasterizer r;
    r.draw(pts.data(), colors.data(), curves, c.w, c.h, 4, 1.5f, c.rgba.data(), c.depth.data());
    images[threads - 1] = c.rgba;
  }
  EXPECT_EQ(images[0], images[1]);
  int lit = 0;
  for (std::size_t p = 0; p < images[0].size(); p += 4) lit += images[0][p] > 0;
  EXPECT_GT(lit, 1000);
}

}  // namespace
}  // namespace hairlod::render
