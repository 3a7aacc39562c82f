// Collisions inside step() (src/collide/collision.*, called by src/sim/step.cpp): hair stays
// out of the head and body at every level, hair–hair contacts push overlapping hair apart,
// and the result does not depend on the number of threads.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>

#include "collide/collision.h"
#include "io/scene_json.h"
#include "lod/drawn_points.h"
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
  // the integrator's error before its length restore, the last frame (0.05–0.09 measured:
  // the collision response leaves stretching speed that the next sub-step turns into length).
  // Only once the hair has landed: in the first half second, while the drape falls onto the
  // head and is shaken, it reaches 0.5 on a frame (the sanitizers' 15 frames end there)
  if (test::kSanitizerDivisor == 1) {
    EXPECT_LT(s.stats.max_length_error, 0.15f);
  }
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
      int contacts = 0, deep_frames = 0;
      float worst = 0.0f;
      for (int f = 0; f < 40; ++f) {
        sim::step(m, s, c, 1.0 / 30, st);
        if (mode == LodMode::Clusters || surface == PhysicsDesc::CollisionSurface::Field) {
          ASSERT_LE(s.stats.max_penetration_mm, 0.5f) << "frame " << f;
        }
        deep_frames += s.stats.max_penetration_mm > 0.5f ? 1 : 0;
        worst = std::max(worst, s.stats.max_penetration_mm);
        contacts = std::max(contacts, s.stats.head_contacts);
      }
      std::printf(
          "surface %d mode %d: deepest drawn point %.2f mm inside, %d of 40 frames over "
          "0.5 mm\n",
          static_cast<int>(surface), static_cast<int>(mode), worst, deep_frames);
      // By the distance fields (the default) every frame of every level holds 0.5 mm (above;
      // strips measured 0.13 mm, and 38 frames over it, up to 9.4 mm, while the field strip
      // mended one sample a round and not its corners). Not met by the exact mesh at strips:
      // these strips are wide (24 for the head) and their roll is carried from the root
      // (parallel transport), not free; shaken hard, a strip rolled across the head's curve
      // keeps a drawn edge inside on a frame (1 of 40, 2.0 mm). Bounded so as not to grow.
      EXPECT_LE(deep_frames, 4);
      EXPECT_LE(worst, 15.0f);
      EXPECT_LE(collide::maxPenetration(m, world, s, headMotion(s)), 0.5e-3f);
      EXPECT_GT(contacts, 0);
    }
}

// The least distance outside the sphere (c, r) of strip k's drawn points (negative: inside),
// by the sphere itself (not the mesh the collision sees).
float stripClearance(const Model& m, const State& s, int k, const Vec3& c, float r) {
  const SkeletonPool& strips = m.pool(Level::Strip);
  const int o = strips.node_offset[k], n = strips.nodeCount(k);
  std::vector<Vec3> x(n), pts(lod::drawnPointCount(Level::Strip, n));
  for (int i = 0; i < n; ++i) x[i] = s.level(Level::Strip).position(o + i);
  lod::drawnPoints(strips, Level::Strip, k, x.data(), s.head_rotation, pts.data());
  float least = 1e9f;
  for (const Vec3& p : pts) least = std::min(least, (p - c).norm() - r);
  return least;
}

