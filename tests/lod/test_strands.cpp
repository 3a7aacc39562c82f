// The rendered strands (src/lod/strands.*): every strand of the head at any level, hybrid
// strands around their skeletons, and the same result on any number of threads.

#include "lod/strands.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sim/head_motion.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

SceneDesc smallScene(int hybrid = 1) {
  SceneDesc sc;
  sc.hair.strands = 360;
  sc.hair.strips = 12;
  sc.lod.hybrid = hybrid;
  return sc;
}

// a head turned and moved at time 0 (one key: held, at rest)
MotionDesc turnedHead() {
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  m.keyframes = {{0.0f, {15, -30, 5}, {0.01f, -0.02f, 0.03f}}};
  return m;
}

// a state that has moved: strands under wind with the head shaking
State movedState(const Model& m, int frames) {
  Controls c = Controls::fromScene(m.scene);
  c.motion.kind = MotionKind::Shake;
  c.wind.speed = 2.0f;
  c.lod_mode = LodMode::Strands;
  State s = sim::makeState(m, c);
  sim::Stepper st;
  for (int f = 0; f < frames; ++f) sim::step(m, s, c, 1.0 / 30, st);
  return s;
}

TEST(Strands, AtStrandsTheRenderedStrandsAreTheSkeletons) {
  const Model m = style::buildModel(smallScene());
  const State s = movedState(m, 10);
  std::vector<std::uint32_t> off;
  std::vector<Vec3> pts;
  lod::renderedStrandNodes(m, s, off, pts);
  const SkeletonPool& p = m.pool(Level::Strand);
  ASSERT_EQ(static_cast<int>(off.size()), m.strandCount() + 1);
  ASSERT_EQ(static_cast<int>(pts.size()), p.node_total);
  for (int k = 0; k <= m.strandCount(); ++k) EXPECT_EQ(static_cast<int>(off[k]), p.node_offset[k]);
  for (int i = 0; i < p.node_total; ++i)
    EXPECT_EQ(pts[i], s.level(Level::Strand).position(i)) << "node " << i;
}

TEST(Strands, HybridStrandsKeepTheirOffsetDistance) {
  const Model m = style::buildModel(smallScene(3));
  ASSERT_EQ(m.hybrid, 3);
  const State s = movedState(m, 15);
  std::vector<std::uint32_t> off;
  std::vector<Vec3> pts;
  lod::renderedStrandNodes(m, s, off, pts);
  const SkeletonPool& p = m.pool(Level::Strand);
  const int nr = m.renderedStrandCount();
  ASSERT_EQ(nr, 3 * m.strandCount());
  ASSERT_EQ(static_cast<int>(off.size()), nr + 1);
  ASSERT_EQ(static_cast<int>(pts.size()), 3 * p.node_total);
  EXPECT_EQ(static_cast<int>(off[nr]), 3 * p.node_total);
  const NodeState& ns = s.level(Level::Strand);
  float bent = 0.0f;  // how far the skeletons are from their rest shape (so the frames turn)
  for (int r = 0; r < nr; ++r) {
    const int k = r / 3;
    const int n = p.nodeCount(k);
    ASSERT_EQ(static_cast<int>(off[r]), lod::renderedPointOffset(m, r));
    ASSERT_EQ(static_cast<int>(off[r + 1] - off[r]), n);
    const float want = m.hybrid_offset[r].norm();
    for (int i = 0; i < n; ++i) {
      const Vec3 x = pts[off[r] + i], skel = ns.position(p.node_offset[k] + i);
      if (r % 3 == 0) {
        EXPECT_EQ(x, skel) << "strand " << r << " node " << i;
      } else {
        // the node frames are orthonormal, so the offset keeps its length
        EXPECT_NEAR((x - skel).norm(), want, 1e-5f) << "strand " << r << " node " << i;
        // and it lies across the hair, not along it
        if (i > 0) {
          const Vec3 d = (skel - ns.position(p.node_offset[k] + i - 1)).normalized();
          EXPECT_NEAR((x - skel).dot(d), 0.0f, 1e-5f) << "strand " << r << " node " << i;
        }
      }
    }
    const Vec3 a = ns.position(p.node_offset[k]), b = ns.position(p.node_offset[k] + n - 1);
    // (either way: hair pressed together shortens, hair pulled straight lengthens)
    bent =
        std::max(bent, std::abs(1.0f - (b - a).norm() / (p.rest_position[p.node_offset[k] + n - 1] -
                                                         p.rest_position[p.node_offset[k]])
                                                            .norm()));
  }
  EXPECT_GT(bent, 0.01f) << "the test should run on bent hair";
}

TEST(Strands, CoarserLevelsAtRestReproduceTheStrandsRestShapes) {
  SceneDesc sc = smallScene();
  sc.motion = turnedHead();
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  const sim::HeadPose pose = sim::headPose(sc.motion, 0.0);
  const SkeletonPool& p = m.pool(Level::Strand);
  for (LodMode mode : {LodMode::Clusters, LodMode::Strips}) {
    State s = sim::makeState(m, c, mode);
    // the strand level's own nodes must not matter: scramble them
    NodeState& ns = s.level(Level::Strand);
    for (int i = 0; i < p.node_total; ++i) ns.setPosition(i, Vec3(1, 2, 3));
    std::vector<std::uint32_t> off;
    std::vector<Vec3> pts;
    lod::renderedStrandNodes(m, s, off, pts);
    ASSERT_EQ(static_cast<int>(pts.size()), p.node_total);
    float worst = 0.0f;
    for (int i = 0; i < p.node_total; ++i) {
      const Vec3 want =
          (pose.rotation * p.rest_position[i].cast<double>() + pose.translation).cast<float>();
      worst = std::max(worst, (pts[i] - want).norm());
    }
    EXPECT_LT(worst, 1e-5f) << (mode == LodMode::Clusters ? "clusters" : "strips");
  }
}

