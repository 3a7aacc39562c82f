// The level-of-detail layout of a built model (src/style/lod_layout.*): child ranges,
// offsets of children in their parents' frames, strip widths, hybrid strands.

#include "style/lod_layout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/frames.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

SceneDesc smallScene() {
  SceneDesc sc;
  sc.hair.strands = 450;
  sc.hair.strips = 15;
  return sc;
}

const Model& smallModel() {
  static const Model m = style::buildModel(smallScene());
  return m;
}

// rest node frames of skeleton s (core/frames.h, as the layout stores its offsets in)
std::vector<Frame> restFramesOf(const SkeletonPool& pool, int s) {
  std::vector<Frame> f(pool.nodeCount(s));
  restFrames(pool, s, f.data());
  return f;
}

// checks child_begin of `parent` against `child.parent` (a partition of the children)
void expectChildRanges(const SkeletonPool& parent, const SkeletonPool& child) {
  ASSERT_EQ(static_cast<int>(parent.child_begin.size()), parent.skeleton_count + 1);
  EXPECT_EQ(parent.child_begin.front(), 0);
  EXPECT_EQ(parent.child_begin.back(), child.skeleton_count);
  for (int p = 0; p < parent.skeleton_count; ++p) {
    EXPECT_LT(parent.child_begin[p], parent.child_begin[p + 1]) << "parent " << p << " childless";
    for (int c = parent.child_begin[p]; c < parent.child_begin[p + 1]; ++c)
      EXPECT_EQ(child.parent[c], p) << "child " << c;
  }
}

TEST(LodLayout, ChildRangesPartitionTheChildren) {
  const Model& m = smallModel();
  expectChildRanges(m.pool(Level::Strip), m.pool(Level::Cluster));
  expectChildRanges(m.pool(Level::Cluster), m.pool(Level::Strand));
  EXPECT_TRUE(m.pool(Level::Strand).child_begin.empty());
  EXPECT_TRUE(m.pool(Level::Strip).parent_offset.empty());
  // and they agree with the sections
  for (const Section& S : m.sections) {
    EXPECT_EQ(m.pool(Level::Strip).child_begin[S.strip], S.cluster_begin);
    EXPECT_EQ(m.pool(Level::Strip).child_begin[S.strip + 1], S.cluster_end);
    EXPECT_EQ(m.pool(Level::Cluster).child_begin[S.cluster_begin], S.strand_begin);
    EXPECT_EQ(m.pool(Level::Cluster).child_begin[S.cluster_end], S.strand_end);
  }
}

TEST(LodLayout, ParentOffsetsPutTheChildBackOnItsRestShape) {
  const Model& m = smallModel();
  for (Level pl : {Level::Strip, Level::Cluster}) {
    const SkeletonPool& pp = m.pool(pl);
    const SkeletonPool& cp = m.pool(static_cast<Level>(levelIndex(pl) + 1));
    ASSERT_EQ(static_cast<int>(cp.parent_offset.size()), cp.node_total);
    for (int p = 0; p < pp.skeleton_count; ++p) {
      const std::vector<Frame> f = restFramesOf(pp, p);
      const Frame root = rootFrame(pp, p, Mat3::Identity());
      const int po = pp.node_offset[p];
      for (int c = pp.child_begin[p]; c < pp.child_begin[p + 1]; ++c) {
        const int co = cp.node_offset[c];
        ASSERT_EQ(cp.nodeCount(c), pp.nodeCount(p));
        // node 0: the root offset in the parent's root frame
        const Vec3 want0 = root.toLocal(cp.root_position[c] - pp.root_position[p]);
        EXPECT_LT((cp.parent_offset[co] - want0).norm(), 1e-6f) << "level " << levelIndex(pl);
        // every node: the parent's rest node plus the offset in its rest frame is the child's
        for (int i = 0; i < pp.nodeCount(p); ++i) {
          const Vec3 back = pp.rest_position[po + i] + f[i].toWorld(cp.parent_offset[co + i]);
          EXPECT_LT((back - cp.rest_position[co + i]).norm(), 1e-6f)
              << "level " << levelIndex(pl) << " child " << c << " node " << i;
        }
      }
    }
  }
}

