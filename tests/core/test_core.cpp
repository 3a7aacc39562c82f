#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/hair_curves.h"
#include "core/mesh.h"
#include "core/model.h"
#include "core/scene.h"
#include "core/state.h"
#include "core/types.h"

namespace hairlod {
namespace {

// the regular tetrahedron's corners of the unit cube's simplex, counter-clockwise outside
TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// the cube [-1, 1]³ as 12 triangles, counter-clockwise outside
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.emplace_back((i & 1) ? 1.0f : -1.0f, (i & 2) ? 1.0f : -1.0f,
                             (i & 4) ? 1.0f : -1.0f);
  // each face as a quad (a, b, c, d) counter-clockwise seen from outside
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

Vec3 centroid(const TriangleMesh& m) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : m.positions) c += p;
  return c / static_cast<float>(m.vertexCount());
}

TEST(Names, LevelStyleAndMotionNames) {
  EXPECT_STREQ(levelName(Level::Strip), "strip");
  EXPECT_STREQ(levelName(Level::Cluster), "cluster");
  EXPECT_STREQ(levelName(Level::Strand), "strand");
  EXPECT_STREQ(levelName(static_cast<Level>(9)), "?");
  EXPECT_STREQ(styleKindName(StyleKind::Straight), "straight");
  EXPECT_STREQ(styleKindName(StyleKind::Wavy), "wavy");
  EXPECT_STREQ(styleKindName(StyleKind::Curly), "curly");
  EXPECT_STREQ(styleKindName(static_cast<StyleKind>(9)), "?");
  EXPECT_STREQ(motionKindName(MotionKind::Still), "still");
  EXPECT_STREQ(motionKindName(MotionKind::Nod), "nod");
  EXPECT_STREQ(motionKindName(MotionKind::Shake), "shake");
  EXPECT_STREQ(motionKindName(MotionKind::Keyframes), "keyframes");
  EXPECT_STREQ(motionKindName(static_cast<MotionKind>(9)), "?");
  // levels are ordered coarsest first and index the per-level arrays
  EXPECT_EQ(levelIndex(Level::Strip), 0);
  EXPECT_EQ(levelIndex(Level::Cluster), 1);
  EXPECT_EQ(levelIndex(Level::Strand), 2);
  EXPECT_EQ(kLevelCount, 3);
}

TEST(Types, DegreesAndRadians) {
  EXPECT_DOUBLE_EQ(degToRad(180.0), kPi);
  EXPECT_DOUBLE_EQ(radToDeg(kPi / 2), 90.0);
  EXPECT_NEAR(radToDeg(degToRad(37.5)), 37.5, 1e-12);
}

TEST(TriangleMesh, TetrahedronNormalsAreUnitOutwardAndAreaWeighted) {
  TriangleMesh m = tetrahedron();
  m.computeNormals();
  ASSERT_EQ(m.normals.size(), m.positions.size());
  const Vec3 c = centroid(m);
  for (int v = 0; v < m.vertexCount(); ++v) {
    EXPECT_NEAR(m.normals[v].norm(), 1.0f, 1e-6f) << "vertex " << v;
    EXPECT_GT(m.normals[v].dot(m.positions[v] - c), 0.0f) << "vertex " << v;
  }
  // the corner at the origin touches three faces of equal area with normals -x, -y, -z
  const Vec3 expected = Vec3(-1, -1, -1).normalized();
  EXPECT_NEAR((m.normals[0] - expected).norm(), 0.0f, 1e-6f);
  // the corner (1,0,0) touches faces -y, -z (area 1/2) and the slanted face (area √3/2)
  const Vec3 e1 = (Vec3(0, -0.5f, 0) + Vec3(0, 0, -0.5f) + Vec3(0.5f, 0.5f, 0.5f)).normalized();
  EXPECT_NEAR((m.normals[1] - e1).norm(), 0.0f, 1e-6f);
}

TEST(TriangleMesh, CubeNormalsAreUnitAndOutward) {
  TriangleMesh m = cube();
  m.computeNormals();
  ASSERT_EQ(m.normals.size(), 8u);
  for (int v = 0; v < 8; ++v) {
    EXPECT_NEAR(m.normals[v].norm(), 1.0f, 1e-6f);
    // a cube corner's normal points into the corner's octant
    for (int k = 0; k < 3; ++k)
      EXPECT_GT(m.normals[v][k] * m.positions[v][k], 0.0f) << "vertex " << v << " axis " << k;
  }
}

TEST(TriangleMesh, ComputeNormalsOverwritesAndHandlesIsolatedVertices) {
  TriangleMesh m = tetrahedron();
  m.positions.emplace_back(5, 5, 5);   // used by no triangle
  m.normals.assign(2, Vec3(3, 3, 3));  // stale, wrong size
  m.computeNormals();
  ASSERT_EQ(m.normals.size(), 5u);
  EXPECT_EQ(m.normals[4], Vec3(0, 1, 0));
  for (const Vec3& n : m.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-6f);
}

TEST(TriangleMesh, Bounds) {
  TriangleMesh m;
  Vec3 lo(7, 7, 7), hi(7, 7, 7);
  EXPECT_FALSE(m.bounds(lo, hi));
  m.positions = {{1, -2, 3}, {-4, 5, 0.5f}, {0, 0, -6}};
  ASSERT_TRUE(m.bounds(lo, hi));
  EXPECT_EQ(lo, Vec3(-4, -2, -6));
  EXPECT_EQ(hi, Vec3(1, 5, 3));
  m.positions.resize(1);
  ASSERT_TRUE(m.bounds(lo, hi));
  EXPECT_EQ(lo, hi);
  EXPECT_EQ(m.vertexCount(), 1);
  EXPECT_EQ(m.triangleCount(), 0);
}

