#pragma once
// The raster helpers of the CPU strand path (strand_raster, strand_shading) over eight float
// or int lanes (core/lanes.h, which holds the lane types and the helpers every layer uses):
// rounding to whole pixels and conversions between float and int lanes.

#include <cmath>

#include "core/lanes.h"

namespace hairlod::render::vec8 {

using hairlod::lanes::F8;
using hairlod::lanes::I8;
using hairlod::lanes::vclamp;  // (the float lanes' overload beside the int lanes' below)

inline I8 vclamp(I8 v, int lo, int hi) {
  v = v < lo ? I8{} + lo : v;
  return v > hi ? I8{} + hi : v;
}
inline F8 vfloor(F8 x) {
  return hairlod::lanes::lanewise(x, [](float v) { return std::floor(v); });
}
inline F8 vceil(F8 x) {
  return hairlod::lanes::lanewise(x, [](float v) { return std::ceil(v); });
}
// toward zero, as a static_cast
inline I8 toInt(F8 x) {
  return __builtin_convertvector(x, I8);
}
inline F8 toFloat(I8 x) {
  return __builtin_convertvector(x, F8);
}

}  // namespace hairlod::render::vec8
