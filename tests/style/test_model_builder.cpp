#include "style/model_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "style/head.h"
#include "style/rest_shape.h"
#include "style/scalp.h"

namespace hairlod::style {
namespace {

// the benchmark head, built once
const Model& defaultModel() {
  static const Model model = buildModel(SceneDesc{});
  return model;
}

// a small generated scene, fast to build
SceneDesc smallScene() {
  SceneDesc s;
  s.hair.strands = 400;
  s.hair.strips = 20;
  s.hair.clusters_per_strip = 3;
  return s;
}

// 200 straight curves along the scalp normal at blue-noise roots of the built-in head
HairCurves straightCurves(int count, float length, int points) {
  const Head head = buildHead(HeadDesc{}, nullptr);
  const std::vector<ScalpPoint> roots = sampleRoots(head, HeadDesc{}, count, 21);
  HairCurves h;
  std::vector<Vec3> p(static_cast<std::size_t>(points));
  for (const ScalpPoint& r : roots) {
    for (int i = 0; i < points; ++i)
      p[i] = r.position + r.normal * (length * static_cast<float>(i) / (points - 1));
    h.addCurve(p.data(), points);
  }
  return h;
}

const char* levelLabel(int l) {
  return levelName(static_cast<Level>(l));
}

// the structural invariants every built model has
void checkModel(const Model& m) {
  const int nsec = static_cast<int>(m.sections.size());
  ASSERT_EQ(m.stripCount(), nsec);
  ASSERT_EQ(static_cast<int>(m.strand_color_jitter.size()), m.strandCount());
  const SkeletonPool& strips = m.pool(Level::Strip);
  const SkeletonPool& clusters = m.pool(Level::Cluster);
  const SkeletonPool& strands = m.pool(Level::Strand);
  // sections tile the pools in order
  int cluster_next = 0, strand_next = 0;
  for (int sec = 0; sec < nsec; ++sec) {
    const Section& S = m.sections[sec];
    SCOPED_TRACE("section " + std::to_string(sec));
    EXPECT_EQ(S.strip, sec);
    EXPECT_EQ(S.cluster_begin, cluster_next);
    EXPECT_EQ(S.strand_begin, strand_next);
    ASSERT_LT(S.cluster_begin, S.cluster_end);
    ASSERT_LT(S.strand_begin, S.strand_end);
    cluster_next = S.cluster_end;
    strand_next = S.strand_end;
    EXPECT_GE(S.root_height, 0.0f);
    EXPECT_LE(S.root_height, 1.0f);
    EXPECT_NEAR(S.width_direction.norm(), 1.0f, 1e-5f);
    EXPECT_NEAR(S.width_direction.dot(strips.root_normal[sec]), 0.0f, 1e-5f);
    // parents: strip ← its clusters ← their strands, all of this section
    EXPECT_EQ(strips.parent[sec], -1);
    EXPECT_EQ(strips.section[sec], sec);
    EXPECT_EQ(strips.nodeCount(sec), S.node_count);
    for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
      EXPECT_EQ(clusters.parent[c], S.strip);
      EXPECT_EQ(clusters.section[c], sec);
      EXPECT_EQ(clusters.nodeCount(c), S.node_count);
    }
    std::vector<int> children(static_cast<std::size_t>(S.cluster_end - S.cluster_begin), 0);
    for (int s = S.strand_begin; s < S.strand_end; ++s) {
      ASSERT_GE(strands.parent[s], S.cluster_begin);
      ASSERT_LT(strands.parent[s], S.cluster_end);
      EXPECT_EQ(strands.section[s], sec);
      EXPECT_EQ(strands.nodeCount(s), S.node_count);
      ++children[strands.parent[s] - S.cluster_begin];
      if (s > S.strand_begin) {
        EXPECT_GE(strands.parent[s], strands.parent[s - 1]);
      }
    }
    for (int k : children) EXPECT_GE(k, 1) << "a cluster without strands";
  }
  EXPECT_EQ(cluster_next, m.clusterCount());
  EXPECT_EQ(strand_next, m.strandCount());

  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& p = m.pools[l];
    SCOPED_TRACE(levelLabel(l));
    const int nskel = p.skeleton_count;
    // array shapes and node offsets
    ASSERT_EQ(static_cast<int>(p.node_offset.size()), nskel + 1);
    EXPECT_EQ(p.node_offset.front(), 0);
    EXPECT_EQ(p.node_offset.back(), p.node_total);
    for (const auto* a : {&p.section, &p.parent}) ASSERT_EQ(static_cast<int>(a->size()), nskel);
    for (const auto* a : {&p.root_position, &p.root_normal, &p.root_tangent})
      ASSERT_EQ(static_cast<int>(a->size()), nskel);
    for (const auto* a : {&p.rest_direction, &p.rest_position})
      ASSERT_EQ(static_cast<int>(a->size()), p.node_total);
    for (const auto* a : {&p.segment_length, &p.radius})
      ASSERT_EQ(static_cast<int>(a->size()), p.node_total);
    for (int s = 0; s < nskel; ++s) {
      const int o = p.node_offset[s], n = p.nodeCount(s);
      ASSERT_GE(n, 3);
      ASSERT_LE(n, kMaxNodes);
      EXPECT_EQ(p.rest_position[o], p.root_position[s]);
      // segment lengths are the distances between rest positions
      for (int i = 0; i + 1 < n; ++i) {
        const float d = (p.rest_position[o + i + 1] - p.rest_position[o + i]).norm();
        ASSERT_GT(p.segment_length[o + i], 0.0f);
        ASSERT_NEAR(d, p.segment_length[o + i], 1e-4f * p.segment_length[o + i])
            << "skeleton " << s << " segment " << i;
        EXPECT_NEAR(p.rest_direction[o + i].norm(), 1.0f, 1e-5f);
      }
      EXPECT_EQ(p.segment_length[o + n - 1], 0.0f);
    }
    // the shortest segment, which sets the stable time step
    float shortest = 0.0f;
    for (int s = 0; s < nskel; ++s)
      for (int i = p.node_offset[s]; i + 1 < p.node_offset[s + 1]; ++i)
        if (shortest == 0.0f || p.segment_length[i] < shortest) shortest = p.segment_length[i];
    EXPECT_EQ(p.min_segment_length, shortest);
    // blocks: every skeleton in exactly one live lane, equal node counts, pads repeat
    const int nblock = p.blockCount();
    ASSERT_EQ(static_cast<int>(p.block_skeleton.size()), nblock * kLanes);
    std::vector<int> seen(static_cast<std::size_t>(nskel), 0);
    for (int b = 0; b < nblock; ++b) {
      const int lanes = p.block_lanes[b];
      ASSERT_GE(lanes, 1);
      ASSERT_LE(lanes, kLanes);
      const int* sk = &p.block_skeleton[static_cast<std::size_t>(b) * kLanes];
      for (int l2 = 0; l2 < kLanes; ++l2) {
        ASSERT_GE(sk[l2], 0);
        ASSERT_LT(sk[l2], nskel);
        EXPECT_EQ(p.nodeCount(sk[l2]), p.nodeCount(sk[0])) << "block " << b;
        if (l2 < lanes) {
          ++seen[sk[l2]];
        } else {
          EXPECT_NE(std::find(sk, sk + lanes, sk[l2]), sk + lanes)
              << "pad lane " << l2 << " of block " << b << " repeats no live lane";
        }
      }
    }
    for (int s = 0; s < nskel; ++s) EXPECT_EQ(seen[s], 1) << "skeleton " << s;
  }
}

