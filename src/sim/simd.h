#pragma once
// A kLanes-wide float vector (GCC/Clang vector extension) and the few maths functions the
// dynamics kernels need, written so that each lane does exactly what a scalar would do:
// results do not depend on how blocks are spread over threads.

#include <cmath>

#include "core/model.h"

#if defined(__AVX__)
#include <immintrin.h>
#endif

namespace hairlod::sim {

typedef float FloatV __attribute__((vector_size(kLanes * sizeof(float))));
typedef int IntV __attribute__((vector_size(kLanes * sizeof(int))));

inline FloatV splat(float s) { return FloatV{} + s; }

inline FloatV vsqrt(FloatV x) {
#if defined(__AVX__)
  if constexpr (kLanes == 8) return (FloatV)_mm256_sqrt_ps((__m256)x);
#endif
  FloatV r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(x[l]);
  return r;
}

inline FloatV vmax(FloatV a, FloatV b) { return a > b ? a : b; }
inline FloatV vmin(FloatV a, FloatV b) { return a < b ? a : b; }
inline FloatV vabs(FloatV a) { return a < 0 ? -a : a; }

inline float hmax(FloatV a, int lanes) {
  float m = a[0];
  for (int l = 1; l < lanes; ++l) m = a[l] > m ? a[l] : m;
  return m;
}

/// sin(x) for |x| < 1e5, error below 1e-6: reduction to [-π/2, π/2] and an odd Taylor
/// polynomial of degree 11. Branch-free, so it vectorises.
inline FloatV vsin(FloatV x) {
  constexpr float kTwoPi = 6.28318530717958647692f, kInvTwoPi = 0.15915494309189533577f;
  constexpr float kPiF = 3.14159265358979323846f, kHalfPi = 1.57079632679489661923f;
  FloatV q = x * kInvTwoPi;
  FloatV rq;
  for (int l = 0; l < kLanes; ++l) rq[l] = std::nearbyint(q[l]);
  FloatV y = x - rq * kTwoPi;                   // [-π, π]
  y = y > kHalfPi ? kPiF - y : y;               // fold into [-π/2, π/2]
  y = y < -kHalfPi ? -kPiF - y : y;
  const FloatV y2 = y * y;
  FloatV p = splat(-2.5052108e-8f);             // -1/11!
  p = p * y2 + 2.7557319e-6f;                   //  1/9!
  p = p * y2 - 1.9841270e-4f;                   // -1/7!
  p = p * y2 + 8.3333333e-3f;                   //  1/5!
  p = p * y2 - 1.6666667e-1f;                   // -1/3!
  return y + y * y2 * p;
}

}  // namespace hairlod::sim
