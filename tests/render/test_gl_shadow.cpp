// The opacity shadow maps' strand part, built on the CPU (OpacityShadowMap::addStrands):
// where a segment's opacity lands (texels, layers) and that the maps do not depend on the
// thread count. The light here is the identity: world x, y ∈ [−1, 1] across the map,
// z ∈ [−1, 1] → depth [0, 1].

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>
#include <vector>

#include "render/gl_shadow.h"
#include "render_fixture.h"

namespace hairlod::render {
namespace {

#define REQUIRE_CONTEXT() \
  if (!testContext()) GTEST_SKIP() << "no EGL display: " << testContextError()

constexpr int kSize = 64, kLayers = 16;

// map texel (x, y) ↔ world: texel centres at x = (i + 0.5) / 32 − 1
float worldOf(float texel) {
  return texel / (0.5f * kSize) - 1.0f;
}

void addCurve(lod::HairGeometry& g, std::initializer_list<Vec3> points) {
  if (g.curve_first.empty()) g.curve_first.push_back(0);
  for (const Vec3& p : points) {
    g.px.push_back(p.x());
    g.py.push_back(p.y());
    g.pz.push_back(p.z());
    g.tx.push_back(1.0f);
    g.ty.push_back(0.0f);
    g.tz.push_back(0.0f);
  }
  g.curve_first.push_back(static_cast<int>(g.px.size()));
}

// the maps as floats: [layer][texel]
std::vector<std::vector<float>> readMaps(const OpacityShadowMap& map) {
  const int slices = OpacityShadowMap::slicesFor(map.layers());
  const std::size_t texels = static_cast<std::size_t>(map.size()) * map.size();
  std::vector<float> rgba(texels * 4 * slices);
  glGetTextureImage(map.texture(), 0, GL_RGBA, GL_FLOAT, static_cast<GLsizei>(rgba.size() * 4),
                    rgba.data());
  std::vector<std::vector<float>> out(map.layers(), std::vector<float>(texels));
  for (int k = 0; k < map.layers(); ++k)
    for (std::size_t t = 0; t < texels; ++t)
      out[k][t] = rgba[(static_cast<std::size_t>(k / 4) * texels + t) * 4 + k % 4];
  return out;
}

TEST(OpacityShadowMap, StrandOpacityLandsInTheTexelsAndLayersItCrosses) {
  REQUIRE_CONTEXT();
  testContext()->makeCurrent();
  // curve 0: a segment along x through row 40 (texel columns 10..29) at depth 0.25;
  // curve 1: a zero-length "segment" at column 20 at depth 0, which draws nothing but
  // starts the layers there, so the first segment lies sqrt(0.25) = half-way into the
  // layers near column 20 and at their start far from it
  lod::HairGeometry g;
  const float y = worldOf(40.5f), z = 2.0f * 0.25f - 1.0f;
  addCurve(g, {Vec3(worldOf(10.0f), y, z), Vec3(worldOf(30.0f), y, z)});
  addCurve(g, {Vec3(worldOf(20.5f), y, -1.0f), Vec3(worldOf(20.5f), y, -1.0f)});
  OpacityShadowMap map;
  map.create(kSize, kLayers);
  const Eigen::Matrix4f light = Eigen::Matrix4f::Identity();
  map.buildStart(g, light);
  const std::vector<std::uint32_t> pairs = {0, 1, 2, 3};
  const std::vector<float> opacity = {0.125f, 0.5f};
  map.addStrands(g, pairs, opacity);
  const auto maps = readMaps(map);
  map.destroy();
  ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  int crossed = 0;
  for (int t = 0; t < kSize * kSize; ++t) {
    const int tx = t % kSize, ty = t / kSize;
    const bool on = ty == 40 && tx >= 10 && tx < 30;
    crossed += on;
    for (int k = 0; k < kLayers; ++k) {
      // every map holds what is in front of its boundary: 0 or the segment's opacity
      const float expect_any = on ? 0.125f : 0.0f;
      if (maps[k][t] != 0.0f) {
        EXPECT_FLOAT_EQ(maps[k][t], expect_any) << tx << "," << ty << " " << k;
      }
      if (k > 0) {
        EXPECT_GE(maps[k][t], maps[k - 1][t]);  // opacity only grows with depth
      }
    }
    if (on) {
      EXPECT_FLOAT_EQ(maps[kLayers - 1][t], 0.125f) << tx;
    }
  }
  EXPECT_EQ(crossed, 20);
  // near column 20 the start is 0, so the segment falls in layer floor(sqrt(0.25)·16) = 8
  const int at20 = 40 * kSize + 20;
  EXPECT_EQ(maps[7][at20], 0.0f);
  EXPECT_FLOAT_EQ(maps[8][at20], 0.125f);
  // far from it the layers start at the segment: it is in layer 0
  EXPECT_FLOAT_EQ(maps[0][40 * kSize + 11], 0.125f);
}

TEST(OpacityShadowMap, StrandMapsDoNotDependOnTheThreadCount) {
  REQUIRE_CONTEXT();
  testContext()->makeCurrent();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.1f, 1.1f), step(-0.15f, 0.15f);
  lod::HairGeometry g;
  std::vector<std::uint32_t> pairs;
  std::vector<float> opacity;
  for (int c = 0; c < 400; ++c) {
    const Vec3 a(u(rng), u(rng), 0.9f * u(rng));
    const Vec3 b = a + Vec3(step(rng), step(rng), step(rng));
    const auto first = static_cast<std::uint32_t>(g.px.size());
    addCurve(g, {a, b});
    pairs.push_back(first);
    pairs.push_back(first + 1);
    opacity.push_back(0.01f + 0.001f * static_cast<float>(c % 7));
  }
  const Eigen::Matrix4f light = Eigen::Matrix4f::Identity();
  std::vector<std::vector<float>> maps[2];
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    OpacityShadowMap map;
    map.create(kSize, kLayers);
    map.buildStart(g, light);
    map.addStrands(g, pairs, opacity);
    maps[threads - 1] = readMaps(map);
    map.destroy();
  }
  double total = 0.0;
  for (int k = 0; k < kLayers; ++k) {
    EXPECT_EQ(maps[0][k], maps[1][k]) << "layer " << k;
    for (float v : maps[0][k]) total += v;
  }
  EXPECT_GT(total, 1.0);  // the segments did land
}

