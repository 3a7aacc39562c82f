#include "style/rest_shape.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "style/head.h"
#include "style/scalp.h"

namespace hairlod::style {
namespace {

const Head& defaultHead() {
  static const Head head = buildHead(HeadDesc{}, nullptr);
  return head;
}

// a random unit vector
Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    if (v.norm() > 1e-3f) return v.normalized();
  }
}

// a styled shape with everything it writes
struct Shape {
  std::vector<Vec3> local, pos;
  std::vector<float> len;
};

Shape styled(const StyleDesc& style, const Vec3& root, const Vec3& normal, const Vec3& tangent,
             int n, float length, std::mt19937* rng = nullptr, float layer = 0.5f,
             const Head& head = defaultHead()) {
  Shape s;
  s.local.resize(n);
  s.pos.resize(n);
  s.len.resize(n);
  styledShape(head, PhysicsDesc{}, style, root, normal, tangent, n, length, layer, rng,
              s.local.data(), s.len.data(), s.pos.data());
  return s;
}

// a style whose drape is a straight line along the scalp normal
StyleDesc straightDrape(StyleKind kind) {
  StyleDesc st;
  st.kind = kind;
  st.lift_deg = 90.0f;
  st.droop = 0.0f;
  st.jitter_deg = 0.0f;
  st.variation = 0.0f;
  return st;
}

// the crown of the built-in head with its frame
void crown(Vec3& root, Vec3& normal, Vec3& tangent) {
  root = Vec3(0.0f, kCraniumRadii.y(), 0.0f);
  normal = Vec3::UnitY();
  tangent = combDirection(defaultHead(), root, normal);
}

// bend angle (deg) at node i: between segment i-1 and segment i
float bendDeg(const std::vector<Vec3>& p, int i) {
  const Vec3 a = (p[i] - p[i - 1]).normalized(), b = (p[i + 1] - p[i]).normalized();
  return static_cast<float>(radToDeg(std::acos(std::clamp(a.dot(b), -1.0f, 1.0f))));
}

// the difference of two angles, wrapped to (-π, π]
float wrapAngle(float a) {
  const float two_pi = static_cast<float>(2 * kPi);
  a = std::fmod(a, two_pi);
  if (a > kPi) a -= two_pi;
  if (a <= -kPi) a += two_pi;
  return a;
}

// distance from x to the polyline p
float distanceToPolyline(const Vec3& x, const std::vector<Vec3>& p) {
  float best = 1e9f;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const Vec3 d = p[i + 1] - p[i];
    const float t = std::clamp((x - p[i]).dot(d) / d.squaredNorm(), 0.0f, 1.0f);
    best = std::min(best, (p[i] + d * t - x).norm());
  }
  return best;
}

TEST(NodeCountFor, SegmentsPerWaveTurnAndSmoothness) {
  StyleDesc st;
  st.smoothness = 1.0f;  // out of the way
  // wavy: two segments per wave; 4 waves → 8 segments → 9 nodes
  st.kind = StyleKind::Wavy;
  st.period = 0.05f;
  EXPECT_EQ(nodeCountFor(st, 0.2f, 3, 40), 9);
  // curly: four segments per turn; 3 turns → 12 segments
  st.kind = StyleKind::Curly;
  st.period = 0.04f;
  EXPECT_EQ(nodeCountFor(st, 0.12f, 3, 40), 13);
  // straight: segments of at most `smoothness`
  st.kind = StyleKind::Straight;
  st.smoothness = 0.01f;
  EXPECT_EQ(nodeCountFor(st, 0.1f, 3, 40), 11);
  // smoothness also bounds the wavy and curly segments
  st.kind = StyleKind::Wavy;
  st.period = 0.2f;  // would give 0.1 m segments
  EXPECT_EQ(nodeCountFor(st, 0.1f, 3, 40), 11);
  // the defaults: 0.38 m wavy with 4 cm waves → 2 cm segments → 20 nodes
  EXPECT_EQ(nodeCountFor(StyleDesc{}, 0.38f, 8, 40), 20);
}

