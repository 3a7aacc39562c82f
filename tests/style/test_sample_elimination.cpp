#include "style/sample_elimination.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace hairlod::style {
namespace {

// a uniform number in [0, 1) from the (standardised) mt19937 stream
double uniform(std::mt19937& rng) {
  return (rng() >> 8) * (1.0 / 16777216.0);
}

// n uniform points on the unit square, z = 0
std::vector<Vec3> randomSquare(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec3> p(n);
  for (Vec3& q : p) {
    const double x = uniform(rng);
    const double y = uniform(rng);
    q = Vec3(static_cast<float>(x), static_cast<float>(y), 0.0f);
  }
  return p;
}

// n uniform points on a sphere of the given radius
std::vector<Vec3> randomSphere(int n, double radius, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec3> p(n);
  for (Vec3& q : p) {
    const double z = 2.0 * uniform(rng) - 1.0;
    const double phi = 2.0 * kPi * uniform(rng);
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    q = (radius * Vec3d(s * std::cos(phi), s * std::sin(phi), z)).cast<float>();
  }
  return p;
}

// n uniform points in the unit cube
std::vector<Vec3> randomCube(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec3> p(n);
  for (Vec3& q : p) {
    const double x = uniform(rng);
    const double y = uniform(rng);
    const double z = uniform(rng);
    q = Vec3d(x, y, z).cast<float>();
  }
  return p;
}

std::vector<Vec3> pick(const std::vector<Vec3>& p, const std::vector<int>& indices) {
  std::vector<Vec3> out;
  out.reserve(indices.size());
  for (int i : indices) out.push_back(p[i]);
  return out;
}

// the slow reference for minimumSpacing
double bruteForceSpacing(const std::vector<Vec3>& p) {
  double best2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      best2 = std::min(best2, (p[i].cast<double>() - p[j].cast<double>()).squaredNorm());
    }
  }
  return std::sqrt(best2);
}

double rMax(double area, int count) {
  return std::sqrt(area / (2.0 * std::sqrt(3.0) * count));
}

// the slow reference for eliminateSamples: all pairs, and a linear search for the
// heaviest candidate (ties to the lower index) at every step
std::vector<int> bruteForceElimination(const std::vector<Vec3>& p, int count, double area) {
  const int m = static_cast<int>(p.size());
  const double r_max = rMax(area, count);
  const double r_min = r_max * (1.0 - std::pow(static_cast<double>(count) / m, 1.5)) * 0.65;
  const auto pairWeight = [&](int i, int j) {
    const double d2 = (p[i].cast<double>() - p[j].cast<double>()).squaredNorm();
    if (d2 >= 4.0 * r_max * r_max) return 0.0;
    return std::pow(1.0 - std::max(std::sqrt(d2), r_min) / (2.0 * r_max), 8.0);
  };
  std::vector<double> weight(m, 0.0);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      if (j != i) weight[i] += pairWeight(i, j);
    }
  }
  std::vector<bool> alive(m, true);
  for (int left = m; left > count; --left) {
    int heaviest = -1;
    for (int i = 0; i < m; ++i) {
      if (alive[i] && (heaviest < 0 || weight[i] > weight[heaviest])) heaviest = i;
    }
    alive[heaviest] = false;
    for (int j = 0; j < m; ++j) {
      if (alive[j]) weight[j] -= pairWeight(heaviest, j);
    }
  }
  std::vector<int> out;
  for (int i = 0; i < m; ++i) {
    if (alive[i]) out.push_back(i);
  }
  return out;
}

// how many indices two sorted index lists share
int sharedCount(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> both;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  return static_cast<int>(both.size());
}

TEST(SampleElimination, ReturnsExactCountOfUniqueSortedIndices) {
  const std::vector<Vec3> candidates = randomSquare(2000, 1);
  for (int count : {1, 7, 400, 1999}) {
    const std::vector<int> chosen = eliminateSamples(candidates, count, 1.0);
    ASSERT_EQ(static_cast<int>(chosen.size()), count);
    EXPECT_TRUE(std::is_sorted(chosen.begin(), chosen.end()));
    EXPECT_EQ(std::adjacent_find(chosen.begin(), chosen.end()), chosen.end());
    EXPECT_GE(chosen.front(), 0);
    EXPECT_LT(chosen.back(), static_cast<int>(candidates.size()));
  }
}

TEST(SampleElimination, IsDeterministic) {
  const std::vector<Vec3> candidates = randomSphere(6000, 0.09, 2);
  const double area = 4.0 * kPi * 0.09 * 0.09;
  const std::vector<int> a = eliminateSamples(candidates, 1200, area);
  const std::vector<int> b = eliminateSamples(candidates, 1200, area);
  EXPECT_EQ(a, b);

  // identical candidates tie everywhere; the lower index wins every tie
  const std::vector<Vec3> same(10, Vec3(0.5f, 0.5f, 0.0f));
  EXPECT_EQ(eliminateSamples(same, 3, 1.0), eliminateSamples(same, 3, 1.0));
  EXPECT_EQ(eliminateSamples(same, 3, 1.0).size(), 3u);
}

