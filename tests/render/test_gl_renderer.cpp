// Renders of tiny scenes checked by properties (pbrt's habit: a known answer within a
// tolerance), and one small reference image compared by SSIM.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "io/png_file.h"
#include "io/scene_json.h"
#include "render_fixture.h"

namespace hairlod::render {
namespace {

#define REQUIRE_CONTEXT() \
  if (!testContext()) GTEST_SKIP() << "no EGL display: " << testContextError()

// how many pixels differ from the background colour by more than `tol` (8-bit)
int hairPixels(const Image& im, const Image& background, int tol, int x0, int y0, int x1, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::uint8_t* a = im.pixel(x, y);
      const std::uint8_t* b = background.pixel(x, y);
      n += std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) > tol;
    }
  return n;
}

// the same draw list with no hair and no head: the background alone
Image backgroundOf(TinyScene& t) {
  DrawList empty = t.list;
  lod::HairGeometry none;
  none.curve_first = {0};
  empty.geometry = &none;
  empty.curve_alpha.clear();
  empty.curve_brightness.clear();
  empty.curve_flags.clear();
  empty.piece_alpha.clear();
  empty.piece_flags.clear();
  empty.piece_strands.clear();
  empty.piece_width.clear();
  empty.piece_sides.clear();
  empty.head = nullptr;
  GlRenderer r(*testContext(), t.model.scene.render, t.model.scene.camera.width,
               t.model.scene.camera.height);
  Image out;
  r.render(empty, out);
  return out;
}

TEST(GlRenderer, HairCoversTheExpectedRegion) {
  REQUIRE_CONTEXT();
  TinyScene t;
  prepare(t, tinySceneDesc(128), LodMode::Strands);
  Image im;
  renderTiny(t, im);
  ASSERT_EQ(im.width, 128);
  ASSERT_EQ(im.height, 128);
  const Image bg = backgroundOf(t);
  // the head of hair fills the middle of the view from behind; the corners stay empty
  const int middle = hairPixels(im, bg, 24, 44, 30, 84, 90);
  EXPECT_GT(middle, 0.9 * 40 * 60) << middle;
  for (auto [x0, y0] : {std::pair{0, 0}, std::pair{112, 0}})
    EXPECT_LT(hairPixels(im, bg, 24, x0, y0, x0 + 16, y0 + 16), 16) << x0 << "," << y0;
  // the hair's projected extent agrees with the camera: its centre near the image centre
  long sx = 0, count = 0;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x)
      if (hairPixels(im, bg, 24, x, y, x + 1, y + 1)) {
        sx += x;
        ++count;
      }
  ASSERT_GT(count, 0);
  EXPECT_NEAR(static_cast<double>(sx) / count, 64.0, 8.0);
}

