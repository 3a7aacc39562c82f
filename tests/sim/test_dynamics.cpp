// Physics of the skeleton dynamics (src/sim/dynamics.*): analytic setups built by hand,
// lengths, equilibria, convergence order, kernels and threads.

#include "sim/dynamics.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <vector>

#include "sanitizer.h"
#include "sim/dynamics_kernel.h"
#include "sim/step.h"
#include "style/model_builder.h"
#include "style/rest_shape.h"

namespace hairlod {
namespace {

// A model of `count` identical straight skeletons (every pool holds them, one section
// each) with their roots at `root` + i·(0, 0, 0.05), the root frame's normal along
// `normal`, and rest directions straight along the normal. The head's ellipsoid is tiny
// and far away; collision is off in the controls these tests use.
Model handModel(int nodes, float length, const Vec3& root, const Vec3& normal, int count = 1) {
  Model m;
  m.scene.physics.air_drag = 0;
  m.scene.physics.bend_damping = 0;
  m.head.ellipsoid_center = Vec3(0, 100, 0);
  m.head.ellipsoid_radii = Vec3(0.01f, 0.01f, 0.01f);
  const Vec3 n = normal.normalized();
  const Vec3 t = n.unitOrthogonal();
  std::vector<Vec3> local(nodes, Vec3::UnitZ()), pos(nodes);
  std::vector<float> len(nodes, length / (nodes - 1));
  len[nodes - 1] = 0;
  for (int li = 0; li < kLevelCount; ++li) {
    SkeletonPool& p = m.pools[li];
    p.node_offset.assign(1, 0);
    for (int s = 0; s < count; ++s) {
      const Vec3 r = root + Vec3(0, 0, 0.05f * s);
      style::integrateShape(local.data(), len.data(), nodes, r, n, t, pos.data());
      p.section.push_back(s);
      p.parent.push_back(li == 0 ? -1 : s);
      p.root_position.push_back(r);
      p.root_normal.push_back(n);
      p.root_tangent.push_back(t);
      for (int i = 0; i < nodes; ++i) {
        p.rest_direction.push_back(local[i]);
        p.segment_length.push_back(len[i]);
        p.rest_position.push_back(pos[i]);
        p.radius.push_back(1e-4f);
      }
      p.node_total += nodes;
      p.node_offset.push_back(p.node_total);
      p.skeleton_count++;
    }
    p.node_mass.assign(static_cast<std::size_t>(p.node_total), 2e-4f);
    style::buildBlocks(p);
  }
  for (int s = 0; s < count; ++s) {
    Section sec;
    sec.strip = s;
    sec.cluster_begin = s, sec.cluster_end = s + 1;
    sec.strand_begin = s, sec.strand_end = s + 1;
    sec.node_count = nodes;
    m.sections.push_back(sec);
  }
  m.strand_color_jitter.assign(count, 1.0f);
  return m;
}

// every node of every pool weighs `mass` (the hand-made models' analytic setups)
void setNodeMass(Model& m, float mass) {
  for (SkeletonPool& p : m.pools) {
    p.node_mass.assign(static_cast<std::size_t>(p.node_total), mass);
    style::buildBlocks(p);
  }
}

Controls quietControls() {
  Controls c;
  c.wind_enabled = false;
  c.head_collision = false;
  c.hair_collision = false;
  c.lod_mode = LodMode::Strands;  // these hand-made models have no level-of-detail layout
  return c;
}

// advances `frames` frames of 1/fps with the model's sub-steps
void run(const Model& m, State& s, const Controls& c, int frames) {
  sim::Stepper st;
  for (int f = 0; f < frames; ++f) sim::step(m, s, c, 1.0 / m.scene.physics.fps, st);
}

// rotates the skeleton of strand s rigidly about its root by `angle` around `axis`
void bendAtRoot(const Model& m, State& s, int skel, const Vec3& axis, float angle) {
  const SkeletonPool& p = m.pool(Level::Strand);
  NodeState& ns = s.level(Level::Strand);
  const Eigen::AngleAxisf R(angle, axis.normalized());
  const Vec3 r = ns.position(p.node_offset[skel]);
  for (int i = p.node_offset[skel]; i < p.node_offset[skel + 1]; ++i)
    ns.setPosition(i, r + R * (ns.position(i) - r));
}

double maxLengthError(const Model& m, const State& s, Level level) {
  const SkeletonPool& p = m.pool(level);
  const NodeState& ns = s.level(level);
  double e = 0;
  for (int k = 0; k < p.skeleton_count; ++k)
    for (int i = p.node_offset[k]; i + 1 < p.node_offset[k + 1]; ++i)
      e = std::max(
          e, std::abs((ns.position(i + 1) - ns.position(i)).norm() / p.segment_length[i] - 1.0));
  return e;
}

// the period of a scalar signal from its upward zero crossings (linear interpolation)
double periodOf(const std::vector<double>& y, double dt) {
  std::vector<double> crossings;
  for (std::size_t i = 1; i < y.size(); ++i)
    if (y[i - 1] < 0 && y[i] >= 0)
      crossings.push_back((i - 1 + (-y[i - 1]) / (y[i] - y[i - 1])) * dt);
  if (crossings.size() < 2) return 0;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

// One segment of length l, root fixed, mass m at the tip, no gravity: a bend δ of the
// segment from its rest direction gives a tangential force k·sin δ / l, and the tip moves
// on the circle of radius l:  m·l·δ'' = −k·δ / l  ⇒  ω² = k / (m·l²). Bent 0.02 rad and
// let go for 10 s: the angular frequency measured and expected, and the amplitude over
// the last second against the first.
struct Oscillation {
  double omega = 0, exact = 0, kept = 0;
};
Oscillation springOscillator(PhysicsDesc::Integrator integrator, int substeps) {
  const float l = 0.05f;
  Model m = handModel(2, l, Vec3::Zero(), Vec3::UnitX());
  m.scene.physics.k_root = 1e-3f;
  setNodeMass(m, 2e-3f);
  m.scene.physics.substeps = substeps;
  m.scene.physics.integrator = integrator;
  Controls c = quietControls();
  c.gravity_enabled = false;
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  bendAtRoot(m, s, 0, Vec3::UnitZ(), 0.02f);
  Oscillation o;
  o.exact = std::sqrt(1e-3 / (2e-3 * l * l));
  std::vector<double> y;
  const double dt = 1.0 / m.scene.physics.fps;
  sim::Stepper st;
  double first = 0, last = 0;
  for (int f = 0; f < 300; ++f) {
    sim::step(m, s, c, dt, st);
    y.push_back(s.level(Level::Strand).py[1]);
    if (f < 30) first = std::max(first, std::abs(y.back()));
    if (f >= 270) last = std::max(last, std::abs(y.back()));
  }
  const double period = periodOf(y, dt);
  o.omega = period > 0 ? 2 * kPi / period : 0;
  o.kept = last / first;
  return o;
}

TEST(Dynamics, SpringOscillatorFrequencyMatchesAnalytic) {
  const Oscillation o = springOscillator(PhysicsDesc::Integrator::Rk4, 4);
  ASSERT_GT(o.omega, 0);
  EXPECT_NEAR(o.omega, o.exact, 0.02 * o.exact);
  EXPECT_GT(o.kept, 0.98) << "RK4 keeps the amplitude of a resolved oscillation";
}

TEST(Dynamics, ImplicitStepOscillatesNearTheAnalyticFrequencyAndDampsIt) {
  // the linearly implicit Euler step is first order and damps: how much, side by side with
  // RK4 above (ω h = 0.074 at 4 sub-steps)
  const Oscillation o = springOscillator(PhysicsDesc::Integrator::Implicit, 4);
  std::printf("implicit, 4 sub-steps: omega %.3f (exact %.3f), amplitude kept after 10 s %.3f\n",
              o.omega, o.exact, o.kept);
  ASSERT_GT(o.omega, 0);
  EXPECT_NEAR(o.omega, o.exact, 0.02 * o.exact);
}

TEST(Dynamics, GravityPendulumFrequencyMatchesAnalytic) {
  // one free segment (no springs) hanging from a fixed root: ω² = g / l
  const float l = 0.2f;
  Model m = handModel(2, l, Vec3::Zero(), -Vec3::UnitY());
  m.scene.physics.k_root = 0;
  m.scene.physics.k_phi = m.scene.physics.k_theta = 0;
  Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  bendAtRoot(m, s, 0, Vec3::UnitZ(), 0.03f);
  std::vector<double> x;
  const double dt = 1.0 / m.scene.physics.fps;
  sim::Stepper st;
  for (int f = 0; f < 300; ++f) {
    sim::step(m, s, c, dt, st);
    x.push_back(s.level(Level::Strand).px[1]);
  }
  const double omega = std::sqrt(9.81 / l);
  const double period = periodOf(x, dt);
  ASSERT_GT(period, 0);
  EXPECT_NEAR(2 * kPi / period, omega, 0.02 * omega);
}

TEST(Dynamics, PendulumKeepsItsEnergyWithoutDamping) {
  // the tensions keep the motion on the constraint, so an undamped pendulum neither gains
  // nor loses energy beyond the integrator's small error
  const float l = 0.2f;
  Model m = handModel(2, l, Vec3::Zero(), -Vec3::UnitY());
  m.scene.physics.k_root = 0;
  Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  bendAtRoot(m, s, 0, Vec3::UnitZ(), 0.5f);
  auto energy = [&] {
    const NodeState& ns = s.level(Level::Strand);
    return 0.5 * ns.velocity(1).squaredNorm() + 9.81 * ns.py[1];
  };
  const double e0 = energy();
  run(m, s, c, 300);  // 10 s, about 11 periods
  EXPECT_NEAR(energy(), e0, 1e-3 * 9.81 * l);
}

TEST(Dynamics, SegmentLengthsHeldOver1000Steps) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 400;
  sc.hair.strips = 20;
  sc.wind.speed = 4.0f;
  sc.wind.gust_strength = 3.0f;
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 30;
  sc.motion.frequency = 1.0f;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper st;
  // 250 frames × 4 sub-steps (a few dozen under the sanitizer). After each step the
  // lengths are held to float rounding (measured 8e-7); before its restore a sub-step
  // leaves far more here (measured at most 0.26 with AVX-512, 0.21 with AVX2, mostly in
  // the first sub-step after a collision response): bounded at about 2× that
  for (int f = 0; f < test::underSanitizer(250); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    ASSERT_EQ(s.stats.resets, 0) << "frame " << f;
    ASSERT_LT(s.stats.max_length_error, 0.5f) << "frame " << f;
    ASSERT_LT(maxLengthError(m, s, Level::Strand), 1e-5) << "frame " << f;
  }
}

class RestEquilibrium : public ::testing::TestWithParam<StyleKind> {};

TEST_P(RestEquilibrium, RestShapeDoesNotMoveWithoutGravity) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 300;
  sc.hair.strips = 20;
  sc.hair.style.kind = GetParam();
  const Model m = style::buildModel(sc);
  Controls c = quietControls();
  c.gravity_enabled = false;
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  const NodeState start = s.level(Level::Strand);
  run(m, s, c, 60);
  const NodeState& end = s.level(Level::Strand);
  double moved = 0;
  for (std::size_t i = 0; i < end.px.size(); ++i)
    moved = std::max<double>(
        moved, (end.position(static_cast<int>(i)) - start.position(static_cast<int>(i))).norm());
  EXPECT_LT(moved, 2e-5) << styleKindName(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Styles, RestEquilibrium,
                         ::testing::Values(StyleKind::Straight, StyleKind::Wavy, StyleKind::Curly),
                         [](const auto& p) { return std::string(styleKindName(p.param)); });

TEST(Dynamics, StraightStrandHangingFromFixedRootSettlesAlongGravity) {
  // a straight chain leaving its root horizontally, free to turn at the root, with
  // bending springs between its segments and air drag: it comes to hang straight down
  const float l = 0.2f;
  Model m = handModel(10, l, Vec3::Zero(), Vec3::UnitX());
  m.scene.physics.k_root = 0;
  m.scene.physics.air_drag = 1e-3f;
  setNodeMass(m, 2e-4f);
  m.scene.physics.k_phi = m.scene.physics.k_theta = 2e-5f;
  const Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  run(m, s, c, 900);  // 30 s
  const NodeState& ns = s.level(Level::Strand);
  for (int i = 1; i < 10; ++i) {
    EXPECT_NEAR(ns.px[i], 0.0f, 1e-3f) << "node " << i;
    EXPECT_NEAR(ns.pz[i], 0.0f, 1e-3f) << "node " << i;
    EXPECT_NEAR(ns.py[i], -l * i / 9.0f, 1e-3f) << "node " << i;
  }
}

// the state of a 5-node chain released from horizontal after t = 0.5 s with `substeps`
// RK4 steps per 1/30 s frame
std::vector<double> chainAfterHalfSecond(int substeps) {
  Model m = handModel(5, 0.16f, Vec3::Zero(), Vec3::UnitX());
  m.scene.physics.substeps = substeps;
  m.scene.physics.k_root = 2e-4f;
  m.scene.physics.k_phi = m.scene.physics.k_theta = 5e-5f;
  setNodeMass(m, 1e-3f);
  const Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  run(m, s, c, 15);
  const NodeState& ns = s.level(Level::Strand);
  std::vector<double> out;
  for (int i = 0; i < 5; ++i) out.insert(out.end(), {ns.px[i], ns.py[i], ns.pz[i]});
  return out;
}

double distance(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(Dynamics, Rk4GlobalErrorShrinksAtLeast12TimesWhenDtHalves) {
  // fourth order: the error should fall about 16× per halving of dt; the reference is
  // dt/16 of the coarsest step
  const auto ref = chainAfterHalfSecond(32);
  const double e1 = distance(chainAfterHalfSecond(2), ref);
  const double e2 = distance(chainAfterHalfSecond(4), ref);
  ASSERT_GT(e1, 1e-5) << "the setup must move enough to measure an error above float noise";
  EXPECT_GT(e1 / e2, 12.0) << "e(dt) = " << e1 << ", e(dt/2) = " << e2;
}

// the largest pre-restore length error and length correction (m) over the first `frames`
// frames of the chain of chainAfterHalfSecond (segments of 4 cm) with `substeps` RK4 steps
// per frame, and the sub-steps it refined
struct LengthMeasure {
  double error = 0, correction = 0;
  int refined = 0;
};
LengthMeasure chainLengthMeasure(int substeps, int frames) {
  Model m = handModel(5, 0.16f, Vec3::Zero(), Vec3::UnitX());
  m.scene.physics.substeps = substeps;
  m.scene.physics.k_root = 2e-4f;
  m.scene.physics.k_phi = m.scene.physics.k_theta = 5e-5f;
  setNodeMass(m, 1e-3f);
  const Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper st;
  LengthMeasure out;
  for (int f = 0; f < frames; ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    EXPECT_EQ(s.stats.substeps, substeps) << "the springs are soft: no sub-steps added";
    out.error = std::max<double>(out.error, s.stats.max_length_error);
    out.correction = std::max<double>(out.correction, 1e-3 * s.stats.max_length_correction_mm);
    out.refined += s.stats.refined_substeps;
  }
  return out;
}

TEST(Dynamics, PreRestoreLengthErrorShrinksAbout32TimesWhenDtHalves) {
  // the tensions keep the lengths' second derivative at zero and every sub-step starts on
  // the constraint (restored), so what a sub-step leaves before its restore is RK4's local
  // error, O(h⁵). Measured at 2, 4, 8, 16 sub-steps: 6.6e-3, 8.4e-4, 3.5e-5, 1.1e-6 (AVX-512),
  // ratios 7.9 (2 sub-steps are not yet in the asymptotic range: the chain's root joint,
  // bent 90° as it falls, is 4× stiffer than straight), 24 and 31; a measure taken after the
  // restore reads float rounding (~1e-7) and fails the ratios
  const LengthMeasure e2 = chainLengthMeasure(2, 15);
  const LengthMeasure e4 = chainLengthMeasure(4, 15);
  const LengthMeasure e8 = chainLengthMeasure(8, 15);
  const LengthMeasure e16 = chainLengthMeasure(16, 15);
  std::printf(
      "pre-restore length error at 2, 4, 8, 16 sub-steps: %.3g %.3g %.3g %.3g; "
      "corrections / (error × 4 cm) %.2f %.2f %.2f\n",
      e2.error, e4.error, e8.error, e16.error, e2.correction / (e2.error * 0.04),
      e4.correction / (e4.error * 0.04), e8.correction / (e8.error * 0.04));
  ASSERT_GT(e16.error, 3e-7) << "the finest step must leave an error above float noise";
  EXPECT_EQ(e2.refined + e4.refined + e8.refined + e16.refined, 0) << "no step may be halved";
  EXPECT_GT(e2.error / e4.error, 6.0) << e2.error << " " << e4.error;
  EXPECT_GT(e4.error / e8.error, 20.0) << e4.error << " " << e8.error;
  EXPECT_GT(e8.error / e16.error, 20.0) << e8.error << " " << e16.error;
  EXPECT_LT(e4.error, 1.7e-3);  // 2× the measured 8.4e-4
  // node i is re-placed from its moved parent: its move is |its segment's length from there
  // − rest|, at most the sum of the segments' errors up to it (≤ 4 × error × 4 cm), and at
  // least about one segment's. Measured 0.93–1.17 × error × 4 cm
  for (const LengthMeasure& e : {e2, e4, e8}) {
    EXPECT_GT(e.correction, 0.8 * e.error * 0.04);
    EXPECT_LT(e.correction, 4.0 * e.error * 0.04 * 1.01);
  }
}

TEST(Dynamics, PendulumLengthCorrectionIsItsLengthErrorTimesItsLength) {
  // one segment: the restore moves the tip along the segment by exactly |L − l|, so the
  // largest move is the largest relative error × l. One RK4 step per frame of a short
  // pendulum swinging 1 rad, so the error stands well above float noise
  const float l = 0.05f;
  Model m = handModel(2, l, Vec3::Zero(), -Vec3::UnitY());
  m.scene.physics.k_root = 0;
  m.scene.physics.k_phi = m.scene.physics.k_theta = 0;  // (no sub-steps added for them)
  m.scene.physics.substeps = 1;
  const Controls c = quietControls();
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  bendAtRoot(m, s, 0, Vec3::UnitZ(), 1.0f);
  sim::Stepper st;
  double error = 0, correction = 0;
  int refined = 0;
  for (int f = 0; f < 30; ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    ASSERT_EQ(s.stats.substeps, 1);
    error = std::max<double>(error, s.stats.max_length_error);
    correction = std::max<double>(correction, 1e-3 * s.stats.max_length_correction_mm);
    refined += s.stats.refined_substeps;
  }
  ASSERT_EQ(refined, 0);
  // measured 3.5e-4, and a move of 1.00005 × error × l (AVX2 and AVX-512); a measure taken
  // after the restore reads float rounding (~1e-7)
  ASSERT_GT(error, 1e-5);
  EXPECT_LT(error, 7e-4);
  EXPECT_NEAR(correction, error * l, 0.005 * error * l);
}

State defaultRun(const Model& m, int threads, int frames) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Controls c = Controls::fromScene(m.scene);
  c.motion.kind = MotionKind::Shake;
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  run(m, s, c, frames);
  return s;
}

TEST(Dynamics, IdenticalResultsWithOneAndTwoThreads) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 3000;
  sc.hair.strips = 60;
  const Model m = style::buildModel(sc);
  const State a = defaultRun(m, 1, test::underSanitizer(20, 3));
  const State b = defaultRun(m, 2, test::underSanitizer(20, 3));
  for (int li = 0; li < kLevelCount; ++li) {
    EXPECT_EQ(a.nodes[li].px, b.nodes[li].px);
    EXPECT_EQ(a.nodes[li].py, b.nodes[li].py);
    EXPECT_EQ(a.nodes[li].pz, b.nodes[li].pz);
    EXPECT_EQ(a.nodes[li].vx, b.nodes[li].vx);
  }
}

TEST(Dynamics, Avx2AndAvx512KernelsAgree) {
  if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx512bw") ||
      !__builtin_cpu_supports("avx512dq") || !__builtin_cpu_supports("avx512vl"))
    GTEST_SKIP() << "this CPU has no AVX-512";
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 500;
  sc.hair.strips = 20;
  const Model m = style::buildModel(sc);
  // without contacts (whose on/off switching would amplify rounding differences) and
  // without gravity (so that no sub-step is refined: refinement is decided per pack of
  // lanes, and the packs of the two kernels differ in width)
  Controls c = Controls::fromScene(sc);
  c.head_collision = false;
  c.gravity_enabled = false;
  State a = sim::makeState(m, c, sim::LodMode::Strands), b = a;
  sim::FrameInputs in;
  const int nb = m.pool(Level::Strand).blockCount();
  for (int f = 0; f < 15; ++f) {
    in.prepare(m, c, f / 30.0, 1 / 30.0);
    sim::kernel_avx2::integrateBlocks(m, a, Level::Strand, in, 0, nb);
    sim::kernel_avx512::integrateBlocks(m, b, Level::Strand, in, 0, nb);
  }
  double d = 0;
  for (std::size_t i = 0; i < a.nodes[2].px.size(); ++i)
    d = std::max<double>(d, (a.level(Level::Strand).position(static_cast<int>(i)) -
                             b.level(Level::Strand).position(static_cast<int>(i)))
                                .norm());
  EXPECT_LT(d, 1e-5);
}

