#include "lod/geometry.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

SceneDesc smallScene() {
  SceneDesc sc;
  sc.hair.strands = 400;
  sc.hair.strips = 16;
  sc.hair.clusters_per_strip = 3;
  return sc;
}

const Model& smallModel() {
  static const Model m = style::buildModel(smallScene());
  return m;
}

// a state after a few frames of wind with every section at `mode`
State settled(const Model& m, LodMode mode, int frames = 5) {
  Controls c = Controls::fromScene(m.scene);
  c.lod_mode = mode;
  State s = sim::makeState(m, c);
  for (int f = 0; f < frames; ++f) sim::step(m, s, c, 1.0 / 30.0);
  return s;
}

lod::CameraView closeCamera(const Model& m) {
  return lod::evaluateCamera(m.scene.camera, 0.0);  // the default path starts close up
}

float distanceToPolyline(const Vec3& p, const NodeState& ns, int o, int n) {
  float best = 1e30f;
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 a = ns.position(o + i), b = ns.position(o + i + 1);
    const Vec3 ab = b - a;
    const float t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-20f), 0.0f, 1.0f);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

TEST(Geometry, DepthGrowsWithScreenSize) {
  LodDesc lod;
  lod.max_depth = 3;
  lod.pixels_per_edge = 6.0f;
  EXPECT_EQ(lod::subdivisionDepth(10.0f, 20, lod), 0);   // an edge is under a pixel
  EXPECT_EQ(lod::subdivisionDepth(114.0f, 20, lod), 0);  // 19 edges of 6 px
  EXPECT_EQ(lod::subdivisionDepth(200.0f, 20, lod), 1);
  EXPECT_EQ(lod::subdivisionDepth(400.0f, 20, lod), 2);
  EXPECT_EQ(lod::subdivisionDepth(1e6f, 20, lod), 3);  // capped
  int last = 0;
  for (float px = 1; px < 5000; px *= 1.1f) {
    const int d = lod::subdivisionDepth(px, 20, lod);
    EXPECT_GE(d, last);
    last = d;
  }
  EXPECT_EQ(lod::surfaceDepth(0), 0);
  EXPECT_EQ(lod::surfaceDepth(3), 2);
}

TEST(Geometry, TablesForEveryNodeCount) {
  const Model& m = smallModel();
  lod::GeometryTables t;
  t.build(m);
  for (const Section& s : m.sections)
    for (int d = 0; d <= t.maxDepth(); ++d) {
      ASSERT_NE(t.curve(s.node_count, d), nullptr);
      EXPECT_EQ(t.curve(s.node_count, d)->pointCount(),
                geom::subdividedPointCount(s.node_count, d));
      ASSERT_NE(t.surface(Level::Strip, s.node_count, d), nullptr);
      ASSERT_NE(t.surface(Level::Cluster, s.node_count, d), nullptr);
      EXPECT_EQ(t.surface(Level::Cluster, s.node_count, d)->cols, m.scene.lod.ring_points);
    }
  EXPECT_EQ(t.curve(1, 0), nullptr);
  EXPECT_EQ(t.curve(kMaxNodes + 1, 0), nullptr);
}

