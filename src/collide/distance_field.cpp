#include "collide/distance_field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hairlod::collide {

void DistanceField::build(const TriangleMesh& mesh, const MeshBvh& bvh, float spacing, float band) {
  d_.clear();
  n_[0] = n_[1] = n_[2] = 0;
  Vec3 lo, hi;
  if (bvh.empty() || !mesh.bounds(lo, hi) || !(spacing > 0.0f) || !(band > 0.0f)) return;
  band_ = band;
  lo_ = lo;
  hi_ = hi;
  origin_ = lo - Vec3::Constant(band);
  const Vec3 extent = hi - lo + Vec3::Constant(2.0f * band);
  h_ = spacing;
  for (;;) {
    double count = 1.0;
    for (int a = 0; a < 3; ++a) {
      n_[a] = std::max(2, static_cast<int>(std::ceil(extent[a] / h_)) + 1);
      count *= n_[a];
    }
    if (count <= kMaxVertices) break;
    h_ *= 1.25f;
  }
  inv_h_ = 1.0f / h_;
  const float kFarMark = std::numeric_limits<float>::quiet_NaN();
  d_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], kFarMark);
  // the vertices within band: exact, signed (each query exact, so the order and the hints,
  // the last triangle found along the row, change the cost only)
  tbb::parallel_for(tbb::blocked_range<int>(0, n_[2]), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k != r.end(); ++k)
      for (int j = 0; j < n_[1]; ++j) {
        int hint = -1;
        for (int i = 0; i < n_[0]; ++i) {
          MeshContact hit;
          if (!bvh.closestToPoint(vertexPosition(i, j, k), band, hit, hint)) continue;
          hint = hit.triangle;
          d_[index(i, j, k)] = hit.inside ? -hit.distance : hit.distance;
        }
      }
  });
  // the far vertices: outside where a path of far vertices reaches the boundary
  std::vector<std::size_t> queue;
  const auto reach = [&](int i, int j, int k) {
    float& v = d_[index(i, j, k)];
    if (!std::isnan(v)) return;
    v = band;
    queue.push_back(index(i, j, k));
  };
  for (int k = 0; k < n_[2]; ++k)
    for (int j = 0; j < n_[1]; ++j)
      for (int i = 0; i < n_[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == n_[0] - 1 || j == n_[1] - 1 || k == n_[2] - 1)
          reach(i, j, k);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const std::size_t id = queue[q];
    const int i = static_cast<int>(id % n_[0]), j = static_cast<int>((id / n_[0]) % n_[1]),
              k = static_cast<int>(id / (static_cast<std::size_t>(n_[0]) * n_[1]));
    if (i > 0) reach(i - 1, j, k);
    if (i + 1 < n_[0]) reach(i + 1, j, k);
    if (j > 0) reach(i, j - 1, k);
    if (j + 1 < n_[1]) reach(i, j + 1, k);
    if (k > 0) reach(i, j, k - 1);
    if (k + 1 < n_[2]) reach(i, j, k + 1);
  }
  for (float& v : d_)
    if (std::isnan(v)) v = -band;
}

bool DistanceField::cellOf(const Vec3& p, int& i, int& j, int& k, Vec3& f) const {
  f = (p - origin_) * inv_h_;
  // outside the grid (or not a number): farther than band from the mesh
  if (!(f.x() >= 0.0f && f.y() >= 0.0f && f.z() >= 0.0f && f.x() <= static_cast<float>(n_[0] - 1) &&
        f.y() <= static_cast<float>(n_[1] - 1) && f.z() <= static_cast<float>(n_[2] - 1)))
    return false;
  i = std::min(static_cast<int>(f.x()), n_[0] - 2);
  j = std::min(static_cast<int>(f.y()), n_[1] - 2);
  k = std::min(static_cast<int>(f.z()), n_[2] - 2);
  return true;
}

float DistanceField::sample(const Vec3& p, Vec3& gradient) const {
  gradient = Vec3::Zero();
  if (empty()) return std::numeric_limits<float>::infinity();
  int i, j, k;
  Vec3 f;
  if (!cellOf(p, i, j, k, f)) return band_;
  const float tx = f.x() - static_cast<float>(i), ty = f.y() - static_cast<float>(j),
              tz = f.z() - static_cast<float>(k);
  const std::size_t o = index(i, j, k), sy = static_cast<std::size_t>(n_[0]),
                    sz = static_cast<std::size_t>(n_[0]) * n_[1];
  const float c000 = d_[o], c100 = d_[o + 1], c010 = d_[o + sy], c110 = d_[o + sy + 1];
  const float c001 = d_[o + sz], c101 = d_[o + sz + 1], c011 = d_[o + sz + sy],
              c111 = d_[o + sz + sy + 1];
  // along x on the cell's four x edges, then y, then z
  const float x00 = c000 + tx * (c100 - c000), x10 = c010 + tx * (c110 - c010);
  const float x01 = c001 + tx * (c101 - c001), x11 = c011 + tx * (c111 - c011);
  const float y0 = x00 + ty * (x10 - x00), y1 = x01 + ty * (x11 - x01);
  const float dx0 = (1 - ty) * (c100 - c000) + ty * (c110 - c010);
  const float dx1 = (1 - ty) * (c101 - c001) + ty * (c111 - c011);
  gradient =
      inv_h_ * Vec3((1 - tz) * dx0 + tz * dx1, (1 - tz) * (x10 - x00) + tz * (x11 - x01), y1 - y0);
  return y0 + tz * (y1 - y0);
}

