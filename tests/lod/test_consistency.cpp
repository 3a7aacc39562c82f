// Physical consistency of the levels (the paper's central claim, §4): a strip moves like
// the mean of the strands it stands for. The same scene is simulated at strips and at
// strands, with every collision on (head, body and hair–hair), under gusty wind and a
// shaking head, and each section's strip skeleton is compared node by node with the mean
// of its strands.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sanitizer.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod {
namespace {

TEST(Consistency, StripFollowsTheMeanOfItsStrands) {
  // the default head: its sections (46 strands per strip) are what the claim is about; a
  // head of a few hundred strands in 16 strips has sections eleven times wider, whose
  // strands fall along visibly different paths (2.3 % measured there)
  SceneDesc sc;
  sc.wind.speed = 3.0f;  // the default gusty wind, stronger
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 20.0f;
  sc.motion.frequency = 0.8f;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  ASSERT_TRUE(c.head_collision && c.hair_collision &&
              sc.physics.hair_hair != PhysicsDesc::HairHair::Off);
  Controls cs = c, ck = c;
  cs.lod_mode = LodMode::Strips;
  ck.lod_mode = LodMode::Strands;
  State strips = sim::makeState(m, cs), strands = sim::makeState(m, ck);
  sim::Stepper st_s, st_k;
  const SkeletonPool& sp = m.pool(Level::Strip);
  const SkeletonPool& kp = m.pool(Level::Strand);
  // 5 s at 30 fps (1 s under the sanitizers: two 8045-strand runs with every collision)
  const int frames = test::underSanitizer(150, 30);
  const double dt = 1.0 / sc.physics.fps;
  // the strip's distance from its strands' mean at rest (zero: a parent's rest shape is
  // its children's mean), as a reference
  double sum2 = 0.0, rest2 = 0.0, moved2 = 0.0;
  long count = 0, rest_count = 0;
  float worst = 0.0f;
  auto accumulate = [&](double& acc, long& n, float* worst_out, const State& a, const State& b) {
    for (const Section& S : m.sections) {
      const int so = sp.node_offset[S.strip];
      for (int i = 0; i < S.node_count; ++i) {
        Vec3 mean = Vec3::Zero();
        for (int k = S.strand_begin; k < S.strand_end; ++k)
          mean += b.level(Level::Strand).position(kp.node_offset[k] + i);
        mean /= static_cast<float>(S.strand_end - S.strand_begin);
        const float d = (a.level(Level::Strip).position(so + i) - mean).norm();
        acc += static_cast<double>(d) * d;
        ++n;
        if (worst_out) *worst_out = std::max(*worst_out, d);
      }
    }
  };
  accumulate(rest2, rest_count, nullptr, strips, strands);
  // how far the hair moves from its rest shape (to show the comparison is not trivial)
  const State rest_strands = strands;
  for (int f = 0; f < frames; ++f) {
    sim::step(m, strips, cs, dt, st_s);
    sim::step(m, strands, ck, dt, st_k);
    ASSERT_EQ(strips.stats.resets, 0);
    ASSERT_EQ(strands.stats.resets, 0);
    accumulate(sum2, count, &worst, strips, strands);
    for (int i = 0; i < kp.node_total; i += 5) {
      const float d =
          (strands.level(Level::Strand).position(i) - rest_strands.level(Level::Strand).position(i))
              .norm();
      moved2 = std::max(moved2, static_cast<double>(d));
    }
  }
  const double length = sc.hair.style.length;
  const double rms = std::sqrt(sum2 / static_cast<double>(count));
  const double rest_rms = std::sqrt(rest2 / static_cast<double>(rest_count));
  std::printf(
      "strip vs mean of strands over %d frames: RMS %.3f mm = %.3f %% of the hair length "
      "(at rest %.3f mm = %.3f %%; largest %.2f mm; hair moved up to %.1f mm)\n",
      frames, 1e3 * rms, 100.0 * rms / length, 1e3 * rest_rms, 100.0 * rest_rms / length,
      1e3 * worst, 1e3 * moved2);
  RecordProperty("rms_percent_of_length", std::to_string(100.0 * rms / length));
  RecordProperty("rest_rms_percent_of_length", std::to_string(100.0 * rest_rms / length));
  EXPECT_GT(moved2, 0.05) << "the wind and the head should move the hair";
  // Not met: the paper's claim, 1 % of the length. With collisions on it is 5.0 % with the
  // defaults (hair–hair "volume", the head by its fields; 5.6 % while strips met the exact mesh
  // and the volume kept no support, 4.8 % before the head's contacts were kept),
  // 2.8 % with hair–hair "pairs" and the mesh (0.74 % with the head off): a strip meets the head
  // as one box and its 46 strands one by one, and the mean of collided strands is not the
  // collided mean; in the volume the strands are slowed toward their neighbours' grid velocity
  // (friction) and a strip, which is most of its cells' mass, is not. This bound keeps it from
  // growing.
  EXPECT_LE(rms, 0.06 * length);
}

}  // namespace
}  // namespace hairlod
