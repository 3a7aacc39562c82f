// The hair–hair grid (src/collide/hair_grid.*): on random scenes of line- and
// rectangle-swept spheres it finds exactly the overlapping pairs brute force finds, tests
// each pair whose bounds overlap exactly once, skips the pairs it must skip, and gives the
// same result with any number of threads.

#include "collide/hair_grid.h"
#include "sanitizer.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <tuple>
#include <vector>

namespace hairlod::collide {
namespace {

// A random scene: `n` segments in a box of side `box` (m), segment lengths up to `len`,
// a mix of thin strands, thick clusters and strips, from skeletons of 8 segments and
// sections of 4 skeletons; some at a second level of the same sections.
HairSegments randomScene(unsigned seed, int n, float box, float len) {
  std::mt19937 rng(seed);
  auto uni = [&](float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng); };
  auto dir = [&] {
    for (;;) {
      const Vec3 v(uni(-1, 1), uni(-1, 1), uni(-1, 1));
      if (v.norm() > 0.1f && v.norm() <= 1.0f) return Vec3(v.normalized());
    }
  };
  HairSegments s;
  s.resize(n);
  for (int g = 0; g < n; ++g) {
    const int kind = uni(0, 1) < 0.6f ? 0 : (uni(0, 1) < 0.6f ? 1 : 2);  // strand, cluster, strip
    const Vec3 a(uni(0, box), uni(0, box), uni(0, box));
    const Vec3 d = dir();
    const Vec3 b = uni(0, 1) < 0.03f ? a : Vec3(a + uni(0.1f, 1.0f) * len * d);
    Vec3 w = Vec3::Zero();
    float r = kind == 0 ? uni(0.0f, 0.002f) : uni(0.002f, 0.01f);
    if (kind == 2) {
      w = d.cross(dir()).normalized() * uni(0.0f, 0.02f);
      r = uni(0.001f, 0.006f);
    }
    s.setVolume(g, a, b, w, r);
    const int skel = g / 8;
    s.skeleton[g] = skel;
    s.section[g] = skel / 4;
    s.index[g] = g % 8;
    s.node[g] = g;
    s.strands[g] = kind == 0 ? 1.0f : 10.0f;
    s.group[g] = 0;
    // levels: strips are level 0, clusters 1, strands 2 (one skeleton is one level)
    const int lv = (skel % 3);
    s.level[g] = static_cast<std::uint8_t>(lv);
    if (lv != 0) s.wx[g] = s.wy[g] = s.wz[g] = 0.0f;  // only strips have a width
    if (lv != 0) s.setVolume(g, a, b, Vec3::Zero(), r);
  }
  s.mean_length = 0.5f * len;
  return s;
}

bool boundsOverlap(const HairSegments& s, int a, int b) {
  return !(s.lox[b] > s.hix[a] || s.hix[b] < s.lox[a] || s.loy[b] > s.hiy[a] ||
           s.hiy[b] < s.loy[a] || s.loz[b] > s.hiz[a] || s.hiz[b] < s.loz[a]);
}

std::vector<HairContact> sorted(std::vector<HairContact> v) {
  std::sort(v.begin(), v.end(), [](const HairContact& x, const HairContact& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  return v;
}

void expectSame(const std::vector<HairContact>& grid, const std::vector<HairContact>& brute) {
  ASSERT_EQ(grid.size(), brute.size());
  for (std::size_t k = 0; k < grid.size(); ++k) {
    EXPECT_EQ(grid[k].a, brute[k].a);
    EXPECT_EQ(grid[k].b, brute[k].b);
    EXPECT_EQ(grid[k].distance, brute[k].distance);
  }
}

TEST(HairGrid, FindsEveryOverlappingPairBruteForceFinds) {
  HairGrid grid;
  std::vector<HairContact> found, brute;
  GridStats stats;
  int total = 0;
  const unsigned seeds = static_cast<unsigned>(test::underSanitizer(12, 3));
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    // dense and sparse scenes, cells from the mean length and forced small and large
    const float box = seed % 3 == 0 ? 0.05f : 0.2f;
    const HairSegments s = randomScene(seed, 1200, box, 0.03f);
    bruteForceContacts(s, brute);
    for (const float cell : {0.0f, 0.004f, 0.05f}) {
      grid.findContacts(s, cell, found, stats);
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " cell " << cell);
      expectSame(sorted(found), brute);
      EXPECT_EQ(stats.contacts, static_cast<int>(brute.size()));
    }
    total += static_cast<int>(brute.size());
  }
  EXPECT_GT(total, 1000 * static_cast<int>(seeds) / 12) << "the scenes should overlap often";
}

TEST(HairGrid, TestsEachPairOnceAndSkipsWhatItMust) {
  const HairSegments s = randomScene(99, 1500, 0.1f, 0.03f);
  // pairs whose bounds overlap, that the grid must test: once each
  std::int64_t eligible = 0, same_skeleton = 0, same_section_levels = 0;
  for (int a = 0; a < s.count; ++a)
    for (int b = a + 1; b < s.count; ++b) {
      if (!boundsOverlap(s, a, b)) continue;
      if (pairEligible(s, a, b))
        ++eligible;
      else if (s.level[a] == s.level[b])
        ++same_skeleton;
      else
        ++same_section_levels;
    }
  HairGrid grid;
  std::vector<HairContact> found;
  GridStats stats;
  for (const float cell : {0.0f, 0.003f, 0.02f, 0.2f}) {
    grid.findContacts(s, cell, found, stats);
    EXPECT_EQ(stats.tested, eligible) << "cell " << cell;
    EXPECT_GE(stats.candidates, stats.tested);
  }
  EXPECT_GT(same_skeleton, 0);
  EXPECT_GT(same_section_levels, 0);
  for (const HairContact& c : found) {
    EXPECT_LT(c.a, c.b);
    EXPECT_TRUE(pairEligible(s, c.a, c.b));
    EXPECT_LT(c.distance, 0.0f);
    EXPECT_NEAR(c.normal.norm(), 1.0f, 1e-5f);
  }
}

TEST(HairGrid, ContactsMatchTheExactVolumeDistance) {
  const HairSegments s = randomScene(5, 800, 0.08f, 0.03f);
  HairGrid grid;
  std::vector<HairContact> found;
  GridStats stats;
  grid.findContacts(s, 0.0f, found, stats);
  ASSERT_FALSE(found.empty());
  for (const HairContact& c : found) {
    const float d = s.isStrip(c.a) || s.isStrip(c.b) ? distance(s.rect(c.a), s.rect(c.b))
                                                     : distance(s.line(c.a), s.line(c.b));
    EXPECT_NEAR(c.distance, d, 1e-6f);
    // where along the cores: the closest points' parameters on the centre lines
    for (const auto& [g, at, on] :
         {std::tuple{c.a, c.at_a, c.on_a}, std::tuple{c.b, c.at_b, c.on_b}}) {
      const Vec3 a0(s.ax[g], s.ay[g], s.az[g]), a1(s.bx[g], s.by[g], s.bz[g]);
      EXPECT_GE(at, 0.0f);
      EXPECT_LE(at, 1.0f);
      const Vec3 d1 = a1 - a0;
      const float dd = d1.squaredNorm();  // (a point's: 0.5)
      EXPECT_NEAR(at, dd > 1e-20f ? std::clamp((on - a0).dot(d1) / dd, 0.0f, 1.0f) : 0.5f, 1e-4f);
    }
  }
}

TEST(HairGrid, ResultDoesNotDependOnThreads) {
  const HairSegments s = randomScene(7, 4000, 0.12f, 0.03f);
  HairGrid grid;
  std::vector<HairContact> one, two;
  GridStats s1, s2;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    grid.findContacts(s, 0.0f, one, s1);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    grid.findContacts(s, 0.0f, two, s2);
  }
  expectSame(one, two);
  EXPECT_EQ(s1.tested, s2.tested);
  ASSERT_FALSE(one.empty());
}

