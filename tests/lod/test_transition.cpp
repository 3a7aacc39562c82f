// Transitions between adjacent levels of a section (src/lod/transition.*): exact at rest,
// inextensible and rooted after motion, velocities from the parent.

#include "lod/transition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "lod/strands.h"
#include "sim/head_motion.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

SceneDesc smallScene() {
  SceneDesc sc;
  sc.hair.strands = 480;
  sc.hair.strips = 16;
  return sc;
}

// a head turned and moved at time 0 (one key: held, so at rest)
MotionDesc turnedHead() {
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  m.keyframes = {{0.0f, {12, 25, -6}, {0.02f, -0.01f, 0.015f}}};
  return m;
}

Level finer(Level l) {
  return static_cast<Level>(levelIndex(l) + 1);
}

// puts every node of `level` in section `sec` somewhere wrong, so a transition must write them
void scramble(const Model& m, State& s, int sec, Level level) {
  int first = 0, end = 0;
  lod::sectionSkeletons(m.sections[sec], level, first, end);
  const SkeletonPool& p = m.pool(level);
  NodeState& ns = s.level(level);
  for (int i = p.node_offset[first]; i < p.node_offset[end]; ++i) {
    ns.setPosition(i, Vec3(0.5f, -1.0f, 0.25f) + 1e-3f * static_cast<float>(i % 7) * Vec3::Ones());
    ns.setVelocity(i, Vec3(3.0f, -2.0f, 1.0f));
  }
}

// the largest distance of the section's nodes of `level` from the rest shape carried by `pose`,
// and the largest speed there
struct RestError {
  float position = 0.0f, speed = 0.0f;
};
RestError restError(const Model& m, const State& s, int sec, Level level,
                    const sim::HeadPose& pose) {
  int first = 0, end = 0;
  lod::sectionSkeletons(m.sections[sec], level, first, end);
  const SkeletonPool& p = m.pool(level);
  const NodeState& ns = s.level(level);
  RestError e;
  for (int i = p.node_offset[first]; i < p.node_offset[end]; ++i) {
    const Vec3 want =
        (pose.rotation * p.rest_position[i].cast<double>() + pose.translation).cast<float>();
    e.position = std::max(e.position, (ns.position(i) - want).norm());
    e.speed = std::max(e.speed, ns.velocity(i).norm());
  }
  return e;
}

struct AtRest : ::testing::Test {
  SceneDesc sc = [] {
    SceneDesc d = smallScene();
    d.motion = turnedHead();
    return d;
  }();
  Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  sim::HeadPose pose = sim::headPose(sc.motion, 0.0);
  lod::HeadFrame head{pose.rotation.cast<float>(), Vec3::Zero()};
  int sections() const { return static_cast<int>(m.sections.size()); }
};

TEST_F(AtRest, RefiningPutsEveryChildInItsRestShape) {
  State s = sim::makeState(m, c, LodMode::Strips);
  for (int sec = 0; sec < sections(); ++sec) {
    for (Level from : {Level::Strip, Level::Cluster}) {
      scramble(m, s, sec, finer(from));
      const float jump = lod::refineSection(m, s, sec, from, head);
      const RestError e = restError(m, s, sec, finer(from), pose);
      EXPECT_LT(e.position, 1e-5f) << "section " << sec << " from level " << levelIndex(from);
      EXPECT_LT(e.speed, 1e-5f) << "section " << sec;
      EXPECT_LT(jump, 1e-5f) << "section " << sec;
    }
  }
}

TEST_F(AtRest, CoarseningPutsEveryParentInItsRestShape) {
  State s = sim::makeState(m, c, LodMode::Strands);
  for (int sec = 0; sec < sections(); ++sec) {
    for (Level from : {Level::Strand, Level::Cluster}) {
      const Level to = static_cast<Level>(levelIndex(from) - 1);
      scramble(m, s, sec, to);
      const float jump = lod::coarsenSection(m, s, sec, from, head);
      const RestError e = restError(m, s, sec, to, pose);
      EXPECT_LT(e.position, 1e-5f) << "section " << sec << " to level " << levelIndex(to);
      EXPECT_LT(e.speed, 1e-5f) << "section " << sec;
      // the parent's inextensible nodes are the children's mean less its offset: no morph
      EXPECT_LT(jump, 1e-5f) << "section " << sec;
    }
  }
}

TEST_F(AtRest, CoarsenThenRefineReturnsTheSameState) {
  const State rest = sim::makeState(m, c, LodMode::Strands);
  State s = rest;
  for (int sec = 0; sec < sections(); ++sec) {
    scramble(m, s, sec, Level::Cluster);
    scramble(m, s, sec, Level::Strip);
    lod::coarsenSection(m, s, sec, Level::Strand, head);
    lod::coarsenSection(m, s, sec, Level::Cluster, head);
    scramble(m, s, sec, Level::Cluster);
    scramble(m, s, sec, Level::Strand);
    lod::refineSection(m, s, sec, Level::Strip, head);
    lod::refineSection(m, s, sec, Level::Cluster, head);
  }
  for (int li = 0; li < kLevelCount; ++li) {
    const NodeState &a = s.nodes[li], &b = rest.nodes[li];
    float dp = 0.0f, dv = 0.0f;
    for (int i = 0; i < m.pools[li].node_total; ++i) {
      dp = std::max(dp, (a.position(i) - b.position(i)).norm());
      dv = std::max(dv, (a.velocity(i) - b.velocity(i)).norm());
    }
    EXPECT_LT(dp, 1e-5f) << "level " << li;
    EXPECT_LT(dv, 1e-5f) << "level " << li;
  }
}

