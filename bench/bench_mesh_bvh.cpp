// The head's collision hierarchy (collide/mesh_bvh): point and segment queries near the
// surface of the built-in head (3968 triangles), as the head collision makes them for every
// hair node and segment of every frame, with and without a hint.
//   bench_mesh_bvh [--benchmark_filter=...]
// Arg: the query's max_distance in mm (0: unbounded, the nearest triangle anywhere).
// Queries: points from 1 mm inside to 10 mm outside the surface; segments of 5–20 mm (a
// hair segment) starting there, in random directions (about a quarter cross the surface), or
// along the surface within ±15° (SegmentAlong, hair lying on the head). The good hint is the
// triangle that the same query, moved by up to 1 mm (last frame), found; each run cycles
// through 4096 queries, so the time is per query.

#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "collide/mesh_bvh.h"
#include "style/head.h"

namespace {

using namespace hairlod;
using namespace hairlod::collide;

constexpr int kQueries = 4096;  // a power of two

struct Setup {
  TriangleMesh mesh;
  MeshBvh bvh;
  std::vector<Vec3> a, b;     // (kQueries) point = a; segment = a–b, in a random direction
  std::vector<Vec3> b_along;  // (kQueries) segment a–b_along, along the surface (±15°)
  std::vector<int> point_hint, segment_hint, along_hint;  // (kQueries) last frame's triangle
};

const Setup& setup() {
  static const Setup s = [] {
    Setup out;
    out.mesh = style::proceduralHead();
    out.bvh.build(out.mesh);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const auto dir = [&] {
      for (;;) {
        Vec3 v;
        for (int i = 0; i < 3; ++i) v[i] = 2 * u01(rng) - 1;
        if (v.norm() > 0.1f && v.norm() <= 1.0f) return Vec3(v.normalized());
      }
    };
    // triangles by area, so that the points cover the surface evenly
    std::vector<double> cdf;
    double area = 0;
    for (const auto& t : out.mesh.triangles) {
      const Vec3 &p = out.mesh.positions[t[0]], &q = out.mesh.positions[t[1]],
                 &r = out.mesh.positions[t[2]];
      area += 0.5 * (q - p).cross(r - p).norm();
      cdf.push_back(area);
    }
    for (int i = 0; i < kQueries; ++i) {
      const double x = u01(rng) * area;
      const int t = static_cast<int>(std::lower_bound(cdf.begin(), cdf.end(), x) - cdf.begin());
      const auto& tri = out.mesh.triangles[std::min<std::size_t>(t, cdf.size() - 1)];
      float w1 = u01(rng), w2 = u01(rng);
      if (w1 + w2 > 1) {
        w1 = 1 - w1;
        w2 = 1 - w2;
      }
      const Vec3& p0 = out.mesh.positions[tri[0]];
      const Vec3 on =
          p0 + w1 * (out.mesh.positions[tri[1]] - p0) + w2 * (out.mesh.positions[tri[2]] - p0);
      const Vec3 n =
          (out.mesh.positions[tri[1]] - p0).cross(out.mesh.positions[tri[2]] - p0).normalized();
      // (one draw per statement: the order of draws within an expression is unspecified)
      const float height = -0.001f + 0.011f * u01(rng);
      const float length = 0.005f + 0.015f * u01(rng);
      const Vec3 a = on + height * n;
      const Vec3 b = a + length * dir();
      const Vec3 tangent = n.cross(dir()).normalized();
      const float tilt = std::tan(static_cast<float>(degToRad(15.0)) * (2.0f * u01(rng) - 1.0f));
      const Vec3 b_along = a + length * (tangent + tilt * n).normalized();
      out.a.push_back(a);
      out.b.push_back(b);
      out.b_along.push_back(b_along);
      // last frame: the same query moved by up to 1 mm
      const float shift = 0.001f * u01(rng);
      const Vec3 moved = shift * dir();
      MeshContact c;
      const float inf = std::numeric_limits<float>::infinity();
      out.point_hint.push_back(out.bvh.closestToPoint(a + moved, inf, c) ? c.triangle : -1);
      out.segment_hint.push_back(out.bvh.closestToSegment(a + moved, b + moved, inf, c) ? c.triangle
                                                                                        : -1);
      out.along_hint.push_back(
          out.bvh.closestToSegment(a + moved, b_along + moved, inf, c) ? c.triangle : -1);
    }
    return out;
  }();
  return s;
}

float maxDistance(const benchmark::State& bs) {
  return bs.range(0) == 0 ? std::numeric_limits<float>::infinity()
                          : 1e-3f * static_cast<float>(bs.range(0));
}

template <bool kHint>
void pointQueries(benchmark::State& bs) {
  const Setup& s = setup();
  const float max_distance = maxDistance(bs);
  int i = 0, found = 0;
  MeshContact c;
  for (auto _ : bs) {
    const int k = i++ & (kQueries - 1);
    found += s.bvh.closestToPoint(s.a[k], max_distance, c, kHint ? s.point_hint[k] : -1);
    benchmark::DoNotOptimize(c);
  }
  bs.counters["found"] = static_cast<double>(found) / static_cast<double>(bs.iterations());
}

template <bool kHint, bool kAlong>
void segmentQueries(benchmark::State& bs) {
  const Setup& s = setup();
  const float max_distance = maxDistance(bs);
  const std::vector<Vec3>& b = kAlong ? s.b_along : s.b;
  const std::vector<int>& hint = kAlong ? s.along_hint : s.segment_hint;
  int i = 0, found = 0;
  MeshContact c;
  for (auto _ : bs) {
    const int k = i++ & (kQueries - 1);
    found += s.bvh.closestToSegment(s.a[k], b[k], max_distance, c, kHint ? hint[k] : -1);
    benchmark::DoNotOptimize(c);
  }
  bs.counters["found"] = static_cast<double>(found) / static_cast<double>(bs.iterations());
}

void BM_PointHint(benchmark::State& bs) {
  pointQueries<true>(bs);
}
void BM_PointNoHint(benchmark::State& bs) {
  pointQueries<false>(bs);
}
void BM_SegmentHint(benchmark::State& bs) {
  segmentQueries<true, false>(bs);
}
void BM_SegmentNoHint(benchmark::State& bs) {
  segmentQueries<false, false>(bs);
}
void BM_SegmentAlongHint(benchmark::State& bs) {
  segmentQueries<true, true>(bs);
}
void BM_SegmentAlongNoHint(benchmark::State& bs) {
  segmentQueries<false, true>(bs);
}
BENCHMARK(BM_PointHint)->Arg(0)->Arg(10)->Arg(2);
BENCHMARK(BM_PointNoHint)->Arg(0)->Arg(10)->Arg(2);
BENCHMARK(BM_SegmentHint)->Arg(0)->Arg(10)->Arg(2);
BENCHMARK(BM_SegmentNoHint)->Arg(0)->Arg(10)->Arg(2);
BENCHMARK(BM_SegmentAlongHint)->Arg(0)->Arg(10)->Arg(2);
BENCHMARK(BM_SegmentAlongNoHint)->Arg(0)->Arg(10)->Arg(2);

// The brute force over every triangle, for scale.
void BM_PointBruteForce(benchmark::State& bs) {
  const Setup& s = setup();
  int i = 0;
  for (auto _ : bs)
    benchmark::DoNotOptimize(s.bvh.signedDistanceBruteForce(s.a[i++ & (kQueries - 1)]));
}
BENCHMARK(BM_PointBruteForce);

// Building the hierarchy of the built-in head.
void BM_Build(benchmark::State& bs) {
  const Setup& s = setup();
  for (auto _ : bs) {
    MeshBvh bvh;
    bvh.build(s.mesh);
    benchmark::DoNotOptimize(bvh.nodeCount());
  }
}
BENCHMARK(BM_Build)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
