#include "sim/export.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "collide/mesh_bvh.h"
#include "core/controls.h"
#include "lod/transition.h"
#include "shaken_scene.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod::sim {
namespace {

// a small scene: 300 strands in 20 strips, built once for every test
const Model& smallModel() {
  static const Model model = [] {
    SceneDesc scene;
    scene.simulation.lod = "strands";
    scene.name = "small";
    scene.hair.strands = 300;
    scene.hair.strips = 20;
    return style::buildModel(scene);
  }();
  return model;
}

TEST(Export, OneCurvePerStrandWithTheStatePositions) {
  const Model& model = smallModel();
  const State state = makeState(model, Controls::fromScene(model.scene), LodMode::Strands);
  HairCurves curves;
  strandCurves(model, state, curves);

  const SkeletonPool& pool = model.pool(Level::Strand);
  ASSERT_EQ(model.strandCount(), 300);
  ASSERT_EQ(curves.curveCount(), pool.skeleton_count);
  ASSERT_EQ(curves.pointCount(), pool.node_total);
  ASSERT_EQ(curves.thickness.size(), curves.points.size());
  ASSERT_EQ(curves.colors.size(), curves.points.size());
  EXPECT_TRUE(curves.transparency.empty());
  EXPECT_EQ(curves.point_offset.front(), 0u);
  EXPECT_EQ(curves.point_offset.back(), static_cast<std::uint32_t>(pool.node_total));

  const NodeState& ns = state.level(Level::Strand);
  const float thickness = 2.0f * model.scene.hair.strand_radius;
  for (int s = 0; s < pool.skeleton_count; ++s) {
    ASSERT_EQ(curves.curvePointCount(s), pool.nodeCount(s)) << "strand " << s;
    ASSERT_GE(curves.curvePointCount(s), 2);
    const Vec3 first_color = curves.colors[curves.point_offset[s]];
    for (auto i = curves.point_offset[s]; i < curves.point_offset[s + 1]; ++i) {
      const int n = static_cast<int>(i);
      EXPECT_EQ(curves.points[i], ns.position(n)) << "node " << n;
      EXPECT_FLOAT_EQ(curves.thickness[i], thickness) << "node " << n;
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(curves.colors[i][k], 0.0f) << "node " << n;
        EXPECT_LE(curves.colors[i][k], 1.0f) << "node " << n;
      }
      // one colour per strand
      EXPECT_EQ(curves.colors[i], first_color) << "node " << n;
    }
  }
  EXPECT_FLOAT_EQ(curves.default_thickness, thickness);
  EXPECT_NE(curves.info.find("small"), std::string::npos);
}

TEST(Export, ColoursVaryPerStrandAndAreClampedToOne) {
  SceneDesc scene;
  scene.simulation.lod = "strands";
  scene.hair.strands = 300;
  scene.hair.strips = 20;
  scene.hair.color[0] = 0.95f;  // brightened by the per-strand jitter beyond 1
  scene.hair.color[1] = 0.5f;
  scene.hair.color[2] = 0.1f;
  const Model model = style::buildModel(scene);
  const State state = makeState(model, Controls::fromScene(scene), LodMode::Strands);
  HairCurves curves;
  strandCurves(model, state, curves);
  float lo_green = 1.0f, hi_green = 0.0f;
  int clamped = 0;
  for (const Vec3& c : curves.colors) {
    EXPECT_GE(c.minCoeff(), 0.0f);
    EXPECT_LE(c.maxCoeff(), 1.0f);
    lo_green = std::min(lo_green, c.y());
    hi_green = std::max(hi_green, c.y());
    clamped += c.x() == 1.0f ? 1 : 0;
  }
  EXPECT_LT(lo_green, hi_green);  // varied per strand
  EXPECT_GT(clamped, 0);          // some strands were brightened past 1 and clamped
}

