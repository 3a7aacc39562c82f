#pragma once
// The dynamics kernel's lanes: kW-wide float and int vectors (core/lanes.h at the kernel's
// width) and the few maths functions it needs beyond core's, written so that each lane does
// exactly what a scalar would do: results do not depend on how blocks are spread over
// threads.

#include <cmath>

#include <immintrin.h>

#include "core/lanes.h"
#include "core/model.h"

#ifndef HAIRLOD_SIMD_WIDTH
#error "simd.h is for the dynamics kernel: HAIRLOD_SIMD_WIDTH must be defined"
#endif

namespace hairlod::sim {

/// Lanes per vector: 8 (AVX2) or 16 (AVX-512); a dynamics block of kLanes skeletons is
/// processed as kLanes / kW packs.
constexpr int kW = HAIRLOD_SIMD_WIDTH;
static_assert(kLanes % kW == 0, "a block must split into whole packs");

typedef lanes::Floats<kW> FloatV;
typedef lanes::Ints<kW> IntV;

using lanes::gather;
using lanes::vabs;
using lanes::vmax;
using lanes::vmin;
using lanes::vrsqrt;
using lanes::vsqrt;

inline FloatV splat(float s) {
  return lanes::splat<kW>(s);
}

/// 1/x: the hardware estimate refined by one Newton step (relative error about 1e-7).
inline FloatV vrcp(FloatV x) {
  FloatV y;
#if HAIRLOD_SIMD_WIDTH == 16
  y = (FloatV)_mm512_maskz_rcp14_ps(0xFFFF, (__m512)x);
#elif HAIRLOD_SIMD_WIDTH == 8
  y = (FloatV)_mm256_rcp_ps((__m256)x);
#else
  return 1.0f / x;
#endif
  return y * (2.0f - x * y);
}

inline bool anyTrue(IntV m) {
#if HAIRLOD_SIMD_WIDTH == 16
  return _mm512_test_epi32_mask((__m512i)m, (__m512i)m) != 0;
#elif HAIRLOD_SIMD_WIDTH == 8
  return _mm256_testz_si256((__m256i)m, (__m256i)m) == 0;
#else
  int any = 0;
  for (int l = 0; l < kW; ++l) any |= m[l];
  return any != 0;
#endif
}

/// Lanes whose value is finite (x − x is 0 for a finite x and NaN otherwise).
inline IntV finite(FloatV x) {
  return (x - x) == 0.0f;
}

/// sin(x) for |x| < 1e5, error below 1e-6: reduction to [-π/2, π/2] and an odd Taylor
/// polynomial of degree 11. Branch-free, so it vectorises.
inline FloatV vsin(FloatV x) {
  constexpr float kTwoPi = 6.28318530717958647692f, kInvTwoPi = 0.15915494309189533577f;
  constexpr float kPiF = 3.14159265358979323846f, kHalfPi = 1.57079632679489661923f;
  FloatV q = x * kInvTwoPi;
  FloatV rq;
  for (int l = 0; l < kW; ++l) rq[l] = std::nearbyint(q[l]);
  FloatV y = x - rq * kTwoPi;      // [-π, π]
  y = y > kHalfPi ? kPiF - y : y;  // fold into [-π/2, π/2]
  y = y < -kHalfPi ? -kPiF - y : y;
  const FloatV y2 = y * y;
  FloatV p = splat(-2.5052108e-8f);  // -1/11!
  p = p * y2 + 2.7557319e-6f;        //  1/9!
  p = p * y2 - 1.9841270e-4f;        // -1/7!
  p = p * y2 + 8.3333333e-3f;        //  1/5!
  p = p * y2 - 1.6666667e-1f;        // -1/3!
  return y + y * y2 * p;
}

}  // namespace hairlod::sim