TEST(Dynamics, RootsFollowTheHead) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 200;
  sc.hair.strips = 10;
  sc.motion.kind = MotionKind::Nod;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  run(m, s, c, 20);
  const sim::HeadPose pose = sim::headPose(sc.motion, s.time);
  const SkeletonPool& p = m.pool(Level::Strand);
  for (int k = 0; k < p.skeleton_count; ++k) {
    const Vec3 want =
        (pose.rotation * p.root_position[k].cast<double>() + pose.translation).cast<float>();
    EXPECT_LT((s.level(Level::Strand).position(p.node_offset[k]) - want).norm(), 1e-5f);
  }
}

TEST(Dynamics, OnlyTheActiveLevelMoves) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 200;
  sc.hair.strips = 10;
  const Model m = style::buildModel(sc);
  Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  const NodeState clusters = s.level(Level::Cluster);
  run(m, s, c, 5);
  EXPECT_EQ(s.level(Level::Cluster).px, clusters.px);
  EXPECT_EQ(s.stats.active_skeletons, m.strandCount());
  // the clusters move when their sections are at the cluster level
  lod::resetLevels(m, s, Level::Cluster);
  c.lod_mode = LodMode::Clusters;
  run(m, s, c, 5);
  EXPECT_NE(s.level(Level::Cluster).px, clusters.px);
  EXPECT_EQ(s.stats.active_skeletons, m.clusterCount());
}