// root frames are orthonormal and the rest directions, integrated from them, give the rest
// positions (what the dynamics' rest state is built from)
void checkRestDirections(const Model& m) {
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& p = m.pools[l];
    SCOPED_TRACE(levelLabel(l));
    int bad_frames = 0, bad_shapes = 0;
    float worst_dot = 0.0f, worst_shape = 0.0f;
    for (int s = 0; s < p.skeleton_count; ++s) {
      const int o = p.node_offset[s], n = p.nodeCount(s);
      EXPECT_NEAR(p.root_normal[s].norm(), 1.0f, 1e-5f);
      EXPECT_NEAR(p.root_tangent[s].norm(), 1.0f, 1e-5f);
      const float dot = std::abs(p.root_tangent[s].dot(p.root_normal[s]));
      worst_dot = std::max(worst_dot, dot);
      if (dot > 1e-5f) ++bad_frames;
      std::vector<Vec3> q(static_cast<std::size_t>(n));
      integrateShape(&p.rest_direction[o], &p.segment_length[o], n, p.root_position[s],
                     p.root_normal[s], p.root_tangent[s], q.data());
      float err = 0.0f;
      for (int i = 0; i < n; ++i) err = std::max(err, (q[i] - p.rest_position[o + i]).norm());
      worst_shape = std::max(worst_shape, err);
      if (err > 1e-5f) ++bad_shapes;
    }
    EXPECT_EQ(bad_frames, 0) << "root tangents not ⊥ normal, worst |t·n| = " << worst_dot;
    EXPECT_EQ(bad_shapes, 0) << "rest directions miss the rest positions by up to "
                             << worst_shape * 1e3f << " mm";
  }
}

