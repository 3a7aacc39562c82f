#pragma once
// The random numbers the collide tests draw their cases from (each test file adds the
// shapes it needs on top).
#include <cmath>
#include <random>

#include "core/types.h"

namespace hairlod::test {

class Random {
 public:
  explicit Random(unsigned seed) : rng_(seed) {}
  float uni(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng_); }
  int index(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  bool chance(float p) { return uni(0.0f, 1.0f) < p; }
  float logUni(float lo, float hi) { return lo * std::pow(hi / lo, uni(0.0f, 1.0f)); }
  /// A unit vector, uniform over directions.
  Vec3 dir() {
    for (;;) {
      const Vec3 v{uni(-1, 1), uni(-1, 1), uni(-1, 1)};
      const float n = v.norm();
      if (n > 0.1f && n <= 1.0f) return v / n;
    }
  }
  /// A unit vector perpendicular to u.
  Vec3 perp(const Vec3& u) {
    for (;;) {
      const Vec3 w = u.cross(dir());
      if (w.norm() > 0.1f) return w.normalized();
    }
  }

 private:
  std::mt19937 rng_;
};

}  // namespace hairlod::test