TEST(Export, FollowsTheStateAndReusesStorage) {
  const Model& model = smallModel();
  State state = makeState(model, Controls::fromScene(model.scene), LodMode::Strands);
  HairCurves curves;
  strandCurves(model, state, curves);
  const auto* points = curves.points.data();
  const auto* offsets = curves.point_offset.data();
  const auto* thickness = curves.thickness.data();
  const auto* colors = curves.colors.data();
  const std::size_t npoint = curves.points.size(), ncurve = curves.point_offset.size();

  // move every node; the second export sees the new positions in the same storage
  NodeState& ns = state.level(Level::Strand);
  for (int i = 0; i < model.pool(Level::Strand).node_total; ++i)
    ns.setPosition(i, ns.position(i) + Vec3(0.01f, -0.02f, 0.005f * static_cast<float>(i % 7)));
  strandCurves(model, state, curves);
  EXPECT_EQ(curves.points.size(), npoint);
  EXPECT_EQ(curves.point_offset.size(), ncurve);
  EXPECT_EQ(curves.thickness.size(), npoint);
  EXPECT_EQ(curves.colors.size(), npoint);
  EXPECT_EQ(curves.points.data(), points);
  EXPECT_EQ(curves.point_offset.data(), offsets);
  EXPECT_EQ(curves.thickness.data(), thickness);
  EXPECT_EQ(curves.colors.data(), colors);
  for (int i = 0; i < model.pool(Level::Strand).node_total; ++i)
    ASSERT_EQ(curves.points[i], ns.position(i)) << "node " << i;
}

TEST(Export, CurvesOfARestStateStartAtTheRoots) {
  // the head is still at t = 0: node 0 of each curve is the strand's root on the scalp
  const Model& model = smallModel();
  const State state = makeState(model, Controls::fromScene(model.scene), LodMode::Strands);
  HairCurves curves;
  strandCurves(model, state, curves);
  const SkeletonPool& pool = model.pool(Level::Strand);
  for (int s = 0; s < pool.skeleton_count; ++s)
    EXPECT_LT((curves.points[curves.point_offset[s]] - pool.root_position[s]).norm(), 1e-6f)
        << "strand " << s;
}

// The default hair (2000 strands) sagged onto the head and shaken (test::shakenScene) at a fixed
// coarse level: what
// the cache holds of that level's strands against the head mesh (exact point queries), and
// where a refinement of the same state puts them.
struct CoarseExport {
  float exported_mm = 0.0f;     // deepest exported point inside the head (any frame)
  float placement_mm = 0.0f;    // the same for the placement alone (no stepper)
  float refined_gap_mm = 0.0f;  // exported strands against a refinement's, the last frame
};

CoarseExport exportAtCoarseLevel(LodMode mode, Level level) {
  const SceneDesc sc = test::shakenScene();
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  c.lod_mode = mode;
  State s = makeState(m, c, mode);
  Stepper st;
  CoarseExport out;
  HairCurves exported, placed;
  auto deepest = [&](const HairCurves& hc) {
    const collide::MeshBvh& head = st.collision_world.head();
    float worst = 0.0f;
    for (int r = 0; r < hc.curveCount(); ++r)
      for (auto q = hc.point_offset[r] + 1; q < hc.point_offset[r + 1]; ++q) {  // not the root
        const Vec3 p = s.head_rotation.transpose() * (hc.points[q] - s.head_translation);
        collide::MeshContact mc;
        if (head.closestToPoint(p, 0.1f, mc) && mc.inside) worst = std::max(worst, mc.distance);
      }
    return 1e3f * worst;
  };
  for (int f = 0; f < 60; ++f) {
    step(m, s, c, 1.0 / 30, st);
    if (f < 30 || f % 10 != 4) continue;
    strandCurves(m, s, exported, false, &st);
    strandCurves(m, s, placed, false);
    out.exported_mm = std::max(out.exported_mm, deepest(exported));
    out.placement_mm = std::max(out.placement_mm, deepest(placed));
  }
  strandCurves(m, s, exported, false, &st);
  // the refinement step() makes from this state: every section one level finer, its new
  // skeletons taken out of the head as placedOutside takes them
  State r = s;
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  const Level finer = static_cast<Level>(levelIndex(level) + 1);
  std::vector<int> all;
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) {
    lod::refineSection(m, r, sec, level, head);
    int first = 0, end = 0;
    lod::sectionSkeletons(m.sections[sec], finer, first, end);
    for (int k = first; k < end; ++k) all.push_back(k);
  }
  placedOutside(m, st, {s.head_rotation, s.head_translation}, st.params)(
      finer, r.nodes[levelIndex(finer)], all);
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) r.section_level[sec] = finer;
  HairCurves refined;
  strandCurves(m, r, refined, false, &st);
  for (std::size_t q = 0; q < refined.points.size(); ++q)
    out.refined_gap_mm =
        std::max(out.refined_gap_mm, 1e3f * (refined.points[q] - exported.points[q]).norm());
  return out;
}