TEST(LodLayout, ChildMeanOffsetIsTheMeanOfTheChildren) {
  const Model& m = smallModel();
  for (Level pl : {Level::Strip, Level::Cluster}) {
    const SkeletonPool& pp = m.pool(pl);
    const SkeletonPool& cp = m.pool(static_cast<Level>(levelIndex(pl) + 1));
    ASSERT_EQ(static_cast<int>(pp.child_mean_offset.size()), pp.node_total);
    for (int p = 0; p < pp.skeleton_count; ++p) {
      // weighted by the strands each child stands for (a cluster its strands, a strand 1)
      float total = 0.0f;
      for (int c = pp.child_begin[p]; c < pp.child_begin[p + 1]; ++c) total += cp.weight(c);
      for (int i = 0; i < pp.nodeCount(p); ++i) {
        Vec3 mean = Vec3::Zero();
        for (int c = pp.child_begin[p]; c < pp.child_begin[p + 1]; ++c)
          mean += cp.weight(c) * cp.parent_offset[cp.node_offset[c] + i];
        mean /= total;
        EXPECT_LT((pp.child_mean_offset[pp.node_offset[p] + i] - mean).norm(), 1e-7f);
        // a parent's rest shape is exactly its strands' mean (its root their mean root),
        // so its children's mean offset vanishes at every node
        EXPECT_LT(pp.child_mean_offset[pp.node_offset[p] + i].norm(), 1e-5f)
            << levelName(pl) << " " << p << " node " << i;
      }
    }
  }
}

TEST(LodLayout, StripHalfWidthSpansItsClusters) {
  const Model& m = smallModel();
  const SkeletonPool& strips = m.pool(Level::Strip);
  const SkeletonPool& clusters = m.pool(Level::Cluster);
  ASSERT_EQ(static_cast<int>(strips.half_width.size()), strips.node_total);
  for (int s = 0; s < strips.skeleton_count; ++s) {
    const int first = strips.child_begin[s], last = strips.child_begin[s + 1] - 1;
    ASSERT_GT(last, first) << "the small model's strips have 3 clusters each";
    for (int i = 0; i < strips.nodeCount(s); ++i) {
      const Vec3 h = strips.half_width[strips.node_offset[s] + i];
      EXPECT_EQ(h.z(), 0.0f);  // across the strip, never along it
      Vec3 span = clusters.parent_offset[clusters.node_offset[last] + i] -
                  clusters.parent_offset[clusters.node_offset[first] + i];
      span.z() = 0.0f;
      const float r = strips.radius[strips.node_offset[s] + i];
      EXPECT_NEAR(h.norm(), 0.5f * span.norm() + r, 1e-6f);
      EXPECT_GT(h.norm(), r);
      if (span.norm() > 1e-5f) {
        EXPECT_NEAR(h.normalized().dot(span.normalized()), 1.0f, 1e-5f);
      }
    }
  }
}

TEST(LodLayout, StripWithOneClusterIsAsWideAsItsRadius) {
  SceneDesc sc = smallScene();
  sc.hair.clusters_per_strip = 1;
  const Model m = style::buildModel(sc);
  const SkeletonPool& strips = m.pool(Level::Strip);
  for (int s = 0; s < strips.skeleton_count; ++s) {
    ASSERT_EQ(strips.child_begin[s + 1] - strips.child_begin[s], 1);
    for (int i = strips.node_offset[s]; i < strips.node_offset[s + 1]; ++i)
      EXPECT_LT((strips.half_width[i] - Vec3(0.0f, strips.radius[i], 0.0f)).norm(), 1e-7f);
  }
}

