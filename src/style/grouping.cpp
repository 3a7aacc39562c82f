#include "style/grouping.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace hairlod::style {
namespace {

// splits [0, n) into parts of sizes differing by at most one; returns part starts (+n)
std::vector<int> evenSplit(int n, int parts) {
  std::vector<int> b(static_cast<std::size_t>(parts) + 1);
  for (int i = 0; i <= parts; ++i) b[i] = static_cast<int>((static_cast<long long>(n) * i) / parts);
  return b;
}

// largest-remainder apportionment of `total` over weights, each at least 1 and at most cap[i]
std::vector<int> apportion(const std::vector<double>& w, int total, const std::vector<int>& cap) {
  const int n = static_cast<int>(w.size());
  const double sum = std::accumulate(w.begin(), w.end(), 0.0);
  std::vector<int> out(n);
  std::vector<double> rem(n);
  int used = 0;
  for (int i = 0; i < n; ++i) {
    const double exact = total * w[i] / sum;
    out[i] = std::clamp(static_cast<int>(std::floor(exact)), 1, cap[i]);
    rem[i] = exact - out[i];
    used += out[i];
  }
  // hand out (or take back) one at a time by remainder, respecting the caps
  while (used != total) {
    int best = -1;
    for (int i = 0; i < n; ++i) {
      if (used < total && out[i] < cap[i] && (best < 0 || rem[i] > rem[best])) best = i;
      if (used > total && out[i] > 1 && (best < 0 || rem[i] < rem[best])) best = i;
    }
    if (best < 0) break;
    const int step = used < total ? 1 : -1;
    out[best] += step;
    rem[best] -= step;
    used += step;
  }
  return used == total ? out : std::vector<int>{};
}

}  // namespace

Grouping groupStrands(const std::vector<ScalpPoint>& roots, int strips, int k) {
  const int n = static_cast<int>(roots.size());
  if (strips < 1 || k < 1 || static_cast<long long>(strips) * k > n)
    throw std::invalid_argument("groupStrands: need at least strips × k strands");

  // strands ordered by angle from the parting point
  std::vector<int> by_s(n);
  std::iota(by_s.begin(), by_s.end(), 0);
  std::stable_sort(by_s.begin(), by_s.end(), [&](int a, int b) { return roots[a].s < roots[b].s; });

  // try row counts from the natural one down to a single row until the split is valid
  const int natural = std::max(1, static_cast<int>(std::lround(std::sqrt(strips / 2.5))));
  for (int rows = natural; rows >= 1; --rows) {
    const std::vector<int> rb = evenSplit(n, rows);
    std::vector<double> weight(rows);
    std::vector<int> cap(rows);
    for (int r = 0; r < rows; ++r) {
      // strips per row ∝ circumference ≈ strands in the row / its width in s
      const float s0 = roots[by_s[rb[r]]].s, s1 = roots[by_s[rb[r + 1] - 1]].s;
      weight[r] = (rb[r + 1] - rb[r]) / std::max(1e-3, static_cast<double>(s1 - s0));
      cap[r] = (rb[r + 1] - rb[r]) / k;
    }
    const std::vector<int> per_row = apportion(weight, strips, cap);
    if (per_row.empty()) continue;

    Grouping g;
    g.cluster_begin.push_back(0);
    g.strip_begin.push_back(0);
    for (int r = 0; r < rows; ++r) {
      // the row's strands ordered by azimuth
      std::vector<int> row(by_s.begin() + rb[r], by_s.begin() + rb[r + 1]);
      std::stable_sort(row.begin(), row.end(),
                       [&](int a, int b) { return roots[a].azimuth < roots[b].azimuth; });
      const std::vector<int> sb = evenSplit(static_cast<int>(row.size()), per_row[r]);
      for (int st = 0; st < per_row[r]; ++st) {
        const int len = sb[st + 1] - sb[st];
        const std::vector<int> cb = evenSplit(len, k);
        for (int c = 0; c < k; ++c) {
          for (int i = sb[st] + cb[c]; i < sb[st] + cb[c + 1]; ++i) g.strand_root.push_back(row[i]);
          g.cluster_begin.push_back(static_cast<int>(g.strand_root.size()));
        }
        g.strip_begin.push_back(static_cast<int>(g.cluster_begin.size()) - 1);
        g.strip_ring.push_back(r);
      }
    }
    return g;
  }
  throw std::invalid_argument("groupStrands: cannot split the strands into strips");
}

}  // namespace hairlod::style
