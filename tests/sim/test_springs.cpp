// The angular springs as an energy (core/rod_energy.h): forces that are its exact gradient,
// rest shapes that hold, energy kept without damping, damping and stiff hair that stay
// stable at the scene's step.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/hair_curves.h"
#include "core/rod_energy.h"
#include "sanitizer.h"
#include "sim/dynamics.h"
#include "sim/step.h"
#include "style/model_builder.h"
#include "style/sag_free.h"

namespace hairlod {
namespace {

Controls stillControls(const SceneDesc& sc) {
  Controls c = Controls::fromScene(sc);
  c.wind_enabled = false;
  c.gravity_enabled = false;
  c.head_collision = false;
  c.hair_collision = false;
  c.motion = MotionDesc{};
  return c;
}

SceneDesc smallScene(StyleKind kind) {
  SceneDesc sc;
  sc.simulation.lod = "strands";
  sc.hair.strands = 120;
  sc.hair.strips = 8;
  sc.hair.style.kind = kind;
  sc.physics.air_drag = 0;
  sc.physics.sag_free = false;  // the styled shape is the springs' rest (no gravity here)
  return sc;
}

// the largest distance any strand node moved from `start`
double maxMove(const NodeState& start, const NodeState& end) {
  double moved = 0;
  for (int i = 0; i < static_cast<int>(end.px.size()); ++i)
    moved = std::max<double>(moved, (end.position(i) - start.position(i)).norm());
  return moved;
}

TEST(Springs, ForcesAreTheExactGradientOfTheEnergy) {
  // a curly strand bent off its rest shape, k_θ ≠ k_φ so that the azimuthal term counts:
  // the forces springEnergy reports against central differences of the energy itself
  SceneDesc sc = smallScene(StyleKind::Curly);
  sc.physics.k_theta = 3 * sc.physics.k_phi;
  const Model m = style::buildModel(sc);
  const SkeletonPool& p = m.pool(Level::Strand);
  State s = sim::makeState(m, stillControls(sc), sim::LodMode::Strands);
  NodeState& ns = s.level(Level::Strand);
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0.0f, 0.004f);
  const int k = 5, o = p.node_offset[k], n = p.nodeCount(k);
  for (int i = 1; i < n; ++i)
    ns.setPosition(o + i, ns.position(o + i) + Vec3(g(rng), g(rng), g(rng)));
  std::vector<Vec3d> f(n, Vec3d::Zero());
  const Mat3 R = Mat3::Identity();
  const double e0 = sim::springEnergy(m, Level::Strand, k, ns, R, f.data());
  ASSERT_GT(e0, 1e-7) << "the bend must store energy";
  // float positions: a step of 0.05 mm keeps the rounding of E (1e-7 relative) well under
  // the differences; double inside springEnergy
  const float h = 5e-5f;
  double worst = 0, scale = 0;
  Vec3d sum = Vec3d::Zero();
  for (int i = 0; i < n; ++i) {
    sum += f[i];
    scale = std::max(scale, f[i].norm());
    for (int a = 0; a < 3; ++a) {
      const Vec3 x = ns.position(o + i);
      Vec3 xp = x, xm = x;
      xp[a] += h;
      xm[a] -= h;
      ns.setPosition(o + i, xp);
      const double ep = sim::springEnergy(m, Level::Strand, k, ns, R);
      ns.setPosition(o + i, xm);
      const double em = sim::springEnergy(m, Level::Strand, k, ns, R);
      ns.setPosition(o + i, x);
      const double fd = -(ep - em) / (double(xp[a]) - double(xm[a]));
      worst = std::max(worst, std::abs(fd - f[i][a]));
    }
  }
  EXPECT_LT(worst, 1e-3 * scale) << "largest force " << scale << " N";
  // E depends on differences of positions only: no net force (the root takes its share)
  EXPECT_LT(sum.norm(), 1e-9 * n + 1e-6 * scale);
}

// Curly hair with every outside force and every damping off, each strand turned 0.3 rad
// about its root and let go: the largest relative gain and loss of kinetic + spring energy
// over `frames` frames at `substeps` RK4 steps a frame, and the largest spring energy met.
struct Drift {
  double gain = 0, loss = 0, spring_max = 0, e0 = 0;
};
Drift energyDrift(int substeps, int frames) {
  SceneDesc sc = smallScene(StyleKind::Curly);
  sc.physics.k_theta = 2 * sc.physics.k_phi;
  sc.physics.substeps = substeps;
  const Model m = style::buildModel(sc);
  const Controls c = stillControls(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  const SkeletonPool& p = m.pool(Level::Strand);
  NodeState& ns = s.level(Level::Strand);
  for (int k = 0; k < p.skeleton_count; ++k) {
    const int o = p.node_offset[k];
    const Vec3 axis = Vec3(std::sin(1.7f * k), std::cos(1.3f * k), 0.5f).normalized();
    const Eigen::AngleAxisf R(0.3f, axis);
    for (int i = o + 1; i < p.node_offset[k + 1]; ++i)
      ns.setPosition(i, ns.position(o) + R * (ns.position(i) - ns.position(o)));
  }
  auto energy = [&](double* spring) {
    double e = 0, es = 0;
    for (int k = 0; k < p.skeleton_count; ++k) {
      es += sim::springEnergy(m, Level::Strand, k, ns, Mat3::Identity());
      for (int i = p.node_offset[k] + 1; i < p.node_offset[k + 1]; ++i)
        e += 0.5 * p.node_mass[i] * ns.velocity(i).squaredNorm();
    }
    if (spring) *spring = es;
    return e + es;
  };
  Drift d;
  d.e0 = energy(nullptr);
  sim::Stepper st;
  for (int f = 0; f < frames; ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    EXPECT_EQ(s.stats.resets, 0);
    EXPECT_EQ(s.stats.substeps, substeps);
    double es = 0;
    const double e = energy(&es);
    d.gain = std::max(d.gain, (e - d.e0) / d.e0);
    d.loss = std::max(d.loss, (d.e0 - e) / d.e0);
    d.spring_max = std::max(d.spring_max, es);
  }
  return d;
}

TEST(Springs, AJointsStiffnessAtItsStyledDirectionIsThePapers) {
  // the paper's k_φ and k_θ are angular stiffnesses: a joint styled at any bend φ0 takes
  // ½ k_φ δ² to bend δ further and ½ k_θ (sin φ0 δ)² to turn its azimuth by δ (as arc). The
  // bend vector alone would make the first 1/cos⁴(φ0/2) times more (2.2× at 70°)
  using D3 = rod::V3<double>;
  const double k_phi = 1.2e-4, k_theta = 2.5e-4, d = 1e-4;
  for (const double phi0 : {0.0, 0.5, 1.2217, 2.1}) {
    const Vec3 r(static_cast<float>(std::sin(phi0)), 0.0f, static_cast<float>(std::cos(phi0)));
    const double c = rod::restStiffnessFactor(r);
    rod::Joint<double> j;
    const Vec3 rest = rod::bendOf(r);
    j.rest = D3{rest.x(), rest.y(), 0};
    const Vec3 q = rod::azimuthDirection(r, false);
    j.aniso = D3{q.x(), q.y(), 0} * std::sqrt(c);
    j.k = k_phi * c;
    const double w = k_theta - k_phi;
    const D3 r3{r.x(), r.y(), r.z()};
    const D3 bent{std::sin(phi0 + d), 0, std::cos(phi0 + d)};
    const D3 turned{std::sin(phi0) * std::cos(d), std::sin(phi0) * std::sin(d), std::cos(phi0)};
    const double e0 = rod::jointEnergy(r3, j, w);
    const double bend = (rod::jointEnergy(bent, j, w) - e0) / (0.5 * d * d);
    std::printf("styled at %.0f deg: bend stiffness %.4g (k_phi %.4g)", phi0 * 180 / kPi, bend,
                k_phi);
    EXPECT_NEAR(bend, k_phi, 2e-3 * k_phi) << "phi0 " << phi0;
    if (phi0 > 0.2) {
      const double arc = std::sin(phi0) * d;
      const double turn = (rod::jointEnergy(turned, j, w) - e0) / (0.5 * arc * arc);
      std::printf(", azimuth %.4g (k_theta %.4g)", turn, k_theta);
      EXPECT_NEAR(turn, k_theta, 2e-3 * k_theta) << "phi0 " << phi0;
    }
    std::printf("\n");
  }
}

TEST(Springs, UndampedForceFreeHairKeepsItsEnergyFor10Seconds) {
  // conservative forces: the energy is kept to within what the integrator loses, which
  // vanishes as the step shrinks. At the default 4 sub-steps (raised to the stable minimum)
  // RK4 damps the stiffest modes and loses 73 % of the energy in 10 s; measured at 52 and
  // 104 sub-steps: 8.9 % and 0.32 % lost, nothing gained
  const int frames = test::underSanitizer(300);
  const Drift fine = energyDrift(104, frames);
  EXPECT_GT(fine.spring_max, 0.2 * fine.e0) << "the motion must load the springs";
  EXPECT_LT(fine.gain, 1e-3);
  EXPECT_LT(fine.loss, 0.01);
  if (frames < 300) return;
  const Drift coarse = energyDrift(52, frames);
  std::printf("energy lost in 10 s: %.2f %% at 104 sub-steps, %.1f %% at 52\n", 100 * fine.loss,
              100 * coarse.loss);
  EXPECT_LT(coarse.gain, 1e-3);
  EXPECT_GT(coarse.loss, 10 * fine.loss) << "the loss must be the integrator's";
}

// rest curves for a .hair model: `count` curves of `points` points rooted on the default
// head's collision ellipsoid, leaving it along its normal
enum class CurveKind { TightHelix, RandomSmooth };
HairCurves restCurves(CurveKind kind, int count, int points) {
  const Model head = style::buildModel([] {
    SceneDesc sc;
    sc.hair.strands = 30;
    sc.hair.strips = 3;
    return sc;
  }());
  const Vec3 c = head.head.ellipsoid_center, r = head.head.ellipsoid_radii;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  HairCurves hc;
  hc.point_offset.push_back(0);
  std::vector<Vec3> pts(points);
  for (int k = 0; k < count; ++k) {
    const float az = 6.2831853f * k / count, el = 0.3f + 0.9f * (k % 5) / 5.0f;
    const Vec3 dir(std::cos(el) * std::cos(az), std::sin(el), std::cos(el) * std::sin(az));
    const Vec3 root = c + dir.cwiseProduct(r);
    const Vec3 nrm = dir.cwiseQuotient(r).normalized();
    const Vec3 t1 = nrm.unitOrthogonal(), t2 = nrm.cross(t1);
    if (kind == CurveKind::TightHelix) {
      // radius 5 mm, pitch 1 cm, 4 turns; the axis along the normal, starting at the root
      const float R = 0.005f, pitch = 0.01f, turns = 4.0f;
      for (int i = 0; i < points; ++i) {
        const float t = turns * 6.2831853f * i / (points - 1);
        pts[i] = root + t1 * (R * (std::cos(t) - 1.0f)) + t2 * (R * std::sin(t)) +
                 nrm * (pitch * t / 6.2831853f);
      }
    } else {
      // a direction that turns smoothly and at random, 1 cm a step
      Vec3 d = (nrm + 0.5f * t1 * u(rng)).normalized();
      Vec3 turn(u(rng), u(rng), u(rng));
      pts[0] = root;
      for (int i = 1; i < points; ++i) {
        turn = (0.8f * turn + 0.2f * Vec3(u(rng), u(rng), u(rng))).eval();
        d = (d + 0.35f * turn).normalized();
        pts[i] = pts[i - 1] + 0.01f * d;
      }
    }
    hc.addCurve(pts.data(), points);
  }
  return hc;
}

struct RestCase {
  const char* name;
  StyleKind kind;
  int curves;  // 0: generated; else 1 + CurveKind
  PhysicsDesc::Integrator integrator = PhysicsDesc::Integrator::Rk4;
  float k_phi = 0;    // 0: the default
  bool fig1 = false;  // scenes/fig1-long-curly-red.json's curls
};

class RestShapes : public ::testing::TestWithParam<RestCase> {};

TEST_P(RestShapes, HoldWithin0Point1MmFor10Seconds) {
  const RestCase& rc = GetParam();
  SceneDesc sc = smallScene(rc.kind);
  sc.physics.air_drag = 5e-4f;
  if (rc.k_phi > 0) sc.physics.k_phi = rc.k_phi;
  if (rc.fig1) {
    sc.hair.style.length = 0.45f;
    sc.hair.style.angle_deg = 35;
    sc.hair.style.period = 0.045f;
  }
  sc.physics.k_theta = 1.5f * sc.physics.k_phi;
  sc.physics.integrator = rc.integrator;
  Model m;
  if (rc.curves) {
    const HairCurves hc = restCurves(static_cast<CurveKind>(rc.curves - 1), 48, 40);
    sc.hair.strands = 48;
    sc.hair.strips = 4;
    m = style::buildModel(sc, nullptr, &hc);
  } else {
    m = style::buildModel(sc);
  }
  const Controls c = stillControls(sc);
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  const NodeState start = s.level(Level::Strand);
  sim::Stepper st;
  for (int f = 0; f < test::underSanitizer(300); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    ASSERT_EQ(s.stats.resets, 0) << "frame " << f;
  }
  EXPECT_LT(maxMove(start, s.level(Level::Strand)), 1e-4) << rc.name;
}

INSTANTIATE_TEST_SUITE_P(
    Styles, RestShapes,
    ::testing::Values(RestCase{"straight", StyleKind::Straight, 0},
                      RestCase{"wavy", StyleKind::Wavy, 0}, RestCase{"curly", StyleKind::Curly, 0},
                      RestCase{"tight_helix_file", StyleKind::Curly, 1},
                      RestCase{"random_smooth_file", StyleKind::Straight, 2},
                      RestCase{"curly_implicit", StyleKind::Curly, 0,
                               PhysicsDesc::Integrator::Implicit},
                      RestCase{"tight_helix_file_implicit", StyleKind::Curly, 1,
                               PhysicsDesc::Integrator::Implicit},
                      RestCase{"random_smooth_file_implicit", StyleKind::Straight, 2,
                               PhysicsDesc::Integrator::Implicit},
                      RestCase{"stiff_curly_implicit", StyleKind::Curly, 0,
                               PhysicsDesc::Integrator::Implicit, 8e-4f},
                      RestCase{"stiff_tight_helix_file_implicit", StyleKind::Curly, 1,
                               PhysicsDesc::Integrator::Implicit, 8e-4f},
                      RestCase{"fig1_stiff_implicit", StyleKind::Curly, 0,
                               PhysicsDesc::Integrator::Implicit, 8e-4f, true}),
    [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace hairlod

namespace hairlod {
namespace {

// The largest distance of a strand node from its rest position carried by the head.
double maxFromRest(const Model& m, const State& s) {
  const SkeletonPool& p = m.pool(Level::Strand);
  const NodeState& ns = s.level(Level::Strand);
  double worst = 0;
  for (int i = 0; i < p.node_total; ++i) {
    const Vec3 rest = s.head_rotation * p.rest_position[i] + s.head_translation;
    worst = std::max<double>(worst, (ns.position(i) - rest).norm());
  }
  return worst;
}

class BendDamping : public ::testing::TestWithParam<PhysicsDesc::Integrator> {};

TEST_P(BendDamping, IsStableAcrossItsRange) {
  // the default style under strong wind with the head shaking, bend_damping from 0 to its
  // documented top (1 N·m·s/rad²): no skeleton breaks down, no sub-step is added
  for (const float c : {0.0f, 1e-5f, 1e-4f, 1e-3f, 1e-2f, 1.0f}) {
    SceneDesc sc;
    sc.simulation.lod = "strands";
    sc.hair.strands = 300;
    sc.hair.strips = 20;
    sc.wind.speed = 4.0f;
    sc.motion.kind = MotionKind::Shake;
    sc.motion.amplitude_deg = 30;
    sc.physics.bend_damping = c;
    sc.physics.integrator = GetParam();
    const Model m = style::buildModel(sc);
    const Controls ctl = Controls::fromScene(sc);
    State s = sim::makeState(m, ctl, sim::LodMode::Strands);
    sim::Stepper st;
    const int asked = sim::stableSubsteps(m, 1.0 / 30);
    for (int f = 0; f < test::underSanitizer(45); ++f) {
      sim::step(m, s, ctl, 1.0 / 30, st);
      ASSERT_EQ(s.stats.resets, 0) << "bend_damping " << c << " frame " << f;
      ASSERT_EQ(s.stats.substeps, asked);
    }
    EXPECT_LT(maxFromRest(m, s), 0.5) << "bend_damping " << c;
  }
}

TEST_P(BendDamping, DampsBendingButNotTheHeadsRigidMotion) {
  // no gravity, no wind, the head shaking 30°: the hair's inertia bends it against the
  // head. The damping acts on the joints' rates relative to the head's motion, so strong
  // damping makes the hair follow the head as one body (near its rest shape in the head's
  // frame), where a drag on its absolute speed would hold it back
  auto deviation = [&](float c) {
    SceneDesc sc;
    sc.simulation.lod = "strands";
    sc.hair.strands = 120;
    sc.hair.strips = 8;
    sc.motion.kind = MotionKind::Shake;
    sc.motion.amplitude_deg = 30;
    sc.physics.air_drag = 0;
    sc.physics.bend_damping = c;
    sc.physics.integrator = GetParam();
    const Model m = style::buildModel(sc);
    Controls ctl = Controls::fromScene(sc);
    ctl.gravity_enabled = ctl.wind_enabled = ctl.head_collision = ctl.hair_collision = false;
    State s = sim::makeState(m, ctl, sim::LodMode::Strands);
    sim::Stepper st;
    double worst = 0;
    for (int f = 0; f < 60; ++f) {
      sim::step(m, s, ctl, 1.0 / 30, st);
      worst = std::max(worst, maxFromRest(m, s));
    }
    return worst;
  };
  const double free = deviation(0), mid = deviation(1e-2f), strong = deviation(1.0f);
  std::printf(
      "largest node distance from the head-carried rest shape: %.1f mm undamped, "
      "%.1f mm at 1e-2, %.2f mm at 1\n",
      free * 1e3, mid * 1e3, strong * 1e3);
  EXPECT_GT(free, 0.01) << "the shaking must bend the hair";
  EXPECT_LT(mid, free);
  // the implicit step takes the damping with the springs: at 1 the hair keeps within 1 % of
  // its undamped excursion (measured 7.8 of 769 mm). RK4 takes it as a step of its own
  // after each sub-step, and within the sub-step the hair moves undamped: it keeps the hair
  // within 40 % (measured 123 of 309 mm)
  EXPECT_LT(strong, (GetParam() == PhysicsDesc::Integrator::Implicit ? 0.02 : 0.5) * free);
}

INSTANTIATE_TEST_SUITE_P(Integrators, BendDamping,
                         ::testing::Values(PhysicsDesc::Integrator::Rk4,
                                           PhysicsDesc::Integrator::Implicit),
                         [](const auto& p) {
                           return std::string(p.param == PhysicsDesc::Integrator::Rk4 ? "rk4"
                                                                                      : "implicit");
                         });

}  // namespace
}  // namespace hairlod

namespace hairlod {
namespace {

// The model of `sc` with, when `on`, the springs alone solved to hold the styled shape (no
// limit, no support from the head: these cases keep the head out of the simulation)
Model springsOnly(const SceneDesc& sc, bool on) {
  Model m = style::buildModel(sc);
  if (on)
    for (SkeletonPool& p : m.pools) {
      style::solveSagFree(p, sc.physics, sc.physics.gravity, 100);
      style::buildBlocks(p);
    }
  return m;
}

TEST(SagFree, TheSolveIsTheStaticEquilibriumOfTheStyledShape) {
  // every style and every level (a strip and a cluster hold their strands' mean shape), no
  // limit: at the styled shape, spring forces, weight and tensions balance at every node,
  // computed here from the energy in double precision (springEnergy), node by node from the
  // tip (what is left across a segment after its tension takes the part along it)
  for (const StyleKind kind : {StyleKind::Straight, StyleKind::Wavy, StyleKind::Curly}) {
    for (const bool on : {true, false}) {
      SceneDesc sc = smallScene(kind);
      sc.physics.k_theta = 1.5f * sc.physics.k_phi;
      const Model m = springsOnly(sc, on);
      double worst = 0, weight = 0;
      for (const auto& [level, mode] : {std::pair{Level::Strand, sim::LodMode::Strands},
                                        std::pair{Level::Cluster, sim::LodMode::Clusters},
                                        std::pair{Level::Strip, sim::LodMode::Strips}}) {
        const State s = sim::makeState(m, stillControls(sc), mode);
        const NodeState& ns = s.level(level);
        const SkeletonPool& p = m.pool(level);
        for (int k = 0; k < p.skeleton_count; ++k) {
          const int o = p.node_offset[k], n = p.nodeCount(k);
          std::vector<Vec3d> f(n, Vec3d::Zero());
          sim::springEnergy(m, level, k, ns, Mat3::Identity(), f.data());
          Vec3d carry = Vec3d::Zero();
          for (int i = n - 1; i >= 1; --i) {
            const Vec3d w = double(p.node_mass[o + i]) * sc.physics.gravity.cast<double>();
            const Vec3d tot = f[i] + w + carry;
            const Vec3d d =
                (ns.position(o + i) - ns.position(o + i - 1)).cast<double>().normalized();
            worst = std::max(worst, (tot - d * d.dot(tot)).norm());
            weight = std::max(weight, w.norm());
            carry = d * d.dot(tot);
          }
        }
      }
      std::printf(
          "%s, sag-free %s: force left across a segment at most %.3g N (a node weighs "
          "up to %.3g N)\n",
          styleKindName(kind), on ? "on" : "off", worst, weight);
      if (on)
        EXPECT_LT(worst, 1e-3 * weight) << styleKindName(kind);  // targets kept as floats
      else
        EXPECT_GT(worst, 0.5 * weight) << "without the solve the styled shape must sag";
    }
  }
}

TEST(SagFree, ShortHairTheSpringsCanHoldHangsStillForFiveSeconds) {
  // short straight hair (8 cm) with springs that can hold its weight, the head, wind and
  // hair–hair off, gravity on: sag-free it stays within 1 mm of its styled shape for 5 s;
  // without the solve the same hair sags by centimetres
  auto moved = [](bool on) {
    SceneDesc sc = smallScene(StyleKind::Straight);
    sc.hair.style.length = 0.08f;
    sc.hair.style.smoothness = 0.01f;
    sc.physics.k_phi = sc.physics.k_theta = 1e-3f;
    sc.physics.k_root = 4e-3f;
    sc.physics.air_drag = 5e-4f;
    const Model m = springsOnly(sc, on);
    Controls c = stillControls(sc);
    c.gravity_enabled = true;
    State s = sim::makeState(m, c, sim::LodMode::Strands);
    const NodeState start = s.level(Level::Strand);
    sim::Stepper st;
    for (int f = 0; f < test::underSanitizer(150); ++f) sim::step(m, s, c, 1.0 / 30, st);
    return maxMove(start, s.level(Level::Strand));
  };
  const double on = moved(true), off = moved(false);
  std::printf("short hair under gravity for 5 s: moved %.3f mm sag-free, %.1f mm without\n",
              on * 1e3, off * 1e3);
  EXPECT_LT(on, 1e-3);
  EXPECT_GT(off, 5e-3);
}

TEST(SagFree, CurlsLyingOnTheHeadRestOnItAndHold) {
  // fig1's groom with the default layer_gap, fewer strands: long stiff curls combed down over
  // the head, gravity and the head on, wind and hair–hair off, 2 s. The solve lets the head
  // carry what lies on it, so hardly a joint needs more than its limit (1 measured); the curls
  // keep their curvature and no strand rises off the head. Without the head's support the
  // same solve caps 259 joints over the crown and their pre-bent springs throw strands up
  // above the head (651 strand-frames against 42).
  SceneDesc sc = smallScene(StyleKind::Curly);
  sc.hair.strands = 400;
  sc.hair.strips = 40;
  sc.hair.style.length = 0.45f;
  sc.hair.style.angle_deg = 35;
  sc.hair.style.period = 0.045f;
  sc.hair.style.lift_deg = 5;
  sc.hair.style.droop = 4;
  sc.physics.air_drag = 5e-4f;
  sc.physics.k_phi = sc.physics.k_theta = 8e-4f;
  sc.physics.k_root = 3e-3f;
  sc.physics.integrator = PhysicsDesc::Integrator::Implicit;
  sc.physics.hair_hair = PhysicsDesc::HairHair::Off;
  sc.physics.sag_free = true;
  const Model m = style::buildModel(sc);
  const Model::SagFree& sf = m.sag_free[levelIndex(Level::Strand)];
  Controls c = stillControls(sc);
  c.gravity_enabled = true;
  c.head_collision = true;
  State s = sim::makeState(m, c, sim::LodMode::Strands);
  const SkeletonPool& p = m.pool(Level::Strand);
  auto curvature = [&](const NodeState& ns) {  // mean turning per metre over the strands
    double turn = 0, len = 0;
    for (int k = 0; k < p.skeleton_count; ++k) {
      const int o = p.node_offset[k], n = p.nodeCount(k);
      for (int i = 1; i + 1 < n; ++i) {
        const Vec3 a = ns.position(o + i) - ns.position(o + i - 1);
        const Vec3 b = ns.position(o + i + 1) - ns.position(o + i);
        turn += std::acos(std::clamp(double(a.normalized().dot(b.normalized())), -1.0, 1.0));
        len += a.norm();
      }
    }
    return turn / len;
  };
  const double before = curvature(s.level(Level::Strand));
  const float top = m.head.ellipsoid_center.y() + m.head.ellipsoid_radii.y() + 0.03f;
  int risen = 0;
  sim::Stepper st;
  for (int f = 0; f < test::underSanitizer(60); ++f) {
    sim::step(m, s, c, 1.0 / 30, st);
    const NodeState& ns = s.level(Level::Strand);
    for (int k = 0; k < p.skeleton_count; ++k)
      for (int i = 0; i < p.nodeCount(k); ++i)
        if (ns.position(p.node_offset[k] + i).y() > top) {
          ++risen;
          break;
        }
  }
  const double after = curvature(s.level(Level::Strand));
  std::printf(
      "curls on the head: %d of %d nodes held by the head, %d joints at the limit; "
      "curvature %.1f -> %.1f 1/m; %d strand-frames more than 3 cm above the head\n",
      sf.supported, p.nodeCount(0) * p.skeleton_count, sf.capped, before, after, risen);
  EXPECT_GT(sf.supported, 0);
  EXPECT_LE(sf.capped, sf.joints / 1000);
  EXPECT_GT(after, 0.95 * before);
  EXPECT_LE(risen, test::underSanitizer(60) * p.skeleton_count / 200);  // 0.5 %
}

}  // namespace
}  // namespace hairlod