TEST(LodLayout, HybridOffsetsLieInTheSpreadDisc) {
  SceneDesc sc = smallScene();
  sc.lod.hybrid = 4;
  sc.lod.hybrid_spread = 0.002f;
  const Model m = style::buildModel(sc);
  ASSERT_EQ(m.hybrid, 4);
  const int nr = m.renderedStrandCount();
  ASSERT_EQ(nr, 4 * m.strandCount());
  ASSERT_EQ(static_cast<int>(m.hybrid_offset.size()), nr);
  ASSERT_EQ(static_cast<int>(m.hybrid_color_jitter.size()), nr);
  double r2 = 0.0;
  Vec2 mean = Vec2::Zero();
  int extra = 0;
  for (int r = 0; r < nr; ++r) {
    const float l = m.hybrid_offset[r].norm();
    if (r % 4 == 0) {
      EXPECT_EQ(l, 0.0f) << "the skeleton's own strand " << r;
      EXPECT_EQ(m.hybrid_color_jitter[r], m.strand_color_jitter[r / 4]);
      continue;
    }
    EXPECT_LE(l, sc.lod.hybrid_spread * (1.0f + 1e-6f)) << r;
    EXPECT_GT(l, 0.0f) << r;
    EXPECT_GE(m.hybrid_color_jitter[r], 0.85f);
    EXPECT_LE(m.hybrid_color_jitter[r], 1.15f);
    r2 += static_cast<double>(l) * l;
    mean += m.hybrid_offset[r];
    ++extra;
  }
  // uniform in the disc: E|o|² = R²/2, mean at the centre (about 1350 samples)
  const double R = sc.lod.hybrid_spread;
  EXPECT_NEAR(r2 / extra, R * R / 2, 0.1 * R * R / 2);
  EXPECT_LT((mean / static_cast<float>(extra)).norm(), 0.1f * sc.lod.hybrid_spread);
}

TEST(LodLayout, WithoutHybridEveryStrandIsItsSkeleton) {
  const Model& m = smallModel();
  EXPECT_EQ(m.hybrid, 1);
  ASSERT_EQ(static_cast<int>(m.hybrid_offset.size()), m.strandCount());
  for (const Vec2& o : m.hybrid_offset) EXPECT_EQ(o.norm(), 0.0f);
  for (int s = 0; s < m.strandCount(); ++s)
    EXPECT_EQ(m.hybrid_color_jitter[s], m.strand_color_jitter[s]);
}

TEST(LodLayout, RebuildingIsDeterministicAndTheSeedMatters) {
  SceneDesc sc = smallScene();
  sc.lod.hybrid = 3;
  const Model m = style::buildModel(sc);
  Model a = m, b = m;
  style::buildLodLayout(a, 11);
  style::buildLodLayout(b, 11);
  EXPECT_EQ(a.hybrid_offset, b.hybrid_offset);
  // the layout other than the hybrid offsets does not depend on the seed
  Model c = m;
  style::buildLodLayout(c, 12);
  EXPECT_NE(a.hybrid_offset, c.hybrid_offset);
  for (int li = 0; li < kLevelCount; ++li) {
    EXPECT_EQ(a.pools[li].parent_offset, c.pools[li].parent_offset);
    EXPECT_EQ(a.pools[li].child_mean_offset, c.pools[li].child_mean_offset);
    EXPECT_EQ(a.pools[li].half_width, c.pools[li].half_width);
    EXPECT_EQ(a.pools[li].child_begin, m.pools[li].child_begin);
    EXPECT_EQ(a.pools[li].parent_offset, m.pools[li].parent_offset);
  }
}

TEST(LodLayout, BenchmarkHeadHasThePapersHierarchy) {
  static const Model m = style::buildModel(SceneDesc{});  // the default: 8045 strands
  ASSERT_EQ(m.strandCount(), 8045);
  ASSERT_EQ(m.clusterCount(), 519);
  ASSERT_EQ(m.stripCount(), 173);
  expectChildRanges(m.pool(Level::Strip), m.pool(Level::Cluster));
  expectChildRanges(m.pool(Level::Cluster), m.pool(Level::Strand));
  for (int s = 0; s < m.stripCount(); ++s)
    EXPECT_EQ(m.pool(Level::Strip).child_begin[s + 1] - m.pool(Level::Strip).child_begin[s], 3);
}

}  // namespace
}  // namespace hairlod