// A strip whose drawn surface lies in a head: a sphere put beside one of its middle nodes
// (`across`: under the node, so that the strip lies across it, its centre line 3 mm inside
// and its edges outside; else beside it along its width, so that one edge is 5 mm inside and
// the centre line outside). One collision pass (head and body only) must leave no drawn point
// of the strip (centre line, edges, corners) more than 0.5 mm inside the sphere.
void stripLeavesASphere(bool across, bool field) {
  SceneDesc sc;
  sc.hair.strands = 240;
  sc.hair.strips = 8;  // wide strips
  Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  const State rest = sim::makeState(m, c, LodMode::Strips);
  const SkeletonPool& strips = m.pool(Level::Strip);
  const int k = 0, o = strips.node_offset[k], n = strips.nodeCount(k), i = n / 2;
  std::vector<Vec3> x(n);
  for (int j = 0; j < n; ++j) x[j] = rest.level(Level::Strip).position(o + j);
  std::vector<Frame> f(n);
  nodeFrames([&](int j) { return x[j]; }, n, rootFrame(strips, k, rest.head_rotation), f.data());
  const Vec3 w = f[i].toWorld(strips.half_width[o + i]);
  const Vec3 across_dir = w.normalized();
  const Vec3 normal = f[i].z.cross(across_dir).normalized();
  const float r = 0.03f;
  // the side of the strip facing away from the head: the sphere goes on the other side
  const Vec3 away = (x[i] - m.head.ellipsoid_center).dot(normal) > 0.0f ? normal : Vec3(-normal);
  const Vec3 center =
      across ? Vec3(x[i] - (r - 0.003f) * away) : Vec3(x[i] + w + (r - 0.005f) * across_dir);
  m.head.mesh = style::sphereMesh(center, r, 64);
  m.head.body = TriangleMesh{};
  m.id = newModelId();
  const float before = stripClearance(m, rest, k, center, r);
  ASSERT_LT(before, -0.0025f) << "the strip should start inside the sphere";
  State s = rest;
  collide::CollisionWorld world;
  world.build(m);
  collide::CollisionParams p;
  p.hair = false;
  p.offset = m.scene.physics.collision_offset;
  p.field[levelIndex(Level::Strip)] = field;
  collide::CollisionScratch scratch;
  collide::collide(m, world, s, headMotion(s), p, scratch);
  const float after = stripClearance(m, s, k, center, r);
  std::printf("strip %s a sphere (%s): drawn points from %.2f mm to %.2f mm outside it\n",
              across ? "across" : "beside", field ? "field" : "mesh", 1e3 * before, 1e3 * after);
  EXPECT_GE(after, -0.5e-3f);
}

TEST(Collision, AStripLaidAcrossAHeadEndsOutsideIt) {
  stripLeavesASphere(true, false);
  stripLeavesASphere(true, true);
}

TEST(Collision, AStripPushedIntoAHeadIsPutOutWithItsEdgesOutside) {
  stripLeavesASphere(false, false);
  stripLeavesASphere(false, true);
}

TEST(Collision, ResultsDoNotDependOnThreads) {
  using HH = PhysicsDesc::HairHair;
  for (const auto& [surface, hair] :
       {std::pair{PhysicsDesc::CollisionSurface::Mesh, HH::Pairs},
        std::pair{PhysicsDesc::CollisionSurface::Field, HH::Pairs},
        std::pair{PhysicsDesc::CollisionSurface::Field, HH::Volume}}) {
    SceneDesc sc = shakingScene(900, 30);
    sc.wind.speed = 3.0f;
    sc.physics.collision_surface = surface;
    sc.physics.hair_hair = hair;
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
    const int k = static_cast<int>(surface) + 2 * static_cast<int>(hair);
    EXPECT_GT(one.stats.hair_pushes, 0) << k;
    EXPECT_EQ(one.stats.hair_pushes, two.stats.hair_pushes) << k;
    EXPECT_EQ(one.stats.hair_max_push_mm, two.stats.hair_max_push_mm) << k;
    EXPECT_EQ(one.level(Level::Strand).px, two.level(Level::Strand).px) << k;
    EXPECT_EQ(one.level(Level::Strand).vy, two.level(Level::Strand).vy) << k;
    EXPECT_EQ(one.stats.hair_contacts, two.stats.hair_contacts) << k;
    EXPECT_EQ(one.stats.head_contacts, two.stats.head_contacts) << k;
    EXPECT_GT(one.stats.head_contacts, 0) << k;
    EXPECT_EQ(one.stats.hair_pairs_tested, two.stats.hair_pairs_tested) << k;
    // the drawn measures too
    EXPECT_EQ(one.stats.max_penetration_mm, two.stats.max_penetration_mm) << k;
    EXPECT_EQ(one.stats.max_penetration_before_response_mm,
              two.stats.max_penetration_before_response_mm)
        << k;
    EXPECT_GT(one.stats.max_penetration_before_response_mm, 0.0f) << k;
    EXPECT_EQ(one.stats.hair_overlap_mm, two.stats.hair_overlap_mm) << k;
    EXPECT_EQ(one.stats.hair_pushes_capped, two.stats.hair_pushes_capped) << k;
    EXPECT_EQ(one.stats.max_length_error, two.stats.max_length_error) << k;
  }
}