TEST(Strands, ShownStrandsAreRootedWhereARefinementPutsThem) {
  // a moving state at clusters: the strands shown are rooted where refineSection roots
  // them (on the head-carried rest roots); further along, the shown strands keep their
  // rest offsets in the cluster's frames while a refinement turns the rest segments, so
  // the two differ where the hair bends unlike its rest shape (printed, not bounded)
  const Model m = style::buildModel(smallScene());
  Controls c = Controls::fromScene(m.scene);
  c.motion.kind = MotionKind::Shake;
  c.lod_mode = LodMode::Clusters;
  State s = sim::makeState(m, c);
  sim::Stepper st;
  for (int f = 0; f < 20; ++f) sim::step(m, s, c, 1.0 / 30, st);
  std::vector<std::uint32_t> off;
  std::vector<Vec3> shown, refined;
  lod::renderedStrandNodes(m, s, off, shown);
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) {
    lod::refineSection(m, s, sec, Level::Cluster, head);
    s.section_level[sec] = Level::Strand;
  }
  lod::renderedStrandNodes(m, s, off, refined);
  ASSERT_EQ(shown.size(), refined.size());
  const SkeletonPool& p = m.pool(Level::Strand);
  float worst = 0.0f;
  for (int k = 0; k < m.strandCount(); ++k) {
    const int o = p.node_offset[k];
    const Vec3 root = s.head_rotation * p.root_position[k] + s.head_translation;
    EXPECT_LT((shown[o] - root).norm(), 1e-5f) << "strand " << k;
    EXPECT_LT((refined[o] - root).norm(), 1e-5f) << "strand " << k;
    for (int i = o; i < p.node_offset[k + 1]; ++i) {
      ASSERT_TRUE(shown[i].allFinite());
      worst = std::max(worst, (shown[i] - refined[i]).norm());
    }
  }
  std::printf("shown at clusters vs refined: largest node distance %.1f mm\n", 1e3 * worst);
  RecordProperty("shown_vs_refined_mm", std::to_string(1e3 * worst));
}

TEST(Strands, SameResultOnOneAndTwoThreads) {
  const Model m = style::buildModel(smallScene(2));
  State s = movedState(m, 8);
  // every level in use, and a geomorph on one strip section
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) {
    const Level want = static_cast<Level>(sec % kLevelCount);
    Level at = Level::Strand;
    while (at != want) {
      lod::coarsenSection(m, s, sec, at, head);
      at = static_cast<Level>(levelIndex(at) - 1);
    }
    s.section_level[sec] = want;
  }
  s.section_lod[0].morph = 0.5f;
  std::vector<std::uint32_t> off1, off2;
  std::vector<Vec3> p1, p2;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    lod::renderedStrandNodes(m, s, off1, p1);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    lod::renderedStrandNodes(m, s, off2, p2);
  }
  EXPECT_EQ(off1, off2);
  ASSERT_EQ(p1.size(), p2.size());
  for (std::size_t i = 0; i < p1.size(); ++i) ASSERT_EQ(p1[i], p2[i]) << "point " << i;
  for (const Vec3& x : p1) ASSERT_TRUE(x.allFinite());
  // and the buffers are reused: a second call with the same state gives the same points
  std::vector<Vec3> again = p2;
  lod::renderedStrandNodes(m, s, off2, again);
  EXPECT_EQ(again, p1);
}

TEST(Strands, GeomorphMovesTheDrawnStrandsByTheMorphOffset) {
  const Model m = style::buildModel(smallScene());
  State s = movedState(m, 10);
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  const int sec = 3;
  lod::coarsenSection(m, s, sec, Level::Strand, head);
  lod::coarsenSection(m, s, sec, Level::Cluster, head);
  s.section_level[sec] = Level::Strip;
  std::vector<std::uint32_t> off;
  std::vector<Vec3> still, morphed;
  lod::renderedStrandNodes(m, s, off, still);
  s.section_lod[sec].morph = 1.0f;
  lod::renderedStrandNodes(m, s, off, morphed);
  // with the whole morph on, the strip is drawn at the children's mean: the strands' roots,
  // driven by the head, are where they are at strands
  const Section& S = m.sections[sec];
  const SkeletonPool& p = m.pool(Level::Strand);
  const SkeletonPool& strips = m.pool(Level::Strip);
  const Vec3 moff = s.morph_offset[levelIndex(Level::Strip)][strips.node_offset[S.strip]];
  EXPECT_LT(moff.norm(), 1e-6f) << "the root does not morph";
  float moved = 0.0f;
  for (int k = S.strand_begin; k < S.strand_end; ++k) {
    EXPECT_LT(
        (morphed[p.node_offset[k]] - s.level(Level::Strand).position(p.node_offset[k])).norm(),
        1e-5f);
    for (int i = p.node_offset[k]; i < p.node_offset[k + 1]; ++i)
      moved = std::max(moved, (morphed[i] - still[i]).norm());
  }
  EXPECT_GT(moved, 0.0f);
  // other sections are untouched
  for (int k = 0; k < m.strandCount(); ++k) {
    if (k >= S.strand_begin && k < S.strand_end) continue;
    for (int i = p.node_offset[k]; i < p.node_offset[k + 1]; ++i) ASSERT_EQ(morphed[i], still[i]);
  }
}

}  // namespace
}  // namespace hairlod
