// Weighted sample elimination (Yuksel 2015) over a dense uniform grid of neighbours.

#include "style/sample_elimination.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace hairlod::style {
namespace {

// Yuksel's defaults: weight exponent alpha, r_min scale beta and exponent gamma.
constexpr double kAlpha = 8.0;
constexpr double kBeta = 0.65;
constexpr double kGamma = 1.5;

// points below this count are compared pairwise by minimumSpacing
constexpr std::size_t kBruteForceLimit = 4096;

// the dense grid holds at most this many cells per point (plus a few); beyond it the
// cells are made larger, which costs distance tests but keeps the memory O(n)
constexpr double kCellsPerPoint = 8.0;
constexpr double kExtraCells = 4096.0;
constexpr double kMaxCells = static_cast<double>(1 << 28);

inline double distanceSquared(const Vec3d& a, const Vec3d& b) {
  const double dx = a.x() - b.x();
  const double dy = a.y() - b.y();
  const double dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

// A uniform grid over the bounding box of the points, with the points counting-sorted by
// cell index x + nx (y + ny z), so each cell, and each run of cells along x, is one
// contiguous range of the sorted arrays. Every pair closer than `cell_size` lies in
// adjacent cells.
struct CellGrid {
  double cell_size = 0.0;
  int nx = 1, ny = 1, nz = 1;   // cells along each axis
  std::vector<int> cell_start;  // first sorted point of each cell   (nx ny nz + 1)
  std::vector<int> cell;        // cell index of each point          (n, sorted)
  std::vector<Vec3d> position;  // position of each point            (n, sorted)
  std::vector<int> original;    // input index of each point         (n, sorted)

  // calls fn(k) for every sorted point k in the 3x3x3 cells around cell c
  template <class Fn>
  void forEachNear(int c, Fn&& fn) const {
    const int cx = c % nx;
    const int cy = (c / nx) % ny;
    const int cz = c / (nx * ny);
    const int x0 = std::max(cx - 1, 0);
    const int x1 = std::min(cx + 1, nx - 1);
    for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, nz - 1); ++z) {
      for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
        const int row = (z * ny + y) * nx;
        const int end = cell_start[row + x1 + 1];
        for (int k = cell_start[row + x0]; k < end; ++k) fn(k);
      }
    }
  }
};

// the cell coordinate of `v` (a distance from the grid origin) on an axis of `cells` cells
inline int cellCoord(double v, double inv_cell, int cells) {
  const double c = std::floor(v * inv_cell);
  if (!(c > 0.0)) return 0;  // also catches NaN
  return c < cells - 1 ? static_cast<int>(c) : cells - 1;
}

