#include "style/head.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hairlod::style {
namespace {

// vertices of the cranium part of proceduralHead(rings), first in the mesh: the top pole and
// the latitude rows 1 .. craniumLastRow(rings) of 2·rings
int craniumVertexCount(int rings) {
  return 1 + craniumLastRow(rings) * 2 * rings;
}

// a triangle of the cranium: all three corners are cranium vertices (the collar band joins
// the last cranium row to the neck)
bool craniumTriangle(const Eigen::Vector3i& t, int rings) {
  return t.maxCoeff() < craniumVertexCount(rings);
}

// |(p - c) / r|: 1 on the ellipsoid, < 1 inside
float ellipsoidNorm(const Vec3& p, const Vec3& c, const Vec3& r) {
  return (p - c).cwiseQuotient(r).norm();
}

TEST(ProceduralHead, CraniumVerticesLieOnTheEllipsoid) {
  for (int rings : {8, 32}) {
    const TriangleMesh m = proceduralHead(rings);
    ASSERT_GT(m.vertexCount(), craniumVertexCount(rings));
    for (int v = 0; v < craniumVertexCount(rings); ++v)
      ASSERT_NEAR(ellipsoidNorm(m.positions[v], Vec3::Zero(), kCraniumRadii), 1.0f, 1e-5f)
          << "rings " << rings << " vertex " << v;
  }
}

TEST(ProceduralHead, NormalsAreUnitAndOutward) {
  const TriangleMesh m = proceduralHead();
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (int v = 0; v < m.vertexCount(); ++v) EXPECT_NEAR(m.normals[v].norm(), 1.0f, 1e-5f);
  for (int v = 0; v < craniumVertexCount(32); ++v)
    ASSERT_GT(m.normals[v].dot(m.positions[v]), 0.0f) << "cranium vertex " << v;
  // the normals follow the ellipsoid's own normal closely away from the poles
  for (int v = 2 * 32 * 2; v < craniumVertexCount(32) - 2 * 32 * 2; ++v) {
    const Vec3 g = m.positions[v].cwiseQuotient(kCraniumRadii.cwiseProduct(kCraniumRadii));
    EXPECT_GT(m.normals[v].dot(g.normalized()), 0.99f) << "vertex " << v;
  }
  // the neck tube's normals point away from its axis (x = 0, z = -0.012), except on its top
  // and bottom rows, which the collar and the round cap tilt (7 rings of 64, then the cap)
  for (int v = craniumVertexCount(32) + 64; v < craniumVertexCount(32) + 6 * 64; ++v) {
    const Vec3 radial(m.positions[v].x(), 0.0f, m.positions[v].z() + 0.012f);
    EXPECT_GT(m.normals[v].dot(radial.normalized()), 0.99f) << "neck vertex " << v;
  }
}

TEST(ProceduralHead, SizeAndTriangleCount) {
  for (int rings : {6, 32}) {
    const TriangleMesh m = proceduralHead(rings);
    const int seg = 2 * rings;
    // cranium: two triangles per quad down to the last row except one at the pole; the
    // collar and 6 rows of neck quads; the round cap's 5 rows of quads and its fan
    const int last = craniumLastRow(rings);
    EXPECT_EQ(m.triangleCount(), seg * (2 * last - 1) + 7 * seg * 2 + 5 * seg * 2 + seg)
        << "rings " << rings;
    EXPECT_EQ(m.vertexCount(), craniumVertexCount(rings) + 7 * seg + 5 * seg + 1);
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(t[k], 0);
        ASSERT_LT(t[k], m.vertexCount());
      }
  }
  const TriangleMesh m = proceduralHead();
  Vec3 lo, hi;
  ASSERT_TRUE(m.bounds(lo, hi));
  // a cranium of about 9 cm radius on a neck
  EXPECT_NEAR(hi.y(), 0.090f, 1e-6f);
  EXPECT_NEAR(0.5f * (hi.x() - lo.x()), 0.078f, 1e-4f);
  EXPECT_NEAR(0.5f * (hi.z() - lo.z()), 0.096f, 1e-4f);
  EXPECT_NEAR(kCraniumRadii.mean(), 0.09f, 0.005f);
  EXPECT_LT(lo.y(), -0.15f);  // the neck goes down to the shoulders
}

TEST(ProceduralHead, TrianglesFaceOutward) {
  const TriangleMesh m = proceduralHead();
  // counter-clockwise outside: every cranium triangle's normal points away from the centre
  int cranium_tris = 0;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const Vec3 n = (b - a).cross(c - a);
    if (craniumTriangle(t, 32)) {
      ++cranium_tris;
      EXPECT_GT(n.dot(a + b + c), 0.0f);
    }
  }
  EXPECT_EQ(cranium_tris, 64 * (2 * craniumLastRow(32) - 1));
}

TEST(ProceduralHead, CollisionEllipsoidLiesInsideTheFacets) {
  // the built-in head's collision ellipsoid must lie inside the cranium's flat facets,
  // not only inside its vertices: check the deepest points of every facet (its centroid
  // and its edge midpoints)
  const Head head = buildHead(HeadDesc{}, nullptr);
  float worst = 2.0f;
  for (const auto& t : head.mesh.triangles) {
    if (!craniumTriangle(t, 32)) continue;
    const Vec3 &a = head.mesh.positions[t[0]], &b = head.mesh.positions[t[1]],
               &c = head.mesh.positions[t[2]];
    for (const Vec3& p : {Vec3((a + b + c) / 3.0f), Vec3(0.5f * (a + b)), Vec3(0.5f * (b + c)),
                          Vec3(0.5f * (c + a))})
      worst = std::min(worst, ellipsoidNorm(p, head.ellipsoid_center, head.ellipsoid_radii));
  }
  EXPECT_GE(worst, 1.0f) << "a facet of the cranium dips inside the collision ellipsoid";
}