void expectSameModel(const Model& a, const Model& b) {
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool &p = a.pools[l], &q = b.pools[l];
    SCOPED_TRACE(levelLabel(l));
    EXPECT_EQ(p.node_offset, q.node_offset);
    EXPECT_EQ(p.section, q.section);
    EXPECT_EQ(p.parent, q.parent);
    EXPECT_EQ(p.root_position, q.root_position);
    EXPECT_EQ(p.root_normal, q.root_normal);
    EXPECT_EQ(p.root_tangent, q.root_tangent);
    EXPECT_EQ(p.segment_length, q.segment_length);
    EXPECT_EQ(p.rest_direction, q.rest_direction);
    EXPECT_EQ(p.rest_position, q.rest_position);
    EXPECT_EQ(p.radius, q.radius);
    EXPECT_EQ(p.block_skeleton, q.block_skeleton);
    EXPECT_EQ(p.block_lanes, q.block_lanes);
  }
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t i = 0; i < a.sections.size(); ++i) {
    EXPECT_EQ(a.sections[i].node_count, b.sections[i].node_count);
    EXPECT_EQ(a.sections[i].strand_begin, b.sections[i].strand_begin);
    EXPECT_EQ(a.sections[i].root_height, b.sections[i].root_height);
  }
  EXPECT_EQ(a.strand_color_jitter, b.strand_color_jitter);
}

TEST(BuildModel, BenchmarkHeadCounts) {
  const Model& m = defaultModel();
  EXPECT_EQ(m.strandCount(), 8045);
  EXPECT_EQ(m.clusterCount(), 519);
  EXPECT_EQ(m.stripCount(), 173);
  ASSERT_EQ(m.sections.size(), 173u);
  for (const Section& S : m.sections) EXPECT_EQ(S.cluster_end - S.cluster_begin, 3);
  // the default hair: wavy, 0.38 m in 2 cm segments
  for (const Section& S : m.sections) EXPECT_EQ(S.node_count, 20);
  EXPECT_GT(m.memoryBytes(), 8045u * 20u * sizeof(Vec3));
}

TEST(BuildModel, BenchmarkHeadInvariants) {
  checkModel(defaultModel());
}