TEST(Export, ACoarseLevelsStrandsAreOutsideTheHeadWhereARefinementPutsThem) {
  for (const auto& [mode, level] :
       {std::pair{LodMode::Clusters, Level::Cluster}, std::pair{LodMode::Strips, Level::Strip}}) {
    const CoarseExport e = exportAtCoarseLevel(mode, level);
    std::printf(
        "%s: exported strands at most %.2f mm inside the head (the placement alone %.1f mm); "
        "a refinement puts them within %.3f mm of the export\n",
        levelName(level), e.exported_mm, e.placement_mm, e.refined_gap_mm);
    // the scene lays the coarse level on the head, so the placement alone goes inside
    EXPECT_GT(e.placement_mm, 5.0f) << levelName(level);
    EXPECT_LE(e.exported_mm, 0.5f) << levelName(level);
    EXPECT_LE(e.refined_gap_mm, 0.05f) << levelName(level);
  }
}

TEST(LodMode, ParsesTheFourNames) {
  LodMode m = LodMode::Auto;
  ASSERT_TRUE(parseLodMode("strands", m));
  EXPECT_EQ(m, LodMode::Strands);
  ASSERT_TRUE(parseLodMode("clusters", m));
  EXPECT_EQ(m, LodMode::Clusters);
  ASSERT_TRUE(parseLodMode("strips", m));
  EXPECT_EQ(m, LodMode::Strips);
  ASSERT_TRUE(parseLodMode("auto", m));
  EXPECT_EQ(m, LodMode::Auto);
}

TEST(LodMode, RejectsOtherNamesAndLeavesTheModeAlone) {
  for (const char* bad : {"", "strand", "cluster", "strip", "Strands", "AUTO", " auto", "auto ",
                          "strands,clusters", "none"}) {
    LodMode m = LodMode::Clusters;
    EXPECT_FALSE(parseLodMode(bad, m)) << '"' << bad << '"';
    EXPECT_EQ(m, LodMode::Clusters) << '"' << bad << '"';
  }
}

TEST(LodMode, MakeStatePutsEverySectionAtTheNamedLevel) {
  const Model& model = smallModel();
  const Controls controls = Controls::fromScene(model.scene);
  const int nsec = static_cast<int>(model.sections.size());
  ASSERT_EQ(nsec, 20);
  const std::pair<LodMode, Level> cases[] = {{LodMode::Strands, Level::Strand},
                                             {LodMode::Clusters, Level::Cluster},
                                             {LodMode::Strips, Level::Strip}};
  for (const auto& [mode, level] : cases) {
    const State state = makeState(model, controls, mode);
    ASSERT_EQ(state.section_level.size(), model.sections.size());
    for (const Level l : state.section_level) EXPECT_EQ(l, level);
    EXPECT_EQ(state.stats.sections_at[levelIndex(level)], nsec);
    // every level's nodes exist, whatever the start level
    for (int li = 0; li < kLevelCount; ++li)
      EXPECT_EQ(static_cast<int>(state.nodes[li].px.size()), model.pools[li].node_total);
  }
}

}  // namespace
}  // namespace hairlod::sim