TEST(NodeCountFor, Clamps) {
  StyleDesc st;
  st.kind = StyleKind::Curly;
  st.period = 0.04f;
  EXPECT_EQ(nodeCountFor(st, 0.38f, 8, 30), 30);         // max_nodes
  EXPECT_EQ(nodeCountFor(st, 2.0f, 8, 500), kMaxNodes);  // kMaxNodes
  st.kind = StyleKind::Straight;
  EXPECT_EQ(nodeCountFor(st, 0.03f, 8, 40), 8);  // min_nodes
  EXPECT_EQ(nodeCountFor(st, 0.0f, 1, 40), 3);   // never fewer than 3 nodes
  EXPECT_EQ(nodeCountFor(st, 0.0f, 0, 40), 3);
}

TEST(SegmentLengths, SumToLengthAndGrowByVariation) {
  StyleDesc st;
  for (float variation : {0.0f, 0.3f, 1.5f})
    for (int n : {2, 3, 20, 64}) {
      SCOPED_TRACE(n);
      st.variation = variation;
      std::vector<float> out(n, -1.0f);
      segmentLengths(st, 0.4f, n, out.data());
      EXPECT_EQ(out[n - 1], 0.0f);
      const double sum = std::accumulate(out.begin(), out.end(), 0.0);
      EXPECT_NEAR(sum, 0.4, 0.4 * 1e-6);
      for (int i = 0; i + 1 < n; ++i) EXPECT_GT(out[i], 0.0f);
      for (int i = 1; i + 1 < n; ++i) EXPECT_GE(out[i], out[i - 1]);
      if (n > 2) {
        EXPECT_NEAR(out[n - 2] / out[0], 1.0f + variation, 1e-5f);
      }
    }
}

TEST(TransportAxis, KeepsTheAxisUnitAndPerpendicular) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 1000; ++trial) {
    const Vec3 z = randomUnit(rng);
    Vec3 d = randomUnit(rng);
    if (z.dot(d) < -0.9f) d = -d;  // keep away from the reversal
    const Vec3 u = z.cross(randomUnit(rng)).normalized();
    const Vec3 v = transportAxis(u, z, d);
    EXPECT_NEAR(v.norm(), 1.0f, 1e-5f);
    EXPECT_NEAR(v.dot(d), 0.0f, 1e-5f);
    // the minimal rotation from z to d carries u there
    const Vec3 r = Eigen::Quaternionf::FromTwoVectors(z, d) * u;
    EXPECT_NEAR((v - r).norm(), 0.0f, 1e-4f);
  }
  // no turn, no change
  const Vec3 u(1, 0, 0), z(0, 0, 1);
  EXPECT_NEAR((transportAxis(u, z, z) - u).norm(), 0.0f, 1e-7f);
}

TEST(LocalDirections, IntegrateShapeRoundTrip) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> ul(0.005f, 0.03f);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 3 + trial % 30;
    const Vec3 normal = randomUnit(rng);
    const Vec3 tangent = normal.cross(randomUnit(rng)).normalized();
    std::vector<Vec3> p(n);
    p[0] = Vec3(0.01f, 0.08f, -0.02f);
    Vec3 dir = normal;
    for (int i = 1; i < n; ++i) {
      // turn by at most about 90° per segment
      dir = (dir + 0.9f * randomUnit(rng)).normalized();
      p[i] = p[i - 1] + ul(rng) * dir;
    }
    std::vector<Vec3> local(n), q(n);
    std::vector<float> len(n, 0.0f);
    for (int i = 0; i + 1 < n; ++i) len[i] = (p[i + 1] - p[i]).norm();
    localDirections(p.data(), n, normal, tangent, local.data());
    for (int i = 0; i < n; ++i) EXPECT_NEAR(local[i].norm(), 1.0f, 1e-5f);
    EXPECT_EQ(local[n - 1], Vec3::UnitZ());
    integrateShape(local.data(), len.data(), n, p[0], normal, tangent, q.data());
    for (int i = 0; i < n; ++i)
      ASSERT_NEAR((q[i] - p[i]).norm(), 0.0f, 1e-5f) << "trial " << trial << " node " << i;
  }
}