TEST_F(AtRest, ChildrenOfARigidlyMovingParentGetItsVelocity) {
  // a rest state translated by d and moving with the uniform velocity u
  const Vec3 d(0.03f, -0.02f, 0.05f), u(0.4f, -1.1f, 0.7f);
  State s = sim::makeState(m, c, LodMode::Strips);
  NodeState& strips = s.level(Level::Strip);
  for (int i = 0; i < m.pool(Level::Strip).node_total; ++i) {
    strips.setPosition(i, strips.position(i) + d);
    strips.setVelocity(i, u);
  }
  for (int sec = 0; sec < sections(); ++sec) {
    for (Level from : {Level::Strip, Level::Cluster}) {
      scramble(m, s, sec, finer(from));
      lod::refineSection(m, s, sec, from, head);
      int first = 0, end = 0;
      lod::sectionSkeletons(m.sections[sec], finer(from), first, end);
      const SkeletonPool& p = m.pool(finer(from));
      const NodeState& ns = s.level(finer(from));
      float dv = 0.0f, dp = 0.0f;
      for (int i = p.node_offset[first]; i < p.node_offset[end]; ++i) {
        dv = std::max(dv, (ns.velocity(i) - u).norm());
        const Vec3 want =
            (pose.rotation * p.rest_position[i].cast<double>() + pose.translation).cast<float>() +
            d;
        dp = std::max(dp, (ns.position(i) - want).norm());
      }
      // the velocities are central differences of the placement over ±1 ms: exact for a
      // translation up to float rounding of the displaced positions (~1e-5 m/s)
      EXPECT_LT(dv, 1e-4f) << "section " << sec << " from level " << levelIndex(from);
      EXPECT_LT(dp, 1e-5f) << "section " << sec << " from level " << levelIndex(from);
    }
  }
}

TEST_F(AtRest, RootVelocityFollowsTheHeadsRotation) {
  // a parent at rest on a head turning with ω: the children's roots move with ω × (x − x_p)
  // relative to the parent's root
  State s = sim::makeState(m, c, LodMode::Strips);
  const lod::HeadFrame turning{head.rotation, Vec3(0.0f, 2.0f, 0.0f)};
  const SkeletonPool& strips = m.pool(Level::Strip);
  const SkeletonPool& clusters = m.pool(Level::Cluster);
  for (int sec = 0; sec < sections(); ++sec) {
    lod::refineSection(m, s, sec, Level::Strip, turning);
    const int so = strips.node_offset[m.sections[sec].strip];
    for (int k = m.sections[sec].cluster_begin; k < m.sections[sec].cluster_end; ++k) {
      const int ko = clusters.node_offset[k];
      const Vec3 want = turning.omega.cross(s.level(Level::Cluster).position(ko) -
                                            s.level(Level::Strip).position(so));
      EXPECT_LT((s.level(Level::Cluster).velocity(ko) - want).norm(), 1e-5f);
    }
  }
}

// a state after 40 frames of gusty wind and head shaking at strands
struct Moved : ::testing::Test {
  static const Model& model() {
    static const Model m = [] {
      SceneDesc sc = smallScene();
      sc.motion.kind = MotionKind::Shake;  // 20°, 0.8 Hz; the default gusty wind
      return style::buildModel(sc);
    }();
    return m;
  }
  static const State& moved() {
    static const State s = [] {
      const Model& m = model();
      Controls c = Controls::fromScene(m.scene);
      c.lod_mode = LodMode::Strands;
      State st = sim::makeState(m, c);
      sim::Stepper scratch;
      for (int f = 0; f < 40; ++f) sim::step(m, st, c, 1.0 / 30, scratch);
      return st;
    }();
    return s;
  }
};

// the largest |segment length / rest − 1| of the section's skeletons at `level`
float lengthError(const Model& m, const State& s, int sec, Level level) {
  int first = 0, end = 0;
  lod::sectionSkeletons(m.sections[sec], level, first, end);
  const SkeletonPool& p = m.pool(level);
  const NodeState& ns = s.level(level);
  float e = 0.0f;
  for (int k = first; k < end; ++k)
    for (int i = p.node_offset[k]; i + 1 < p.node_offset[k + 1]; ++i)
      e = std::max(
          e, std::abs((ns.position(i + 1) - ns.position(i)).norm() / p.segment_length[i] - 1.0f));
  return e;
}