TEST(FitInnerEllipsoid, ProceduralHeadGivesTheCranium) {
  const TriangleMesh m = proceduralHead();
  Vec3 c, r;
  fitInnerEllipsoid(m, c, r);
  // no cranium vertex above the 40 % cut lies strictly inside
  Vec3 lo, hi;
  ASSERT_TRUE(m.bounds(lo, hi));
  const float cut = lo.y() + 0.4f * (hi.y() - lo.y());
  int checked = 0;
  for (int v = 0; v < craniumVertexCount(32); ++v) {
    const Vec3& p = m.positions[v];
    if (p.y() < cut) continue;
    ASSERT_GE(ellipsoidNorm(p, c, r), 1.0f - 1e-6f) << "vertex " << v;
    ++checked;
  }
  EXPECT_GT(checked, craniumVertexCount(32) / 2);
  // the fit is the cranium, a little shrunk. Across (x, z) it is measured; the mesh stops at
  // latitude −45° (then the collar and neck), so the vertical radius is the fit's own rule
  // (the mean of the other two, 0.087 m against the cranium's 0.090): its top is held to the
  // cranium's top instead
  for (int k : {0, 2}) {
    EXPECT_NEAR(r[k], kCraniumRadii[k], 0.03f * kCraniumRadii[k]) << "axis " << k;
    EXPECT_NEAR(c[k], 0.0f, 0.03f * kCraniumRadii[k]) << "axis " << k;
  }
  EXPECT_NEAR(r.y(), kCraniumRadii.y(), 0.06f * kCraniumRadii.y());
  EXPECT_NEAR(c.y() + r.y(), kCraniumRadii.y(), 0.03f * kCraniumRadii.y());
}

TEST(FitInnerEllipsoid, TranslatedScaledSphere) {
  const Vec3 center(0.3f, -1.2f, 0.05f);
  const float radius = 0.25f;
  const TriangleMesh m = style::sphereMesh(center, radius, 24);
  Vec3 c, r;
  fitInnerEllipsoid(m, c, r);
  EXPECT_NEAR((c - center).norm(), 0.0f, 1e-4f * radius);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(r[k], radius);
    EXPECT_NEAR(r[k], 0.99f * radius, 1e-4f * radius) << "axis " << k;
  }
  for (const Vec3& p : m.positions) EXPECT_GE(ellipsoidNorm(p, c, r), 1.0f);
}

TEST(BuildHead, BuiltInHead) {
  HeadDesc desc;
  desc.part_elevation_deg = 30.0f;
  const Head head = buildHead(desc, nullptr);
  EXPECT_EQ(head.mesh.vertexCount(), proceduralHead().vertexCount());
  EXPECT_EQ(head.mesh.normals.size(), head.mesh.positions.size());
  EXPECT_EQ(head.ellipsoid_center, Vec3::Zero());
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(head.ellipsoid_radii[k], kCraniumRadii[k]);
    EXPECT_GT(head.ellipsoid_radii[k], 0.99f * kCraniumRadii[k]);
  }
  const float e = static_cast<float>(degToRad(30.0));
  EXPECT_NEAR((head.part_direction - Vec3(0, std::sin(e), std::cos(e))).norm(), 0.0f, 1e-6f);
}

TEST(BuildHead, ObjMeshFitsTheEllipsoidAndComputesMissingNormals) {
  const TriangleMesh sphere = style::sphereMesh(Vec3(0, 0.01f, 0), 0.09f, 16);
  ASSERT_TRUE(sphere.normals.empty());
  const Head head = buildHead(HeadDesc{}, &sphere);
  ASSERT_EQ(head.mesh.normals.size(), sphere.positions.size());
  for (int v = 0; v < head.mesh.vertexCount(); ++v)
    EXPECT_GT(head.mesh.normals[v].dot(head.mesh.positions[v] - Vec3(0, 0.01f, 0)), 0.0f);
  Vec3 c, r;
  fitInnerEllipsoid(sphere, c, r);
  EXPECT_EQ(head.ellipsoid_center, c);
  EXPECT_EQ(head.ellipsoid_radii, r);
}

TEST(BuildHead, ExplicitEllipsoidOverrides) {
  HeadDesc desc;
  desc.has_ellipsoid = true;
  desc.ellipsoid_center = Vec3(0.01f, 0.02f, -0.03f);
  desc.ellipsoid_radii = Vec3(0.06f, 0.07f, 0.08f);
  const Head builtin = buildHead(desc, nullptr);
  EXPECT_EQ(builtin.ellipsoid_center, desc.ellipsoid_center);
  EXPECT_EQ(builtin.ellipsoid_radii, desc.ellipsoid_radii);
  const TriangleMesh sphere = style::sphereMesh(Vec3::Zero(), 0.1f, 12);
  const Head obj = buildHead(desc, &sphere);
  EXPECT_EQ(obj.ellipsoid_center, desc.ellipsoid_center);
  EXPECT_EQ(obj.ellipsoid_radii, desc.ellipsoid_radii);
  // without the flag the given values are ignored
  desc.has_ellipsoid = false;
  EXPECT_NE(buildHead(desc, nullptr).ellipsoid_radii, desc.ellipsoid_radii);
}

}  // namespace
}  // namespace hairlod::style
