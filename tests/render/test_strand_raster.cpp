// The CPU strand rasteriser against what GL's multisampled lines do: which samples a
// segment covers, the depth test, coverage masks, and thread-count independence. Pure CPU:
// no GL context needed.

#include "render/strand_raster.h"

#include "render/draw_list.h"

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

TEST(StrandRasterizer, ColoursArePerspectiveCorrect) {
  // a horizontal line whose ends lie at clip w 1 and 4, black to red: at its middle on the
  // screen, GL's perspective-correct colour is a fifth of the way (t·q_b / (q_a + t·(q_b −
  // q_a)) with q = 1 / w), not half
  Canvas c(16, 16);
  const std::vector<RasterPoint> pts = {{2.0f, 8.0f, 0.5f, 1.0f}, {14.0f, 8.0f, 0.5f, 4.0f}};
  const std::vector<std::uint32_t> colors = {packColor(0.0f, 0.0f, 0.0f),
                                             packColor(1.0f, 0.0f, 0.0f)};
  const std::vector<RasterCurve> curves = {{0, 2, 1.0f, false, 0}};
  StrandRasterizer r;
  r.draw(pts.data(), colors.data(), curves, c.w, c.h, 1, 1.0f, c.rgba.data(), c.depth.data());
  // pixel 7's centre (7.5) lies 5.5 / 12 of the way along the screen
  const double t = 5.5 / 12.0, want = 255.0 * t * 0.25 / (1.0 + t * (0.25 - 1.0));
  EXPECT_NEAR(c.red(7, 8), want, 1.0);
  EXPECT_LT(c.red(7, 8), 255.0 * t - 20.0);  // well short of the linear colour
}

TEST(StrandRasterizer, SegmentsReachingBehindTheCameraAreClippedAtTheNearPlane) {
  // a segment from in front of the camera to behind it (in clip coordinates there) draws as
  // the segment up to where it crosses the near plane, computed here in double and given in
  // window coordinates
  const int W = 64, H = 64;
  const lod::CameraView cam = [] {
    lod::CameraView v;
    v.position = Vec3(0, 0, 0);
    v.tan_half_y = v.tan_half_x = 1.0f;
    v.near = 0.05f;
    return v;
  }();
  const Eigen::Matrix4f m = viewProjection(cam);
  // world points: in front at z = −0.5 (the camera looks down −z), behind at z = +0.3
  const float x[2] = {-0.2f, 0.25f}, y[2] = {0.1f, -0.15f}, z[2] = {-0.5f, 0.3f};
  std::vector<RasterPoint> pts;
  projectToWindow(m, x, y, z, 2, W, H, pts);
  ASSERT_GT(pts[0].w, 0.0f);
  ASSERT_LE(pts[1].w, 0.0f);
  // the crossing of the near plane (camera z = −near) in double, projected
  const double s = (-0.5 + 0.05) / (-0.5 - 0.3);  // of the way from the front end
  const double cx = x[0] + s * (x[1] - x[0]), cy = y[0] + s * (y[1] - y[0]);
  const RasterPoint clipped{static_cast<float>((cx / 0.05 + 1.0) * W / 2),
                            static_cast<float>((cy / 0.05 + 1.0) * H / 2), 0.0f, 0.05f};
  const std::vector<std::uint32_t> colors = {packColor(1, 0, 0), packColor(1, 0, 0)};
  const std::vector<RasterCurve> curves = {{0, 2, 1.0f, false, 0}};
  Canvas got(W, H), want(W, H);
  StrandRasterizer r;
  r.draw(pts.data(), colors.data(), curves, W, H, 4, 1.0f, got.rgba.data(), got.depth.data());
  EXPECT_EQ(r.segments(), 1);
  const std::vector<RasterPoint> direct = {pts[0], clipped};
  r.draw(direct.data(), colors.data(), curves, W, H, 4, 1.0f, want.rgba.data(), want.depth.data());
  int drawn = 0, differ = 0;
  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      drawn += want.red(px, py) > 0;
      differ += std::abs(got.red(px, py) - want.red(px, py)) > 64;
    }
  EXPECT_GT(drawn, 40);  // it crosses the image
  EXPECT_LE(differ, 2);  // float against double at the clipped end, at most
  // both ends behind the camera: nothing
  const float zb[2] = {0.3f, 0.4f};
  projectToWindow(m, x, y, zb, 2, W, H, pts);
  Canvas none(W, H);
  r.draw(pts.data(), colors.data(), curves, W, H, 4, 1.0f, none.rgba.data(), none.depth.data());
  EXPECT_EQ(r.segments(), 0);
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