// Two strip volumes (rectangle cores), or a strip and a line, tested in float lanes
// (overlapPair, as the grid tests them) agree with the exact distance in double (a line is a
// rectangle of zero width to rectangleRectangle): on random pairs, nearly parallel
// stacked pairs (angles down to 1e-8), coplanar ones, zero widths and edges passing just
// inside or outside the other's boundary. With a large reach every pair overlaps and its
// distance is compared; with the reach a little above or below the exact distance, the
// decision is.
TEST(HairGrid, StripPairsInLanesAgreeWithTheExactDistance) {
  std::mt19937 rng(41);
  auto uni = [&](float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng); };
  auto dir = [&] {
    for (;;) {
      const Vec3 v(uni(-1, 1), uni(-1, 1), uni(-1, 1));
      if (v.norm() > 0.1f && v.norm() <= 1.0f) return Vec3(v.normalized());
    }
  };
  const Vec3 origin(0.2f, 1.5f, 0.1f);  // head-sized coordinates, as in a scene
  struct Strip {
    Vec3 a, b, w;
  };
  auto randomStrip = [&](const Vec3& near) {
    const Vec3 d = dir();
    const Vec3 a = near + Vec3(uni(-0.02f, 0.02f), uni(-0.02f, 0.02f), uni(-0.02f, 0.02f));
    return Strip{a, a + uni(0.005f, 0.03f) * d, d.cross(dir()).normalized() * uni(0.0f, 0.02f)};
  };
  int cases = 0, decided = 0, worst_kind = -1;
  float worst = 0.0f;
  HairContact c;
  for (int k = 0; k < 12000; ++k) {
    const int kind = k % 4;
    Strip A = randomStrip(origin), B;
    if (kind == 0) {
      B = randomStrip(origin);
    } else {
      // B: A turned by a small angle about a random axis through its centre, then moved along
      // A's normal (kind 2: not at all, coplanar) and across it
      const float angle = std::pow(10.0f, uni(-8.0f, -1.0f));
      const Eigen::AngleAxisf turn(angle, dir());
      const Vec3 centre = 0.5f * (A.a + A.b);
      const Vec3 u = (A.b - A.a).normalized();
      const Vec3 n = A.w.norm() > 0.0f ? Vec3(u.cross(A.w).normalized()) : u.unitOrthogonal();
      const Vec3 shift = (kind == 2 ? 0.0f : uni(-0.01f, 0.01f)) * n + uni(-0.03f, 0.03f) * u +
                         uni(-0.03f, 0.03f) * A.w;
      B.a = centre + shift + turn * (A.a - centre);
      B.b = centre + shift + turn * (A.b - centre);
      B.w = turn * A.w;
      if (kind == 3) {
        // an edge of B just inside or outside A's boundary: B across A, its centre line
        // through the plane 1e-7 .. 1e-4 m from A's side edge
        const float off = std::pow(10.0f, uni(-7.0f, -4.0f)) * (uni(0, 1) < 0.5f ? -1.0f : 1.0f);
        const Vec3 edge = centre + A.w * (1.0f + off / std::max(A.w.norm(), 1e-6f));
        B.a = edge - 0.01f * n;
        B.b = edge + 0.01f * n;
        B.w = u * uni(0.0f, 0.01f);
      }
    }
    if (k % 7 == 0) A.w = Vec3::Zero();  // zero widths
    // every fifth pair a strip and a line (a section fading between strips and clusters)
    const bool b_line = k % 5 == 0;
    if (b_line) B.w = Vec3::Zero();
    // w must be ⊥ b − a
    const Vec3 ub = (B.b - B.a).normalized();
    B.w -= ub * B.w.dot(ub);
    HairSegments s;
    s.resize(2);
    const float exact =
        rectangleRectangle(stripVolume(A.a, A.b, A.w, 0.0f), stripVolume(B.a, B.b, B.w, 0.0f))
            .distance;
    const auto test = [&](float reach) {
      const Strip* st[2] = {&A, &B};
      for (int g = 0; g < 2; ++g) {
        s.setVolume(g, st[g]->a, st[g]->b, st[g]->w, 0.5f * reach);
        const Level level = g == 1 && b_line ? Level::Cluster : Level::Strip;
        s.level[g] = static_cast<std::uint8_t>(levelIndex(level));
        s.skeleton[g] = s.section[g] = g;
      }
      return overlapPair(s, 0, 1, c);
    };
    ++cases;
    // every pair overlaps a reach of 1 m: its distance, closest points and normal
    ASSERT_TRUE(test(1.0f)) << "case " << k;
    const float err = std::abs((c.distance + 1.0f) - exact);
    if (err > worst) worst = err, worst_kind = kind;
    EXPECT_LE(err, 1e-6f) << "case " << k << " kind " << kind << " exact " << exact;
    EXPECT_NEAR((c.on_b - c.on_a).norm(), c.distance + 1.0f, 1e-6f) << "case " << k;
    EXPECT_NEAR(c.normal.norm(), 1.0f, 1e-5f) << "case " << k;
    // the decision a little either side of the exact distance
    for (const float margin : {3e-5f, 1e-3f}) {
      EXPECT_TRUE(test(exact + margin)) << "case " << k << " kind " << kind << " exact " << exact;
      if (exact > margin) {
        EXPECT_FALSE(test(exact - margin)) << "case " << k << " kind " << kind;
        ++decided;
      }
    }
  }
  EXPECT_GT(decided, cases);
  std::printf("[ strip pairs in lanes ] %d cases, largest distance error %.3g m (kind %d)\n", cases,
              worst, worst_kind);
}

TEST(HairGrid, EmptyAndSingleScenes) {
  HairSegments s;
  HairGrid grid;
  std::vector<HairContact> found;
  GridStats stats;
  grid.findContacts(s, 0.0f, found, stats);
  EXPECT_TRUE(found.empty());
  s = randomScene(3, 1, 0.1f, 0.02f);
  grid.findContacts(s, 0.0f, found, stats);
  EXPECT_TRUE(found.empty());
}

}  // namespace
}  // namespace hairlod::collide
