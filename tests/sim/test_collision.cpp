// Collisions inside step() (src/collide/collision.*, called by src/sim/step.cpp): hair stays
// out of the head and body at every level, hair–hair contacts push overlapping hair apart,
// and the result does not depend on the number of threads.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>

#include "collide/collision.h"
#include "sanitizer.h"
#include "sim/step.h"
#include "style/head.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

collide::RigidMotion headMotion(const State& s) {
  collide::RigidMotion m;
  m.R = s.head_rotation;
  m.T = s.head_translation;
  return m;
}

SceneDesc shakingScene(int strands, int strips) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // no level-of-detail switches
  sc.hair.strands = strands;
  sc.hair.strips = strips;
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 30;
  sc.motion.frequency = 1.0f;
  return sc;
}

// The default benchmark head (8045 strands), the head shaking 30° at 1 Hz, colliding with
// the head's mesh or its distance field: no node ends a step more than 0.5 mm inside.
void defaultSceneStaysOutOfTheHead(PhysicsDesc::CollisionSurface surface) {
  SceneDesc sc = shakingScene(8045, 173);
  sc.physics.collision_surface = surface;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, LodMode::Strands);
  sim::Stepper st;
  collide::CollisionWorld world;
  world.build(m);
  int contacts = 0;
  for (int f = 0; f < test::underSanitizer(45, 15); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    ASSERT_EQ(s.stats.resets, 0) << "frame " << f;
    ASSERT_LE(s.stats.max_penetration_mm, 0.5f) << "frame " << f;
    contacts = std::max(contacts, s.stats.head_contacts);
    if (f % 15 == 14) {
      // every node of every skeleton, independently of the response's bookkeeping
      EXPECT_LE(collide::maxPenetration(m, world, s, headMotion(s)), 0.5e-3f) << "frame " << f;
    }
  }
  EXPECT_GT(contacts, 1000) << "the hair should lie on the head";
  EXPECT_LT(s.stats.max_length_error, 1e-4f);
}

TEST(Collision, NoNodeEndsAStepInsideTheHeadOnTheDefaultSceneWithShaking) {
  defaultSceneStaysOutOfTheHead(PhysicsDesc::CollisionSurface::Mesh);
}

TEST(Collision, FieldKeepsTheDefaultSceneOutOfTheHeadWithShaking) {
  defaultSceneStaysOutOfTheHead(PhysicsDesc::CollisionSurface::Field);
}

TEST(Collision, EveryLevelStaysOutOfTheHead) {
  for (const auto surface :
       {PhysicsDesc::CollisionSurface::Mesh, PhysicsDesc::CollisionSurface::Field})
    for (const LodMode mode : {LodMode::Clusters, LodMode::Strips}) {
      SCOPED_TRACE(::testing::Message() << "surface " << static_cast<int>(surface) << " mode "
                                        << static_cast<int>(mode));
      SceneDesc sc = shakingScene(600, 24);
      sc.wind.speed = 4.0f;
      sc.physics.collision_surface = surface;
      const Model m = style::buildModel(sc);
      Controls c = Controls::fromScene(sc);
      c.lod_mode = mode;
      State s = sim::makeState(m, c, mode);
      sim::Stepper st;
      collide::CollisionWorld world;
      world.build(m);
      int contacts = 0;
      for (int f = 0; f < 40; ++f) {
        sim::step(m, s, c, 1.0 / 30, st);
        ASSERT_LE(s.stats.max_penetration_mm, 0.5f) << "frame " << f;
        contacts = std::max(contacts, s.stats.head_contacts);
      }
      EXPECT_LE(collide::maxPenetration(m, world, s, headMotion(s)), 0.5e-3f);
      EXPECT_GT(contacts, 0);
    }
}

TEST(Collision, ResultsDoNotDependOnThreads) {
  for (const auto surface :
       {PhysicsDesc::CollisionSurface::Mesh, PhysicsDesc::CollisionSurface::Field}) {
    SceneDesc sc = shakingScene(900, 30);
    sc.wind.speed = 3.0f;
    sc.physics.collision_surface = surface;
    const Model m = style::buildModel(sc);
    const Controls c = Controls::fromScene(sc);
    auto run = [&](int threads) {
      tbb::global_control g(tbb::global_control::max_allowed_parallelism, threads);
      State s = sim::makeState(m, c, LodMode::Strands);
      sim::Stepper st;
      for (int f = 0; f < test::underSanitizer(20, 5); ++f) sim::step(m, s, c, 1.0 / 30, st);
      return s;
    };
    const State one = run(1), two = run(2);
    const int k = static_cast<int>(surface);
    EXPECT_EQ(one.level(Level::Strand).px, two.level(Level::Strand).px) << k;
    EXPECT_EQ(one.level(Level::Strand).vy, two.level(Level::Strand).vy) << k;
    EXPECT_EQ(one.stats.hair_contacts, two.stats.hair_contacts) << k;
    EXPECT_EQ(one.stats.head_contacts, two.stats.head_contacts) << k;
    EXPECT_GT(one.stats.head_contacts, 0) << k;
    EXPECT_EQ(one.stats.hair_pairs_tested, two.stats.hair_pairs_tested) << k;
  }
}