// a grid with cells of at least `min_cell_size` (larger where the box would need too many)
CellGrid buildGrid(const std::vector<Vec3>& points, double min_cell_size) {
  const int n = static_cast<int>(points.size());
  CellGrid g;

  // bounding box
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = -lo;
  for (const Vec3& p : points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  Vec3d extent = (hi - lo).cwiseMax(0.0);
  if (!extent.allFinite()) extent.setZero();  // odd input: everything in one cell

  // cell size and counts, growing the cells until the grid is small enough
  const double max_cells = std::min(kCellsPerPoint * n + kExtraCells, kMaxCells);
  double cell = min_cell_size > 0.0 ? min_cell_size : std::numeric_limits<double>::min();
  Vec3d dims;
  for (;; cell *= 1.5) {
    dims = (extent / cell).array().floor() + 1.0;
    if (dims.prod() <= max_cells) break;
  }
  g.cell_size = cell;
  g.nx = static_cast<int>(dims.x());
  g.ny = static_cast<int>(dims.y());
  g.nz = static_cast<int>(dims.z());

  // cell of every input point
  const double inv_cell = 1.0 / cell;
  std::vector<int> cell_of(n);
  for (int i = 0; i < n; ++i) {
    const Vec3d d = points[i].cast<double>() - lo;
    cell_of[i] =
        cellCoord(d.x(), inv_cell, g.nx) +
        g.nx * (cellCoord(d.y(), inv_cell, g.ny) + g.ny * cellCoord(d.z(), inv_cell, g.nz));
  }

  // counting sort by cell (stable, so input order is kept within a cell)
  const int cells = g.nx * g.ny * g.nz;
  g.cell_start.assign(cells + 1, 0);
  for (int i = 0; i < n; ++i) ++g.cell_start[cell_of[i] + 1];
  std::partial_sum(g.cell_start.begin(), g.cell_start.end(), g.cell_start.begin());
  std::vector<int> next(g.cell_start.begin(), g.cell_start.end() - 1);
  g.cell.resize(n);
  g.position.resize(n);
  g.original.resize(n);
  for (int i = 0; i < n; ++i) {
    const int k = next[cell_of[i]]++;
    g.cell[k] = cell_of[i];
    g.position[k] = points[i].cast<double>();
    g.original[k] = i;
  }
  return g;
}

// An indexed binary max-heap of points ordered by weight, ties going to the lower tie
// key (the input index), so that the order of removal is fully determined by the input.
// The weights live in the heap entries, so a comparison touches no other array.
class WeightHeap {
 public:
  WeightHeap(const std::vector<double>& weight, const std::vector<int>& tie_key)
      : heap_(weight.size()), slot_(weight.size()) {
    for (int k = 0; k < size(); ++k) {
      heap_[k] = {weight[k], tie_key[k], k};
      slot_[k] = k;
    }
    for (int s = size() / 2 - 1; s >= 0; --s) siftDown(s);
  }

  int size() const { return static_cast<int>(heap_.size()); }
  int top() const { return heap_.front().point; }
  bool contains(int k) const { return slot_[k] >= 0; }

  // removes the top point
  void pop() {
    slot_[heap_.front().point] = -1;
    heap_.front() = heap_.back();
    heap_.pop_back();
    if (!heap_.empty()) {
      slot_[heap_.front().point] = 0;
      siftDown(0);
    }
  }

  // lowers the weight of point k (still in the heap) by `amount` >= 0
  void decrease(int k, double amount) {
    const int s = slot_[k];
    heap_[s].weight -= amount;
    siftDown(s);
  }

 private:
  struct Entry {
    double weight;
    int tie_key;
    int point;
  };

  static bool above(const Entry& a, const Entry& b) {
    return a.weight > b.weight || (a.weight == b.weight && a.tie_key < b.tie_key);
  }

  void siftDown(int s) {
    const int n = size();
    const Entry e = heap_[s];
    for (;;) {
      int child = 2 * s + 1;
      if (child >= n) break;
      if (child + 1 < n && above(heap_[child + 1], heap_[child])) ++child;
      if (!above(heap_[child], e)) break;
      heap_[s] = heap_[child];
      slot_[heap_[s].point] = s;
      s = child;
    }
    heap_[s] = e;
    slot_[e.point] = s;
  }

  std::vector<Entry> heap_;  // entry at each heap slot               (size)
  std::vector<int> slot_;    // heap slot of each point, -1 once popped (n)
};

}  // namespace