TEST(BuildModel, RootsOnTheScalpAndRadii) {
  const Model& m = defaultModel();
  const SkeletonPool& strands = m.pool(Level::Strand);
  for (int s = 0; s < strands.skeleton_count; ++s) {
    EXPECT_TRUE(onScalp(m.head, m.scene.head, strands.root_position[s]));
    for (int i = strands.node_offset[s]; i < strands.node_offset[s + 1]; ++i)
      EXPECT_EQ(strands.radius[i], m.scene.hair.strand_radius);
  }
  for (float j : m.strand_color_jitter) {
    EXPECT_GE(j, 0.85f);
    EXPECT_LE(j, 1.15f);
  }
  // cluster and strip radii go from top to bottom radius
  for (Level l : {Level::Cluster, Level::Strip}) {
    const SkeletonPool& p = m.pool(l);
    for (int s = 0; s < p.skeleton_count; ++s) {
      EXPECT_FLOAT_EQ(p.radius[p.node_offset[s]], m.scene.hair.cluster_radius_top);
      EXPECT_FLOAT_EQ(p.radius[p.node_offset[s + 1] - 1], m.scene.hair.cluster_radius_bottom);
    }
  }
  // root heights span [0, 1]
  float lo = 2, hi = -1;
  for (const Section& S : m.sections) {
    lo = std::min(lo, S.root_height);
    hi = std::max(hi, S.root_height);
  }
  EXPECT_EQ(lo, 0.0f);
  EXPECT_EQ(hi, 1.0f);
}

// the deepest rest node (node 0, the root, excluded) inside the head's collision ellipsoid
// grown by `grow`, in metres along the ray from the centre; 0 when none is inside
float deepestRestNode(const Model& m, Level level, float grow) {
  const SkeletonPool& p = m.pool(level);
  const Vec3 radii = m.head.ellipsoid_radii + Vec3::Constant(grow);
  float deepest = 0.0f;
  for (int s = 0; s < p.skeleton_count; ++s)
    for (int i = p.node_offset[s] + 1; i < p.node_offset[s + 1]; ++i) {
      const Vec3 q = p.rest_position[i] - m.head.ellipsoid_center;
      const float f = q.cwiseQuotient(radii).norm();
      if (f < 1.0f) deepest = std::max(deepest, q.norm() * (1.0f / f - 1.0f));
    }
  return deepest;
}

TEST(BuildModel, RestShapesOutsideTheCollisionEllipsoid) {
  // hair at rest does not start inside the body it collides with
  const Model& m = defaultModel();
  for (Level l : {Level::Strip, Level::Cluster, Level::Strand})
    EXPECT_EQ(deepestRestNode(m, l, 0.0f), 0.0f) << levelName(l);
}

TEST(BuildModel, RestShapesKeepTheCollisionOffset) {
  // nor inside the band of collision_offset the collision response keeps hair out of:
  // a rest node there is pushed out on the first step
  const Model& m = defaultModel();
  for (Level l : {Level::Strip, Level::Cluster, Level::Strand})
    EXPECT_EQ(deepestRestNode(m, l, m.scene.physics.collision_offset), 0.0f)
        << levelName(l) << " (m)";
}

TEST(BuildModel, CurlyRestShapesOutsideTheHead) {
  SceneDesc s;
  s.hair.strands = 3000;
  s.hair.strips = 60;
  s.hair.style.kind = StyleKind::Curly;
  const Model m = buildModel(s);
  for (Level l : {Level::Strip, Level::Cluster, Level::Strand})
    EXPECT_EQ(deepestRestNode(m, l, 0.0f), 0.0f) << levelName(l) << " (m)";
}

TEST(BuildModel, Deterministic) {
  const Model again = buildModel(SceneDesc{});
  expectSameModel(defaultModel(), again);
}

TEST(BuildModel, SeedChangesTheRoots) {
  SceneDesc a = smallScene(), b = smallScene();
  b.seed = 2;
  const Model ma = buildModel(a), mb = buildModel(b);
  ASSERT_EQ(ma.strandCount(), mb.strandCount());
  EXPECT_NE(ma.pool(Level::Strand).root_position, mb.pool(Level::Strand).root_position);
}

