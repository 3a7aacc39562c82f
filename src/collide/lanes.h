#pragma once
// Eight pairs of segment cores at once, in float lanes (GCC vector extensions: AVX2 where the
// build has it, else what the compiler makes of them): the hair grid's test of two lines and
// the response's rest overlap share these, so that a distance is computed one way wherever
// it is computed in lanes.
#include <immintrin.h>

#include <cmath>

namespace hairlod::collide::lanes {

typedef float F8 __attribute__((vector_size(32)));
typedef int I8 __attribute__((vector_size(32)));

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

/// v clamped to [0, 1] lane by lane (a NaN to 0).
inline F8 clamp01(F8 v) {
  v = v > 0.0f ? v : F8{};
  return v < 1.0f ? v : F8{} + 1.0f;
}

/// The closest points of segments p1 + s·d1 and p2 + t·d2 (s, t in [0, 1]; each argument
/// three lanes of x, y, z), by Ericson §5.1.9 in float, lane by lane.
struct ClosestLines {
  F8 s, t;      // the closest parameters
  F8 pa[3];     // p1 + s·d1
  F8 pb[3];     // p2 + t·d2
  F8 diff[3];   // pb − pa
  F8 distance;  // |pb − pa|
  // lanes where float picks s and t well: not too near parallel, neither segment too short
  // (elsewhere the results are anything: the caller takes the exact distance in double)
  I8 valid;
};

inline ClosestLines closestLines(const F8 p1[3], const F8 d1[3], const F8 p2[3], const F8 d2[3]) {
  F8 r[3];
  for (int x = 0; x < 3; ++x) r[x] = p1[x] - p2[x];
  const F8 aa = dot3(d1, d1), ee = dot3(d2, d2), bb = dot3(d1, d2);
  const F8 cc = dot3(d1, r), ff = dot3(d2, r);
  const F8 denom = aa * ee - bb * bb;
  ClosestLines out;
  out.valid = (aa > 1e-14f) & (ee > 1e-14f) & (denom >= 1e-4f * aa * ee);
  // (the lanes that are not valid may divide by zero here: their results are not used)
  F8 s = clamp01((bb * ff - cc * ee) / denom);
  F8 t = (bb * s + ff) / ee;
  const I8 below = (t < 0.0f), above = (t > 1.0f);
  s = below ? clamp01(-cc / aa) : above ? clamp01((bb - cc) / aa) : s;
  t = below ? F8{} : above ? F8{} + 1.0f : t;
  for (int x = 0; x < 3; ++x) {
    out.pa[x] = p1[x] + s * d1[x];
    out.pb[x] = p2[x] + t * d2[x];
    out.diff[x] = out.pb[x] - out.pa[x];
  }
  const F8 dd = dot3(out.diff, out.diff);
  for (int k = 0; k < 8; ++k) out.distance[k] = std::sqrt(dd[k]);
  out.s = s;
  out.t = t;
  return out;
}

}  // namespace hairlod::collide::lanes