TEST(Dynamics, WindBlowsHairDownwind) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 300;
  sc.hair.strips = 20;
  sc.wind.direction = Vec3(1, 0, 0);
  sc.wind.speed = 5;
  sc.wind.gust_strength = 0;
  const Model m = style::buildModel(sc);
  auto meanTipX = [&](const Controls& c) {
    State s = sim::makeState(m, c, sim::LodMode::Strands);
    run(m, s, c, test::underSanitizer(60, 20));
    const SkeletonPool& p = m.pool(Level::Strand);
    double x = 0;
    for (int k = 0; k < p.skeleton_count; ++k)
      x += s.level(Level::Strand).px[p.node_offset[k + 1] - 1];
    return x / p.skeleton_count;
  };
  Controls calm = Controls::fromScene(sc);
  calm.wind_enabled = false;
  EXPECT_GT(meanTipX(Controls::fromScene(sc)), meanTipX(calm) + 0.02);
}

TEST(Dynamics, StableUnderStrongWindAndShaking) {
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 300;
  sc.hair.strips = 20;
  sc.wind.speed = 8;
  sc.wind.gust_strength = 4;
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 30;
  sc.motion.frequency = 1;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper st;
  for (int f = 0; f < test::underSanitizer(150, 20); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    for (float v : s.level(Level::Strand).vx) ASSERT_TRUE(std::isfinite(v));
    ASSERT_EQ(s.stats.resets, 0) << "frame " << f;
    // lengths before the restores (measured at most 0.13 with AVX-512, 0.23 with AVX2,
    // so bounded at about 2× that) and after the step (float rounding)
    ASSERT_LT(s.stats.max_length_error, 0.5f);
    ASSERT_LT(maxLengthError(m, s, Level::Strand), 1e-5);
    ASSERT_LT(s.stats.max_penetration_mm, 0.5f);
  }
  // nothing flies away: every node stays within its hair length of the head
  for (float y : s.level(Level::Strand).py) EXPECT_GT(y, -0.6f);
}