TEST(BuildModel, SmallSceneInvariants) {
  const Model m = buildModel(smallScene());
  EXPECT_EQ(m.strandCount(), 400);
  EXPECT_EQ(m.clusterCount(), 60);
  EXPECT_EQ(m.stripCount(), 20);
  checkModel(m);
  checkRestDirections(m);
}

TEST(BuildModel, SectionStylesOverrideTheirStrips) {
  const SceneDesc base = smallScene();
  SceneDesc over = base;
  SectionStyle curly;
  curly.first_strip = 3;
  curly.last_strip = 5;
  curly.style.kind = StyleKind::Curly;  // 1 cm segments: 39 nodes for 0.38 m
  SectionStyle straight;
  straight.first_strip = 12;
  straight.last_strip = 12;
  straight.style.kind = StyleKind::Straight;  // 2.5 cm segments: 16 nodes
  over.hair.sections = {curly, straight};
  const Model a = buildModel(base), b = buildModel(over);
  checkModel(b);
  checkRestDirections(b);
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t i = 0; i < a.sections.size(); ++i) {
    const int expected = (i >= 3 && i <= 5) ? 39 : i == 12 ? 16 : a.sections[i].node_count;
    EXPECT_EQ(b.sections[i].node_count, expected) << "section " << i;
    if (i >= 3 && i <= 5) {
      EXPECT_EQ(b.sections[i].style.kind, StyleKind::Curly);
    }
    if (i == 12) {
      EXPECT_EQ(b.sections[i].style.kind, StyleKind::Straight);
    }
    // the grouping does not depend on the style
    EXPECT_EQ(a.sections[i].strand_begin, b.sections[i].strand_begin);
  }
  for (std::size_t i = 0; i < a.sections.size(); ++i)
    EXPECT_EQ(a.sections[i].node_count, 20) << "section " << i;
}

TEST(BuildModel, TooFewStrandsForTheStripsThrows) {
  SceneDesc s;
  s.hair.strands = 50;
  s.hair.strips = 20;
  s.hair.clusters_per_strip = 3;
  EXPECT_THROW(buildModel(s), InputError);
  s.hair.clusters_per_strip = 2;  // 40 ≤ 50
  EXPECT_NO_THROW(buildModel(s));
}

TEST(BuildModel, HeadWithoutScalpThrowsInputError) {
  SceneDesc s = smallScene();
  s.head.hairline_front_deg = s.head.hairline_side_deg = s.head.hairline_back_deg = -5.0f;
  EXPECT_THROW(buildModel(s), InputError);
}

class RestCurves : public ::testing::Test {
 protected:
  static constexpr float kLength = 0.3f;
  static void SetUpTestSuite() {
    curves_ = new HairCurves(straightCurves(200, kLength, 12));
    SceneDesc s;
    s.hair.strands = 200;
    s.hair.strips = 20;
    s.hair.clusters_per_strip = 2;
    model_ = new Model(buildModel(s, nullptr, curves_));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete curves_;
    model_ = nullptr;
    curves_ = nullptr;
  }
  static HairCurves* curves_;
  static Model* model_;
};
HairCurves* RestCurves::curves_ = nullptr;
Model* RestCurves::model_ = nullptr;

TEST_F(RestCurves, CountsAndInvariants) {
  EXPECT_EQ(model_->strandCount(), 200);
  EXPECT_EQ(model_->clusterCount(), 40);
  EXPECT_EQ(model_->stripCount(), 20);
  checkModel(*model_);
  // the node count comes from the curves' own detail (hair.file_nodes "detail"): straight
  // 12-point curves of 0.3 m want 13 nodes for segments of at most 2.5 cm (the style's
  // smoothness) but keep no more than their 12 points; every point is kept, so all the arc
  for (const Section& S : model_->sections) {
    EXPECT_EQ(S.node_count, 12);
    EXPECT_EQ(S.file_points, 12);
    EXPECT_NEAR(S.arc_kept, 1.0f, 1e-5f);
  }
}

