// The distance field (src/collide/distance_field.*): its vertices hold the exact signed
// distance within the band and the right side beyond it, its samples are near the true
// signed distance near the surface and point outward, its clearance is a certain lower
// bound outside, and its size stays bounded.

#include "collide/distance_field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "collide/random.h"
#include "sanitizer.h"
#include "style/head.h"

namespace hairlod::collide {
namespace {

constexpr int kDivisor = test::kSanitizerDivisor;

struct Built {
  TriangleMesh mesh;
  MeshBvh bvh;
  DistanceField field;
};

void build(Built& b, const TriangleMesh& mesh, float spacing, float band) {
  b.mesh = mesh;
  b.bvh.build(b.mesh);
  b.field.build(b.mesh, b.bvh, spacing, band);
}

TEST(DistanceField, VerticesHoldTheExactSignedDistanceWithinTheBandAndTheSideBeyond) {
  Built b;
  build(b, style::proceduralHead(), 0.004f, 0.012f);
  ASSERT_FALSE(b.field.empty());
  test::Random rng(5);
  int near = 0, far_in = 0, far_out = 0;
  for (int t = 0; t < 4000 / kDivisor; ++t) {
    const int i = rng.index(b.field.dimension(0)), j = rng.index(b.field.dimension(1)),
              k = rng.index(b.field.dimension(2));
    const float exact = b.bvh.signedDistanceBruteForce(b.field.vertexPosition(i, j, k));
    const float v = b.field.vertex(i, j, k);
    if (std::abs(exact) < 0.999f * b.field.band()) {
      ++near;
      EXPECT_NEAR(v, exact, 1e-6f) << i << " " << j << " " << k;
    } else if (std::abs(exact) > 1.001f * b.field.band()) {
      (exact < 0 ? far_in : far_out) += 1;
      EXPECT_EQ(v, exact < 0 ? -b.field.band() : b.field.band()) << i << " " << j << " " << k;
    }
  }
  // the cases cover all three kinds
  EXPECT_GT(near, 20);
  EXPECT_GT(far_in, 20);
  EXPECT_GT(far_out, 20);
}

// The errors of the samples and of their gradients' direction at random points within
// `within` of the surface of the mesh (the exact signed distance from the hierarchy), sorted.
struct SampleErrors {
  std::vector<float> distance;  // m
  std::vector<float> angle;     // rad, between the gradient and the true outward direction
  static float at(const std::vector<float>& v, double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  }
};

SampleErrors sampleErrors(const Built& b, float within, int cases, unsigned seed) {
  test::Random rng(seed);
  SampleErrors e;
  for (int t = 0; t < cases; ++t) {
    // a point on a random triangle, moved off the surface along a random direction
    const Eigen::Vector3i tri = b.mesh.triangles[rng.index(b.mesh.triangleCount())];
    float u = rng.uni(0, 1), v = rng.uni(0, 1);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 p0 = b.mesh.positions[tri[0]];
    const Vec3 on = p0 + u * (b.mesh.positions[tri[1]] - p0) + v * (b.mesh.positions[tri[2]] - p0);
    const Vec3 p = on + rng.uni(0, within) * rng.dir();
    MeshContact hit;
    if (!b.bvh.closestToPoint(p, 1.0f, hit)) continue;
    const float exact = hit.inside ? -hit.distance : hit.distance;
    Vec3 g;
    const float d = b.field.sample(p, g);
    e.distance.push_back(std::abs(d - exact));
    // the outward direction, where it is defined: off the surface, and near it (away from
    // the medial axis, which a cell of the field may straddle)
    if (hit.distance > 0.25f * b.field.spacing() && hit.distance < 2.0f * b.field.spacing()) {
      const Vec3 out = (hit.inside ? -1.0f : 1.0f) * (p - hit.on_mesh).normalized();
      e.angle.push_back(std::acos(std::clamp(g.normalized().dot(out), -1.0f, 1.0f)));
    }
  }
  std::sort(e.distance.begin(), e.distance.end());
  std::sort(e.angle.begin(), e.angle.end());
  return e;
}

TEST(DistanceField, SamplesNearTheSurfaceAreNearTheTrueSignedDistance) {
  // the built-in head (smooth but for the creases at the jaw and neck) and a coarse one
  // (rings = 8: facets meeting at sharp edges), a 3 mm grid, points within 1 cm of them.
  // Measured (20,000 points): largest error 0.63 / 0.58 mm, 99 % within 0.12 / 0.22 mm; the
  // gradient 99 % within 7.5° / 14.8° of the true outward direction.
  for (const int rings : {32, 8}) {
    Built b;
    build(b, style::proceduralHead(rings), 0.003f, 0.02f);
    const SampleErrors e = sampleErrors(b, 0.01f, 20000 / kDivisor, 11 + rings);
    ASSERT_GT(e.distance.size(), 100u);
    ASSERT_GT(e.angle.size(), 100u);
    const float h = b.field.spacing(), deg = 180.0f / 3.14159265f;
    std::printf(
        "rings %d: error largest %.3f mm, 99 %% %.3f mm; gradient largest %.1f deg, "
        "99 %% %.1f deg\n",
        rings, e.distance.back() * 1e3f, SampleErrors::at(e.distance, 0.99) * 1e3f,
        e.angle.back() * deg, SampleErrors::at(e.angle, 0.99) * deg);
    EXPECT_LE(e.distance.back(), (rings == 32 ? 0.25f : 0.3f) * h);
    EXPECT_LE(SampleErrors::at(e.distance, 0.99), (rings == 32 ? 0.06f : 0.1f) * h);
    EXPECT_LE(SampleErrors::at(e.angle, 0.99) * deg, rings == 32 ? 10.0f : 25.0f);
  }
}

TEST(DistanceField, ClearanceIsACertainLowerBoundOfTheDistanceOutside) {
  // the built-in head and the coarse one (closed: on an open mesh "inside" by the
  // pseudo-normal and "on the vertex's side" can differ near the holes)
  for (const int rings : {32, 8}) {
    Built b;
    build(b, style::proceduralHead(rings), 0.003f, 0.02f);
    test::Random rng(40 + rings);
    // near the surface (within band), and out to 8 cm: beyond band and off the grid
    for (const float reach : {0.015f, 0.08f}) {
      int certain = 0, outside = 0, far = 0, far_certain = 0;
      for (int t = 0; t < 20000 / kDivisor; ++t) {
        const Eigen::Vector3i tri = b.mesh.triangles[rng.index(b.mesh.triangleCount())];
        const Vec3 p = b.mesh.positions[tri[0]] + rng.uni(0, reach) * rng.dir();
        MeshContact hit;
        ASSERT_TRUE(b.bvh.closestToPoint(p, 1.0f, hit));
        const float bound = b.field.clearance(p);
        outside += hit.inside ? 0 : 1;
        const bool beyond = !hit.inside && hit.distance > b.field.band();
        far += beyond;
        if (bound <= 0.0f) continue;
        ++certain;
        far_certain += beyond;
        EXPECT_FALSE(hit.inside) << t;
        EXPECT_LE(bound, hit.distance) << t;
      }
      std::printf("rings %d, within %g m: %d of %d outside shown outside (%d of %d beyond band)\n",
                  rings, reach, certain, outside, far_certain, far);
      EXPECT_GT(certain, outside / 2);
      EXPECT_EQ(far_certain, far);  // every point beyond band is shown outside
    }
  }
}

TEST(DistanceField, SegmentClearanceIsACertainLowerBoundOfTheSegmentsDistance) {
  // hair-sized segments (2–30 mm, a few much longer) starting near the surface in random
  // directions, about a quarter of them crossing it: the bound is positive only for segments
  // wholly outside, and never above their exact distance; stopping at `need` returns a
  // value below need exactly when the whole bound is
  Built b;
  build(b, style::proceduralHead(32), 0.003f, 0.02f);
  test::Random rng(77);
  int shown = 0, outside = 0, crossing = 0;
  for (int t = 0; t < 20000 / kDivisor; ++t) {
    const Eigen::Vector3i tri = b.mesh.triangles[rng.index(b.mesh.triangleCount())];
    const Vec3 a = b.mesh.positions[tri[0]] + rng.uni(-0.002, 0.03) * rng.dir();
    const float len = t % 50 == 0 ? rng.uni(0.1, 0.5) : rng.uni(0.002, 0.03);
    const Vec3 e = a + len * rng.dir();
    MeshContact hit;
    ASSERT_TRUE(b.bvh.closestToSegment(a, e, 10.0f, hit));
    const bool out = hit.distance > 0.0f && !hit.inside;
    outside += out;
    crossing += hit.distance == 0.0f;
    const float bound = b.field.segmentClearance(a, e);
    EXPECT_GE(bound, 0.0f) << t;
    const float need = rng.uni(0.0, 0.01);
    const float stopped = b.field.segmentClearance(a, e, need);
    EXPECT_EQ(stopped < need, bound < need) << t;
    if (!(stopped < need)) {
      EXPECT_EQ(stopped, bound) << t;
    }
    if (bound <= 0.0f) continue;
    ++shown;
    EXPECT_TRUE(out) << t;
    EXPECT_LE(bound, hit.distance) << t;
  }
  std::printf("%d of %d segments outside shown outside (%d crossing the surface)\n", shown, outside,
              crossing);
  EXPECT_GT(shown, outside / 3);
  EXPECT_GT(crossing, 0);
  // degenerate: a point, and NaN
  const Vec3 p = b.mesh.positions[0] + Vec3(0.01f, 0.0f, 0.0f);
  EXPECT_EQ(b.field.segmentClearance(p, p), std::max(b.field.clearance(p), 0.0f));
  EXPECT_EQ(b.field.segmentClearance(p, Vec3(std::nanf(""), 0, 0)), 0.0f);
}

TEST(DistanceField, EightSamplesAtOnceAreTheSamplesOneByOne) {
  // random points in and around the grid (a quarter off it), the grid's corners and far faces
  // (where the cell index is clamped), and a NaN: sample8 against sample, to rounding
  Built b;
  build(b, style::proceduralHead(16), 0.004f, 0.02f);
  Vec3 lo, hi;
  ASSERT_TRUE(b.mesh.bounds(lo, hi));
  const Vec3 g0 = b.field.vertexPosition(0, 0, 0);
  const Vec3 g1 = b.field.vertexPosition(b.field.dimension(0) - 1, b.field.dimension(1) - 1,
                                         b.field.dimension(2) - 1);
  test::Random rng(5);
  std::vector<Vec3> points = {g0, g1, Vec3(g1.x(), g0.y(), g1.z()), Vec3(std::nanf(""), 0, 0)};
  for (int t = 0; t < 4000; ++t) {
    const Vec3 span = g1 - g0;
    points.push_back(g0 + Vec3(rng.uni(-0.15f, 1.15f) * span.x(), rng.uni(-0.15f, 1.15f) * span.y(),
                               rng.uni(-0.15f, 1.15f) * span.z()));
  }
  while (points.size() % 8) points.push_back(0.5f * (lo + hi));
  int off = 0;
  for (std::size_t k = 0; k < points.size(); k += 8) {
    float x[8], y[8], z[8], d[8];
    for (int q = 0; q < 8; ++q)
      x[q] = points[k + q].x(), y[q] = points[k + q].y(), z[q] = points[k + q].z();
    b.field.sample8(x, y, z, d);
    for (int q = 0; q < 8; ++q) {
      Vec3 g;
      const float one = b.field.sample(points[k + q], g);
      if (one == b.field.band()) ++off;
      EXPECT_NEAR(d[q], one, 1e-6f) << "point " << k + q;
    }
  }
  EXPECT_GT(off, 500);  // (off the grid, or far: both +band)
  DistanceField empty;
  float x[8] = {}, d[8];
  empty.sample8(x, x, x, d);
  for (const float v : d) EXPECT_EQ(v, std::numeric_limits<float>::infinity());
}

TEST(DistanceField, EmptyMeshGivesAnEmptyField) {
  Built b;
  build(b, TriangleMesh{}, 0.003f, 0.02f);
  EXPECT_TRUE(b.field.empty());
  Vec3 g;
  EXPECT_EQ(b.field.sample(Vec3::Zero(), g), std::numeric_limits<float>::infinity());
  EXPECT_EQ(g, Vec3::Zero());
}

TEST(DistanceField, SpacingGrowsToKeepTheGridBounded) {
  // two triangles 60 m across, asked for a 1 mm grid
  TriangleMesh m;
  m.positions = {{-30, 0, -30}, {30, 0, -30}, {30, 0, 30}, {-30, 0, 30}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  Built b;
  build(b, m, 0.001f, 0.02f);
  EXPECT_LE(b.field.vertexCount(), DistanceField::kMaxVertices);
  EXPECT_GT(b.field.spacing(), 0.001f);
  Vec3 g;
  EXPECT_NEAR(b.field.sample(Vec3(0.3f, 0.01f, -0.2f), g), 0.01f, 0.5f * b.field.spacing());
}

TEST(DistanceField, PointsOffTheGridAreFarOutside) {
  Built b;
  build(b, style::proceduralHead(8), 0.004f, 0.02f);
  Vec3 g;
  EXPECT_EQ(b.field.sample(Vec3(5, 5, 5), g), b.field.band());
  EXPECT_EQ(g, Vec3::Zero());
  EXPECT_EQ(b.field.sample(Vec3(std::nanf(""), 0, 0), g), b.field.band());
  // and certainly outside, by at least their distance from the mesh's bounds
  Vec3 lo, hi;
  ASSERT_TRUE(b.mesh.bounds(lo, hi));
  const Vec3 far(5, 5, 5);
  const float bound = b.field.clearance(far);
  EXPECT_NEAR(bound, (far - hi).norm(), 1e-5f);
  MeshContact hit;
  ASSERT_TRUE(b.bvh.closestToPoint(far, 100.0f, hit));
  EXPECT_FALSE(hit.inside);
  EXPECT_LE(bound, hit.distance);
  EXPECT_EQ(b.field.clearance(Vec3(std::nanf(""), 0, 0)), 0.0f);
}

}  // namespace
}  // namespace hairlod::collide
