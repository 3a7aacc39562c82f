#pragma once
// Lanes: W floats or ints in one vector (GCC/Clang vector extensions; eight are one AVX
// register, sixteen one AVX-512 register) and the lane-wise helpers every layer uses: the
// collide layer's eight-pair tests (collide/lanes.h), the CPU strand renderer (render/vec8.h)
// and the dynamics kernel, built once per instruction set at its own width (sim/simd.h).
// Each lane does what the scalar code would, so a result does not depend on which lanes it
// shares; g++ turns the lane loops below into packed instructions (-fno-math-errno,
// -fno-trapping-math).
#include <immintrin.h>

#include <cmath>
#include <cstring>
#include <type_traits>

namespace hairlod::lanes {

template <int W>
struct Of {
  typedef float Floats __attribute__((vector_size(W * sizeof(float))));
  typedef int Ints __attribute__((vector_size(W * sizeof(int))));
};
/// W float lanes, W int lanes.
template <int W>
using Floats = typename Of<W>::Floats;
template <int W>
using Ints = typename Of<W>::Ints;

typedef Floats<8> F8;
typedef Ints<8> I8;

/// The lanes of a lane type.
template <class V>
constexpr int kWidth = static_cast<int>(sizeof(V) / sizeof(float));
template <class V>
concept FloatLanes = std::is_same_v<V, Floats<kWidth<V>>>;
template <class V>
concept IntLanes = std::is_same_v<V, Ints<kWidth<V>>>;

/// v in every lane.
template <int W = 8>
inline Floats<W> splat(float v) {
  return Floats<W>{} + v;
}

template <FloatLanes V>
inline V vmin(V a, V b) {
  return a < b ? a : b;
}
template <FloatLanes V>
inline V vmax(V a, V b) {
  return a > b ? a : b;
}
/// v clamped to [lo, hi] lane by lane (a NaN to lo).
template <FloatLanes V>
inline V vclamp(V v, float lo, float hi) {
  return vmin(vmax(v, splat<kWidth<V>>(lo)), splat<kWidth<V>>(hi));
}
/// v clamped to [0, 1] lane by lane (a NaN to 0).
template <FloatLanes V>
inline V clamp01(V v) {
  return vclamp(v, 0.0f, 1.0f);
}

/// The lanes' bits as the other type.
template <FloatLanes V>
inline Ints<kWidth<V>> bitsOf(V x) {
  Ints<kWidth<V>> r;
  std::memcpy(&r, &x, sizeof r);
  return r;
}
template <IntLanes I>
inline Floats<kWidth<I>> fromBits(I x) {
  Floats<kWidth<I>> r;
  std::memcpy(&r, &x, sizeof r);
  return r;
}

/// |v| lane by lane (the sign bit cleared).
template <FloatLanes V>
inline V vabs(V v) {
  return fromBits(bitsOf(v) & 0x7FFFFFFF);
}

/// f applied to each lane.
template <FloatLanes V, class F>
inline V lanewise(V x, F f) {
  V r;
  for (int l = 0; l < kWidth<V>; ++l) r[l] = f(x[l]);
  return r;
}
template <FloatLanes V>
inline V vsqrt(V x) {
  return lanewise(x, [](float v) { return std::sqrt(v); });
}

/// 1/√x for x > 0: the hardware estimate refined by one Newton step (relative error about
/// 1e-7, like a float division), much cheaper than a square root and a division.
template <FloatLanes V>
inline V vrsqrt(V x) {
#if defined(__AVX512F__)
  if constexpr (kWidth<V> == 16) {
    const V y = (V)_mm512_maskz_rsqrt14_ps(0xFFFF, (__m512)x);
    return y * (1.5f - 0.5f * x * y * y);
  }
#endif
#if defined(__AVX__)
  if constexpr (kWidth<V> == 8) {
    const V y = (V)_mm256_rsqrt_ps((__m256)x);
    return y * (1.5f - 0.5f * x * y * y);
  }
#endif
  return lanewise(x, [](float v) { return 1.0f / std::sqrt(v); });
}

/// base[idx[l]] for every lane (a hardware gather where there is one).
template <IntLanes I>
inline Floats<kWidth<I>> gather(const float* base, I idx) {
  typedef Floats<kWidth<I>> V;
#if defined(__AVX512F__)
  if constexpr (kWidth<I> == 16)
    return (V)_mm512_mask_i32gather_ps(_mm512_setzero_ps(), 0xFFFF, (__m512i)idx, base, 4);
#endif
#if defined(__AVX2__)
  if constexpr (kWidth<I> == 8) return (V)_mm256_i32gather_ps(base, (__m256i)idx, 4);
#endif
  V r;
  for (int l = 0; l < kWidth<I>; ++l) r[l] = base[idx[l]];
  return r;
}

/// Bit k set where lane k of the mask is.
inline unsigned maskBits(I8 mask) {
#if defined(__AVX__)
  return static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(mask)));
#else
  unsigned bits = 0;
  for (int k = 0; k < 8; ++k) bits |= (mask[k] & 1u) << k;
  return bits;
#endif
}

/// x·y for three lanes each (x, y, z).
inline F8 dot3(const F8* x, const F8* y) {
  return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

}  // namespace hairlod::lanes