TEST(HairCurves, AddCurveKeepsOffsetsAndPoints) {
  HairCurves h;
  EXPECT_EQ(h.curveCount(), 0);
  EXPECT_EQ(h.pointCount(), 0);
  const std::vector<Vec3> a = {{0, 0, 0}, {0, 1, 0}, {0, 2, 0}};
  const std::vector<Vec3> b = {{1, 0, 0}, {1, 1, 0}};
  h.addCurve(a.data(), 3);
  ASSERT_EQ(h.point_offset, (std::vector<std::uint32_t>{0, 3}));
  h.addCurve(b.data(), 2);
  h.addCurve(a.data(), 1);
  EXPECT_EQ(h.point_offset, (std::vector<std::uint32_t>{0, 3, 5, 6}));
  EXPECT_EQ(h.curveCount(), 3);
  EXPECT_EQ(h.pointCount(), 6);
  EXPECT_EQ(h.curvePointCount(0), 3);
  EXPECT_EQ(h.curvePointCount(1), 2);
  EXPECT_EQ(h.curvePointCount(2), 1);
  EXPECT_EQ(h.points[3], b[0]);
  EXPECT_EQ(h.points[4], b[1]);
  EXPECT_EQ(h.points[5], a[0]);
  EXPECT_EQ(h.point_offset.back(), static_cast<std::uint32_t>(h.pointCount()));
}

TEST(NodeState, ResizeZeroesEveryArray) {
  NodeState s;
  s.resize(5);
  for (const auto* a : {&s.px, &s.py, &s.pz, &s.vx, &s.vy, &s.vz}) {
    ASSERT_EQ(a->size(), 5u);
    for (float x : *a) EXPECT_EQ(x, 0.0f);
  }
  s.setPosition(2, Vec3(1, 2, 3));
  s.setVelocity(4, Vec3(-1, -2, -3));
  EXPECT_EQ(s.position(2), Vec3(1, 2, 3));
  EXPECT_EQ(s.velocity(4), Vec3(-1, -2, -3));
  EXPECT_EQ(s.px[2], 1.0f);
  EXPECT_EQ(s.vz[4], -3.0f);
  // resizing again clears what was set
  s.resize(3);
  for (const auto* a : {&s.px, &s.py, &s.pz, &s.vx, &s.vy, &s.vz}) {
    ASSERT_EQ(a->size(), 3u);
    for (float x : *a) EXPECT_EQ(x, 0.0f);
  }
  s.resize(0);
  EXPECT_TRUE(s.px.empty());
}

TEST(State, LevelAccessorIndexesByLevel) {
  State st;
  st.level(Level::Cluster).resize(4);
  EXPECT_EQ(st.nodes[1].px.size(), 4u);
  EXPECT_TRUE(st.nodes[0].px.empty());
  const State& cst = st;
  EXPECT_EQ(&cst.level(Level::Strand), &st.nodes[2]);
}

TEST(Model, MemoryBytesGrowsWithContent) {
  Model m;
  const std::size_t empty = m.memoryBytes();
  m.head.mesh = cube();
  const std::size_t with_head = m.memoryBytes();
  EXPECT_EQ(with_head - empty,
            8 * 2 * sizeof(Vec3) + 12 * sizeof(Eigen::Vector3i));  // positions + normals
  SkeletonPool& p = m.pools[levelIndex(Level::Strand)];
  p.rest_position.resize(10);
  p.segment_length.resize(10);
  const std::size_t with_nodes = m.memoryBytes();
  EXPECT_EQ(with_nodes - with_head, 10 * (sizeof(Vec3) + sizeof(float)));
  m.pools[levelIndex(Level::Strip)].node_offset.resize(3);
  EXPECT_EQ(m.memoryBytes() - with_nodes, 3 * sizeof(int));
  const std::size_t before_sections = m.memoryBytes();
  m.sections.resize(2);
  m.strand_color_jitter.resize(5);
  EXPECT_EQ(m.memoryBytes() - before_sections, 2 * sizeof(Section) + 5 * sizeof(float));
}

TEST(Model, CountsComeFromThePools) {
  Model m;
  m.pools[levelIndex(Level::Strip)].skeleton_count = 2;
  m.pools[levelIndex(Level::Cluster)].skeleton_count = 6;
  m.pools[levelIndex(Level::Strand)].skeleton_count = 40;
  EXPECT_EQ(m.stripCount(), 2);
  EXPECT_EQ(m.clusterCount(), 6);
  EXPECT_EQ(m.strandCount(), 40);
  EXPECT_EQ(&m.pool(Level::Cluster), &m.pools[1]);
  SkeletonPool& p = m.pools[0];
  p.node_offset = {0, 8, 20};
  EXPECT_EQ(p.nodeCount(0), 8);
  EXPECT_EQ(p.nodeCount(1), 12);
}

TEST(SceneDesc, DefaultIsTheBenchmarkHead) {
  const SceneDesc s;
  EXPECT_EQ(s.hair.strands, 8045);
  EXPECT_EQ(s.hair.strips, 173);
  EXPECT_EQ(s.hair.clusters_per_strip, 3);
  EXPECT_EQ(s.hair.strips * s.hair.clusters_per_strip, 519);
  EXPECT_EQ(s.hair.style.kind, StyleKind::Wavy);
  EXPECT_LE(s.hair.max_nodes, kMaxNodes);
  EXPECT_LE(s.hair.min_nodes, s.hair.max_nodes);
  EXPECT_TRUE(s.head.mesh.empty());
}

}  // namespace
}  // namespace hairlod