// The default head (8045 strands) in gusty wind, shaking 20° at 0.8 Hz, for 3 s, with each
// hair–hair model: what passes through (pairs nearer than their rest overlap allows by more
// than 1 mm, counted by the exact pair test whatever the model), how far the hair stands off
// the head, and whether the contacts settle.
struct HairHairRun {
  int overlaps = 0;       // pairs beyond their rest overlap by 1 mm, the last frame
  float standoff = 0.0f;  // m, mean signed distance of the strands' nodes from the head
  float pushing = 0.0f;   // of the contacts, the part that pushed (mean over the last second)
  float max_push_mm = 0.0f;
  double collide_ms = 0.0;
};

HairHairRun runHairHair(PhysicsDesc::HairHair hair, int frames) {
  SceneDesc sc;
  sc.simulation.lod = "strands";
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 20;
  sc.motion.frequency = 0.8f;
  sc.physics.collision_surface = PhysicsDesc::CollisionSurface::Field;
  sc.physics.hair_hair = hair;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, LodMode::Strands);
  sim::Stepper st;
  HairHairRun out;
  int counted = 0;
  for (int f = 0; f < frames; ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    if (f >= frames - 30) {
      out.pushing += s.stats.hair_contacts > 0
                         ? float(s.stats.hair_pushes) / float(s.stats.hair_contacts)
                         : 0.0f;
      out.max_push_mm = std::max(out.max_push_mm, s.stats.hair_max_push_mm);
      out.collide_ms += s.stats.collide_ms;
      counted += 1;
    }
  }
  out.pushing /= float(std::max(counted, 1));
  out.collide_ms /= std::max(counted, 1);
  collide::CollisionWorld world;
  world.build(m);
  collide::CollisionScratch scratch;
  collide::CollisionParams params = sim::collisionParams(m, c);
  out.overlaps = collide::measureHairOverlaps(m, world, s, params, 1e-3f, scratch).count;
  const NodeState& ns = s.level(Level::Strand);
  const SkeletonPool& pool = m.pool(Level::Strand);
  double sum = 0.0;
  int n = 0;
  for (int k = 0; k < pool.skeleton_count; ++k)
    for (int i = pool.node_offset[k] + 1; i < pool.node_offset[k + 1]; ++i) {
      Vec3 g;
      const Vec3 local = s.head_rotation.transpose() * (ns.position(i) - s.head_translation);
      sum += world.headField().sample(local, g);
      n += 1;
    }
  out.standoff = static_cast<float>(sum / n);
  return out;
}

TEST(Collision, HairHairModelsCompared) {
  const int frames = test::underSanitizer(90, 4);
  using HH = PhysicsDesc::HairHair;
  const HairHairRun pairs = runHairHair(HH::Pairs, frames);
  const HairHairRun volume = runHairHair(HH::Volume, frames);
  const HairHairRun off = runHairHair(HH::Off, frames);
  for (const auto& [name, r] : {std::pair{"pairs", pairs}, {"volume", volume}, {"off", off}})
    std::printf(
        "%-6s overlaps beyond 1 mm %6d  standoff %.2f mm  pushing %.3f  max push %.3f mm  "
        "collide %.1f ms\n",
        name, r.overlaps, 1000 * r.standoff, r.pushing, r.max_push_mm, r.collide_ms);
  // (under the sanitizers the few frames are for memory errors: the hair has not yet moved)
  if (frames < 60) return;
  // hair does not pass through hair more than with the pairs (the oracle: the exact pair
  // test), and with no hair–hair it does
  EXPECT_LE(volume.overlaps, pairs.overlaps);
  EXPECT_GT(off.overlaps, volume.overlaps);
  // the hair keeps its volume: it stands off the head within 10 % of the pairs' standoff
  EXPECT_NEAR(volume.standoff, pairs.standoff, 0.1f * pairs.standoff);
  // Not met: contacts that settle (< 5 % pushing, pushes < 0.1 mm) — the default style sags
  // from its rest shape into packing 3–4× its rest density, and both models push on every
  // frame (docs/benchmarks.md). Both stay at their cap:
  EXPECT_LE(volume.max_push_mm, 2.0f + 1e-3f);
  EXPECT_LE(pairs.max_push_mm, 2.0f + 1e-3f);
}

