#pragma once
// Eight float or int lanes (GCC/Clang vector extensions: one AVX register each, two SSE
// ones elsewhere) and the few lane-wise helpers the CPU strand path needs (strand_raster,
// strand_shading). Each lane does what the scalar code would; g++ turns the lane loops
// below into packed instructions (-fno-math-errno, -fno-trapping-math). The dynamics kernel
// has its own width-templated set (sim/simd.h): it is built once per instruction set.

#include <cmath>
#include <cstring>

namespace hairlod::render::vec8 {

typedef float v8f __attribute__((vector_size(32)));
typedef int v8i __attribute__((vector_size(32)));

inline v8f splat(float v) {
  return v8f{} + v;
}
inline v8f vmin(v8f a, v8f b) {
  return a < b ? a : b;
}
inline v8f vmax(v8f a, v8f b) {
  return a > b ? a : b;
}
inline v8f vclamp(v8f v, float lo, float hi) {
  return vmin(vmax(v, splat(lo)), splat(hi));
}
inline v8i vclamp(v8i v, int lo, int hi) {
  v = v < lo ? v8i{} + lo : v;
  return v > hi ? v8i{} + hi : v;
}
// the lanes' bits as the other type
inline v8i bitsOf(v8f x) {
  v8i r;
  std::memcpy(&r, &x, sizeof r);
  return r;
}
inline v8f fromBits(v8i x) {
  v8f r;
  std::memcpy(&r, &x, sizeof r);
  return r;
}
inline v8f vabs(v8f v) {
  return fromBits(bitsOf(v) & 0x7FFFFFFF);
}
// f applied to each lane
template <class F>
inline v8f lanewise(v8f x, F f) {
  v8f r;
  for (int l = 0; l < 8; ++l) r[l] = f(x[l]);
  return r;
}
inline v8f vsqrt(v8f x) {
  return lanewise(x, [](float v) { return std::sqrt(v); });
}
inline v8f vfloor(v8f x) {
  return lanewise(x, [](float v) { return std::floor(v); });
}
inline v8f vceil(v8f x) {
  return lanewise(x, [](float v) { return std::ceil(v); });
}
// toward zero, as a static_cast
inline v8i toInt(v8f x) {
  return __builtin_convertvector(x, v8i);
}
inline v8f toFloat(v8i x) {
  return __builtin_convertvector(x, v8f);
}

}  // namespace hairlod::render::vec8