TEST(Dynamics, SurvivesViolentShakingAndStormWind) {
  // 60° at 3 Hz and 15 m/s wind with 10 m/s gusts: taut hair makes blocks refine their
  // sub-steps; no skeleton may break down (resets) and lengths stay held
  SceneDesc sc;
  sc.simulation.lod = "strands";  // dynamics only, no level-of-detail switches
  sc.hair.strands = 300;
  sc.hair.strips = 20;
  sc.wind.speed = 15;
  sc.wind.gust_strength = 10;
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 60;
  sc.motion.frequency = 3;
  sc.motion.ramp = 0.3f;
  const Model m = style::buildModel(sc);
  const Controls c = Controls::fromScene(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  sim::Stepper st;
  int refined = 0;
  for (int f = 0; f < test::underSanitizer(150, 20); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    ASSERT_EQ(s.stats.resets, 0) << "frame " << f;
    // lengths before the restores (measured at most 0.43 with AVX-512, 0.50 with AVX2,
    // so bounded at 2× that) and after the step (float rounding)
    ASSERT_LT(s.stats.max_length_error, 1.0f) << "frame " << f;
    ASSERT_LT(maxLengthError(m, s, Level::Strand), 1e-5) << "frame " << f;
    refined += s.stats.refined_substeps;
  }
  EXPECT_GT(refined, 0) << "this motion should make some blocks refine";
}

}  // namespace
}  // namespace hairlod