std::vector<int> eliminateSamples(const std::vector<Vec3>& candidates, int count,
                                  double surface_area) {
  if (candidates.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument("eliminateSamples: too many candidates");
  }
  const int m = static_cast<int>(candidates.size());
  if (count <= 0 || count > m) {
    throw std::invalid_argument("eliminateSamples: count must be in [1, candidates.size()]");
  }

  // nothing to eliminate
  std::vector<int> result(count);
  if (count == m) {
    std::iota(result.begin(), result.end(), 0);
    return result;
  }
  if (!(surface_area > 0.0) || !std::isfinite(surface_area)) {
    throw std::invalid_argument("eliminateSamples: surface_area must be positive and finite");
  }

  // radii: the maximal Poisson-disk radius on a 2D surface, and Yuksel's r_min
  const double r_max = std::sqrt(surface_area / (2.0 * std::sqrt(3.0) * count));
  const double r_min = r_max * (1.0 - std::pow(static_cast<double>(count) / m, kGamma)) * kBeta;
  const double reach = 2.0 * r_max;
  const double reach2 = reach * reach;
  const double inv_reach = 1.0 / reach;

  // w_ij = (1 - max(d_ij, r_min) / 2 r_max)^alpha for d_ij < 2 r_max
  static_assert(kAlpha == 8.0, "pairWeight raises to the 8th power by squaring");
  const auto pairWeight = [&](double d2) {
    const double t = 1.0 - std::max(std::sqrt(d2), r_min) * inv_reach;
    const double t2 = t * t;
    const double t4 = t2 * t2;
    return t4 * t4;
  };

  // neighbour grid with cells of at least 2 r_max; all work below is in its sorted order
  const CellGrid grid = buildGrid(candidates, reach);

  // weight of each candidate: the sum over its neighbours (each pair visited once)
  std::vector<double> weight(m, 0.0);
  for (int k = 0; k < m; ++k) {
    const Vec3d& p = grid.position[k];
    double sum = 0.0;
    grid.forEachNear(grid.cell[k], [&](int j) {
      const double d2 = distanceSquared(p, grid.position[j]);
      if (j > k && d2 < reach2) {
        const double w = pairWeight(d2);
        sum += w;
        weight[j] += w;
      }
    });
    weight[k] += sum;
  }

  // eliminate the heaviest candidate until `count` remain
  // (the heap's own arrays are the only state; nothing is allocated in the loop)
  WeightHeap heap(weight, grid.original);
  while (heap.size() > count) {
    const int k = heap.top();
    heap.pop();
    const Vec3d& p = grid.position[k];
    grid.forEachNear(grid.cell[k], [&](int j) {
      if (!heap.contains(j)) return;
      const double d2 = distanceSquared(p, grid.position[j]);
      if (d2 < reach2) heap.decrease(j, pairWeight(d2));
    });
  }

  // survivors in input order
  int out = 0;
  for (int k = 0; k < m; ++k) {
    if (heap.contains(k)) result[out++] = grid.original[k];
  }
  std::sort(result.begin(), result.end());
  return result;
}

double minimumSpacing(const std::vector<Vec3>& points) {
  const std::size_t n = points.size();
  if (n < 2) return std::numeric_limits<double>::infinity();

  // bounding box; a non-finite one is left to the brute force
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = -lo;
  for (const Vec3& p : points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const double diagonal = (hi - lo).norm();
  if (diagonal == 0.0) return 0.0;

  // small or odd sets: every pair
  if (n < kBruteForceLimit || !std::isfinite(diagonal)) {
    double best2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3d a = points[i].cast<double>();
      for (std::size_t j = i + 1; j < n; ++j) {
        best2 = std::min(best2, distanceSquared(a, points[j].cast<double>()));
      }
    }
    return std::sqrt(best2);
  }

  // grid: any pair closer than the cell size lies in adjacent cells, so a closest pair
  // found below the cell size is the answer; otherwise retry with cells twice as large.
  // The first size is the spacing of n points spread over a surface the size of the box.
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument("minimumSpacing: too many points");
  }
  for (double cell = diagonal / std::sqrt(static_cast<double>(n));; cell *= 2.0) {
    const CellGrid grid = buildGrid(points, cell);
    double best2 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < static_cast<int>(n); ++k) {
      const Vec3d& p = grid.position[k];
      grid.forEachNear(grid.cell[k], [&](int j) {
        if (j > k) best2 = std::min(best2, distanceSquared(p, grid.position[j]));
      });
    }
    if (best2 < grid.cell_size * grid.cell_size) return std::sqrt(best2);
    cell = grid.cell_size;
  }
}

}  // namespace hairlod::style
