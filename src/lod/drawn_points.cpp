#include "lod/drawn_points.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace hairlod::lod {

void drawnPoints(const SkeletonPool& pool, Level level, int s, const Vec3* x, const Mat3& rotation,
                 Vec3* out) {
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  if (n < 2) return;
  if (level == Level::Strand) {
    // the four-point scheme's inserted points (geom/subdivision_curve.h), ends reflected
    int k = 0;
    for (int i = 0; i + 1 < n; ++i) {
      const Vec3 a = i > 0 ? x[i - 1] : Vec3(2.0f * x[0] - x[1]);
      const Vec3 d = i + 2 < n ? x[i + 2] : Vec3(2.0f * x[n - 1] - x[n - 2]);
      out[k++] = (9.0f * (x[i] + x[i + 1]) - a - d) / 16.0f;
      out[k++] = x[i + 1];
    }
    return;
  }
  std::array<Frame, kMaxNodes> f;
  nodeFrames([&](int i) { return x[i]; }, n, rootFrame(pool, s, rotation), f.data());
  if (level == Level::Cluster) {
    int k = 0;
    for (int i = 1; i < n; ++i) {
      const float r = pool.radius[o + i];
      for (int c = 0; c < kTubeDirections; ++c) {
        const float a = static_cast<float>(2.0 * kPi) * static_cast<float>(c) /
                        static_cast<float>(kTubeDirections);
        out[k++] = x[i] + r * (std::cos(a) * f[i].x + std::sin(a) * f[i].y);
      }
    }
    return;
  }
  // strips: the edges as geometry's control points (node ∓ its half width)
  std::array<Vec3, kMaxNodes> h;
  for (int i = 0; i < n; ++i)
    h[i] = f[i].toWorld(pool.half_width.empty() ? Vec3(0, pool.radius[o + i], 0)
                                                : pool.half_width[o + i]);
  int k = 0;
  for (int i = 0; i + 1 < n; ++i) {
    // (the first segment's edge midpoints lie halfway to the root's edge, a chord of the
    // scalp: they are taken a quarter of the way from node 1's corners instead)
    const float t = i == 0 ? 0.25f : 0.5f;
    out[k++] = (1.0f - t) * (x[i + 1] - h[i + 1]) + t * (x[i] - h[i]);
    out[k++] = 0.5f * (x[i] + x[i + 1]);
    out[k++] = (1.0f - t) * (x[i + 1] + h[i + 1]) + t * (x[i] + h[i]);
    out[k++] = x[i + 1] - h[i + 1];
    out[k++] = x[i + 1];
    out[k++] = x[i + 1] + h[i + 1];
  }
}

}  // namespace hairlod::lod
