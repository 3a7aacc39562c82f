// The API-free draw list: per-curve and per-piece records from Model + State + geometry.

#include <gtest/gtest.h>

#include "render/strand_texture.h"
#include "render_fixture.h"

namespace hairlod::render {
namespace {

TEST(DrawList, StrandsCarryBrightnessAlphaAndLevel) {
  TinyScene t;
  prepare(t, tinySceneDesc(128), LodMode::Strands, 1);
  const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, t.state.time);
  lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
  buildDrawList(t.model, t.state, t.geometry, camera, t.list);
  ASSERT_EQ(t.list.curveCount(), t.geometry.curveCount());
  EXPECT_GT(t.list.curveCount(), 0);
  for (int c = 0; c < t.list.curveCount(); ++c) {
    EXPECT_EQ(t.list.curve_flags[c] & kFlagLevelMask, static_cast<unsigned>(Level::Strand));
    EXPECT_FLOAT_EQ(t.list.curve_alpha[c], 1.0f);
    EXPECT_GT(t.list.curve_brightness[c], 0.5f);
    EXPECT_LT(t.list.curve_brightness[c], 1.5f);
  }
  EXPECT_EQ(t.list.pieceCount(), 0);
  // the hair's bounds hold every point
  for (int k = 0; k < t.geometry.strandPointCount(); k += 97) {
    EXPECT_GE(t.geometry.py[k], t.list.hair_lo.y() - 1e-5f);
    EXPECT_LE(t.geometry.py[k], t.list.hair_hi.y() + 1e-5f);
  }
}

TEST(DrawList, PiecesStandForTheirStrands) {
  for (LodMode mode : {LodMode::Clusters, LodMode::Strips}) {
    TinyScene t;
    prepare(t, tinySceneDesc(128), mode, 1);
    const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, t.state.time);
    lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
    buildDrawList(t.model, t.state, t.geometry, camera, t.list);
    ASSERT_GT(t.list.pieceCount(), 0);
    // the visible pieces' strands add up to the visible sections' strands
    double strands = 0.0, expected = 0.0;
    for (int i = 0; i < t.list.pieceCount(); ++i) {
      strands += t.list.piece_strands[i];
      EXPECT_GT(t.list.piece_width[i], 0.0f);
      EXPECT_EQ(t.list.piece_sides[i], mode == LodMode::Strips ? 1 : 2);
    }
    for (int s = 0; s < static_cast<int>(t.model.sections.size()); ++s)
      if (!t.state.section_lod[s].hidden)
        expected += t.model.sections[s].strand_end - t.model.sections[s].strand_begin;
    EXPECT_NEAR(strands, expected, 1e-6);
  }
}

TEST(DrawList, CrossFadesMarkTheOldLevel) {
  TinyScene t;
  prepare(t, tinySceneDesc(128), LodMode::Strands, 1);
  // pretend section 0 is fading from clusters into strands
  t.state.section_lod[0].fading = true;
  t.state.section_lod[0].fade_from = Level::Cluster;
  t.state.section_lod[0].blend = 0.25f;
  t.state.section_lod[0].hidden = false;
  const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, t.state.time);
  lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
  buildDrawList(t.model, t.state, t.geometry, camera, t.list);
  int old_pieces = 0;
  for (int i = 0; i < t.list.pieceCount(); ++i) {
    EXPECT_TRUE(t.list.piece_flags[i] & kFlagFadingOut);
    EXPECT_FLOAT_EQ(t.list.piece_alpha[i], 0.75f);
    ++old_pieces;
  }
  EXPECT_EQ(old_pieces, t.model.sections[0].cluster_end - t.model.sections[0].cluster_begin);
  for (const lod::StrandPiece& p : t.geometry.strands)
    if (p.section == 0) {
      EXPECT_FLOAT_EQ(t.list.curve_alpha[p.first_curve], 0.25f);
    }
}

TEST(DrawList, CachedCurvesBecomeGeometry) {
  HairCurves curves;
  for (int c = 0; c < 3; ++c) {
    std::vector<Vec3> p;
    for (int i = 0; i < 10; ++i) p.emplace_back(0.01f * c, -0.02f * i, 0.0f);
    curves.addCurve(p.data(), 10);
  }
  SceneDesc d = tinySceneDesc(128);
  const lod::CameraView camera = lod::evaluateCamera(d.camera, 0.0);
  lod::HairGeometry g;
  curvesGeometry(curves, camera, d.lod, g);
  ASSERT_EQ(g.curveCount(), 3);
  for (int c = 0; c < 3; ++c) {
    const int a = g.curve_first[c], b = g.curve_first[c + 1];
    EXPECT_GE(b - a, 10);
    EXPECT_NEAR(g.py[a], 0.0f, 1e-6f);  // interpolating: the ends are kept
    EXPECT_NEAR(g.py[b - 1], -0.18f, 1e-6f);
    EXPECT_NEAR(g.ty[a], -1.0f, 1e-5f);  // tangents along the straight curve
  }
}

TEST(DrawList, InterpolatedStateLiesBetween) {
  TinyScene t;
  prepare(t, tinySceneDesc(64), LodMode::Strips, 0);
  State a = t.state, b = t.state, mid;
  for (float& x : b.level(Level::Strip).px) x += 0.01f;
  b.time = 1.0;
  interpolateState(a, b, 0.5f, mid);
  EXPECT_NEAR(mid.level(Level::Strip).px[3], a.level(Level::Strip).px[3] + 0.005f, 1e-6f);
  EXPECT_NEAR(mid.time, 0.5, 1e-12);
}

TEST(StrandTexture, StrandsAcrossAndRaggedTips) {
  const StrandTexture t = makeStrandTexture(128, 128, 16);
  ASSERT_EQ(t.rgba.size(), 128u * 128u * 4u);
  EXPECT_GT(t.mean_alpha, 0.2f);
  EXPECT_LT(t.mean_alpha, 0.9f);
  // across a row near the root coverage varies (strands and gaps); at the very tip it fades
  int lo = 255, hi = 0, tip = 0;
  for (int x = 0; x < 128; ++x) {
    const int a = t.rgba[4 * (10 * 128 + x) + 3];
    lo = std::min(lo, a);
    hi = std::max(hi, a);
    tip += t.rgba[4 * (127 * 128 + x) + 3];
  }
  EXPECT_LT(lo, 100);
  EXPECT_GT(hi, 200);
  EXPECT_LT(tip / 128, 40);
}

}  // namespace
}  // namespace hairlod::render
