#pragma once
// C¹ interpolation of keyframed values in time (head motion, camera path).

#include <algorithm>
#include <vector>

namespace hairlod {

/// Cubic Hermite between p1 (at t1) and p2 (at t2) with Catmull–Rom tangents scaled to
/// the real key times, so that the curve is C¹ in time even for unevenly spaced keys. A
/// missing neighbour (t0 == t1 or t3 == t2) gives a zero tangent: the first and last keys
/// are held, so the curve arrives at them at rest.
template <class V>
V hermite(const V& p0, const V& p1, const V& p2, const V& p3, double t0, double t1, double t2,
          double t3, double t) {
  const double h = t2 - t1, s = (t - t1) / h, s2 = s * s, s3 = s2 * s;
  const V m1 = t1 > t0 ? V((p2 - p0) / (t2 - t0)) : V(p1 * 0.0);
  const V m2 = t3 > t2 ? V((p3 - p1) / (t3 - t1)) : V(p1 * 0.0);
  return (2 * s3 - 3 * s2 + 1) * p1 + (s3 - 2 * s2 + s) * h * m1 + (-2 * s3 + 3 * s2) * p2 +
         (s3 - s2) * h * m2;
}

/// The value at time t of keys (each with a `time` member, increasing), where value(key)
/// gives the interpolated quantity. Before the first and after the last key it is held.
template <class Key, class ValueFn>
auto sampleKeys(const std::vector<Key>& keys, double t, ValueFn value) {
  const int n = static_cast<int>(keys.size());
  auto val = [&](int i) { return value(keys[std::clamp(i, 0, n - 1)]); };
  if (n == 1 || t <= keys[0].time) return val(0);
  if (t >= keys[n - 1].time) return val(n - 1);
  int i = static_cast<int>(std::upper_bound(keys.begin(), keys.end(), t,
                                            [](double v, const Key& k) { return v < k.time; }) -
                           keys.begin()) -
          1;
  i = std::clamp(i, 0, n - 2);
  auto time = [&](int j) { return static_cast<double>(keys[std::clamp(j, 0, n - 1)].time); };
  const double t0 = i > 0 ? time(i - 1) : time(i), t3 = i + 2 < n ? time(i + 2) : time(i + 1);
  return hermite(val(i - 1), val(i), val(i + 1), val(i + 2), t0, time(i), time(i + 1), t3, t);
}

}  // namespace hairlod