TEST(LocalDirections, FirstSegmentInTheRootFrame) {
  // local = (d·t, d·(n×t), d·n) for the first segment
  const Vec3 n(0, 1, 0), t(0, 0, -1);
  const Vec3 d = Vec3(0.3f, 0.8f, -0.5f).normalized();
  const Vec3 p[3] = {Vec3::Zero(), d * 0.02f, d * 0.04f};
  Vec3 local[3];
  localDirections(p, 3, n, t, local);
  EXPECT_NEAR((local[0] - Vec3(d.dot(t), d.dot(n.cross(t)), d.dot(n))).norm(), 0.0f, 1e-6f);
  // a straight continuation is +z in the previous segment's frame
  EXPECT_NEAR((local[1] - Vec3::UnitZ()).norm(), 0.0f, 1e-6f);
}

TEST(StyledShape, TotalLengthIsTheRequestedLength) {
  const auto roots = sampleRoots(defaultHead(), HeadDesc{}, 40, 2);
  std::mt19937 rng(5);
  for (StyleKind kind : {StyleKind::Straight, StyleKind::Wavy, StyleKind::Curly}) {
    StyleDesc st;
    st.kind = kind;
    for (const ScalpPoint& r : roots) {
      const int n = 24;
      const float L = 0.33f;
      const Shape s = styled(st, r.position, r.normal, r.tangent, n, L, &rng);
      EXPECT_EQ(s.pos[0], r.position);
      double sum = 0.0, polyline = 0.0;
      for (int i = 0; i + 1 < n; ++i) {
        sum += s.len[i];
        polyline += (s.pos[i + 1] - s.pos[i]).norm();
        // segment lengths are those the positions have
        EXPECT_NEAR((s.pos[i + 1] - s.pos[i]).norm(), s.len[i], 1e-5f * s.len[i]);
      }
      EXPECT_EQ(s.len[n - 1], 0.0f);
      EXPECT_NEAR(sum, L, 1e-5 * L);
      EXPECT_NEAR(polyline, L, 1e-5 * L);
      for (int i = 0; i < n; ++i) EXPECT_NEAR(s.local[i].norm(), 1.0f, 1e-5f);
    }
  }
}

TEST(StyledShape, RestPositionsIntegrateFromTheLocalDirections) {
  const auto roots = sampleRoots(defaultHead(), HeadDesc{}, 10, 3);
  std::mt19937 rng(8);
  for (const ScalpPoint& r : roots) {
    const Shape s = styled(StyleDesc{}, r.position, r.normal, r.tangent, 20, 0.38f, &rng);
    std::vector<Vec3> q(20);
    integrateShape(s.local.data(), s.len.data(), 20, r.position, r.normal, r.tangent, q.data());
    for (int i = 0; i < 20; ++i) EXPECT_NEAR((q[i] - s.pos[i]).norm(), 0.0f, 1e-6f);
  }
}

TEST(StyledShape, StraightWithLift90AndNoDroopIsALineAlongTheNormal) {
  const auto roots = sampleRoots(defaultHead(), HeadDesc{}, 20, 4);
  StyleDesc st = straightDrape(StyleKind::Straight);
  st.variation = 0.3f;  // uneven segments, still a line
  std::mt19937 rng(1);
  for (const ScalpPoint& r : roots) {
    const int n = 16;
    const Shape s = styled(st, r.position, r.normal, r.tangent, n, 0.3f, &rng);
    float along = 0.0f;
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR((s.pos[i] - (r.position + along * r.normal)).norm(), 0.0f, 1e-5f) << "node " << i;
      along += s.len[i];
    }
  }
}