void DistanceField::sample8(const float* x, const float* y, const float* z, float* out) const {
#if defined(__AVX2__)
  if (empty()) {
    for (int q = 0; q < 8; ++q) out[q] = std::numeric_limits<float>::infinity();
    return;
  }
  const __m256 inv = _mm256_set1_ps(inv_h_);
  const __m256 fx =
      _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(x), _mm256_set1_ps(origin_.x())), inv);
  const __m256 fy =
      _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(y), _mm256_set1_ps(origin_.y())), inv);
  const __m256 fz =
      _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(z), _mm256_set1_ps(origin_.z())), inv);
  // on the grid (false for a NaN); the rest read vertex 0 and take +band
  const __m256 zero = _mm256_setzero_ps();
  __m256 on =
      _mm256_and_ps(_mm256_cmp_ps(fx, zero, _CMP_GE_OQ), _mm256_cmp_ps(fy, zero, _CMP_GE_OQ));
  on = _mm256_and_ps(on, _mm256_cmp_ps(fz, zero, _CMP_GE_OQ));
  on = _mm256_and_ps(on,
                     _mm256_cmp_ps(fx, _mm256_set1_ps(static_cast<float>(n_[0] - 1)), _CMP_LE_OQ));
  on = _mm256_and_ps(on,
                     _mm256_cmp_ps(fy, _mm256_set1_ps(static_cast<float>(n_[1] - 1)), _CMP_LE_OQ));
  on = _mm256_and_ps(on,
                     _mm256_cmp_ps(fz, _mm256_set1_ps(static_cast<float>(n_[2] - 1)), _CMP_LE_OQ));
  const __m256 gx = _mm256_and_ps(fx, on), gy = _mm256_and_ps(fy, on), gz = _mm256_and_ps(fz, on);
  const __m256i i = _mm256_min_epi32(_mm256_cvttps_epi32(gx), _mm256_set1_epi32(n_[0] - 2));
  const __m256i j = _mm256_min_epi32(_mm256_cvttps_epi32(gy), _mm256_set1_epi32(n_[1] - 2));
  const __m256i k = _mm256_min_epi32(_mm256_cvttps_epi32(gz), _mm256_set1_epi32(n_[2] - 2));
  const __m256 tx = _mm256_sub_ps(gx, _mm256_cvtepi32_ps(i));
  const __m256 ty = _mm256_sub_ps(gy, _mm256_cvtepi32_ps(j));
  const __m256 tz = _mm256_sub_ps(gz, _mm256_cvtepi32_ps(k));
  const int sy = n_[0], sz = n_[0] * n_[1];
  const __m256i o = _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(k, _mm256_set1_epi32(sz)),
                                                      _mm256_mullo_epi32(j, _mm256_set1_epi32(sy))),
                                     i);
  const float* d = d_.data();
  const auto at = [&](int offset) {
    return _mm256_i32gather_ps(d, _mm256_add_epi32(o, _mm256_set1_epi32(offset)), 4);
  };
  const auto lerp = [](__m256 a, __m256 b, __m256 t) {
    return _mm256_add_ps(a, _mm256_mul_ps(t, _mm256_sub_ps(b, a)));
  };
  const __m256 x00 = lerp(at(0), at(1), tx), x10 = lerp(at(sy), at(sy + 1), tx);
  const __m256 x01 = lerp(at(sz), at(sz + 1), tx), x11 = lerp(at(sz + sy), at(sz + sy + 1), tx);
  const __m256 v = lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
  _mm256_storeu_ps(out, _mm256_blendv_ps(_mm256_set1_ps(band_), v, on));
#else
  for (int q = 0; q < 8; ++q) {
    Vec3 g;
    out[q] = sample(Vec3(x[q], y[q], z[q]), g);
  }
#endif
}

float DistanceField::clearance(const Vec3& p) const {
  // m: far above the float rounding of a vertex's distance and of |p − v|
  constexpr float kRounding = 1e-6f;
  if (empty()) return 0.0f;
  int i, j, k;
  Vec3 f;
  if (!cellOf(p, i, j, k, f)) {
    // off the grid (which holds the bounds and band around them): outside the bounds
    const float out = (lo_ - p).cwiseMax(p - hi_).cwiseMax(0.0f).norm() - kRounding;
    return std::isfinite(out) ? std::max(out, 0.0f) : 0.0f;
  }
  float best = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int vi = i + (c & 1), vj = j + ((c >> 1) & 1), vk = k + (c >> 2);
    const float d = d_[index(vi, vj, vk)];
    if (!(d > 0.0f)) continue;  // inside
    best = std::max(best, d - (p - vertexPosition(vi, vj, vk)).norm() - kRounding);
  }
  return best;
}

float DistanceField::segmentClearance(const Vec3& a, const Vec3& b, float need) const {
  if (empty()) return 0.0f;
  const Vec3 d = b - a;
  const float len = d.norm();
  if (!std::isfinite(len)) return 0.0f;
  // (at most 1024 points: a longer segment takes longer steps, a weaker bound)
  const float want = std::ceil(len / (kSegmentStep * h_));
  const int steps = want > 1024.0f ? 1024 : std::max(1, static_cast<int>(want));
  const float half = 0.5f * len / static_cast<float>(steps);
  float least = std::numeric_limits<float>::infinity();
  for (int k = 0; k <= steps && least >= need; ++k)
    least = std::min(least,
                     clearance(a + (static_cast<float>(k) / static_cast<float>(steps)) * d) - half);
  return std::max(least, 0.0f);
}

}  // namespace hairlod::collide