// hue (degrees), HSV saturation and value of an sRGB colour (0..1)
struct Hsv {
  double hue, saturation, value;
};
Hsv hsv(double r, double g, double b) {
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b}), c = mx - mn;
  double h = 0;
  if (c > 1e-9) {
    if (mx == r)
      h = std::fmod((g - b) / c + 6.0, 6.0);
    else if (mx == g)
      h = (b - r) / c + 2.0;
    else
      h = (r - g) / c + 4.0;
  }
  return {60.0 * h, mx > 0 ? c / mx : 0.0, mx};
}
double srgb(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

TEST(GlRenderer, HairIsDrawnInTheScenesColour) {
  // each shipped scene's hair colour, drawn small from behind: the mean colour of the hair's
  // pixels has the hue of hair.color (sRGB-encoded) within 15°, at least half its saturation
  // (the white highlights take some) and its value within a factor of 1.6 (light and shadow
  // move it). The fixed beige tip colour there was before drew fig2's brown at value 0.63
  // against 0.35 (fails here), fig1's red at hue 19° against 16° (passes: seen from behind,
  // the roots' colour dominates)
  REQUIRE_CONTEXT();
  for (const char* file : {"scenes/fig1-long-curly-red.json", "scenes/fig2-short-wavy-brown.json",
                           "scenes/default.json"}) {
    const SceneDesc scene = io::readScene(std::string(HAIRLOD_SOURCE_DIR) + "/" + file);
    SceneDesc d = tinySceneDesc(96);
    d.hair = scene.hair;
    d.hair.strands = 600;
    d.hair.strips = 20;
    d.physics = scene.physics;
    d.render.tip_color = scene.render.tip_color;
    TinyScene t;
    prepare(t, d, LodMode::Strands);
    Image im;
    renderTiny(t, im);
    const Image bg = backgroundOf(t);
    double sum[3] = {0, 0, 0};
    int n = 0;
    for (int y = 20; y < 76; ++y)
      for (int x = 20; x < 76; ++x)
        if (hairPixels(im, bg, 24, x, y, x + 1, y + 1)) {
          for (int c = 0; c < 3; ++c) sum[c] += im.pixel(x, y)[c] / 255.0;
          ++n;
        }
    ASSERT_GT(n, 500) << file;
    const Hsv got = hsv(sum[0] / n, sum[1] / n, sum[2] / n);
    const float* c = d.hair.color;
    const Hsv want = hsv(srgb(c[0]), srgb(c[1]), srgb(c[2]));
    double dh = std::abs(got.hue - want.hue);
    dh = std::min(dh, 360 - dh);
    std::printf(
        "%s: hair pixels hue %.0f saturation %.2f value %.2f; hair.color %.0f, %.2f, %.2f\n", file,
        got.hue, got.saturation, got.value, want.hue, want.saturation, want.value);
    EXPECT_LT(dh, 15.0) << file;
    EXPECT_GT(got.saturation, 0.5 * want.saturation) << file;
    EXPECT_GT(got.value, want.value / 1.6) << file;
    EXPECT_LT(got.value, want.value * 1.6) << file;
  }
}

TEST(GlRenderer, ShadowedSideIsDarkerWithOpacityShadows) {
  REQUIRE_CONTEXT();
  // the key light from one side: the hair on the other side lies in the shadow of the
  // head and of the hair in between
  SceneDesc d = tinySceneDesc(128);
  d.hair.strands = 2000;
  d.hair.strips = 40;
  d.render.light_direction = Vec3(1.0f, 0.3f, 0.2f);
  d.render.fill_intensity = 0.0f;
  d.render.specular = d.render.specular_secondary = 0.0f;
  Image on, off;
  for (bool shadows : {true, false}) {
    TinyScene t;
    d.render.shadows = shadows;
    prepare(t, d, LodMode::Strands);
    renderTiny(t, shadows ? on : off);
  }
  // the side of the image away from the light: the camera's right axis against the light
  const lod::CameraView camera = lod::evaluateCamera(d.camera, 0.0);
  const bool light_on_right = camera.right.dot(d.render.light_direction) > 0.0f;
  const int far_x = light_on_right ? 30 : 78, near_x = light_on_right ? 78 : 30;
  const double far_on = meanLuminance(on, far_x, 50, far_x + 20, 100);
  const double far_off = meanLuminance(off, far_x, 50, far_x + 20, 100);
  const double near_on = meanLuminance(on, near_x, 50, near_x + 20, 100);
  const double near_off = meanLuminance(off, near_x, 50, near_x + 20, 100);
  // the far side loses light to the shadow of the head and the hair in between, much more
  // than the side facing the light
  EXPECT_LT(far_on, 0.85 * far_off) << far_on << " vs " << far_off;
  EXPECT_LT(far_on / far_off, 0.9 * near_on / near_off)
      << "far side " << far_on / far_off << ", near side " << near_on / near_off;
}

TEST(GlRenderer, MsaaSoftensEdges) {
  REQUIRE_CONTEXT();
  // intermediate values between hair and background exist only with multisampling
  const auto mixedPixels = [](int samples) {
    SceneDesc d = tinySceneDesc(128);
    d.render.msaa = samples;
    d.hair.strands = 60;  // sparse hair: many edges against the background
    d.hair.strips = 20;
    TinyScene t;
    prepare(t, d, LodMode::Strands);
    Image im;
    renderTiny(t, im);
    const Image bg = backgroundOf(t);
    // count distinct grey levels on the hair's boundary pixels as a softness measure:
    // pixels that differ from the background but by less than half the hair's contrast
    int soft = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const std::uint8_t* a = im.pixel(x, y);
        const std::uint8_t* b = bg.pixel(x, y);
        const int diff = std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
        soft += diff > 6 && diff < 60;
      }
    return soft;
  };
  const int hard = mixedPixels(1), soft = mixedPixels(4);
  EXPECT_GT(soft, 2 * hard + 20) << "msaa 4: " << soft << ", msaa 1: " << hard;
}