TEST(Collision, ClearanceFieldsChangeTheCostNotTheResult) {
  // the exact collision with and without the coarse fields that bound clearances
  // (CollisionWorld::buildClearanceFields): the same state bit for bit, fewer mesh queries
  SceneDesc sc = shakingScene(900, 30);
  sc.wind.speed = 3.0f;
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  c.head_collision = c.hair_collision = false;  // step() runs the dynamics; collide() below
  int contacts = 0;
  auto run = [&](bool fields, int& queries) {
    State s = sim::makeState(m, c, LodMode::Strands);
    sim::Stepper st;
    collide::CollisionWorld world;
    world.build(m);
    if (fields) world.buildClearanceFields();
    EXPECT_EQ(world.headField().empty(), !fields);
    collide::CollisionScratch scratch;
    queries = 0;
    for (int f = 0; f < test::underSanitizer(20, 6); ++f) {
      sim::step(m, s, c, 1.0 / 30, st);
      const sim::HeadKinematics k = sim::headKinematics(c.motion, s.time);
      const collide::RigidMotion motion{k.R.cast<float>(), k.T.cast<float>(), k.dR.cast<float>(),
                                        k.dT.cast<float>()};
      const collide::CollisionStats cs = collide::collide(
          m, world, s, motion, sim::collisionParams(m, Controls::fromScene(sc)), scratch);
      queries += cs.head_queries;
      contacts += cs.head_contacts;
    }
    return s;
  };
  int with = 0, without = 0;
  const State a = run(true, with), b = run(false, without);
  EXPECT_EQ(a.level(Level::Strand).px, b.level(Level::Strand).px);
  EXPECT_EQ(a.level(Level::Strand).vy, b.level(Level::Strand).vy);
  std::printf("mesh queries over the frames: %d with the fields, %d without\n", with, without);
  EXPECT_LT(with, without);
  EXPECT_GT(contacts, 1000) << "the hair should touch the head";
}

TEST(Collision, AScratchGivenAnotherWorldForgetsItsClearances) {
  // the clearances a scratch keeps (with which segments skip their queries) were found
  // against one world's meshes: given a world built for another model (here the same hair
  // with a head 4 % larger, which the hair that was clear now enters), it collides as a new
  // scratch does
  const Model small = style::buildModel(shakingScene(300, 20));
  Model large = small;
  large.id = newModelId();  // changed below: another model
  Vec3 lo, hi;
  ASSERT_TRUE(large.head.mesh.bounds(lo, hi));
  const Vec3 centre = 0.5f * (lo + hi);
  for (Vec3& p : large.head.mesh.positions) p = centre + 1.04f * (p - centre);
  Controls c = Controls::fromScene(small.scene);
  c.head_collision = c.hair_collision = false;  // step() runs the dynamics; collide() below
  const collide::CollisionParams params =
      sim::collisionParams(small, Controls::fromScene(small.scene));
  collide::CollisionWorld small_world, large_world;
  small_world.build(small);
  large_world.build(large);
  State s = sim::makeState(small, c, LodMode::Strands);
  sim::Stepper st;
  collide::CollisionScratch kept;
  for (int f = 0; f < 5; ++f) {
    sim::step(small, s, c, 1.0 / 30, st);
    collide::collide(small, small_world, s, headMotion(s), params, kept);
  }
  sim::step(small, s, c, 1.0 / 30, st);
  State a = s, b = s;
  collide::CollisionScratch fresh;
  const collide::CollisionStats ka =
      collide::collide(large, large_world, a, headMotion(a), params, kept);
  const collide::CollisionStats kb =
      collide::collide(large, large_world, b, headMotion(b), params, fresh);
  EXPECT_GT(kb.head_contacts, 0);
  EXPECT_EQ(ka.head_queries, kb.head_queries);
  EXPECT_EQ(a.level(Level::Strand).px, b.level(Level::Strand).px);
  EXPECT_EQ(a.level(Level::Strand).vy, b.level(Level::Strand).vy);
}

// The total overlap of hair volumes beyond what they overlapped at rest.
float excessOverlap(const Model& m, const State& s, collide::StrandVolumes as) {
  collide::HairSegments segs;
  segs.gather(m, s, as);
  std::vector<collide::HairContact> contacts;
  collide::GridStats gs;
  collide::HairGrid grid;
  grid.findContacts(segs, 0.0f, contacts, gs);
  float sum = 0.0f;
  for (const collide::HairContact& c : contacts) sum += -c.distance;
  return sum;
}

