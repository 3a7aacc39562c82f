#include "style/grouping.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "style/head.h"

namespace hairlod::style {
namespace {

// synthetic roots with uniform s in [0, 2] and azimuth in [-π, π); only s and azimuth matter
std::vector<ScalpPoint> syntheticRoots(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> us(0.0f, 2.0f), ua(-3.14159f, 3.14159f);
  std::vector<ScalpPoint> roots(static_cast<std::size_t>(n));
  for (ScalpPoint& r : roots) {
    r.s = us(rng);
    r.azimuth = ua(rng);
    r.position = Vec3(r.azimuth, r.s, 0.0f);
    r.normal = Vec3::UnitZ();
    r.tangent = Vec3::UnitX();
  }
  return roots;
}

// the benchmark head's 8045 roots, sampled once
const std::vector<ScalpPoint>& benchmarkRoots() {
  static const std::vector<ScalpPoint> roots =
      sampleRoots(buildHead(HeadDesc{}, nullptr), HeadDesc{}, 8045, 1);
  return roots;
}

// every invariant groupStrands promises, for one input
void checkGrouping(const std::vector<ScalpPoint>& roots, int strips, int k, const Grouping& g) {
  const int n = static_cast<int>(roots.size());
  SCOPED_TRACE(std::to_string(n) + " roots, " + std::to_string(strips) + " strips × " +
               std::to_string(k));
  // exact counts
  ASSERT_EQ(g.stripCount(), strips);
  ASSERT_EQ(g.clusterCount(), strips * k);
  ASSERT_EQ(static_cast<int>(g.strip_begin.size()), strips + 1);
  ASSERT_EQ(static_cast<int>(g.strand_root.size()), n);
  EXPECT_EQ(g.strip_begin.front(), 0);
  EXPECT_EQ(g.strip_begin.back(), strips * k);
  EXPECT_EQ(g.cluster_begin.front(), 0);
  EXPECT_EQ(g.cluster_begin.back(), n);
  // every root used exactly once
  std::vector<int> used = g.strand_root;
  std::sort(used.begin(), used.end());
  std::vector<int> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  ASSERT_EQ(used, all);
  // rows: ordered, and bands in s (no root of a later row is closer to the parting)
  for (int st = 1; st < strips; ++st) EXPECT_GE(g.strip_ring[st], g.strip_ring[st - 1]);
  const int rows = g.strip_ring.back() + 1;
  std::vector<float> row_min(rows, 1e9f), row_max(rows, -1e9f);
  for (int st = 0; st < strips; ++st) {
    ASSERT_EQ(g.strip_begin[st + 1] - g.strip_begin[st], k) << "strip " << st;
    const int r = g.strip_ring[st];
    for (int s = g.cluster_begin[g.strip_begin[st]]; s < g.cluster_begin[g.strip_begin[st + 1]];
         ++s) {
      row_min[r] = std::min(row_min[r], roots[g.strand_root[s]].s);
      row_max[r] = std::max(row_max[r], roots[g.strand_root[s]].s);
    }
  }
  for (int r = 1; r < rows; ++r) EXPECT_LE(row_max[r - 1], row_min[r]) << "row " << r;
  // strips of a row hold equal strand counts (±1)
  for (int st = 1; st < strips; ++st)
    if (g.strip_ring[st] == g.strip_ring[st - 1]) {
      const int a = g.cluster_begin[g.strip_begin[st]] - g.cluster_begin[g.strip_begin[st - 1]];
      const int b = g.cluster_begin[g.strip_begin[st + 1]] - g.cluster_begin[g.strip_begin[st]];
      EXPECT_LE(std::abs(a - b), 1) << "strips " << st - 1 << ", " << st;
    }
  for (int st = 0; st < strips; ++st) {
    int lo = n, hi = 0;
    for (int c = g.strip_begin[st]; c < g.strip_begin[st + 1]; ++c) {
      const int size = g.cluster_begin[c + 1] - g.cluster_begin[c];
      ASSERT_GE(size, 1) << "cluster " << c << " is empty";
      lo = std::min(lo, size);
      hi = std::max(hi, size);
    }
    EXPECT_LE(hi - lo, 1) << "cluster sizes of strip " << st;
    // clusters are side by side in azimuth: no strand of a sibling lies inside a
    // cluster's azimuth range
    for (int c = g.strip_begin[st]; c < g.strip_begin[st + 1]; ++c) {
      float amin = 1e9f, amax = -1e9f;
      for (int s = g.cluster_begin[c]; s < g.cluster_begin[c + 1]; ++s) {
        amin = std::min(amin, roots[g.strand_root[s]].azimuth);
        amax = std::max(amax, roots[g.strand_root[s]].azimuth);
      }
      for (int o = g.strip_begin[st]; o < g.strip_begin[st + 1]; ++o) {
        if (o == c) continue;
        for (int s = g.cluster_begin[o]; s < g.cluster_begin[o + 1]; ++s) {
          const float a = roots[g.strand_root[s]].azimuth;
          EXPECT_FALSE(a > amin && a < amax)
              << "strand " << s << " of cluster " << o << " inside cluster " << c;
        }
      }
    }
  }
}

TEST(GroupStrands, BenchmarkHead) {
  const auto& roots = benchmarkRoots();
  const Grouping g = groupStrands(roots, 173, 3);
  checkGrouping(roots, 173, 3, g);
  EXPECT_EQ(g.clusterCount(), 519);
  // several rows, the rows nearer the hairline having more strips
  const int rows = g.strip_ring.back() + 1;
  EXPECT_GE(rows, 4);
  std::vector<int> per_row(rows, 0);
  for (int r : g.strip_ring) ++per_row[r];
  for (int r = 0; r < rows; ++r) EXPECT_GE(per_row[r], 1);
  EXPECT_GT(per_row.back(), per_row.front());
}

TEST(GroupStrands, SmallCases) {
  struct Case {
    int n, strips, k;
  };
  for (const Case& c : {Case{30, 10, 3}, Case{31, 10, 3}, Case{1, 1, 1}, Case{7, 1, 7},
                        Case{10, 3, 3}, Case{100, 50, 2}, Case{400, 20, 3}, Case{64, 16, 4}}) {
    const auto roots = syntheticRoots(c.n, 3 + c.n);
    const Grouping g = groupStrands(roots, c.strips, c.k);
    checkGrouping(roots, c.strips, c.k, g);
  }
  // exactly one strand per cluster when the counts are tight
  const auto roots = syntheticRoots(30, 1);
  const Grouping g = groupStrands(roots, 10, 3);
  for (int c = 0; c < g.clusterCount(); ++c)
    EXPECT_EQ(g.cluster_begin[c + 1] - g.cluster_begin[c], 1);
}

TEST(GroupStrands, RandomSizesAlwaysSplitExactly) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 60; ++trial) {
    const int k = 1 + static_cast<int>(rng() % 4);
    const int strips = 1 + static_cast<int>(rng() % 60);
    const int n = strips * k + static_cast<int>(rng() % 200);
    const auto roots = syntheticRoots(n, trial);
    Grouping g;
    ASSERT_NO_THROW(g = groupStrands(roots, strips, k)) << n << " " << strips << " " << k;
    checkGrouping(roots, strips, k, g);
  }
}

TEST(GroupStrands, Deterministic) {
  const auto roots = syntheticRoots(500, 4);
  const Grouping a = groupStrands(roots, 25, 3);
  const Grouping b = groupStrands(roots, 25, 3);
  EXPECT_EQ(a.strand_root, b.strand_root);
  EXPECT_EQ(a.cluster_begin, b.cluster_begin);
  EXPECT_EQ(a.strip_begin, b.strip_begin);
  EXPECT_EQ(a.strip_ring, b.strip_ring);
}

TEST(GroupStrands, InvalidInputThrows) {
  const auto roots = syntheticRoots(20, 2);
  EXPECT_THROW(groupStrands(roots, 0, 3), std::invalid_argument);
  EXPECT_THROW(groupStrands(roots, 5, 0), std::invalid_argument);
  EXPECT_THROW(groupStrands(roots, -1, 3), std::invalid_argument);
  EXPECT_THROW(groupStrands(roots, 7, 3), std::invalid_argument);  // 21 > 20
  EXPECT_THROW(groupStrands({}, 1, 1), std::invalid_argument);
  EXPECT_NO_THROW(groupStrands(roots, 10, 2));  // 20 = 20
}

}  // namespace
}  // namespace hairlod::style