TEST(StyledShape, WavyBendsByTheAngleAndAlternatesSides) {
  Vec3 root, normal, tangent;
  crown(root, normal, tangent);
  for (float angle : {15.0f, 22.0f, 40.0f}) {
    SCOPED_TRACE(angle);
    StyleDesc st = straightDrape(StyleKind::Wavy);
    st.angle_deg = angle;
    const int n = 20;
    const Shape s = styled(st, root, normal, tangent, n, 0.38f);
    for (int i = 1; i + 1 < n; ++i) EXPECT_NEAR(bendDeg(s.pos, i), angle, 1e-2f) << "node " << i;
    // the bend turns one way, then the other: a planar zig-zag
    for (int i = 1; i + 2 < n; ++i) {
      const Vec3 a = (s.pos[i] - s.pos[i - 1]).cross(s.pos[i + 1] - s.pos[i]).normalized();
      const Vec3 b = (s.pos[i + 1] - s.pos[i]).cross(s.pos[i + 2] - s.pos[i + 1]).normalized();
      EXPECT_NEAR(a.dot(b), -1.0f, 1e-4f) << "node " << i;
    }
    // θ measured from the positions advances by 180° per node
    std::vector<Vec3> local(n);
    localDirections(s.pos.data(), n, normal, tangent, local.data());
    for (int i = 2; i + 1 < n; ++i) {
      const float t0 = std::atan2(local[i - 1].y(), local[i - 1].x());
      const float t1 = std::atan2(local[i].y(), local[i].x());
      EXPECT_NEAR(std::abs(wrapAngle(t1 - t0)), static_cast<float>(kPi), 1e-3f) << "node " << i;
    }
    // the zig-zag stays near the drape (the normal): the first segment takes half the bend
    EXPECT_NEAR(radToDeg(std::acos((s.pos[1] - s.pos[0]).normalized().dot(normal))), 0.5 * angle,
                1e-2);
  }
}

TEST(StyledShape, CurlyBendsByTheAngleAndIsNotPlanar) {
  Vec3 root, normal, tangent;
  crown(root, normal, tangent);
  StyleDesc st = straightDrape(StyleKind::Curly);
  st.angle_deg = 30.0f;
  const int n = 33;
  const Shape s = styled(st, root, normal, tangent, n, 0.3f);
  for (int i = 1; i + 1 < n; ++i) EXPECT_NEAR(bendDeg(s.pos, i), 30.0f, 1e-2f) << "node " << i;
  // θ advances by 90° per node
  std::vector<Vec3> local(n);
  localDirections(s.pos.data(), n, normal, tangent, local.data());
  for (int i = 2; i + 1 < n; ++i) {
    const float t0 = std::atan2(local[i - 1].y(), local[i - 1].x());
    const float t1 = std::atan2(local[i].y(), local[i].x());
    EXPECT_NEAR(wrapAngle(t1 - t0), static_cast<float>(kPi / 2), 1e-3f) << "node " << i;
  }
  // a helix: the points span three dimensions
  Eigen::MatrixXf m(n, 3);
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : s.pos) mean += p;
  mean /= static_cast<float>(n);
  for (int i = 0; i < n; ++i) m.row(i) = (s.pos[i] - mean).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXf> svd(m);
  const Vec3 sv = svd.singularValues();
  // long along its axis, and round across it (a zig-zag would be flat: sv[2] ≈ 0)
  EXPECT_GT(sv[0], 10.0f * sv[1]);
  EXPECT_GT(sv[2], 0.5f * sv[1]);
  EXPECT_GT(sv[2], 1e-3f);
  // and it winds around the drape: the helix axis is about the normal
  const Vec3 axis = (s.pos[n - 1] - s.pos[0]).normalized();
  EXPECT_GT(axis.dot(normal), 0.95f);
}

TEST(StyledShape, CurlyHelixWindsAroundTheDrape) {
  // on a straight drape (along the normal) a curl is a helix about the drape: no node is
  // farther from the drape line than a curl's diameter (at most a turn of 4 segments / π)
  Vec3 root, normal, tangent;
  crown(root, normal, tangent);
  for (float angle : {10.0f, 22.0f, 45.0f}) {
    SCOPED_TRACE(angle);
    StyleDesc st = straightDrape(StyleKind::Curly);
    st.angle_deg = angle;
    const int n = 41;
    const Shape s = styled(st, root, normal, tangent, n, 0.4f);
    const float bound = 4.0f * s.len[0] / static_cast<float>(kPi);
    float off = 0.0f;
    for (const Vec3& p : s.pos) {
      const Vec3 d = p - root;
      off = std::max(off, (d - normal * d.dot(normal)).norm());
    }
    EXPECT_LE(off, bound) << "the curl leaves the drape by " << off * 1e3f << " mm";
  }
}