TEST(RestCurveDetail, AHelixKeepsItsPointsAndTheStyleRuleWouldNot) {
  // 40-point helices (1 cm radius, 2 cm pitch, 4 turns, 26 cm of arc) along the normal: by
  // their detail a section keeps all 40 points (the turning asks for more); by the style's
  // rule (wavy: 2 cm segments) it would keep 14 and lose a tenth of the arc. Hair weighs
  // per metre, so both weigh the arc they keep
  const Head head = buildHead(HeadDesc{}, nullptr);
  const std::vector<ScalpPoint> roots = sampleRoots(head, HeadDesc{}, 60, 5);
  HairCurves h;
  std::vector<Vec3> p(40);
  for (const ScalpPoint& r : roots) {
    const Vec3 t1 = r.tangent, t2 = r.normal.cross(r.tangent);
    for (int i = 0; i < 40; ++i) {
      const float t = 4.0f * 6.2831853f * static_cast<float>(i) / 39.0f;
      p[i] = r.position + t1 * (0.01f * (std::cos(t) - 1.0f)) + t2 * (0.01f * std::sin(t)) +
             r.normal * (0.02f * t / 6.2831853f);
    }
    h.addCurve(p.data(), 40);
  }
  auto build = [&](HairDesc::FileNodes mode) {
    SceneDesc s;
    s.hair.strands = 60;
    s.hair.strips = 6;
    s.hair.clusters_per_strip = 2;
    s.hair.file_nodes = mode;
    return buildModel(s, nullptr, &h);
  };
  const Model detail = build(HairDesc::FileNodes::Detail);
  const Model rule = build(HairDesc::FileNodes::Style);
  float kept_detail = 1, kept_rule = 1;
  for (const Section& S : detail.sections) {
    EXPECT_EQ(S.node_count, 40);
    kept_detail = std::min(kept_detail, S.arc_kept);
  }
  for (const Section& S : rule.sections) {
    EXPECT_EQ(S.node_count, 14);
    kept_rule = std::min(kept_rule, S.arc_kept);
  }
  std::printf("helix arc kept: %.1f %% by its detail, %.1f %% by the style's rule\n",
              100 * kept_detail, 100 * kept_rule);
  EXPECT_GT(kept_detail, 0.999f);
  EXPECT_LT(kept_rule, 0.95f);
  // mass per metre: a strand weighs λ × the arc it keeps, whatever its node count
  for (const Model* m : {&detail, &rule}) {
    const SkeletonPool& sp = m->pool(Level::Strand);
    for (int k = 0; k < sp.skeleton_count; k += 7) {
      double mass = 0, arc = 0;
      for (int i = sp.node_offset[k]; i < sp.node_offset[k + 1]; ++i) {
        mass += sp.node_mass[i];
        arc += sp.segment_length[i];
      }
      EXPECT_NEAR(mass, m->scene.physics.hair_linear_density * arc, 1e-6 * mass);
    }
  }
}

TEST_F(RestCurves, RootFramesAndRestDirections) {
  // hair leaving the scalp almost along the normal: the root tangent must still be a clean
  // unit vector ⊥ the normal, or the rest directions no longer reproduce the rest shape
  checkRestDirections(*model_);
}

