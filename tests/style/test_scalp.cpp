#include "style/scalp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "style/head.h"
#include "style/sample_elimination.h"

namespace hairlod::style {
namespace {

const Head& defaultHead() {
  static const Head head = buildHead(HeadDesc{}, nullptr);
  return head;
}

// the point of the built-in cranium in the given direction (x, y, z need not be unit)
Vec3 onCranium(float x, float y, float z) {
  const Vec3 d = Vec3(x, y, z).normalized();
  return d.cwiseProduct(kCraniumRadii);
}

// the scalp's area by the rule sampleRoots uses: triangles whose centroid is on the scalp
double scalpArea(const Head& head, const HeadDesc& desc) {
  double area = 0.0;
  for (const auto& t : head.mesh.triangles) {
    const Vec3 &a = head.mesh.positions[t[0]], &b = head.mesh.positions[t[1]],
               &c = head.mesh.positions[t[2]];
    if (onScalp(head, desc, (a + b + c) / 3.0f)) area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

TEST(HairlineAngle, PassesThroughBackSideAndFront) {
  HeadDesc d;
  for (int variant = 0; variant < 2; ++variant) {
    if (variant == 1) {
      d.hairline_back_deg = 110.0f;
      d.hairline_side_deg = 70.0f;
      d.hairline_front_deg = 20.0f;
    }
    SCOPED_TRACE(variant);
    const float back = static_cast<float>(degToRad(d.hairline_back_deg));
    const float side = static_cast<float>(degToRad(d.hairline_side_deg));
    const float front = static_cast<float>(degToRad(d.hairline_front_deg));
    const float pi = static_cast<float>(kPi);
    EXPECT_NEAR(hairlineAngle(d, 0.0f), back, 1e-5f);
    EXPECT_NEAR(hairlineAngle(d, pi / 2), side, 1e-5f);
    EXPECT_NEAR(hairlineAngle(d, -pi / 2), side, 1e-5f);
    EXPECT_NEAR(hairlineAngle(d, pi), front, 1e-5f);
    EXPECT_NEAR(hairlineAngle(d, -pi), front, 1e-5f);
    // symmetric left-right
    EXPECT_NEAR(hairlineAngle(d, 1.0f), hairlineAngle(d, -1.0f), 1e-6f);
  }
}

TEST(ScalpCoordinates, PartingPointAndCrown) {
  const Head& head = defaultHead();
  float s = 1, az = 1;
  // the parting point itself
  scalpCoordinates(head, head.part_direction.cwiseProduct(head.ellipsoid_radii), s, az);
  EXPECT_NEAR(s, 0.0f, 1e-3f);
  // the top of the head is (90° - part elevation) behind the parting, at azimuth 0
  scalpCoordinates(head, onCranium(0, 1, 0), s, az);
  EXPECT_NEAR(s, static_cast<float>(degToRad(90.0 - HeadDesc{}.part_elevation_deg)), 1e-4f);
  EXPECT_NEAR(az, 0.0f, 1e-4f);
  // the face is at azimuth ±π
  scalpCoordinates(head, onCranium(0, 0, 1), s, az);
  EXPECT_NEAR(std::abs(az), static_cast<float>(kPi), 1e-4f);
  // left and right have opposite azimuths
  float s_left, az_left, s_right, az_right;
  scalpCoordinates(head, onCranium(1, 0.3f, 0), s_left, az_left);
  scalpCoordinates(head, onCranium(-1, 0.3f, 0), s_right, az_right);
  EXPECT_NEAR(s_left, s_right, 1e-5f);
  EXPECT_NEAR(az_left, -az_right, 1e-5f);
  EXPECT_NEAR(std::abs(az_left), static_cast<float>(kPi / 2), 0.5f);
}

TEST(OnScalp, CrownYesFaceChinAndNeckNo) {
  const Head& head = defaultHead();
  const HeadDesc d;
  EXPECT_TRUE(onScalp(head, d, onCranium(0, 1, 0)));      // crown
  EXPECT_TRUE(onScalp(head, d, onCranium(0, 0.2f, -1)));  // back of the head
  EXPECT_TRUE(onScalp(head, d, onCranium(1, 0.5f, 0)));   // above the ear
  EXPECT_TRUE(onScalp(head, d, head.part_direction.cwiseProduct(head.ellipsoid_radii)));
  EXPECT_FALSE(onScalp(head, d, onCranium(0, 0, 1)));             // face front
  EXPECT_FALSE(onScalp(head, d, onCranium(0, -0.6f, 1)));         // chin: face front-bottom
  EXPECT_FALSE(onScalp(head, d, onCranium(0, -1, 0)));            // under the cranium
  EXPECT_FALSE(onScalp(head, d, Vec3(0, -0.15f, -0.064f)));       // back of the neck
  EXPECT_FALSE(onScalp(head, d, Vec3(0.052f, -0.12f, -0.012f)));  // side of the neck
}

TEST(CombDirection, UnitTangentAwayFromThePartingPoint) {
  const Head& head = defaultHead();
  const HeadDesc d;
  int tested = 0;
  for (int v = 0; v < head.mesh.vertexCount(); ++v) {
    const Vec3& p = head.mesh.positions[v];
    const Vec3& n = head.mesh.normals[v];
    if (!onScalp(head, d, p)) continue;
    float s0, az0;
    scalpCoordinates(head, p, s0, az0);
    if (s0 < 0.05f) continue;  // the direction is arbitrary at the parting point itself
    const Vec3 t = combDirection(head, p, n);
    EXPECT_NEAR(t.norm(), 1.0f, 1e-5f);
    EXPECT_NEAR(t.dot(n), 0.0f, 1e-5f);
    // moving along it increases the angle from the parting point
    float s1, az1;
    scalpCoordinates(head, p + 1e-3f * t, s1, az1);
    EXPECT_GT(s1, s0) << "vertex " << v;
    ++tested;
  }
  EXPECT_GT(tested, 500);
  // at the crown it points toward the back
  const Vec3 crown = onCranium(0, 1, 0);
  EXPECT_LT(combDirection(head, crown, Vec3::UnitY()).z(), -0.99f);
}

TEST(SampleRoots, ExactCountOnScalpWithUnitFrames) {
  const Head& head = defaultHead();
  const HeadDesc d;
  for (int count : {1, 37, 1000}) {
    const std::vector<ScalpPoint> roots = sampleRoots(head, d, count, 5);
    ASSERT_EQ(static_cast<int>(roots.size()), count);
    for (const ScalpPoint& r : roots) {
      EXPECT_TRUE(onScalp(head, d, r.position));
      EXPECT_NEAR(r.normal.norm(), 1.0f, 1e-5f);
      EXPECT_NEAR(r.tangent.norm(), 1.0f, 1e-5f);
      EXPECT_NEAR(r.tangent.dot(r.normal), 0.0f, 1e-5f);
      // on the head's surface, with an outward normal
      EXPECT_NEAR(r.position.cwiseQuotient(kCraniumRadii).norm(), 1.0f, 0.003f);
      EXPECT_GT(r.normal.dot(r.position), 0.0f);
      // its scalp coordinates are those of its position
      float s, az;
      scalpCoordinates(head, r.position, s, az);
      EXPECT_EQ(s, r.s);
      EXPECT_EQ(az, r.azimuth);
    }
  }
}

TEST(SampleRoots, DeterministicInTheSeed) {
  const Head& head = defaultHead();
  const HeadDesc d;
  const auto a = sampleRoots(head, d, 300, 11);
  const auto b = sampleRoots(head, d, 300, 11);
  const auto c = sampleRoots(head, d, 300, 12);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  int same_as_other_seed = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].normal, b[i].normal);
    EXPECT_EQ(a[i].tangent, b[i].tangent);
    if (a[i].position == c[i].position) ++same_as_other_seed;
  }
  EXPECT_EQ(same_as_other_seed, 0);
}

TEST(SampleRoots, BlueNoiseSpacing) {
  const Head& head = defaultHead();
  const HeadDesc d;
  constexpr int kCount = 2000;
  const auto roots = sampleRoots(head, d, kCount, 1);
  std::vector<Vec3> p;
  for (const ScalpPoint& r : roots) p.push_back(r.position);
  const double area = scalpArea(head, d);
  // a scalp of a few hundred cm²
  EXPECT_GT(area, 0.02);
  EXPECT_LT(area, 0.07);
  const double bound = std::sqrt(area / (2.0 * std::sqrt(3.0) * kCount));
  EXPECT_GE(minimumSpacing(p), 0.5 * bound);
}

TEST(SampleRoots, ThrowsWithoutScalp) {
  const Head& head = defaultHead();
  HeadDesc d;
  d.hairline_front_deg = d.hairline_side_deg = d.hairline_back_deg = -10.0f;
  EXPECT_THROW(sampleRoots(head, d, 10, 1), std::runtime_error);
  EXPECT_THROW(sampleRoots(head, HeadDesc{}, 0, 1), std::runtime_error);
}

}  // namespace
}  // namespace hairlod::style