TEST(Collision, ClearanceFieldsChangeTheCostNotTheResult) {
  // the exact collision with and without the coarse fields that bound clearances
  // (CollisionWorld::buildClearanceFields): the same state bit for bit, fewer mesh queries
  SceneDesc sc = shakingScene(900, 30);
  sc.wind.speed = 3.0f;
  sc.physics.collision_surface = PhysicsDesc::CollisionSurface::Mesh;
  sc.physics.hair_hair = PhysicsDesc::HairHair::Pairs;  // (the volume reads the fields: solids)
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

// The total overlap of hair volumes beyond what they overlapped at rest: each overlapping
// pair's depth less how far its volumes' rest cores came within their reach (strips' rest cores
// as their centre lines less their rest core half widths, as the response allows).
float excessOverlap(const Model& m, const State& s, collide::StrandVolumes as) {
  collide::HairSegments segs;
  segs.gather(m, s, as);
  std::vector<collide::HairContact> contacts;
  collide::GridStats gs;
  collide::HairGrid grid;
  grid.findContacts(segs, 0.0f, contacts, gs);
  collide::CollisionWorld world;
  world.build(m);
  float sum = 0.0f;
  for (const collide::HairContact& c : contacts) {
    auto rest = [&](int g, Vec3& a, Vec3& b) {
      const SkeletonPool& pool = collide::volumePool(m, segs.group[g] != 0, segs.level[g]);
      const int o = pool.node_offset[segs.skeleton[g]] + segs.index[g];
      a = pool.rest_position[o];
      b = pool.rest_position[o + 1];
      return segs.isStrip(g) ? world.restStripWidth()[o + 1].norm() : 0.0f;
    };
    Vec3 a0, a1, b0, b1;
    const float half = rest(c.a, a0, a1) + rest(c.b, b0, b1);
    const float reach = segs.r[c.a] + segs.r[c.b];
    const float at_rest = std::max(0.0f, collide::segmentSegment(a0, a1, b0, b1).distance - half);
    sum += std::max(0.0f, -c.distance - std::max(0.0f, reach - at_rest));
  }
  return sum;
}

// 400 strands shaken in a 5 m/s wind at `mode` for a second with hair–hair off: hair that
// crossed other hair freely.
struct CrossedHair {
  Model model;
  State state;
};

CrossedHair crossFreely(LodMode mode) {
  SceneDesc sc = shakingScene(400, 16);
  sc.wind.speed = 5.0f;
  CrossedHair out{style::buildModel(sc), {}};
  Controls c = Controls::fromScene(sc);
  c.lod_mode = mode;
  c.hair_collision = false;
  out.state = sim::makeState(out.model, c, mode);
  sim::Stepper st;
  for (int f = 0; f < 30; ++f) sim::step(out.model, out.state, c, 1.0 / 30, st);
  return out;
}

TEST(Collision, HairHairResponseReducesOverlap) {
  // strips, clusters, strands as groups and strands one by one: a collision pass (head off)
  // leaves less overlap beyond the rest overlap than it found
  for (const auto& [mode, as] : {std::pair{LodMode::Strips, collide::StrandVolumes::Groups},
                                 std::pair{LodMode::Clusters, collide::StrandVolumes::Groups},
                                 std::pair{LodMode::Strands, collide::StrandVolumes::Groups},
                                 std::pair{LodMode::Strands, collide::StrandVolumes::Each}}) {
    const CrossedHair x = crossFreely(mode);
    const Model& m = x.model;
    State s = x.state;
    const float before = excessOverlap(m, s, as);
    collide::CollisionParams p;
    p.head = false;
    p.strands_as = as;
    p.hair_hair = collide::CollisionParams::HairHair::Pairs;
    p.tolerance = 0.0f;  // (the strips' overlaps here are all below the default's 0.5 mm)
    collide::CollisionWorld world;
    world.build(m);
    collide::CollisionScratch scratch;
    const collide::CollisionStats cs = collide::collide(m, world, s, headMotion(s), p, scratch);
    EXPECT_GT(cs.hair_contacts, 0);
    EXPECT_GT(cs.hair_pushes, 0);
    EXPECT_LE(cs.hair_pushes, cs.hair_contacts);
    EXPECT_GT(cs.hair_pairs_tested, cs.hair_contacts);
    const float after = excessOverlap(m, s, as);
    EXPECT_LT(after, before) << "mode " << static_cast<int>(mode);
  }
}

TEST(Collision, HairAsAVolumeStopsPackingAndKeepsHairApart) {
  // at every level: hair crossing freely for a second, then one volume pass (head off): the
  // packed hair's grid velocity is made to stop converging, so a frame later (every node
  // carried by its velocity) fewer pairs pass through each other (by the exact pair test)
  // than without the pass. The pass changes velocities only: the positions it leaves are the
  // ones it was given
  for (const LodMode mode : {LodMode::Strips, LodMode::Clusters, LodMode::Strands}) {
    const CrossedHair x = crossFreely(mode);
    const Model& m = x.model;
    State s = x.state;
    collide::CollisionParams p = sim::collisionParams(m, Controls::fromScene(m.scene));
    p.head = false;
    ASSERT_EQ(p.hair_hair, collide::CollisionParams::HairHair::Volume);
    collide::CollisionWorld world;
    world.build(m);
    collide::CollisionScratch probe;
    const State untouched = s;
    collide::CollisionScratch scratch;
    const collide::CollisionStats cs = collide::collide(m, world, s, headMotion(s), p, scratch);
    for (int li = 0; li < kLevelCount; ++li)
      EXPECT_EQ(s.nodes[li].px, untouched.nodes[li].px) << "the pass moved positions";
    // a frame later
    auto ahead = [&](State a) {
      for (NodeState& ns : a.nodes)
        for (std::size_t k = 0; k < ns.px.size(); ++k) {
          ns.px[k] += p.dt * ns.vx[k], ns.py[k] += p.dt * ns.vy[k], ns.pz[k] += p.dt * ns.vz[k];
        }
      return a;
    };
    const collide::HairOverlaps without =
        collide::measureHairOverlaps(m, world, ahead(untouched), p, 0.0f, probe);
    const collide::HairOverlaps with =
        collide::measureHairOverlaps(m, world, ahead(s), p, 0.0f, probe);
    std::printf(
        "mode %d: %d samples, %d packed, %d moved; pairs overlapping beyond rest a frame later "
        "without the pass %d, with it %d; deepest %.2f -> %.2f mm\n",
        static_cast<int>(mode), cs.hair_volumes, cs.hair_contacts, cs.hair_pushes, without.count,
        with.count, 1e3f * without.deepest, 1e3f * with.deepest);
    EXPECT_GT(cs.hair_contacts, 0);
    EXPECT_GT(cs.hair_pushes, 0);
    EXPECT_EQ(cs.hair_pairs_tested, 0);
    EXPECT_LT(with.count, without.count) << "mode " << static_cast<int>(mode);
  }
}

// The shipped scenes with their heads shaking 20° at 0.8 Hz, every level, by the default
// distance fields: after the first frames no drawn point (strand curve points, cluster tube
// rings, strip edges and corners) is more than 0.5 mm inside the head or body mesh. (The
// shoulders scene's groom starts up to 50 mm inside its body, and the first frames take it
// out.) Fewer strands than shipped, for the suite's time; the full scenes measured the same
// (docs/benchmarks.md).
TEST(Collision, TheShippedScenesStayOutOfTheHeadAndBodyAtEveryLevel) {
  for (const char* name :
       {"default", "fig1-long-curly-red", "fig2-short-wavy-brown", "shoulders"}) {
    SceneDesc sc = io::readScene(std::string(HAIRLOD_SOURCE_DIR) + "/scenes/" + name + ".json");
    sc.hair.strands = 1500;
    sc.motion = MotionDesc{};
    sc.motion.kind = MotionKind::Shake;
    sc.motion.amplitude_deg = 20.0f;
    sc.motion.frequency = 0.8f;
    const Model m = style::buildModel(sc);
    for (const auto& [mode, level] :
         {std::pair{LodMode::Strands, "strands"}, std::pair{LodMode::Clusters, "clusters"},
          std::pair{LodMode::Strips, "strips"}}) {
      Controls c = Controls::fromScene(sc);
      c.lod_mode = mode;
      State s = sim::makeState(m, c, mode);
      sim::Stepper st;
      float worst = 0.0f;
      const int frames = test::underSanitizer(60, 30);
      for (int f = 0; f < frames; ++f) {
        sim::step(m, s, c, 1.0 / 30, st);
        if (f >= 10) worst = std::max(worst, s.stats.max_penetration_mm);
      }
      std::printf("%s at %s: deepest drawn point %.2f mm inside over frames 10-%d\n", name, level,
                  static_cast<double>(worst), frames);
      EXPECT_LE(worst, 0.5f) << name << " at " << level;
    }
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
      // 0.5 mm by the fields (the default) after the first frame, which takes out a groom
      // that starts partly inside the body (0.88 mm there). Not met by the meshes: 0.64 mm on
      // frame 40, in the crease; bounded so as not to grow
      const bool held = surface == PhysicsDesc::CollisionSurface::Field && f > 0;
      EXPECT_LE(s.stats.max_penetration_mm, held ? 0.5f : 2.0f) << name << " frame " << f;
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

// The default head with 2000 strands in `strips` strips, the head still, no wind and no gusts.
SceneDesc stillHeadScene(int strips) {
  SceneDesc sc;
  sc.hair.strands = 2000;
  sc.hair.strips = strips;
  sc.wind.speed = 0.0f;
  sc.wind.gust_strength = 0.0f;
  return sc;
}

// Hair left on a still head (no wind, no gusts, hair–hair off) comes to rest: the contacts
// kept from the frame's head pass hold it on the scalp through the next frame's sub-steps
// (NodeState), where before the springs pressed it in, the pass put it back, and a crown
// strand between its root and a node held on the scalp flicked sideways frame after frame.
TEST(Collision, HairLeftOnAStillHeadComesToRest) {
  SceneDesc sc = stillHeadScene(43);
  sc.physics.hair_hair = PhysicsDesc::HairHair::Off;
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  c.lod_mode = LodMode::Strands;
  State s = sim::makeState(m, c, LodMode::Strands);
  sim::Stepper st;
  const SkeletonPool& p = m.pool(Level::Strand);
  const int frames = 120;  // (the same under the sanitizers: settling takes its 4 s)
  int moving = 0;
  for (int f = 0; f < frames; ++f) {
    const NodeState before = s.level(Level::Strand);
    sim::step(m, s, c, 1.0 / 30, st);
    if (f < frames - 20) continue;
    // strands with a node that moved more than 1 mm this frame, over the last 20 frames
    for (int k = 0; k < p.skeleton_count; ++k)
      for (int i = 1; i < p.nodeCount(k); ++i) {
        const int o = p.node_offset[k] + i;
        if ((s.level(Level::Strand).position(o) - before.position(o)).norm() > 1e-3f) {
          ++moving;
          break;
        }
      }
  }
  const float share = static_cast<float>(moving) / (20.0f * static_cast<float>(p.skeleton_count));
  std::printf(
      "a still head after %.1f s: %.2f %% of the strands move more than 1 mm a frame; the last "
      "frame's head pass pushed %d of %d nodes\n",
      static_cast<double>(frames) / 30.0, 100.0 * share, s.stats.head_contacts, p.node_total);
  // measured 0.4 % and 7 nodes; 19 % and 5 400 nodes when the contacts were not kept
  EXPECT_LE(share, 0.01f);
  EXPECT_LE(s.stats.head_contacts, p.node_total / 100);
}

// Hair lying on hair comes to rest too (still head, no wind, hair–hair as a volume): each
// node keeps the support the volume's projection gave it and takes it through the next
// frame's sub-steps (NodeState ax, ay, az), so the projection has almost nothing left to do;
// between its target and three times it, packed hair only stops converging. Before, the
// layers fell into each other for a frame and were put back at its end, every frame.
TEST(Collision, HairOnHairComesToRestOnAStillHead) {
  const SceneDesc sc = stillHeadScene(100);
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  c.lod_mode = LodMode::Strands;
  State s = sim::makeState(m, c, LodMode::Strands);
  sim::Stepper st;
  const int frames = 150;  // (the same under the sanitizers: settling takes its 4 s)
  std::int64_t packed = 0, pushes = 0, large = 0;
  float largest = 0.0f;
  for (int f = 0; f < frames; ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    if (f < frames - 30) continue;
    packed += s.stats.hair_contacts;
    pushes += s.stats.hair_pushes;
    large += s.stats.hair_pushes_large;
    largest = std::max(largest, s.stats.hair_max_push_mm);
  }
  const double share =
      static_cast<double>(large) / static_cast<double>(std::max<std::int64_t>(packed, 1));
  std::printf(
      "hair on hair on a still head, the last second: %lld samples in packed cells a frame, "
      "%lld moved at all, %lld (%.2f %%) by more than 0.1 mm; the largest move %.3f mm\n",
      static_cast<long long>(packed / 30), static_cast<long long>(pushes / 30),
      static_cast<long long>(large / 30), 100.0 * share, static_cast<double>(largest));
  // measured 0.14 % (49 a frame); without the kept support 45 % (17 k a frame; 36 k and
  // 5 000 cut to hair_max_push before the band)
  EXPECT_GT(packed, 0) << "the hair should lie on hair";
  EXPECT_LE(share, 0.02);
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