TEST(GlRenderer, OverlayColoursMatchTheLevels) {
  REQUIRE_CONTEXT();
  for (auto [mode, level] :
       {std::pair{LodMode::Strands, Level::Strand}, std::pair{LodMode::Clusters, Level::Cluster},
        std::pair{LodMode::Strips, Level::Strip}}) {
    SceneDesc d = tinySceneDesc(128);
    d.render.overlay = true;
    TinyScene t;
    prepare(t, d, mode);
    Image im;
    renderTiny(t, im);
    const Image bg = backgroundOf(t);
    // the dominant channel of the hair pixels is the level's overlay channel
    double sum[3] = {0, 0, 0};
    for (int y = 30; y < 100; ++y)
      for (int x = 34; x < 94; ++x) {
        if (!hairPixels(im, bg, 30, x, y, x + 1, y + 1)) continue;
        for (int c = 0; c < 3; ++c) sum[c] += im.pixel(x, y)[c];
      }
    const Vec3 want = overlayColor(level);
    int want_c = 0, got_c = 0;
    for (int c = 1; c < 3; ++c) {
      if (want[c] > want[want_c]) want_c = c;
      if (sum[c] > sum[got_c]) got_c = c;
    }
    EXPECT_EQ(got_c, want_c) << levelName(level) << ": " << sum[0] << " " << sum[1] << " "
                             << sum[2];
  }
}

TEST(GlRenderer, BrightnessHoldsAcrossLevels) {
  REQUIRE_CONTEXT();
  // clusters and strips stand for their strands in colour and in shadow: the hair's mean
  // brightness stays within a band across the three levels
  double lum[3];
  int i = 0;
  for (LodMode mode : {LodMode::Strands, LodMode::Clusters, LodMode::Strips}) {
    TinyScene t;
    prepare(t, tinySceneDesc(128), mode);
    Image im;
    renderTiny(t, im);
    lum[i++] = meanLuminance(im, 44, 40, 84, 90);
  }
  EXPECT_NEAR(lum[1] / lum[0], 1.0, 0.3) << lum[0] << " " << lum[1];
  EXPECT_NEAR(lum[2] / lum[0], 1.0, 0.3) << lum[0] << " " << lum[2];
}

TEST(GlRenderer, MotionBlurOfAStillSceneIsTheFrame) {
  REQUIRE_CONTEXT();
  // sub-frames of an unmoving state accumulate to the same picture (within rounding)
  SceneDesc d = tinySceneDesc(64);
  d.render.motion_blur_subframes = 4;
  TinyScene t;
  prepare(t, d, LodMode::Strips, 0);
  const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, 0.0);
  lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
  buildDrawList(t.model, t.state, t.geometry, camera, t.list);
  GlRenderer r(*testContext(), t.model.scene.render, 64, 64);
  Image one, blurred;
  r.render(t.list, one);
  r.beginFrame();
  for (int k = 0; k < 4; ++k) r.addSubframe(t.list, 0.25f);
  r.finishFrame(blurred);
  EXPECT_GT(ssim(one, blurred), 0.97);
}

