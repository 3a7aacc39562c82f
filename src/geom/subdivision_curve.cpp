#include "geom/subdivision_curve.h"

#include <stdexcept>

namespace hairlod::geom {
namespace {

// a sparse row: control point indices and weights
struct Row {
  std::vector<int> source;
  std::vector<float> weight;
  void add(const Row& r, float w) {
    for (std::size_t k = 0; k < r.source.size(); ++k) {
      bool merged = false;
      for (std::size_t j = 0; j < source.size(); ++j)
        if (source[j] == r.source[k]) {
          weight[j] += w * r.weight[k];
          merged = true;
          break;
        }
      if (!merged) {
        source.push_back(r.source[k]);
        weight.push_back(w * r.weight[k]);
      }
    }
  }
};

// neighbour j of a level's points, with the reflection rule at the ends
Row neighbour(const std::vector<Row>& rows, int j) {
  const int n = static_cast<int>(rows.size());
  if (j >= 0 && j < n) return rows[j];
  Row r;
  if (j < 0) {  // p_{-1} = 2 p_0 - p_1
    r.add(rows[0], 2.0f);
    r.add(rows[1], -1.0f);
  } else {  // p_n = 2 p_{n-1} - p_{n-2}
    r.add(rows[n - 1], 2.0f);
    r.add(rows[n - 2], -1.0f);
  }
  return r;
}

}  // namespace

CurveStencils buildCurveStencils(int n, int levels) {
  if (n < 2 || levels < 0 || levels > 8)
    throw std::invalid_argument("buildCurveStencils: need n >= 2 and 0 <= levels <= 8");
  // level 0: the identity
  std::vector<Row> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) rows[i] = Row{{i}, {1.0f}};
  for (int l = 0; l < levels; ++l) {
    const int m = static_cast<int>(rows.size());
    std::vector<Row> next;
    next.reserve(static_cast<std::size_t>(2 * m - 1));
    for (int i = 0; i < m; ++i) {
      next.push_back(rows[i]);
      if (i + 1 == m) break;
      Row r;
      r.add(neighbour(rows, i - 1), -1.0f / 16);
      r.add(rows[i], 9.0f / 16);
      r.add(rows[i + 1], 9.0f / 16);
      r.add(neighbour(rows, i + 2), -1.0f / 16);
      next.push_back(std::move(r));
    }
    rows = std::move(next);
  }
  CurveStencils t;
  t.control_points = n;
  t.levels = levels;
  t.offset.push_back(0);
  for (const Row& r : rows) {
    for (std::size_t k = 0; k < r.source.size(); ++k) {
      if (r.weight[k] == 0.0f) continue;
      t.source.push_back(r.source[k]);
      t.weight.push_back(r.weight[k]);
    }
    t.offset.push_back(static_cast<int>(t.source.size()));
  }
  return t;
}

void applyStencils(const CurveStencils& t, const Vec3* in, Vec3* out) {
  const int np = t.pointCount();
  const int* src = t.source.data();
  const float* w = t.weight.data();
  for (int k = 0; k < np; ++k) {
    Vec3 p = Vec3::Zero();
    for (int e = t.offset[k]; e < t.offset[k + 1]; ++e) p += w[e] * in[src[e]];
    out[k] = p;
  }
}

namespace {

// one level of one coordinate: m points of a into 2m − 1 points of b
inline void fourPointLevel(const float* a, int m, float* b) {
  const float before = 2.0f * a[0] - a[1], after = 2.0f * a[m - 1] - a[m - 2];
  for (int i = 0; i + 1 < m; ++i) {
    const float p0 = i > 0 ? a[i - 1] : before;
    const float p3 = i + 2 < m ? a[i + 2] : after;
    b[2 * i] = a[i];
    b[2 * i + 1] = (9.0f * (a[i] + a[i + 1]) - (p0 + p3)) * (1.0f / 16.0f);
  }
  b[2 * (m - 1)] = a[m - 1];
}

}  // namespace

void subdivideCurve(const float* in_x, const float* in_y, const float* in_z, int n, int levels,
                    float* out_x, float* out_y, float* out_z) {
  constexpr int kMax = 63 * 8 + 1;  // the largest intermediate level: 64 nodes, 3 levels
  float ping[3][kMax], pong[3][kMax];
  const float* in[3] = {in_x, in_y, in_z};
  float* out[3] = {out_x, out_y, out_z};
  for (int c = 0; c < 3; ++c) {
    if (levels == 0) {
      for (int i = 0; i < n; ++i) out[c][i] = in[c][i];
      continue;
    }
    const float* a = in[c];
    int m = n;
    for (int l = 0; l < levels; ++l) {
      float* b = l + 1 == levels ? out[c] : (l % 2 == 0 ? ping[c] : pong[c]);
      fourPointLevel(a, m, b);
      a = b;
      m = 2 * m - 1;
    }
  }
}

std::vector<Vec3> subdivideOnce(const std::vector<Vec3>& p) {
  const int n = static_cast<int>(p.size());
  auto at = [&](int j) -> Vec3 {
    if (j < 0) return 2.0f * p[0] - p[1];
    if (j >= n) return 2.0f * p[n - 1] - p[n - 2];
    return p[j];
  };
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(2 * n - 1));
  for (int i = 0; i < n; ++i) {
    out.push_back(p[i]);
    if (i + 1 < n) out.push_back((-at(i - 1) + 9.0f * p[i] + 9.0f * p[i + 1] - at(i + 2)) / 16.0f);
  }
  return out;
}

}  // namespace hairlod::geom