TEST_F(RestCurves, StrandsFollowTheirCurves) {
  const SkeletonPool& strands = model_->pool(Level::Strand);
  std::vector<int> used(static_cast<std::size_t>(curves_->curveCount()), 0);
  for (int s = 0; s < strands.skeleton_count; ++s) {
    // the curve this strand was made from: the one rooted at its root
    int curve = -1;
    for (int c = 0; c < curves_->curveCount(); ++c)
      if (curves_->points[curves_->point_offset[c]] == strands.root_position[s]) curve = c;
    ASSERT_GE(curve, 0) << "strand " << s << " is rooted at no curve";
    ++used[curve];
    const Vec3 a = curves_->points[curves_->point_offset[curve]];
    const Vec3 b = curves_->points[curves_->point_offset[curve + 1] - 1];
    const int n = strands.nodeCount(s), o = strands.node_offset[s];
    for (int i = 0; i < n; ++i) {
      const Vec3 expected = a + (b - a) * (static_cast<float>(i) / (n - 1));
      EXPECT_NEAR((strands.rest_position[o + i] - expected).norm(), 0.0f, 1e-4f)
          << "strand " << s << " node " << i;
    }
  }
  for (int k : used) EXPECT_EQ(k, 1);
}

TEST_F(RestCurves, ParentsAreTheNodeWiseMeanOfTheirStrands) {
  const SkeletonPool& strands = model_->pool(Level::Strand);
  for (Level level : {Level::Cluster, Level::Strip}) {
    const SkeletonPool& p = model_->pool(level);
    for (int k = 0; k < p.skeleton_count; ++k) {
      // the strands under this skeleton
      std::vector<int> kids;
      for (int s = 0; s < strands.skeleton_count; ++s) {
        const bool mine =
            level == Level::Cluster ? strands.parent[s] == k : strands.section[s] == p.section[k];
        if (mine) kids.push_back(s);
      }
      ASSERT_FALSE(kids.empty());
      const int n = p.nodeCount(k);
      // the root: on or just outside the mean of the strands' roots, along the mean normal
      Vec3 mean_root = Vec3::Zero();
      for (int s : kids) mean_root += strands.root_position[s];
      mean_root /= static_cast<float>(kids.size());
      const Vec3 lift = p.root_position[k] - mean_root;
      EXPECT_NEAR(lift.cross(p.root_normal[k]).norm(), 0.0f, 1e-6f);
      EXPECT_GE(lift.dot(p.root_normal[k]), -1e-7f);
      for (int i = 0; i < n; ++i) {
        Vec3 mean = Vec3::Zero();
        for (int s : kids)
          mean += strands.rest_position[strands.node_offset[s] + i] - strands.root_position[s];
        mean /= static_cast<float>(kids.size());
        EXPECT_NEAR((p.rest_position[p.node_offset[k] + i] - (p.root_position[k] + mean)).norm(),
                    0.0f, 1e-5f)
            << levelName(level) << " " << k << " node " << i;
      }
    }
  }
}

TEST(BuildModel, MoreCurvesThanStrandsKeepsABlueNoiseSubset) {
  const HairCurves curves = straightCurves(300, 0.2f, 5);
  SceneDesc s;
  s.hair.strands = 120;
  s.hair.strips = 10;
  s.hair.clusters_per_strip = 3;
  const Model m = buildModel(s, nullptr, &curves);
  ASSERT_EQ(m.strandCount(), 120);
  checkModel(m);
  const SkeletonPool& strands = m.pool(Level::Strand);
  std::vector<int> used(300, 0);
  for (int k = 0; k < strands.skeleton_count; ++k) {
    int curve = -1;
    for (int c = 0; c < curves.curveCount(); ++c)
      if (curves.points[curves.point_offset[c]] == strands.root_position[k]) curve = c;
    ASSERT_GE(curve, 0);
    ++used[curve];
  }
  for (int u : used) EXPECT_LE(u, 1);
}

