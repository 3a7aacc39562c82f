// The four-point subdivision curve and its stencil tables (src/geom/subdivision_curve.*).

#include "geom/subdivision_curve.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <stdexcept>

namespace hairlod::geom {
namespace {

std::vector<Vec3> randomPolyline(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.01f, 0.01f);
  std::vector<Vec3> p(static_cast<std::size_t>(n));
  Vec3 x = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    p[i] = x;
    x += Vec3(0.02f + u(rng), u(rng), u(rng));
  }
  return p;
}

std::vector<Vec3> subdivided(const CurveStencils& t, const std::vector<Vec3>& in) {
  std::vector<Vec3> out(static_cast<std::size_t>(t.pointCount()));
  applyStencils(t, in.data(), out.data());
  return out;
}

float distanceToPolyline(const Vec3& x, const std::vector<Vec3>& p) {
  float best = 1e30f;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const Vec3 e = p[i + 1] - p[i];
    const float t = std::clamp((x - p[i]).dot(e) / e.squaredNorm(), 0.0f, 1.0f);
    best = std::min(best, (p[i] + t * e - x).norm());
  }
  return best;
}

TEST(CurveStencils, CountsAndIdentityAtLevelZero) {
  for (int n : {2, 3, 8, 20, 40})
    for (int levels : {0, 1, 2, 4}) {
      const CurveStencils t = buildCurveStencils(n, levels);
      EXPECT_EQ(t.pointCount(), subdividedPointCount(n, levels));
      EXPECT_EQ(t.pointCount(), (n - 1) * (1 << levels) + 1);
    }
  const auto p = randomPolyline(7, 1);
  const auto q = subdivided(buildCurveStencils(7, 0), p);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(q[i], p[i]);
}

TEST(CurveStencils, InterpolatesTheControlPoints) {
  const auto p = randomPolyline(20, 2);
  for (int levels = 1; levels <= 4; ++levels) {
    const auto q = subdivided(buildCurveStencils(20, levels), p);
    for (int i = 0; i < 20; ++i) EXPECT_LT((q[i << levels] - p[i]).norm(), 1e-6f) << levels;
  }
}

TEST(CurveStencils, WeightsOfEveryPointSumToOne) {
  const CurveStencils t = buildCurveStencils(12, 3);
  for (int k = 0; k < t.pointCount(); ++k) {
    float sum = 0;
    for (int e = t.offset[k]; e < t.offset[k + 1]; ++e) sum += t.weight[e];
    EXPECT_NEAR(sum, 1.0f, 1e-6f) << "point " << k;
  }
}

TEST(CurveStencils, ReproducesStraightLines) {
  // evenly spaced points on a line stay on it, evenly spaced, ends included
  std::vector<Vec3> p;
  const Vec3 a(0.1f, -0.2f, 0.05f), d(0.3f, 0.1f, -0.2f);
  for (int i = 0; i < 9; ++i) p.push_back(a + d * (0.1f * i));
  const auto q = subdivided(buildCurveStencils(9, 3), p);
  for (std::size_t k = 0; k < q.size(); ++k)
    EXPECT_LT((q[k] - (a + d * (0.1f * k / 8.0f))).norm(), 1e-6f) << k;
}

TEST(CurveStencils, ReproducesCubicsAwayFromTheEnds) {
  auto f = [](float s) { return Vec3(s, 0.3f * s * s - 0.02f * s * s * s, 0.1f * s * s * s - s); };
  std::vector<Vec3> p;
  for (int i = 0; i < 10; ++i) p.push_back(f(static_cast<float>(i)));
  const auto q = subdivided(buildCurveStencils(10, 1), p);
  // inserted points between control points 1..7 use only true neighbours
  for (int i = 1; i + 2 < 10; ++i) EXPECT_LT((q[2 * i + 1] - f(i + 0.5f)).norm(), 1e-4f) << i;
}

TEST(CurveStencils, TablesEqualDirectSubdivision) {
  for (unsigned seed = 0; seed < 5; ++seed) {
    const auto p = randomPolyline(15, seed);
    std::vector<Vec3> direct = p;
    for (int levels = 1; levels <= 4; ++levels) {
      direct = subdivideOnce(direct);
      const auto q = subdivided(buildCurveStencils(15, levels), p);
      ASSERT_EQ(q.size(), direct.size());
      for (std::size_t k = 0; k < q.size(); ++k) EXPECT_LT((q[k] - direct[k]).norm(), 1e-6f);
    }
  }
}

TEST(CurveStencils, LevelByLevelFormEqualsTheTables) {
  for (int n : {2, 3, 5, 20, 40, 64}) {
    const auto p = randomPolyline(n, static_cast<unsigned>(n));
    std::vector<float> x(n), y(n), z(n);
    for (int i = 0; i < n; ++i) {
      x[i] = p[i].x();
      y[i] = p[i].y();
      z[i] = p[i].z();
    }
    for (int levels = 0; levels <= 4; ++levels) {
      const auto q = subdivided(buildCurveStencils(n, levels), p);
      const int np = subdividedPointCount(n, levels);
      ASSERT_EQ(static_cast<int>(q.size()), np);
      std::vector<float> ox(np), oy(np), oz(np);
      subdivideCurve(x.data(), y.data(), z.data(), n, levels, ox.data(), oy.data(), oz.data());
      for (int k = 0; k < np; ++k)
        EXPECT_LT((q[k] - Vec3(ox[k], oy[k], oz[k])).norm(), 1e-5f)
            << "n " << n << " levels " << levels << " point " << k;
    }
  }
}

TEST(CurveStencils, Converges) {
  // the inserted points' offsets from the chord midpoints shrink level after level
  const auto p = randomPolyline(12, 7);
  std::vector<Vec3> cur = p;
  float prev = 0;
  for (int level = 1; level <= 6; ++level) {
    const auto next = subdivideOnce(cur);
    float dev = 0;
    for (std::size_t i = 0; i + 1 < cur.size(); ++i)
      dev = std::max(dev, (next[2 * i + 1] - 0.5f * (cur[i] + cur[i + 1])).norm());
    if (level > 1) {
      EXPECT_LT(dev, 0.6f * prev) << "level " << level;
    }
    prev = dev;
    cur = next;
  }
  EXPECT_LT(prev, 1e-5f);
}

TEST(CurveStencils, StaysNearTheControlPolygon) {
  // each inserted point moves off its chord by at most max|Δ²p|/8, and less at each level
  for (unsigned seed = 10; seed < 15; ++seed) {
    const auto p = randomPolyline(20, seed);
    float d2 = 0;
    for (std::size_t i = 1; i + 1 < p.size(); ++i)
      d2 = std::max(d2, (p[i + 1] - 2 * p[i] + p[i - 1]).norm());
    const auto q = subdivided(buildCurveStencils(20, 4), p);
    for (const Vec3& x : q) EXPECT_LE(distanceToPolyline(x, p), 0.25f * d2);
  }
}

TEST(CurveStencils, RejectsBadArguments) {
  EXPECT_THROW(buildCurveStencils(1, 2), std::invalid_argument);
  EXPECT_THROW(buildCurveStencils(5, -1), std::invalid_argument);
  EXPECT_THROW(buildCurveStencils(5, 9), std::invalid_argument);
}

}  // namespace
}  // namespace hairlod::geom