TEST(SampleElimination, BlueNoiseOnUnitSquare) {
  constexpr int kCount = 2000;
  const std::vector<Vec3> candidates = randomSquare(5 * kCount, 3);
  const std::vector<int> chosen = eliminateSamples(candidates, kCount, 1.0);
  const double spacing = minimumSpacing(pick(candidates, chosen));
  const double random_spacing =
      minimumSpacing(std::vector<Vec3>(candidates.begin(), candidates.begin() + kCount));
  EXPECT_GE(spacing, 2.5 * random_spacing);
  EXPECT_GE(spacing, 0.5 * rMax(1.0, kCount));
}

TEST(SampleElimination, BlueNoiseOnSphere) {
  constexpr int kCount = 2000;
  constexpr double kRadius = 0.09;
  const double area = 4.0 * kPi * kRadius * kRadius;
  const std::vector<Vec3> candidates = randomSphere(5 * kCount, kRadius, 4);
  const std::vector<int> chosen = eliminateSamples(candidates, kCount, area);
  const double spacing = minimumSpacing(pick(candidates, chosen));
  const double random_spacing =
      minimumSpacing(std::vector<Vec3>(candidates.begin(), candidates.begin() + kCount));
  EXPECT_GE(spacing, 2.5 * random_spacing);
  EXPECT_GE(spacing, 0.5 * rMax(area, kCount));
}

TEST(SampleElimination, MatchesBruteForceReference) {
  // a square, a sphere, and two squares 50 m apart (a sparse box: larger grid cells)
  std::vector<Vec3> two_patches = randomSquare(1500, 15);
  for (int i = 750; i < 1500; ++i) two_patches[i].z() = 50.0f;
  struct Case {
    std::vector<Vec3> candidates;
    int count;
    double area;
  };
  const std::vector<Case> cases = {
      {randomSquare(1500, 16), 300, 1.0},
      {randomSphere(1500, 0.09, 17), 300, 4.0 * kPi * 0.09 * 0.09},
      {two_patches, 300, 2.0},
  };
  for (const Case& c : cases) {
    const std::vector<int> fast = eliminateSamples(c.candidates, c.count, c.area);
    const std::vector<int> slow = bruteForceElimination(c.candidates, c.count, c.area);
    // sums taken in another order may flip a near-tie, so allow a few differences
    EXPECT_GE(sharedCount(fast, slow), c.count * 99 / 100);
  }
}

TEST(SampleElimination, AllCandidatesWhenCountIsSize) {
  const std::vector<Vec3> candidates = randomSquare(100, 5);
  const std::vector<int> chosen = eliminateSamples(candidates, 100, 1.0);
  ASSERT_EQ(chosen.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(chosen[i], i);
}

TEST(SampleElimination, InvalidArgumentsThrow) {
  const std::vector<Vec3> candidates = randomSquare(100, 6);
  EXPECT_THROW(eliminateSamples(candidates, 0, 1.0), std::invalid_argument);
  EXPECT_THROW(eliminateSamples(candidates, -3, 1.0), std::invalid_argument);
  EXPECT_THROW(eliminateSamples(candidates, 101, 1.0), std::invalid_argument);
  EXPECT_THROW(eliminateSamples({}, 1, 1.0), std::invalid_argument);
  EXPECT_THROW(eliminateSamples(candidates, 50, 0.0), std::invalid_argument);
  EXPECT_THROW(eliminateSamples(candidates, 50, -1.0), std::invalid_argument);
}

TEST(SampleElimination, MinimumSpacingMatchesBruteForce) {
  // below the brute-force limit, above it on a plane, in a volume and on a sphere
  const std::vector<std::vector<Vec3>> sets = {
      randomSquare(500, 7), randomCube(1000, 8),          randomSquare(4200, 9),
      randomCube(4500, 10), randomSphere(4200, 0.09, 11), randomSquare(4096, 12),
  };
  for (const std::vector<Vec3>& p : sets) {
    const double expected = bruteForceSpacing(p);
    EXPECT_NEAR(minimumSpacing(p), expected, 1e-12 * expected) << p.size() << " points";
  }
}

TEST(SampleElimination, MinimumSpacingEdgeCases) {
  EXPECT_EQ(minimumSpacing({}), std::numeric_limits<double>::infinity());
  EXPECT_EQ(minimumSpacing({Vec3(1, 2, 3)}), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(minimumSpacing({Vec3(0, 0, 0), Vec3(3, 4, 0)}), 5.0, 1e-12);

  // duplicates give zero, below and above the brute-force limit
  std::vector<Vec3> small = randomCube(100, 13);
  small.push_back(small[17]);
  EXPECT_EQ(minimumSpacing(small), 0.0);
  std::vector<Vec3> large = randomCube(5000, 14);
  large.push_back(large[4321]);
  EXPECT_EQ(minimumSpacing(large), 0.0);
  EXPECT_EQ(minimumSpacing(std::vector<Vec3>(5000, Vec3(1, 1, 1))), 0.0);
}

}  // namespace
}  // namespace hairlod::style