TEST(BuildModel, RestCurvesTransformAndDegenerateCurves) {
  // curves given in centimetres, shifted: scale and offset bring them onto the head
  const HairCurves metres = straightCurves(60, 0.2f, 6);
  HairCurves cm;
  const Vec3 offset(0.0f, 0.01f, 0.0f);
  for (int c = 0; c < metres.curveCount(); ++c) {
    std::vector<Vec3> p;
    for (std::uint32_t i = metres.point_offset[c]; i < metres.point_offset[c + 1]; ++i)
      p.push_back((metres.points[i] - offset) * 100.0f);
    cm.addCurve(p.data(), static_cast<int>(p.size()));
  }
  const Vec3 lone(0, 0, 0);
  cm.addCurve(&lone, 1);  // too short: skipped
  SceneDesc s;
  s.hair.strands = 60;
  s.hair.strips = 5;
  s.hair.clusters_per_strip = 2;
  s.hair.file_scale = 0.01f;
  s.hair.file_offset = offset;
  const Model m = buildModel(s, nullptr, &cm);
  ASSERT_EQ(m.strandCount(), 60);
  const SkeletonPool& strands = m.pool(Level::Strand);
  for (int k = 0; k < strands.skeleton_count; ++k) {
    float best = 1e9f;
    for (int c = 0; c < metres.curveCount(); ++c)
      best =
          std::min(best, (metres.points[metres.point_offset[c]] - strands.root_position[k]).norm());
    EXPECT_LT(best, 1e-5f) << "strand " << k;
  }
  // only degenerate curves: an input error
  HairCurves bad;
  bad.addCurve(&lone, 1);
  const Vec3 twice[2] = {lone, lone};
  bad.addCurve(twice, 2);
  EXPECT_THROW(buildModel(s, nullptr, &bad), InputError);
  // a point far beyond any head (e.g. a file in centimetres read as metres): an input error
  HairCurves far = metres;
  far.points[3] *= 1000.0f;
  s.hair.file_scale = 1.0f;
  s.hair.file_offset = Vec3::Zero();
  EXPECT_THROW(buildModel(s, nullptr, &far), InputError);
}

TEST(BuildBlocks, GroupsByNodeCount) {
  SkeletonPool p;
  p.node_offset = {0};
  const int counts[] = {5, 8, 5, 5, 8, 3};
  for (int n : counts) p.node_offset.push_back(p.node_offset.back() + n);
  p.skeleton_count = 6;
  for (int i = 0; i < 40; ++i) p.node_offset.push_back(p.node_offset.back() + 4);  // 40 of 4
  p.skeleton_count += 40;
  p.node_total = p.node_offset.back();
  // segment lengths (tips 0); the shortest is in skeleton 7
  p.segment_length.assign(static_cast<std::size_t>(p.node_total), 0.02f);
  for (int s = 0; s < p.skeleton_count; ++s) p.segment_length[p.node_offset[s + 1] - 1] = 0.0f;
  p.rest_direction.assign(static_cast<std::size_t>(p.node_total), Vec3::UnitZ());
  p.segment_length[p.node_offset[7] + 1] = 0.004f;
  setMasses(p, 0.01f);
  buildBlocks(p);
  EXPECT_EQ(p.min_segment_length, 0.004f);
  // blocks in order of node count: {3}, {4 ×16}, {4 ×16}, {4 ×8}, {5 ×3}, {8 ×2}
  ASSERT_EQ(p.blockCount(), 6);
  EXPECT_EQ(p.block_lanes, (std::vector<int>{1, 16, 16, 8, 3, 2}));
  const int* b0 = &p.block_skeleton[0];
  for (int l = 0; l < kLanes; ++l) EXPECT_EQ(b0[l], 5);
  const int* b4 = &p.block_skeleton[4 * kLanes];
  EXPECT_EQ(b4[0], 0);
  EXPECT_EQ(b4[1], 2);
  EXPECT_EQ(b4[2], 3);
  for (int l = 3; l < kLanes; ++l) EXPECT_EQ(b4[l], 3);
  // rebuilding replaces the blocks
  buildBlocks(p);
  EXPECT_EQ(p.blockCount(), 6);
}

}  // namespace
}  // namespace hairlod::style