TEST(Geometry, StrandCurvesPassThroughTheirNodes) {
  const Model& m = smallModel();
  const State s = settled(m, LodMode::Strands);
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry g;
  lod::buildGeometry(m, s, closeCamera(m), t, g);
  EXPECT_EQ(g.curveCount(), m.renderedStrandCount());
  EXPECT_TRUE(g.surfaces.empty());
  const SkeletonPool& pool = m.pool(Level::Strand);
  const NodeState& ns = s.level(Level::Strand);
  int checked = 0;
  for (const lod::StrandPiece& piece : g.strands) {
    EXPECT_FLOAT_EQ(piece.alpha, 1.0f);
    const int depth = g.section_depth[piece.section];
    for (int c = piece.first_curve; c < piece.first_curve + piece.curve_count; ++c) {
      const int k = g.curve_strand[c];
      const int o = pool.node_offset[k], n = pool.nodeCount(k);
      ASSERT_EQ(g.curve_first[c + 1] - g.curve_first[c], geom::subdividedPointCount(n, depth));
      for (int i = 0; i < n; ++i) {  // interpolating: every 2^depth-th point is a node
        const int q = g.curve_first[c] + (i << depth);
        EXPECT_NEAR(g.px[q], ns.px[o + i], 1e-6f);
        EXPECT_NEAR(g.py[q], ns.py[o + i], 1e-6f);
        EXPECT_NEAR(g.pz[q], ns.pz[o + i], 1e-6f);
      }
      for (int q = g.curve_first[c]; q < g.curve_first[c + 1]; ++q) {
        const float l = std::sqrt(g.tx[q] * g.tx[q] + g.ty[q] * g.ty[q] + g.tz[q] * g.tz[q]);
        EXPECT_NEAR(l, 1.0f, 1e-4f);
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, m.strandCount());
  // the close-up camera asks for more than the control polygon
  int deepest = 0;
  for (auto d : g.section_depth) deepest = std::max<int>(deepest, d);
  EXPECT_GE(deepest, 2);
}

TEST(Geometry, ClusterTubesSurroundTheirSkeletons) {
  const Model& m = smallModel();
  const State s = settled(m, LodMode::Clusters);
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry g;
  lod::buildGeometry(m, s, closeCamera(m), t, g);
  EXPECT_EQ(g.curveCount(), 0);
  ASSERT_EQ(static_cast<int>(g.surfaces.size()), m.clusterCount());
  const SkeletonPool& pool = m.pool(Level::Cluster);
  const NodeState& ns = s.level(Level::Cluster);
  const float r_top = m.scene.hair.cluster_radius_top,
              r_bottom = m.scene.hair.cluster_radius_bottom;
  for (const lod::SurfacePiece& piece : g.surfaces) {
    ASSERT_EQ(piece.level, Level::Cluster);
    const int o = pool.node_offset[piece.skeleton], n = pool.nodeCount(piece.skeleton);
    double mean = 0;
    for (int v = 0; v < piece.table->vertexCount(); ++v) {
      const int q = piece.first_vertex + v;
      const Vec3 p(g.sx[q], g.sy[q], g.sz[q]);
      const float d = distanceToPolyline(p, ns, o, n);
      EXPECT_LT(d, 1.6f * r_bottom);  // nothing far off the tube
      mean += d;
      const Vec3 tan(g.stx[q], g.sty[q], g.stz[q]);
      EXPECT_NEAR(tan.norm(), 1.0f, 1e-3f);
    }
    mean /= piece.table->vertexCount();
    // on average the tube is as wide as the cluster (its radius runs top → bottom)
    EXPECT_GT(mean, 0.6 * r_top);
    EXPECT_LT(mean, 1.2 * r_bottom);
  }
}

TEST(Geometry, StripsSpanTheirClusters) {
  const Model& m = smallModel();
  const State s = settled(m, LodMode::Strips);
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry g;
  lod::buildGeometry(m, s, closeCamera(m), t, g);
  ASSERT_EQ(static_cast<int>(g.surfaces.size()), m.stripCount());
  const SkeletonPool& pool = m.pool(Level::Strip);
  const NodeState& ns = s.level(Level::Strip);
  for (const lod::SurfacePiece& piece : g.surfaces) {
    const int o = pool.node_offset[piece.skeleton], n = pool.nodeCount(piece.skeleton);
    float widest = 0.0f, half = 0.0f;
    for (int i = 0; i < n; ++i) half = std::max(half, pool.half_width[o + i].norm());
    for (int v = 0; v < piece.table->vertexCount(); ++v) {
      const int q = piece.first_vertex + v;
      widest = std::max(widest, distanceToPolyline(Vec3(g.sx[q], g.sy[q], g.sz[q]), ns, o, n));
      EXPECT_GE(piece.table->v[v], 0.0f);
      EXPECT_LE(piece.table->v[v], 1.0f);
    }
    EXPECT_LE(widest, half * 1.05f + 1e-4f);
    EXPECT_GE(widest, half * 0.5f);  // it does reach out across the strip
  }
}

TEST(Geometry, HiddenSectionsAreNotDrawnAndFadesDrawBothLevels) {
  const Model& m = smallModel();
  State s = settled(m, LodMode::Clusters);
  s.section_lod[0].hidden = true;
  s.section_lod[1].fading = true;
  s.section_lod[1].fade_from = Level::Strand;
  s.section_lod[1].blend = 0.25f;
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry g;
  lod::buildGeometry(m, s, closeCamera(m), t, g);
  for (const lod::SurfacePiece& p : g.surfaces) EXPECT_NE(p.section, 0);
  for (const lod::StrandPiece& p : g.strands) EXPECT_NE(p.section, 0);
  float cluster_alpha = -1, strand_alpha = -1;
  for (const lod::SurfacePiece& p : g.surfaces)
    if (p.section == 1) cluster_alpha = p.alpha;
  for (const lod::StrandPiece& p : g.strands)
    if (p.section == 1) strand_alpha = p.alpha;
  EXPECT_FLOAT_EQ(cluster_alpha, 0.25f);
  EXPECT_FLOAT_EQ(strand_alpha, 0.75f);
  const Section& S1 = m.sections[1];
  EXPECT_EQ(g.curveCount(), S1.strand_end - S1.strand_begin);
  EXPECT_EQ(static_cast<int>(g.surfaces.size()),
            m.clusterCount() - (m.sections[0].cluster_end - m.sections[0].cluster_begin));
}

TEST(Geometry, HybridDrawsMoreStrandsThanItSimulates) {
  SceneDesc sc = smallScene();
  sc.lod.hybrid = 3;
  const Model m = style::buildModel(sc);
  ASSERT_EQ(m.renderedStrandCount(), 3 * m.strandCount());
  const State s = settled(m, LodMode::Strands, 2);
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry g;
  lod::buildGeometry(m, s, closeCamera(m), t, g);
  EXPECT_EQ(g.curveCount(), 3 * m.strandCount());
}

TEST(Geometry, ReusesItsStorageAndDoesNotDependOnThreads) {
  const Model& m = smallModel();
  const State s = settled(m, LodMode::Strands);
  lod::GeometryTables t;
  t.build(m);
  lod::HairGeometry a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    lod::buildGeometry(m, s, closeCamera(m), t, a);
  }
  lod::buildGeometry(m, s, closeCamera(m), t, b);
  EXPECT_EQ(a.px, b.px);
  EXPECT_EQ(a.tz, b.tz);
  const float* before = b.px.data();
  lod::buildGeometry(m, s, closeCamera(m), t, b);
  EXPECT_EQ(b.px.data(), before);
}

}  // namespace
}  // namespace hairlod