// the largest distance of the section's roots at `level` from the head-carried rest roots
float rootError(const Model& m, const State& s, int sec, Level level) {
  int first = 0, end = 0;
  lod::sectionSkeletons(m.sections[sec], level, first, end);
  const SkeletonPool& p = m.pool(level);
  float e = 0.0f;
  for (int k = first; k < end; ++k) {
    const Vec3 want = s.head_rotation * p.root_position[k] + s.head_translation;
    e = std::max(e, (s.level(level).position(p.node_offset[k]) - want).norm());
  }
  return e;
}

bool finiteVelocities(const Model& m, const State& s, int sec, Level level) {
  int first = 0, end = 0;
  lod::sectionSkeletons(m.sections[sec], level, first, end);
  const SkeletonPool& p = m.pool(level);
  for (int i = p.node_offset[first]; i < p.node_offset[end]; ++i)
    if (!s.level(level).velocity(i).allFinite() || !s.level(level).position(i).allFinite())
      return false;
  return true;
}

TEST_F(Moved, RoundTripKeepsLengthsAndRoots) {
  const Model& m = model();
  State s = moved();
  // the moved strands are rooted and inextensible to begin with
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  float worst_refine = 0.0f, worst_morph = 0.0f;
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) {
    ASSERT_LT(rootError(m, s, sec, Level::Strand), 1e-5f);
    worst_morph = std::max(worst_morph, lod::coarsenSection(m, s, sec, Level::Strand, head));
    worst_morph = std::max(worst_morph, lod::coarsenSection(m, s, sec, Level::Cluster, head));
    for (Level l : {Level::Cluster, Level::Strip}) {
      EXPECT_LT(lengthError(m, s, sec, l), 1e-4f) << "section " << sec << " level " << int(l);
      EXPECT_LT(rootError(m, s, sec, l), 1e-5f) << "section " << sec << " level " << int(l);
      EXPECT_TRUE(finiteVelocities(m, s, sec, l)) << "section " << sec;
    }
    for (Level from : {Level::Strip, Level::Cluster}) {
      const float jump = lod::refineSection(m, s, sec, from, head);
      worst_refine = std::max(worst_refine, jump);
      EXPECT_LT(jump, 2e-3f) << "section " << sec << " from level " << levelIndex(from);
      const Level l = finer(from);
      EXPECT_LT(lengthError(m, s, sec, l), 1e-4f) << "section " << sec << " level " << int(l);
      EXPECT_LT(rootError(m, s, sec, l), 1e-5f) << "section " << sec << " level " << int(l);
      EXPECT_TRUE(finiteVelocities(m, s, sec, l)) << "section " << sec;
    }
  }
  std::printf(
      "round trip after motion: largest refinement jump %.3f mm, coarsening morph %.3f mm\n",
      1e3 * worst_refine, 1e3 * worst_morph);
  RecordProperty("refine_jump_mm", std::to_string(1e3 * worst_refine));
}

TEST_F(Moved, CoarseningTakesTheChildrensMeanVelocity) {
  const Model& m = model();
  State s = moved();
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  const SkeletonPool& clusters = m.pool(Level::Cluster);
  const SkeletonPool& strands = m.pool(Level::Strand);
  float worst = 0.0f, scale = 0.0f;
  for (int sec = 0; sec < static_cast<int>(m.sections.size()); ++sec) {
    lod::coarsenSection(m, s, sec, Level::Strand, head);
    for (int k = m.sections[sec].cluster_begin; k < m.sections[sec].cluster_end; ++k) {
      // at the root (where restoring lengths changes nothing) the velocity is the mean
      Vec3 mean = Vec3::Zero();
      for (int j = clusters.child_begin[k]; j < clusters.child_begin[k + 1]; ++j)
        mean += s.level(Level::Strand).velocity(strands.node_offset[j]);
      mean /= static_cast<float>(clusters.child_begin[k + 1] - clusters.child_begin[k]);
      worst = std::max(worst,
                       (s.level(Level::Cluster).velocity(clusters.node_offset[k]) - mean).norm());
      scale = std::max(scale, mean.norm());
    }
  }
  EXPECT_GT(scale, 1e-3f) << "the head should be moving";
  EXPECT_LT(worst, 1e-5f);
}

TEST_F(Moved, RefinementLeavesOtherSectionsAlone) {
  const Model& m = model();
  State s = moved();
  const State before = s;
  const lod::HeadFrame head{s.head_rotation, s.head_omega};
  const int sec = 5;
  lod::coarsenSection(m, s, sec, Level::Strand, head);
  lod::refineSection(m, s, sec, Level::Cluster, head);
  const Section& S = m.sections[sec];
  const SkeletonPool& p = m.pool(Level::Strand);
  for (int i = 0; i < p.node_total; ++i) {
    const bool inside = i >= p.node_offset[S.strand_begin] && i < p.node_offset[S.strand_end];
    if (!inside) {
      ASSERT_EQ(s.level(Level::Strand).position(i), before.level(Level::Strand).position(i));
      ASSERT_EQ(s.level(Level::Strand).velocity(i), before.level(Level::Strand).velocity(i));
    }
  }
}

}  // namespace
}  // namespace hairlod