// One frame of scene `d` at strands, its strands rasterised by GL ([0]) and by the CPU ([1])
// (strand_raster): the images, whether each renderer drew the strands on the CPU, and the
// strand segments each drew.
struct GlAndCpu {
  Image im[2];
  bool cpu[2] = {false, false};
  int segments[2] = {0, 0};
};
GlAndCpu renderGlAndCpu(SceneDesc d) {
  GlAndCpu out;
  for (int k = 0; k < 2; ++k) {
    d.render.strand_raster = k ? RenderDesc::StrandRaster::Cpu : RenderDesc::StrandRaster::Gl;
    TinyScene t;
    prepare(t, d, LodMode::Strands);
    GlRenderer r(*testContext(), t.model.scene.render, d.camera.width, d.camera.height);
    const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, 0.0);
    lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
    buildDrawList(t.model, t.state, t.geometry, camera, t.list);
    r.render(t.list, out.im[k]);
    out.cpu[k] = r.cpuStrands();
    out.segments[k] = r.timings().strand_segments;
  }
  return out;
}

TEST(GlRenderer, CpuStrandsLookLikeGlStrands) {
  REQUIRE_CONTEXT();
  // the same frame with the strands rasterised by GL and by the CPU: the CPU path follows
  // GL's sample rules, so the two pictures agree
  const GlAndCpu g = renderGlAndCpu(tinySceneDesc(128));
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(g.cpu[k], k == 1);
    EXPECT_GT(g.segments[k], 100);
  }
  const double s = ssim(g.im[0], g.im[1]);
  EXPECT_GE(s, 0.97) << "SSIM GL against CPU strands: " << s;
  std::printf("SSIM of GL against CPU strands: %.4f\n", s);
}

TEST(GlRenderer, CpuStrandsLookLikeGlStrandsWithTheCameraInTheHair) {
  REQUIRE_CONTEXT();
  // the camera among the strands behind the head, looking up at it: strands pass close by
  // it (segments long on screen, ends at very different depths) and behind it
  SceneDesc d = tinySceneDesc(128);
  d.camera.position = Vec3(0.0f, -0.12f, -0.09f);
  d.camera.target = Vec3(0.0f, 0.05f, 0.0f);
  d.camera.fov_deg = 70.0f;
  const GlAndCpu g = renderGlAndCpu(d);
  const double s = ssim(g.im[0], g.im[1]);
  std::printf("camera in the hair: SSIM of GL against CPU strands %.4f, segments %d / %d\n", s,
              g.segments[0], g.segments[1]);
  EXPECT_GE(s, 0.97) << "SSIM GL against CPU strands: " << s;
}

TEST(GlRenderer, OddSizeAndAbsurdSizeAreRefused) {
  REQUIRE_CONTEXT();
  EXPECT_THROW(GlRenderer(*testContext(), RenderDesc{}, 0, 64), RenderError);
  EXPECT_THROW(GlRenderer(*testContext(), RenderDesc{}, 64, 1 << 20), RenderError);
}

// The reference: tests/render/data/reference_128.png, the tiny scene at strands from
// behind. Refresh after an intended change of the look with
//   HAIRLOD_REFRESH_REFERENCE=1 build/tests/test_render --gtest_filter='*Reference*'
TEST(GlRenderer, MatchesTheReferenceImage) {
  REQUIRE_CONTEXT();
  TinyScene t;
  prepare(t, tinySceneDesc(128), LodMode::Strands);
  Image im;
  renderTiny(t, im);
  const std::string path = std::string(HAIRLOD_SOURCE_DIR) + "/tests/render/data/reference_128.png";
  if (std::getenv("HAIRLOD_REFRESH_REFERENCE")) {
    io::writePngFile(path, im.rgb.data(), im.width, im.height, 9);
    GTEST_SKIP() << "wrote " << path;
  }
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing (see the comment above)";
  const io::RgbImage ref = io::readPngFile(path);
  Image r;
  r.width = ref.width;
  r.height = ref.height;
  r.rgb = ref.rgb;
  EXPECT_GE(ssim(im, r), 0.98);
}

}  // namespace
}  // namespace hairlod::render
