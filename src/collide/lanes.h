#pragma once
// Eight pairs of segment cores at once, in float lanes (core/lanes.h): the hair grid's test of
// two lines and the response's rest overlap share this kernel, so that a distance is computed
// one way wherever it is computed in lanes.
#include <cmath>

#include "core/lanes.h"

namespace hairlod::collide::lanes {

using hairlod::lanes::clamp01;
using hairlod::lanes::dot3;
using hairlod::lanes::F8;
using hairlod::lanes::I8;
using hairlod::lanes::maskBits;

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