TEST(OpacityShadowMap, EveryTexelCrossedGetsItsSegmentsOpacity) {
  REQUIRE_CONTEXT();
  testContext()->makeCurrent();
  // a map of 200 texels: rows in several upload groups, the last band partial. Segments
  // anywhere inside it, long and short, steep and flat: the deepest map sums everything, so
  // its total is each segment's opacity times the texels GL would step it through (the
  // columns of its major axis whose centres lie in [start, end)), to half-float rounding
  constexpr int n = 200;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> at(1.0f, n - 1.0f), len(-40.0f, 40.0f), depth(-0.8f, 0.8f);
  lod::HairGeometry g;
  std::vector<std::uint32_t> pairs;
  std::vector<float> opacity;
  double expect = 0.0;
  const auto world = [&](float texel) { return texel / (0.5f * n) - 1.0f; };
  for (int c = 0; c < 300; ++c) {
    const float u0 = at(rng), v0 = at(rng);
    const float u1 = std::clamp(u0 + len(rng), 1.0f, n - 1.0f);
    const float v1 = std::clamp(v0 + len(rng), 1.0f, n - 1.0f);
    const auto first = static_cast<std::uint32_t>(g.px.size());
    addCurve(g, {Vec3(world(u0), world(v0), depth(rng)), Vec3(world(u1), world(v1), depth(rng))});
    pairs.push_back(first);
    pairs.push_back(first + 1);
    const float a = 0.01f * static_cast<float>(1 + c % 5);
    opacity.push_back(a);
    // the endpoints as the map sees them (float, as buildStart projects them)
    const float pu0 = (g.px[first] + 1.0f) * 0.5f * n, pu1 = (g.px[first + 1] + 1.0f) * 0.5f * n;
    const float pv0 = (g.py[first] + 1.0f) * 0.5f * n, pv1 = (g.py[first + 1] + 1.0f) * 0.5f * n;
    const bool xmajor = std::abs(pu1 - pu0) >= std::abs(pv1 - pv0);
    const float lo = xmajor ? std::min(pu0, pu1) : std::min(pv0, pv1);
    const float hi = xmajor ? std::max(pu0, pu1) : std::max(pv0, pv1);
    expect += a * (std::ceil(hi - 0.5f) - std::ceil(lo - 0.5f));
  }
  const Eigen::Matrix4f light = Eigen::Matrix4f::Identity();
  OpacityShadowMap map;
  map.create(n, kLayers);
  map.buildStart(g, light);
  map.addStrands(g, pairs, opacity);
  const auto maps = readMaps(map);
  map.destroy();
  double total = 0.0;
  for (float v : maps[kLayers - 1]) total += v;
  EXPECT_GT(expect, 10.0);
  EXPECT_NEAR(total, expect, 1e-3 * expect);
}

}  // namespace
}  // namespace hairlod::render