TEST(StyledShape, StyleFollowsACurvedDrape) {
  // with droop the drape turns down; the wave or curl laid on it stays near it: every node
  // within 1.5 segment lengths of the drape (the style's own amplitude is below one). The
  // collision ellipsoid is shrunk to a point here, so that the drape is the pure droop curve
  // whatever clearance a style asks for.
  Head head = defaultHead();
  head.ellipsoid_radii = Vec3::Constant(1e-4f);
  const auto roots = sampleRoots(defaultHead(), HeadDesc{}, 60, 9);
  for (StyleKind kind : {StyleKind::Wavy, StyleKind::Curly})
    for (float droop : {1.0f, 2.0f}) {
      SCOPED_TRACE(std::string(styleKindName(kind)) + " droop " + std::to_string(droop));
      StyleDesc st;
      st.kind = kind;
      st.droop = droop;
      st.jitter_deg = 0.0f;
      StyleDesc drape = st;
      drape.kind = StyleKind::Straight;
      const int n = nodeCountFor(st, st.length, 8, 40);
      float worst = 0.0f, bound = 0.0f;
      for (const ScalpPoint& r : roots) {
        const Shape a =
            styled(st, r.position, r.normal, r.tangent, n, st.length, nullptr, 0.5f, head);
        const Shape b =
            styled(drape, r.position, r.normal, r.tangent, n, st.length, nullptr, 0.5f, head);
        bound = 1.5f * *std::max_element(a.len.begin(), a.len.end());
        for (const Vec3& p : a.pos) worst = std::max(worst, distanceToPolyline(p, b.pos));
      }
      EXPECT_LE(worst, bound) << "a node " << worst * 1e3f << " mm off the drape";
    }
}

TEST(StyledShape, DrapeKeepsLongDroopyHairOutsideTheHead) {
  const Head& head = defaultHead();
  const PhysicsDesc physics;
  const auto roots = sampleRoots(head, HeadDesc{}, 300, 6);
  const Vec3 radii = head.ellipsoid_radii + Vec3::Constant(physics.collision_offset);
  for (float droop : {1.0f, 2.5f, 4.0f}) {
    StyleDesc st;
    st.kind = StyleKind::Straight;
    st.length = 0.6f;
    st.droop = droop;
    st.jitter_deg = 0.0f;
    const int n = nodeCountFor(st, st.length, 8, 40);
    float worst = 2.0f;
    for (const ScalpPoint& r : roots) {
      for (float layer : {0.0f, 1.0f}) {
        const Shape s = styled(st, r.position, r.normal, r.tangent, n, st.length, nullptr, layer);
        for (int i = 1; i < n; ++i)
          worst = std::min(worst, (s.pos[i] - head.ellipsoid_center).cwiseQuotient(radii).norm());
        // and it does hang down
        EXPECT_LT(s.pos[n - 1].y(), r.position.y());
      }
    }
    EXPECT_GE(worst, 1.0f) << "droop " << droop;
  }
}

TEST(StyledShape, JitterIsDeterministicAndSmall) {
  Vec3 root, normal, tangent;
  crown(root, normal, tangent);
  const StyleDesc st;  // wavy, 3° jitter
  std::mt19937 a(4), b(4);
  const Shape s1 = styled(st, root, normal, tangent, 20, 0.38f, &a);
  const Shape s2 = styled(st, root, normal, tangent, 20, 0.38f, &b);
  const Shape s0 = styled(st, root, normal, tangent, 20, 0.38f, nullptr);
  float diff = 0.0f;
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(s1.pos[i], s2.pos[i]);
    diff = std::max(diff, (s1.pos[i] - s0.pos[i]).norm());
  }
  EXPECT_GT(diff, 1e-4f);  // jitter changes the shape
  EXPECT_LT(diff, 0.1f);   // by a few degrees, not a different hairstyle
}

}  // namespace
}  // namespace hairlod::style
