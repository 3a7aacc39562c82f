// step() and makeState() (src/sim/step.*).

#include "sim/step.h"

#include <gtest/gtest.h>

#include "style/model_builder.h"

namespace hairlod {
namespace {

SceneDesc smallScene() {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 300;
  sc.hair.strips = 20;
  return sc;
}

TEST(Step, MakeStateStartsAtRestCarriedByTheHead) {
  SceneDesc sc = smallScene();
  sc.motion.kind = MotionKind::Keyframes;
  sc.motion.keyframes = {{0.0f, {10, 20, 0}, {0.01f, 0.02f, 0}}, {1.0f, {0, 0, 0}, {0, 0, 0}}};
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  const State s = sim::makeState(m, c, sim::LodMode::Strands);
  const sim::HeadPose pose = sim::headPose(sc.motion, 0.0);
  for (int li = 0; li < kLevelCount; ++li) {
    const SkeletonPool& p = m.pools[li];
    ASSERT_EQ(static_cast<int>(s.nodes[li].px.size()), p.node_total);
    for (int i = 0; i < p.node_total; i += 7) {
      const Vec3 want =
          (pose.rotation * p.rest_position[i].cast<double>() + pose.translation).cast<float>();
      EXPECT_LT((s.nodes[li].position(i) - want).norm(), 1e-6f);
    }
  }
  EXPECT_EQ(s.time, 0.0);
  EXPECT_EQ(s.frame, 0);
}

TEST(Step, LodModeSetsTheStartingLevel) {
  const Model m = style::buildModel(smallScene());
  const Controls c = Controls::fromScene(m.scene);
  const State strands = sim::makeState(m, c, sim::LodMode::Strands);
  const State strips = sim::makeState(m, c, sim::LodMode::Strips);
  for (Level l : strands.section_level) EXPECT_EQ(l, Level::Strand);
  for (Level l : strips.section_level) EXPECT_EQ(l, Level::Strip);
  EXPECT_EQ(strips.stats.sections_at[levelIndex(Level::Strip)], 20);
}

TEST(Step, AdvancesTimeAndFillsStatistics) {
  const Model m = style::buildModel(smallScene());
  const Controls c = Controls::fromScene(m.scene);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper st;
  sim::step(m, s, c, 1.0 / 30, st);
  sim::step(m, s, c, 1.0 / 30, st);
  EXPECT_EQ(s.frame, 2);
  EXPECT_NEAR(s.time, 2.0 / 30, 1e-12);
  EXPECT_EQ(s.stats.active_skeletons, m.strandCount());
  EXPECT_EQ(s.stats.sections_at[levelIndex(Level::Strand)], 20);
  EXPECT_EQ(s.stats.sections_at[levelIndex(Level::Strip)], 0);
  EXPECT_GT(s.stats.dyn_ms, 0.0);
  EXPECT_GT(s.stats.collide_ms, 0.0);
  EXPECT_GT(s.stats.measure_ms, 0.0);
  // hair–hair as a volume (the default): every strand node splatted, no pairs
  EXPECT_EQ(s.stats.hair_volumes, m.pool(Level::Strand).node_total);
  EXPECT_EQ(s.stats.hair_pairs_tested, 0);
  EXPECT_LE(s.stats.hair_pushes_capped, s.stats.hair_pushes);
  EXPECT_LE(s.stats.max_penetration_mm, 0.5f);
  // before the restore (measured 9.3e-4 on both kernels), and the restore's moves
  EXPECT_LT(s.stats.max_length_error, 2e-3f);
  EXPECT_GT(s.stats.max_length_correction_mm, 0.0f);
}

TEST(Step, SteppingWithAndWithoutAScratchAgree) {
  const Model m = style::buildModel(smallScene());
  const Controls c = Controls::fromScene(m.scene);
  State a = sim::makeState(m, c, sim::LodMode::Strands), b = a;
  sim::Stepper st;
  for (int f = 0; f < 5; ++f) {
    sim::step(m, a, c, 1.0 / 30, st);
    sim::step(m, b, c, 1.0 / 30);
  }
  EXPECT_EQ(a.level(Level::Strand).px, b.level(Level::Strand).px);
}

// A Stepper keeps what it built for a model (the head's and body's hierarchies, the
// clearances found last frame, the level-of-detail measures). Given another model, even one
// assigned over the first (the same address), it steps that one as a new Stepper does.
TEST(Step, AStepperGivenAnotherModelStepsItAsANewOneDoes) {
  SceneDesc first = smallScene(), second = smallScene();
  second.hair.strands = 240;
  second.body.mesh = "shoulders";
  second.hair.style.length = 0.45f;
  Model m = style::buildModel(first);
  const Controls c = Controls::fromScene(m.scene);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper reused;
  for (int f = 0; f < 3; ++f) sim::step(m, s, c, 1.0 / 30, reused);
  m = style::buildModel(second);
  const Controls c2 = Controls::fromScene(m.scene);
  State a = sim::makeState(m, c2, sim::LodMode::Strands), b = a;
  sim::Stepper fresh;
  for (int f = 0; f < 8; ++f) {
    sim::step(m, a, c2, 1.0 / 30, reused);
    sim::step(m, b, c2, 1.0 / 30, fresh);
  }
  EXPECT_GT(b.stats.head_contacts, 0);
  for (int li = 0; li < kLevelCount; ++li) {
    EXPECT_EQ(a.nodes[li].px, b.nodes[li].px);
    EXPECT_EQ(a.nodes[li].vy, b.nodes[li].vy);
  }
}

}  // namespace
}  // namespace hairlod