TEST(Collision, HairHairResponseReducesOverlap) {
  // clusters, strands as groups and strands one by one: a collision pass (head off)
  // leaves less overlap than it found
  for (const auto& [mode, as] : {std::pair{LodMode::Clusters, collide::StrandVolumes::Groups},
                                 std::pair{LodMode::Strands, collide::StrandVolumes::Groups},
                                 std::pair{LodMode::Strands, collide::StrandVolumes::Each}}) {
    SceneDesc sc = shakingScene(400, 16);
    sc.wind.speed = 5.0f;
    const Model m = style::buildModel(sc);
    Controls c = Controls::fromScene(sc);
    c.lod_mode = mode;
    c.hair_collision = false;  // let the hair cross freely first
    State s = sim::makeState(m, c, mode);
    sim::Stepper st;
    for (int f = 0; f < 30; ++f) sim::step(m, s, c, 1.0 / 30, st);
    const float before = excessOverlap(m, s, as);
    collide::CollisionParams p;
    p.head = false;
    p.strands_as = as;
    collide::CollisionWorld world;
    world.build(m);
    collide::CollisionScratch scratch;
    const collide::CollisionStats cs = collide::collide(m, world, s, headMotion(s), p, scratch);
    EXPECT_GT(cs.hair_contacts, 0);
    EXPECT_GT(cs.hair_pairs_tested, cs.hair_contacts);
    const float after = excessOverlap(m, s, as);
    EXPECT_LT(after, before) << "mode " << static_cast<int>(mode);
  }
}

TEST(Collision, HairLandsOnTheShouldersNotInThem) {
  // by the meshes' hierarchies and by their distance fields. Hair caught in the crease where
  // the neck enters the body, where a push out of one goes into the other, leaves it along
  // the way out of the crease (turnOutOfSurfaces): no frame leaves a node inside either
  for (const auto surface :
       {PhysicsDesc::CollisionSurface::Mesh, PhysicsDesc::CollisionSurface::Field}) {
    SceneDesc sc = shakingScene(500, 20);
    sc.hair.style.length = 0.5f;  // long enough to reach the shoulders
    sc.physics.collision_surface = surface;
    Model m = style::buildModel(sc);
    m.head.body = style::proceduralShoulders();
    const Controls c = Controls::fromScene(sc);
    State s = sim::makeState(m, c, LodMode::Strands);
    sim::Stepper st;
    const char* name = surface == PhysicsDesc::CollisionSurface::Mesh ? "mesh" : "field";
    float worst = 0.0f;
    for (int f = 0; f < 45; ++f) {
      sim::step(m, s, c, 1.0 / 30, st);
      ASSERT_EQ(s.stats.resets, 0) << name << " frame " << f;
      EXPECT_LE(s.stats.max_penetration_mm, 0.5f) << name << " frame " << f;
      worst = std::max(worst, s.stats.max_penetration_mm);
    }
    std::printf("shoulders (%s): worst %.3f mm inside over 45 frames\n", name, worst);
    collide::CollisionWorld world;
    world.build(m);
    // some hair rests on the body (nodes within a few millimetres of it), none inside it or
    // the head (checked again by the hierarchies, apart from the step's own measurement)
    int near_body = 0;
    float in_body = 0.0f;
    const NodeState& ns = s.level(Level::Strand);
    for (int i = 0; i < m.pool(Level::Strand).node_total; ++i) {
      collide::MeshContact hit;
      if (world.body().closestToPoint(ns.position(i) - s.head_translation, 0.004f, hit)) {
        ++near_body;
        if (hit.inside) in_body = std::max(in_body, hit.distance);
      }
    }
    EXPECT_GT(near_body, 20) << name;
    EXPECT_LE(in_body, 0.5e-3f) << name;
    EXPECT_LE(collide::maxPenetration(m, world, s, headMotion(s)), 0.5e-3f) << name;
  }
}

TEST(Collision, HeadOffLetsHairIn) {
  // the switch works: without head collision hair falls into the head
  SceneDesc sc = shakingScene(300, 20);
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  c.head_collision = false;
  State s = sim::makeState(m, c, LodMode::Strands);
  sim::Stepper st;
  for (int f = 0; f < 30; ++f) sim::step(m, s, c, 1.0 / 30, st);
  collide::CollisionWorld world;
  world.build(m);
  EXPECT_GT(collide::maxPenetration(m, world, s, headMotion(s)), 1e-3f);
  EXPECT_EQ(s.stats.head_contacts, 0);
}

}  // namespace
}  // namespace hairlod
